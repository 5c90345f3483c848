"""Allowable play of the interface structure (thesis §1.3, §5.1.3, §H.1.2): the load overshoot
and the load error at load reversals against the total play g = 0 ... 0.5 mm of the interface,
at fatigue loading of 1, 2 and 5 Hz.

    python examples/study_play.py [--quick] [--stiction rig|none|both] [--out DIR]
                                  [--workers N | --dask ADDRESS]

The rig (updated plant) has the play interface of RIG_SPEC §3 (a hard stop, K_is = 1e8 N/m,
D_is = 1e5 N s/m, damping that pulls while the parts separate, as in the thesis' Simscape
block) between the rod and the beam tip, and runs under position control with the gains of
examples/tune_controller.py: force control with the thesis controller does not track on this
plant (see tune_controller.py --control force).  The load profile (rig_studies.py) has load
reversals - the load crossing zero, where the rod crosses the gap - once per half period of the
loading frequency f, i.e. a step time of 1 / (2 f).  The play gap ``play.g`` is an FMU
parameter: one FMU serves the whole study.  The contact spikes last about 0.1 ms; the FMU's
output is sampled at 5 kHz, so their peak values are lower bounds.  The allowable play is the
largest gap that adds at most 5 % of the load amplitude, over the gap-free interface, to the
error at the reversals and to the overshoot.
Writes play.csv (resumable) and study_play.png.
"""
from __future__ import annotations

import argparse
import functools
import os
import sys
import time

import numpy as np

from demo_rig import PARAMETERS
from hydromech import study
from rig_studies import (LOAD_AMPLITUDE, NO_STICTION, TUNED_POSITION_GAINS, add_common_options,
                         backend_args, fatigue_experiment, gain_values, rig_fmu, study_metrics,
                         volts_per_newton)

FREQUENCIES = (1.0, 2.0, 5.0)        # [Hz] fatigue loading
FAIL_SAFE = 5.0                      # [%] the rig's shut-down threshold (thesis §2.2.1)
ALLOWED_EXTRA = 5.0                  # [% of amplitude] what play may add at the reversals
OUTPUT_INTERVAL = 2e-4               # [s] 5 kHz: the contact spikes are ~0.1 ms wide


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_common_options(ap)
    ap.add_argument("--stiction", default="both", choices=["rig", "none", "both"],
                    help="friction as RIG_SPEC (F_s = 650 N), without its breakaway hump "
                         "(F_s = F_c), or both")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    gaps = np.array([0.0, 0.05, 0.17, 0.5] if args.quick else
                    [0.0, 0.01, 0.02, 0.05, 0.1, 0.17, 0.25, 0.35, 0.5]) * 1e-3
    n = 8 if args.quick else 12
    F_s = {"rig": [PARAMETERS["updated"]["F_s"]], "none": [NO_STICTION["friction.F_s"]]}
    F_s["both"] = F_s["rig"] + F_s["none"]
    fmu = rig_fmu(args.out, interface="play", control="position", rebuild=args.rebuild)
    points = study.grid({"friction.F_s": F_s[args.stiction], "f_load": list(FREQUENCIES),
                         "play.g": list(gaps), **{k: [v] for k, v in
                                            gain_values(TUNED_POSITION_GAINS).items()}})
    out = os.path.join(args.out, "play.csv" if not args.quick else "play_quick.csv")
    if args.fresh and os.path.exists(out):
        os.remove(out)
    v = volts_per_newton("position")
    t0 = time.perf_counter()
    table = study.run(fmu, points, study_metrics("position", n=n),
                      experiment=functools.partial(fatigue_experiment, v_per_n=v, n=n),
                      output=["F_loadcell", "x_piston"], output_interval=OUTPUT_INTERVAL, out=out,
                      timeout=900, **backend_args(args))
    print(f"play study: {len(table)} runs ({len(table.failed)} not ok), position control, "
          f"tuned gains, {n} conditions within +-{LOAD_AMPLITUDE:g} N "
          f"({time.perf_counter() - t0:.0f} s)")
    for fs in F_s[args.stiction]:
        print(f"\nfriction F_s = {fs:g} N (F_c = {PARAMETERS['updated']['F_c']:g} N)")
        print("   f [Hz]  gap [mm]  overshoot [%]  error at reversals [%]  in band [%]  "
              "load cycles (target)")
        for f in FREQUENCIES:
            for r in table.where(**{"friction.F_s": fs, "f_load": f}):
                print(f"  {f:7.3g}  {r['play.g'] * 1e3:8.3g}  {r['overshoot']:13.4g}  "
                      f"{r['rev_err']:22.4g}  {r['band_err']:11.3g}  {r['cycles']:6.0f} "
                      f"({r['target_cycles']:.1f})"
                      + ("" if r["status"] == "ok" else f"  {r['status']}: {r['error']}"))
            sub = table.where(**{"friction.F_s": fs, "f_load": f}).ok
            g_ok = allowable_gap(sub["play.g"], sub["rev_err"], sub["overshoot"])
            print(f"           largest gap adding <= {ALLOWED_EXTRA:g} % of the amplitude to "
                  f"the error at reversals and to the overshoot (vs g = 0): "
                  + (f"{g_ok * 1e3:.3g} mm" if np.isfinite(g_ok) else "-"))
    plot(table, F_s[args.stiction], os.path.join(args.out, "study_play.png"))
    return table


def allowable_gap(gaps, rev_err, overshoot, extra=ALLOWED_EXTRA):
    """The largest gap [m] up to which every gap adds at most ``extra`` [% of amplitude] to
    the error at reversals and to the overshoot of the gap-free interface (g = 0)."""
    order = np.argsort(gaps)
    g, e, o = (np.asarray(v, float)[order] for v in (gaps, rev_err, overshoot))
    if g.size == 0 or g[0] != 0.0:
        return np.nan
    ok = (e - e[0] <= extra) & (o - o[0] <= extra)
    bad = np.nonzero(~ok)[0]
    return float(g[bad[0] - 1] if bad.size else g[-1])


def plot(table, friction_values, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    styles = {fs: ls for fs, ls in zip(friction_values, ("-", "--"))}
    for fs in friction_values:
        for k, f in enumerate(FREQUENCIES):
            sub = table.where(**{"friction.F_s": fs, "f_load": f}).ok
            label = f"{f:g} Hz, F_s = {fs:g} N"
            g = sub["play.g"] * 1e3
            for a, col in zip(ax, ("overshoot", "rev_err", "cycles")):
                a.plot(g, sub[col], "o", ls=styles[fs], color=f"C{k}", label=label)
    ax[0].set_ylabel("load overshoot max(|F| - |F_target|) [% of amplitude]")
    ax[1].set_ylabel("load error at reversals [% of amplitude]")
    ax[1].axhline(FAIL_SAFE, color="r", lw=0.8, ls=":", label="fail-safe 5 %")
    ax[2].set_ylabel("rainflow cycles above 10 % of the amplitude")
    for a in ax:
        a.set_xlabel("total play g of the interface [mm]")
        a.set_yscale("log")
        a.grid(True, which="both", alpha=0.3)
    ax[1].legend(fontsize=7)
    fig.suptitle(f"allowable play: demonstration rig (updated, position control), "
                 f"+-{LOAD_AMPLITUDE:g} N fatigue profile")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print(f"saved {png}")


if __name__ == "__main__":
    sys.exit(0 if main() is not None else 1)
