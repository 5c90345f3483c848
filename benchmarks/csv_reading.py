"""Reading a CSV recording: hydromech's load_recording against numpy.loadtxt alone.

    python benchmarks/csv_reading.py [--rows 100000] [--columns 9] [--repeat 5]

Writes a recording of ``rows`` samples (time and columns-1 channels, ``%.10g`` as
Recording.to_csv writes) to a temporary file and prints the best of ``repeat`` wall times of
numpy.loadtxt (the bare parse) and of load_recording (parse, header checks, validation,
uniform-sampling check), and their ratio.  Other work on the machine inflates both.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np


def best_of(fn, repeat: int) -> float:
    """Shortest wall time [s] of ``repeat`` calls of fn()."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None) -> dict:
    """Run the comparison; returns {'loadtxt': s, 'load_recording': s, 'ratio': -}."""
    from hydromech.diagnose.recording import Recording, load_recording
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=100_000, help="samples in the file")
    ap.add_argument("--columns", type=int, default=9, help="columns, time included")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions (the best is kept)")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    t = np.arange(args.rows) * 1e-3
    names = ["x_piston", "F_loadcell", "p_A", "p_B", "reference", "u_valve", "x_spool",
             "p_supply"]
    names = (names * (1 + args.columns // len(names)))[:args.columns - 1]
    names = [n if names.count(n) == 1 else f"{n}_{i}" for i, n in enumerate(names)]
    # magnitudes of a rig's channels in SI (pressures ~1e7 Pa, strokes ~0.05 m)
    scale = {"p": 1e7, "x": 0.05, "F": 1e4}
    rec = Recording(t, {n: scale.get(n[0], 1.0) * rng.standard_normal(args.rows) for n in names})
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "recording.csv")
        rec.to_csv(path)
        size = os.path.getsize(path)
        t_np = best_of(lambda: np.loadtxt(path, delimiter=",", skiprows=1), args.repeat)
        t_hm = best_of(lambda: load_recording(path), args.repeat)
    out = {"loadtxt": t_np, "load_recording": t_hm, "ratio": t_hm / t_np}
    print(f"{args.rows} rows x {args.columns} columns ({size / 1e6:.1f} MB), best of "
          f"{args.repeat}:")
    print(f"  numpy.loadtxt   {t_np:.3f} s")
    print(f"  load_recording  {t_hm:.3f} s  ({out['ratio']:.2f} x numpy.loadtxt)")
    return out


if __name__ == "__main__":
    main()
