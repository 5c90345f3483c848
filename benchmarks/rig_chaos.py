"""How chaotic is the demonstration rig with its Stribeck friction?  Measures, on the updated
rig in position control under the fatigue profile (the reference played back inside the
model, as a diagnosis does):

- the divergence time: when two runs that differ only by a 0.1 % parameter change (or by the
  solver tolerance) part, i.e. when the moving RMS (50 ms) of their difference first exceeds
  10 % of the channel's spread;
- the parameter sensitivity: the NRMSE between the nominal run and runs with one parameter
  changed by 0.1 % and 1 %, per channel, over the whole record, and the same in the band
  below the reproducible frequency (the time-domain band of the diagnosis) and in band power
  above it (the band-power comparison of hydromech.diagnose.spectra).

    python benchmarks/rig_chaos.py [--T 8]
"""
import argparse
import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "examples"))
from demo_rig import build_rig  # noqa: E402
from rig_recordings import excitation  # noqa: E402

import hydromech  # noqa: E402
from hydromech.components import signal as sg  # noqa: E402
from hydromech.diagnose.spectra import band_edges, block_powers  # noqa: E402

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--T", type=float, default=8.0, help="record length [s]")
    ap.add_argument("--fs", type=float, default=1000.0, help="output rate [Hz]")
    args = ap.parse_args(argv)
    s = build_rig("updated", friction=True)
    t, ref = excitation("fatigue", args.T, 2000.0, 0)
    pb = s.add(sg.TablePlayback("reference_signal", t, ref))
    s.drive_input("reference", pb.y)
    fmu = s.export_fmu(os.path.join(tempfile.mkdtemp(), "rig_friction.fmu"))

    def run(sv=None, rtol=None):
        kw = {"tolerance": rtol} if rtol else {}
        r = hydromech.simulate(fmu, stop_time=t[-1], output=CHANNELS, start_values=sv or {},
                               output_interval=1 / args.fs, **kw)
        return np.column_stack([r[c] for c in CHANNELS])[: t.size // int(2000 / args.fs)]

    base = run()
    scale = np.std(base, axis=0)
    n_win = int(0.05 * args.fs)

    def parting(other):
        d = other - base
        out = []
        for j in range(len(CHANNELS)):
            m = np.sqrt(np.convolve(d[:, j] ** 2, np.ones(n_win) / n_win, mode="same"))
            hit = np.flatnonzero(m > 0.1 * scale[j])
            out.append(t[0] + hit[0] / args.fs if hit.size else float("nan"))
        return out

    print(f"updated rig, friction on, fatigue profile, {args.T:g} s at {args.fs:g} Hz")
    print("| perturbation | " + " | ".join(f"{c}: part at [s] / NRMSE" for c in CHANNELS) + " |")
    print("|---|" + "---|" * len(CHANNELS))
    params = ("cyl.V_0", "cyl.E", "valve.K_v", "friction.F_c")
    from fmpy import read_model_description
    md = read_model_description(fmu)
    start = {v.name: float(v.start) for v in md.modelVariables
             if v.causality == "parameter" and v.start is not None}
    runs = [("rtol 1e-6 -> 1e-9", run(rtol=1e-9))]
    for p in params:
        for rel in (1e-3, 1e-2):
            runs.append((f"{p} +{rel:.1%}", run({p: start[p] * (1 + rel)})))
    for label, other in runs:
        n = min(len(other), len(base))
        part = parting(other[:n])
        nr = np.sqrt(np.mean((other[:n] - base[:n]) ** 2, axis=0)) / scale
        print(f"| {label} | " + " | ".join(f"{a:.2f} / {b:.3g}" for a, b in zip(part, nr))
              + " |", flush=True)
    # band powers of the chaotic band, per 1/3 octave, 1.3-s blocks: how much they move
    blocks = np.minimum((np.arange(len(base)) * 6) // len(base), 5)
    edges = band_edges(30.0, 400.0)
    P0 = np.nanmean(block_powers(base, blocks, 6, args.fs, 256, edges), axis=0)
    print("\nband power (30-400 Hz, 1/3 octave) change, RMS of ln P over bands:")
    for label, other in runs:
        n = min(len(other), len(base))
        P = np.nanmean(block_powers(other[:n], blocks[:n], 6, args.fs, 256, edges), axis=0)
        d = np.sqrt(np.mean(np.log(P / P0) ** 2, axis=1))
        print(f"  {label}: " + ", ".join(f"{c} {v:.3f}" for c, v in zip(CHANNELS, d)))


if __name__ == "__main__":
    main()
