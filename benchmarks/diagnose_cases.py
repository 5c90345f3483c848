"""The diagnosis proof table: one recording per concealed effect, each diagnosed with the full
candidate library; prints the top answer, the fitted principal parameter against the truth,
the NRMSE drop on the most affected channel, and the wall time.

    python benchmarks/diagnose_cases.py [--friction] [--kind fatigue|sweep|sine] [--T 8]
"""
import argparse
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from demo_rig import build_rig  # noqa: E402
from rig_recordings import make_recording  # noqa: E402

import hydromech  # noqa: E402

TRUTH = {"none": None, "play": ("gap", 0.2e-3), "dead_time": ("delay", 5e-3),
         "friction": ("coulomb", 300.0), "friction_asymmetric": ("coulomb_pos", 400.0),
         "gain": ("factor", 1.4), "leakage": ("coefficient", 3e-12),
         "entrained_air": ("air_fraction", 0.02), "parameter": ("value", 1.3 * 1.0581e-4)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--friction", action="store_true", help="rig with Stribeck friction on")
    ap.add_argument("--kind", default="fatigue")
    ap.add_argument("--T", type=float, default=8.0)
    ap.add_argument("--effects", default=",".join(TRUTH))
    args = ap.parse_args(argv)
    work = tempfile.mkdtemp(prefix="diagnose_cases_")
    print(f"| concealed | found | parameter (fit / truth) | NRMSE drop | time [s] |")
    print("|---|---|---|---|---|")
    for effect in args.effects.split(","):
        rec = make_recording(effect, os.path.join(work, f"{effect}.csv"), kind=args.kind,
                             T=args.T, friction=args.friction)
        model = build_rig("updated", friction=args.friction)
        t0 = time.perf_counter()
        d = hydromech.diagnose(model, rec, inputs=["reference"],
                               outputs=["x_piston", "F_loadcell", "p_A", "p_B"],
                               workdir=os.path.join(work, effect), progress=False)
        dt = time.perf_counter() - t0
        found = d.missing[0].effect if d.missing else "none"
        par = ""
        if TRUTH[effect] and d.missing:
            k, v = TRUTH[effect]
            got = d.missing[0].parameters.get(k)
            par = f"{got:.4g} / {v:.4g}" if isinstance(got, float) else f"- / {v:.4g}"
        drop = max(d.nrmse_before[c] / max(d.nrmse_after[c], 1e-12) for c in d.channels)
        print(f"| {effect} | {found} | {par} | {drop:.1f}x | {dt:.0f} |", flush=True)


if __name__ == "__main__":
    main()
