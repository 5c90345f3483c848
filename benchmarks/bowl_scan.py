"""The judged error of one candidate over its principal parameter, in the first round's
comparison of a proof case: the bowl a fit through the rig's chaos has to find (README,
"With the rig's own friction").  Each value is one simulation of the candidate model with
the principal parameter at ``factor`` times its nominal value, judged as the diagnosis
judges it (fit band, irreducible error, band powers).

    python benchmarks/bowl_scan.py [--effect gain] [--candidate gain:valve] [--no-friction]
                                   [--T 8] [--factors 1.2,1.3,1.4,1.5] [--realisations]

--realisations judges every value at each solver tolerance of engine.REALISATIONS (each a
realisation of the chaos) and prints them with their mean, as the diagnosis ranks its fits.
"""
import argparse
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from demo_rig import build_rig  # noqa: E402
from rig_recordings import make_recording, proof_truth  # noqa: E402

from hydromech.diagnose import engine, fitting  # noqa: E402
from hydromech.diagnose.candidates import candidates_for  # noqa: E402

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]


def scan(effect, key, factors, T=8.0, friction=True, work=None, tolerances=(1.0,)):
    """[(factor, [judged SSE per tolerance factor])] of candidate ``key`` on the proof case
    ``effect``, and the base model's judged SSEs (per realisation) and chaos jitter."""
    work = work or tempfile.mkdtemp(prefix="bowl_scan_")
    kind, _, _, _, rig = proof_truth(effect)
    rec = make_recording(effect, os.path.join(work, f"{effect}.csv"), kind=kind, T=T,
                         friction=friction, **rig)
    system = build_rig("updated", friction=friction, **rig)
    setup = engine._setup(system, rec, ["reference"], CHANNELS)
    session = engine._Session(work, 1)
    try:
        prepared = engine.play_back(system, rec, ["reference"], CHANNELS)
        fmu = session.fmu("base", prepared)
        problem = fitting.Problem(fmu, CHANNELS, setup.grid, setup.data, setup.scale,
                                  setup.train, setup.valid)
        base = engine._Model(prepared, fmu, engine._calibrate(setup, problem))
        c = next(c for c in candidates_for(base.system, setup.context()) if c.key == key)
        pc = engine._variants(session, base, [c], 0, [])[c.key][1]
        p0 = c.params[0]
        rows = []
        rtol = pc.rtol or 1e-6
        for f in factors:
            rows.append((f, [fitting.sse(pc, engine._run_raw(pc, {p0.name: p0.initial * f},
                                                             rtol=rtol * k), setup.valid)
                             for k in tolerances]))
        return rows, base.comp.sse_runs, base.comp.sse_jitter
    finally:
        session.close()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--effect", default="gain")
    ap.add_argument("--candidate", default="gain:valve")
    ap.add_argument("--no-friction", action="store_true", help="the friction-free rig")
    ap.add_argument("--T", type=float, default=8.0)
    ap.add_argument("--factors", default="1.2,1.25,1.304,1.33,1.36,1.38,1.4,1.42,1.45,1.5,1.6")
    ap.add_argument("--realisations", action="store_true",
                    help="judge each value at every tolerance of engine.REALISATIONS")
    args = ap.parse_args(argv)
    tol = engine.REALISATIONS if args.realisations else (1.0,)
    t0 = time.perf_counter()
    rows, s0, jitter = scan(args.effect, args.candidate,
                            [float(f) for f in args.factors.split(",")], args.T,
                            not args.no_friction, tolerances=tol)
    print(f"{args.effect}, candidate {args.candidate}: nominal model judged SSE "
          + ", ".join(f"{s:.4g}" for s in s0) + f" (mean {np.mean(s0):.4g}), spread over "
          f"realisations of its chaos {jitter:.4g}")
    print("| factor | judged SSE" + (" per tolerance factor " + ", ".join(map(str, tol))
                                    if len(tol) > 1 else "") + " | mean |\n|---|---|---|")
    for f, s in rows:
        print(f"| {f:g} | {', '.join(f'{x:.4g}' for x in s)} | {np.mean(s):.4g} |")
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
