"""The diagnosis proof table: one recording of the demonstration rig per concealed effect
(examples/rig_recordings.py: hydromech's own simulator, sensor noise, the excitation that
case's test would use), each diagnosed with the full candidate library.  Prints the top answer,
the fitted principal parameter against the truth, the NRMSE drop on the most affected channel,
the wall time, and whether the case passes the proof's criteria (right effect, parameter within
20 % of the truth, NRMSE drop at least 5x; none: nothing reported).

    python benchmarks/diagnose_cases.py [--friction] [--T 8] [--effects play,gain] [--kind K]
"""
import argparse
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from demo_rig import PARAMETERS, build_rig  # noqa: E402
from rig_recordings import TRUE_L, make_recording  # noqa: E402

import hydromech  # noqa: E402

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]


def equivalent_f_scale(L_model: float, L_true: float) -> float:
    """The modal frequency factor that gives the model beam (clamping length L_model) the
    static tip compliance sum(phi_tip^2 / w^2) of the true one: the truth of the 'parameter'
    case in the model's own parameter."""
    def compliance(L):
        beam = build_rig("updated", friction=False, L=L)["beam"]
        phi = beam.Phi[beam.tip_dof]
        return float(np.sum(phi**2 / beam.omega**2))
    return float(np.sqrt(compliance(L_model) / compliance(L_true)))


#: effect -> (excitation, principal parameter, truth, compare the deviation from the model's
#: value instead of the value itself: (model value) or None)
CASES = {
    "none": ("fatigue", None, None, None),
    "play": ("fatigue", "gap", 0.2e-3, None),
    "dead_time": ("sweep", "delay", 5e-3, None),
    "friction": ("fatigue", "coulomb", 300.0, None),
    "friction_asymmetric": ("sine", "coulomb_pos", 400.0, None),
    "gain": ("fatigue", "factor", 1.4, 1.0),
    "leakage": ("fatigue", "coefficient", 3e-12, None),
    "entrained_air": ("wide_sweep", "air_fraction", 0.02, None),
    "parameter": ("fatigue", "value", None, 1.0),
}


def truth_of(effect):
    kind, key, truth, ref = CASES[effect]
    if effect == "parameter":
        truth = equivalent_f_scale(PARAMETERS["updated"]["L"], TRUE_L)
    return kind, key, truth, ref


def run_case(effect, work, T=8.0, friction=False, kind=None):
    """Diagnose one concealed effect; returns a dict of what the table prints."""
    kind_default, key, truth, ref = truth_of(effect)
    kind = kind or kind_default
    rig = {"P_s": 5e6} if effect == "entrained_air" else {}
    rec = make_recording(effect, os.path.join(work, f"{effect}.csv"), kind=kind, T=T,
                         friction=friction, **rig)
    model = build_rig("updated", friction=friction, **rig)
    t0 = time.perf_counter()
    d = hydromech.diagnose(model, rec, inputs=["reference"], outputs=CHANNELS,
                           workdir=os.path.join(work, effect), progress=False)
    dt = time.perf_counter() - t0
    found = d.missing[0].effect if d.missing else "none"
    got = d.missing[0].parameters.get(key) if (d.missing and key) else None
    drop = max(d.nrmse_before[c] / max(d.nrmse_after[c], 1e-12) for c in d.channels)
    if effect == "none":
        ok = not d.missing
    else:
        expected = "friction_asymmetric" if effect == "friction_asymmetric" else effect
        err = (abs((got - ref) / (truth - ref) - 1) if ref is not None else
               abs(got / truth - 1)) if isinstance(got, float) else np.inf
        ok = found == expected and err <= 0.2 and drop >= 5
    return dict(effect=effect, kind=kind, found=found, got=got, truth=truth, drop=drop,
                time=dt, ok=ok, summary=d.summary())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--friction", action="store_true", help="rig with Stribeck friction on")
    ap.add_argument("--T", type=float, default=8.0, help="recording length [s]")
    ap.add_argument("--kind", default=None, help="one excitation for every case")
    ap.add_argument("--effects", default=",".join(CASES))
    ap.add_argument("--verbose", action="store_true", help="print each diagnosis' summary")
    args = ap.parse_args(argv)
    work = tempfile.mkdtemp(prefix="diagnose_cases_")
    print("| concealed | excitation | found | parameter (fit / truth) | NRMSE drop | time [s] "
          "| pass |")
    print("|---|---|---|---|---|---|---|")
    for effect in args.effects.split(","):
        r = run_case(effect, work, args.T, args.friction, args.kind)
        par = (f"{r['got']:.4g} / {r['truth']:.4g}" if isinstance(r["got"], float) else
               (f"- / {r['truth']:.4g}" if r["truth"] is not None else ""))
        print(f"| {effect} | {r['kind']} | {r['found']} | {par} | {r['drop']:.1f}x | "
              f"{r['time']:.0f} | {'yes' if r['ok'] else 'NO'} |", flush=True)
        if args.verbose:
            print("\n".join("    " + ln for ln in r["summary"].splitlines()), flush=True)


if __name__ == "__main__":
    main()
