"""Held-out diagnosis cases: machines, places, sizes and excitations that no decision rule of
the diagnosis was tuned on.

The proof table (benchmarks/diagnose_cases.py) is the set the engine was developed against:
one recording per effect of the demonstration rig, one size each, mostly the fatigue profile.
These cases were written down in session 9, after the engine's rules of that session were
fixed, and were run once: their results are reported as they came out, not used to change a
rule.  Each differs from its proof case in at least two of: the machine (the rig fed by a
power unit through hoses, examples/hpu_rig.py; in session 14 a circuit built from parts,
examples/parts_rig.py; in session 15 a rotary torsion rig, examples/motor_rig.py), the place of the effect, its size, the excitation and the
profile's seed.  Friction is off in truth and model (the friction-on
cases are the proof table's).

Pass: the top answer is the concealed effect, its principal parameter lies within 20 % of the
truth and the most improved channel's NRMSE drops at least 5x (for 'none': nothing reported).
The component the answer names is printed beside it.

    python benchmarks/diagnose_holdout.py [--cases hpu_none,hpu_leakage] [--verbose]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from demo_rig import build_rig  # noqa: E402
from hpu_rig import build_hpu_rig  # noqa: E402
from motor_rig import CHANNELS as MOTOR_CHANNELS  # noqa: E402
from motor_rig import NOISE as MOTOR_NOISE  # noqa: E402
from motor_rig import motor_rig  # noqa: E402
from parts_rig import parts_rig  # noqa: E402
from rig_recordings import (answer_verdict, fit_cell, improvement, record,  # noqa: E402
                            top_answer)

import hydromech  # noqa: E402
from hydromech.components import rotational as ro  # noqa: E402
from hydromech.components import signal as sg  # noqa: E402
from hydromech.components import translational as tr  # noqa: E402
from hydromech.diagnose import RecordingError  # noqa: E402

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]


def _demo(name, **kw):
    return build_rig("updated", friction=False, name=name, **kw)


def _hpu(name, **kw):
    # two segments a line: the hoses' first modes, at a fraction of the states of six
    return build_hpu_rig("updated", friction=False, segments=2, name=name, **kw)


def _leak(s, C):
    s["cyl"].params["C_leak"].value = C
    return s


def _delay(s, T, a, b):
    d = s.add(sg.TransportDelay("true_delay", order=4, T=T))
    s.insert(d, a(s), b(s), port_a="u", port_b="y")
    return s


def _valve_gain(s, k):
    s["valve"].params["K_v"].value *= k
    return s


def _coulomb(s, F_c, F_v):
    g = s.add(tr.Fixed("true_ground"))
    f = s.add(tr.CoulombFriction("true_friction", F_c_pos=F_c, F_c_neg=F_c, F_v=F_v))
    s.connect(g.flange, f.flange_a)
    s.connect(f.flange_b, s["cyl"].flange)
    return s


def _parts_friction(s, F_c, F_v):
    g = s.add(tr.Fixed("true_housing"))
    f = s.add(tr.StribeckFriction("true_friction", F_s=F_c, F_c=F_c, F_v=F_v, c_v=1.0,
                                  v_th=1e-3))
    s.connect(g.flange, f.flange_a)
    s.connect(f.flange_b, s["rod"].flange)
    return s


def _parts_play(s, gap):
    s.insert(tr.Play("true_play", g=gap), "loadcell.flange_b", "load.flange_a")
    return s


def _gear_backlash(s, b):
    r = s["gearbox"].params["ratio"].value
    s.replace("gearbox", ro.GearWithBacklash("gearbox", ratio=r, b=b, c=2e5, d=20.0))
    return s


def _coupling_play(s, b):
    s.insert(ro.Backlash("true_coupling", b=b, c=5e5, d=20.0), "torque_cell.flange_b",
             "shaft.flange_a")
    return s


def _load_friction(s, tau_c, d_v):
    g = s.add(ro.Fixed("true_bearing_housing"))
    f = s.add(ro.CoulombFriction("true_bearing", tau_c_pos=tau_c, tau_c_neg=tau_c, d_v=d_v))
    s.connect(g.flange, f.flange_a)
    s.connect(f.flange_b, s["load"].flange)
    return s


#: the recorded channels (the input first) and sensor noise of the rotary rig's cases
MOTOR = (MOTOR_CHANNELS, MOTOR_NOISE)

#: name: (truth builder, model builder, excitation, seed, effect, parameter, truth, model
#: value or None (then the truth is compared with the fitted value itself)[, (channels,
#: noise) of another machine than the demonstration rig])
CASES = {
    "hpu_none": (lambda: _hpu("truth"), lambda: _hpu("model"), "fatigue", 11,
                 "none", None, None, None),
    "hpu_leakage": (lambda: _leak(_hpu("truth"), 5e-12), lambda: _hpu("model"), "fatigue", 12,
                    "leakage", "coefficient", 5e-12, None),
    "hpu_dead_time": (lambda: _delay(_hpu("truth"), 8e-3, lambda s: s["ctrl"].y,
                                     lambda s: s["valve"].u),
                      lambda: _hpu("model"), "sweep", 0, "dead_time", "delay", 8e-3, None),
    # session 10: the power-unit rig cannot run the sweep (its return hose is drawn below
    # vacuum at 5.4 s, with or without the delay; the line has no cavitation model), so the
    # same delay on the sine, declared before it was diagnosed
    "hpu_dead_time_sine": (lambda: _delay(_hpu("truth"), 8e-3, lambda s: s["ctrl"].y,
                                          lambda s: s["valve"].u),
                           lambda: _hpu("model"), "sine", 0, "dead_time", "delay", 8e-3, None),
    # a delay in the position feedback, not in the valve command
    "feedback_delay": (lambda: _delay(_demo("truth"), 12e-3, lambda s: s["K_sx"].y,
                                      lambda s: s["ctrl"].u_m),
                       lambda: _demo("model"), "sweep", 0, "dead_time", "delay", 12e-3, None),
    "weak_valve": (lambda: _valve_gain(_demo("truth"), 0.75), lambda: _demo("model"), "sine", 0,
                   "gain", "factor", 0.75, 1.0),
    "wide_play": (lambda: _demo("truth", interface="play", gap=0.4e-3),
                  lambda: _demo("model"), "sweep", 0, "play", "gap", 0.4e-3, None),
    "heavy_friction": (lambda: _coulomb(_demo("truth"), 500.0, 100.0), lambda: _demo("model"),
                       "sine", 0, "friction", "coulomb", 500.0, None),
    # session 14: a circuit from parts (examples/parts_rig.py: no cylinder class, a PID, a
    # spring-damper load), written down before the first run and run once at 4 s
    "parts_friction": (lambda: _parts_friction(parts_rig(), 250.0, 300.0), parts_rig, "sine",
                       0, "friction", "coulomb", 250.0, None),
    "parts_dead_time": (lambda: _delay(parts_rig(), 6e-3, lambda s: s["ctrl"].y,
                                       lambda s: s["valve"].u),
                        parts_rig, "sweep", 0, "dead_time", "delay", 6e-3, None),
    "parts_gain": (lambda: _valve_gain(parts_rig(), 0.8), parts_rig, "fatigue", 0, "gain",
                   "factor", 0.8, 1.0),
    "parts_play": (lambda: _parts_play(parts_rig(), 0.3e-3), parts_rig, "fatigue", 0, "play",
                   "gap", 0.3e-3, None),
    "parts_leakage": (lambda: parts_rig(C_leak=3e-12), parts_rig, "fatigue", 0, "leakage",
                      "coefficient", 3e-12, None),
    "parts_air": (lambda: parts_rig(air=0.02, P_s=5e6), lambda: parts_rig(P_s=5e6),
                  "wide_sweep", 0, "entrained_air", "air_fraction", 0.02, None),
    # session 15: a rotary torsion test rig (examples/motor_rig.py: electric drive, gearbox,
    # torque cell, shaft, clamped specimen; another domain, another controller), written down
    # before the first run and run once at 4 s, 1 kHz
    "motor_none": (lambda: motor_rig("truth"), motor_rig, "fatigue", 21, "none", None, None,
                   None, MOTOR),
    "motor_gear_backlash": (lambda: _gear_backlash(motor_rig("truth"), 3e-3), motor_rig,
                            "sine", 0, "play", "gap", 3e-3, None, MOTOR),
    "motor_coupling_play": (lambda: _coupling_play(motor_rig("truth"), 2e-3), motor_rig,
                            "fatigue", 22, "play", "gap", 2e-3, None, MOTOR),
    "motor_load_friction": (lambda: _load_friction(motor_rig("truth"), 4.0, 1.0), motor_rig,
                            "sine", 0, "friction", "coulomb", 4.0, None, MOTOR),
    "motor_dead_time": (lambda: _delay(motor_rig("truth"), 4e-3, lambda s: s["ctrl"].y,
                                       lambda s: s["K_t"].u),
                        motor_rig, "sweep", 0, "dead_time", "delay", 4e-3, None, MOTOR),
    # session 15: the 4 ms delay makes the loop unstable (its derivative gain crosses over
    # high: a 2 ms delay diverges too, 1 ms does not); the same place with 1 ms, declared
    # after the 4 ms truth diverged and before it was diagnosed
    "motor_dead_time_1ms": (lambda: _delay(motor_rig("truth"), 1e-3, lambda s: s["ctrl"].y,
                                           lambda s: s["K_t"].u),
                            motor_rig, "sweep", 0, "dead_time", "delay", 1e-3, None, MOTOR),
    "motor_specimen_stiffness": (lambda: motor_rig("truth", c_spec=1400.0), motor_rig,
                                 "fatigue", 23, "parameter", "value", 1400.0, 2000.0, MOTOR),
}


def run_case(name, work, T=8.0, fs=2000.0):
    """Record the truth of case ``name`` (at fs [Hz]), diagnose it with the model and the
    full library."""
    truth_of, model_of, kind, seed, effect, key, truth, ref, *machine = CASES[name]
    channels, noise = machine[0] if machine else (None, None)
    try:
        rec = record(truth_of(), os.path.join(work, f"{name}.csv"), kind=kind, T=T, seed=seed,
                     fs=fs, channels=channels, noise=noise)
    except (hydromech.SimulationError, RecordingError) as e:
        # the truth itself cannot be run as declared (e.g. a hose pressure below vacuum,
        # which the line model refuses, or a loop the concealed effect makes unstable, whose
        # recording diverges): a row that says so, not a diagnosis
        why = str(e).split(": ", 1)[-1].split(" (then:")[0]
        return dict(name=name, kind=kind, effect=effect, found=f"truth not recordable: {why}",
                    got=None, truth=truth, drop=float("nan"), verdict="-", time=0.0,
                    ok=False, summary="")
    t0 = time.perf_counter()
    outputs = channels[1:] if channels else CHANNELS
    d = hydromech.diagnose(model_of(), rec, inputs=["reference"], outputs=outputs,
                           workdir=os.path.join(work, name), progress=False)
    dt = time.perf_counter() - t0
    ok, _, got = answer_verdict(d, effect, key, truth, ref)
    found = top_answer(d, where=True)
    return dict(name=name, kind=kind, effect=effect, found=found, got=got, truth=truth,
                drop=improvement(d)[0], verdict=d.verdict, time=dt, ok=ok,
                summary=d.summary() + "\n" + "\n".join(d.log))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--T", type=float, default=8.0, help="recording length [s]")
    ap.add_argument("--fs", type=float, default=2000.0, help="sampling rate [Hz]")
    ap.add_argument("--verbose", action="store_true", help="print each diagnosis' summary")
    args = ap.parse_args(argv)
    work = tempfile.mkdtemp(prefix="diagnose_holdout_")
    print("| case | excitation | concealed | top answer | fit / truth | NRMSE drop | verdict "
          "| time [s] | pass |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name in args.cases.split(","):
        r = run_case(name, work, args.T, args.fs)
        par = fit_cell(r["got"], r["truth"])
        print(f"| {name} | {r['kind']} | {r['effect']} | {r['found']} | {par} | "
              f"{r['drop']:.1f}x | {r['verdict']} | {r['time']:.0f} | "
              f"{'yes' if r['ok'] else 'NO'} |", flush=True)
        if args.verbose:
            print("\n".join("    " + ln for ln in r["summary"].splitlines()), flush=True)


if __name__ == "__main__":
    main()
