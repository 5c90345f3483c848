"""How far a recording of the chattering rig pins the play gap down: the friction-on play case
of the proof table (examples/rig_recordings.py: truth gap 0.2 mm, 8 s of the fatigue profile,
sensor noise), compared with the truth's own model run at other gaps and at other solver
tolerances (which re-draw its chaos and nothing else).

For each run it prints, against the recording:

- the NRMSE of F_loadcell and x_piston below ``--band`` Hz (the time-domain comparison's
  fit band of the diagnosis);
- the share of time the low-passed force spends near zero (|F| < 5 % of its spread), the
  dwell while the rod crosses the gap: a statistic that does not need the chatter's phase;
- the RMS difference of the force's quantiles (2 % .. 98 %) over the force's spread.

If two tolerances at the true gap differ by as much as two gaps do, no comparison of these
kinds can tell the gaps apart from this record.

    python benchmarks/play_identifiability.py [--T 8] [--band 21.5] [--kind fatigue]

``--kind`` is the excitation (examples/rig_recordings.py: fatigue, sweep, wide_sweep, sine).
"""
import argparse
import os
import sys
import tempfile

import numpy as np
from scipy.signal import butter, sosfiltfilt

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from demo_rig import build_rig  # noqa: E402
from rig_recordings import excitation, make_recording  # noqa: E402

import hydromech  # noqa: E402
from hydromech.components import signal as sg  # noqa: E402

#: (gap [m], relative tolerance) of each run; the first is the truth as recorded
RUNS = [(0.2e-3, 1e-6), (0.2e-3, 1e-7), (0.2e-3, 3e-8), (0.15e-3, 1e-6), (0.25e-3, 1e-6),
        (0.3e-3, 1e-6), (0.337e-3, 1e-6), (0.4e-3, 1e-6)]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--T", type=float, default=8.0, help="recording length [s]")
    ap.add_argument("--band", type=float, default=21.5, help="low-pass for the comparison [Hz]")
    ap.add_argument("--kind", default="fatigue", help="excitation of the recording")
    args = ap.parse_args(argv)
    work = tempfile.mkdtemp(prefix="play_ident_")
    rec = make_recording("play", os.path.join(work, "play.csv"), kind=args.kind, T=args.T,
                         friction=True)
    t, ref = excitation(args.kind, args.T, 2000.0)
    model = build_rig("updated", interface="play", gap=0.2e-3, friction=True, name="model")
    pb = model.add(sg.TablePlayback("reference_signal", t, ref))
    model.drive_input("reference", pb.y)
    fmu = model.export_fmu(os.path.join(work, "model.fmu"))
    dt = float(rec.time[1] - rec.time[0])
    sos = butter(4, args.band, fs=1 / dt, output="sos")

    def low(y):
        return sosfiltfilt(sos, y)

    q = np.linspace(0.02, 0.98, 49)
    F_rec, x_rec = rec.channels["F_loadcell"], rec.channels["x_piston"]
    spread = np.std(F_rec)

    def dwell(F):
        return float(np.mean(np.abs(low(F)) < 0.05 * spread))

    print(f"recording (truth gap 0.2 mm): dwell near zero force {dwell(F_rec):.4f}")
    print(f"| gap [mm] | rtol | NRMSE F_loadcell < {args.band:g} Hz | NRMSE x_piston "
          f"< {args.band:g} Hz | dwell | force quantiles |")
    print("|---|---|---|---|---|---|")
    for gap, rtol in RUNS:
        r = hydromech.simulate(fmu, stop_time=float(rec.time[-1]), output_interval=dt,
                               output=["x_piston", "F_loadcell"],
                               start_values={"play.g": gap, "solver.rtol": rtol})
        n = min(len(r), len(rec.time))
        F, x = r["F_loadcell"][:n], r["x_piston"][:n]
        e_F = np.std(low(F) - low(F_rec[:n])) / np.std(low(F_rec[:n]))
        e_x = np.std(low(x) - low(x_rec[:n])) / np.std(x_rec[:n])
        d_q = np.sqrt(np.mean((np.quantile(F, q) - np.quantile(F_rec[:n], q)) ** 2)) / spread
        print(f"| {gap * 1e3:.3f} | {rtol:g} | {e_F:.3f} | {e_x:.4f} | {dwell(F):.4f} | "
              f"{d_q:.4f} |", flush=True)


if __name__ == "__main__":
    main()
