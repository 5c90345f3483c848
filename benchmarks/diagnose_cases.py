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

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from demo_rig import build_rig  # noqa: E402
from rig_recordings import (PROOF_CASES, answered_truth, fit_cell, improvement,  # noqa: E402
                            make_recording, proof_truth, proof_verdict, top_answer)

import hydromech  # noqa: E402

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]


def run_case(effect, work, T=8.0, friction=False, kind=None):
    """Diagnose one concealed effect with the full candidate library; returns what the table
    prints."""
    kind_default, key, truth, _, rig = proof_truth(effect)
    kind = kind or kind_default
    rec = make_recording(effect, os.path.join(work, f"{effect}.csv"), kind=kind, T=T,
                         friction=friction, **rig)
    model = build_rig("updated", friction=friction, **rig)
    t0 = time.perf_counter()
    d = hydromech.diagnose(model, rec, inputs=["reference"], outputs=CHANNELS,
                           workdir=os.path.join(work, effect), progress=False)
    dt = time.perf_counter() - t0
    ok, why = proof_verdict(effect, d, friction)
    got = d.missing[0].parameters.get(key) if (d.missing and key) else None
    truth = answered_truth(effect, truth, d, friction)   # a refit of the rig's friction: totals
    drop, excess = improvement(d)
    found = top_answer(d)
    return dict(effect=effect, kind=kind, found=found,
                verdict=d.verdict, why=why, excess=excess,
                got=got, truth=truth, drop=drop, time=dt, ok=ok,
                summary=d.summary() + "\n" + "\n".join(d.log))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--friction", action="store_true", help="rig with Stribeck friction on")
    ap.add_argument("--T", type=float, default=8.0, help="recording length [s]")
    ap.add_argument("--kind", default=None, help="one excitation for every case")
    ap.add_argument("--effects", default=",".join(PROOF_CASES))
    ap.add_argument("--verbose", action="store_true", help="print each diagnosis' summary")
    args = ap.parse_args(argv)
    work = tempfile.mkdtemp(prefix="diagnose_cases_")
    print("| concealed | excitation | found | parameter (fit / truth) | NRMSE drop "
          "| excess drop | verdict | time [s] | pass |")
    print("|---|---|---|---|---|---|---|---|---|")
    for effect in args.effects.split(","):
        r = run_case(effect, work, args.T, args.friction, args.kind)
        par = fit_cell(r["got"], r["truth"])
        print(f"| {effect} | {r['kind']} | {r['found']} | {par} | {r['drop']:.1f}x | "
              f"{r['excess']:.1f}x | {r['verdict']} | {r['time']:.0f} | {'yes' if r['ok'] else 'NO'} |", flush=True)
        if args.verbose:
            print("\n".join("    " + ln for ln in r["summary"].splitlines()), flush=True)


if __name__ == "__main__":
    main()
