"""Allowable test speed of the demonstration rig: the load error against the step time of the
fatigue profile (thesis §1.3, §2.2: shorter step times are faster tests, but excite the rig's
dynamics), 2 s down to 0.1 s, for the thesis controller under position and force control.

    python examples/study_speed.py [--quick] [--out DIR] [--workers N | --dask ADDRESS]

Controllers (updated plant, rigid interface, Stribeck friction): position control with the
RIG_SPEC baseline gains and with the gains of examples/tune_controller.py; force control with
the gains tune_controller.py finds on a 1 s-step profile; the tuned ones also with friction
that has no breakaway hump (F_s = F_c), which separates the speed limit from the stick-slip
chatter of the updated friction.  The load is judged the same way for
both (rig_studies.py): load-cell force against the load profile, in % of its amplitude; the
thesis' rig holds 1 % on the conditions and 3-5 % between them, and shuts down above 5 %
(§2.2.1), so the allowable step time is the shortest with a load error <= 5 %, judged on the
load as recorded and on the load below 20 Hz (the profile's band: without the 85-90 Hz chatter).
Writes speed_<control>.csv (speed_<control>_quick.csv with --quick; resumable) and
study_speed.png.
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
from rig_studies import (GAINS, LOAD_AMPLITUDE, NO_STICTION, TUNED_FORCE_GAINS,
                         TUNED_POSITION_GAINS, add_common_options, backend_args,
                         fatigue_experiment, gain_values, rig_fmu, study_metrics,
                         volts_per_newton)

FAIL_SAFE = 5.0      # [%] the rig's shut-down threshold on the load error (thesis §2.2.1)

CASES = {   # label: (control, gains, other start values)
    "position, RIG_SPEC gains": ("position", GAINS[("updated", "position")], {}),
    "position, tuned gains": ("position", TUNED_POSITION_GAINS, {}),
    "position, tuned gains, F_s = F_c": ("position", TUNED_POSITION_GAINS, NO_STICTION),
    "force, tuned gains": ("force", TUNED_FORCE_GAINS, {}),
    "force, tuned gains, F_s = F_c": ("force", TUNED_FORCE_GAINS, NO_STICTION),
}


def step_times(quick):
    return [2.0, 1.0, 0.5, 0.2, 0.1] if quick else list(np.round(np.geomspace(2.0, 0.1, 9), 4))


def allowable(t_steps, err, limit=FAIL_SAFE):
    """Shortest step time [s] with err <= limit, the error taken as linear in log t_step
    between grid points (nan if even the slowest step exceeds it)."""
    order = np.argsort(t_steps)[::-1]                      # slowest first
    t, e = np.asarray(t_steps)[order], np.asarray(err)[order]
    if not e[0] <= limit:
        return np.nan
    for i in range(1, len(t)):
        if not e[i] <= limit:
            w = (limit - e[i - 1]) / (e[i] - e[i - 1]) if np.isfinite(e[i]) else 0.0
            return float(np.exp(np.log(t[i - 1]) + w * (np.log(t[i]) - np.log(t[i - 1]))))
    return float(t[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_common_options(ap)
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    n = 10 if args.quick else 20          # conditions of the load profile
    t0 = time.perf_counter()
    tables = {}
    for control in ("position", "force"):
        cases = [{"case": k, **gain_values(g), "friction.F_s": PARAMETERS["updated"]["F_s"],
                  **sv}
                 for k, (c, g, sv) in CASES.items() if c == control]
        fmu = rig_fmu(args.out, control=control, rebuild=args.rebuild)
        points = study.product(cases, study.grid({"t_step": step_times(args.quick)}))
        out = os.path.join(args.out, f"speed_{control}{'_quick' if args.quick else ''}.csv")
        if args.fresh and os.path.exists(out):
            os.remove(out)
        exp = functools.partial(fatigue_experiment, v_per_n=volts_per_newton(control), n=n)
        tables[control] = study.run(fmu, points, study_metrics(control, n=n), experiment=exp,
                                    output=["F_loadcell", "x_piston"], output_interval=1e-3,
                                    out=out, timeout=600, **backend_args(args))
    print(f"load profile: {n} conditions within +-{LOAD_AMPLITUDE:g} N, updated rig "
          f"({time.perf_counter() - t0:.0f} s)")
    results = {}
    for label, (control, gains, sv) in CASES.items():
        tab = tables[control].where(case=label)
        results[label] = tab
        print(f"\n{label}: K_p = {gains[0]:g}, K_i = {gains[1]:g}, K_d = {gains[2]:g}"
              + "".join(f", {k} = {v:g}" for k, v in sv.items()))
        print("  t_step   load error [%]: max  in band  on conditions  rms   load cycles"
              + ("   position error [%]" if control == "position" else ""))
        for r in tab:
            line = (f"  {r['t_step']:6.3g}  {r['load_err']:20.3g}  {r['band_err']:7.3g}  "
                    f"{r['cond_err']:13.3g}  {r['load_rms']:4.3g}  {r['cycles']:6.0f} "
                    f"({r['target_cycles']:.1f})")
            if control == "position":
                line += f"  {r['track_err']:17.3g}"
            print(line + ("" if r["status"] == "ok" else f"  {r['status']}: {r['error']}"))
        ok = tab.ok
        for col, what in (("band_err", "in band"), ("load_err", "max")):
            t_allow = allowable(ok["t_step"], ok[col]) if len(ok) else np.nan
            print(f"  allowable step time, load error ({what}) <= {FAIL_SAFE:g} %: "
                  + (f"{t_allow:.3g} s" if np.isfinite(t_allow) else
                     "none in 0.1-2 s (2 s steps exceed it)"))
    plot(results, os.path.join(args.out, "study_speed.png"))
    return results


def plot(results, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    for label, tab in results.items():
        ok = tab.ok
        line, = ax[0].loglog(ok["t_step"], ok["load_err"], "o-", label=label)
        ax[1].loglog(ok["t_step"], ok["band_err"], "o-", color=line.get_color(), label=label)
        ax[2].loglog(ok["t_step"], ok["cond_err"], "o-", color=line.get_color(), label=label)
    for a, title in zip(ax, ("largest load error (load cell as recorded)",
                             "largest load error below 20 Hz",
                             "load error on the conditions (below 20 Hz)")):
        a.axhline(FAIL_SAFE, color="r", lw=0.8, ls="--", label="fail-safe 5 %")
        a.axhline(1.0, color="g", lw=0.8, ls=":", label="1 % (thesis rig, on conditions)")
        a.set_xlabel("step time of the fatigue profile [s]")
        a.set_ylabel("load error [% of amplitude]")
        a.set_title(title, fontsize=10)
        a.invert_xaxis()
        a.grid(True, which="both", alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.suptitle(f"allowable test speed, demonstration rig (updated), +-{LOAD_AMPLITUDE:g} N")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print(f"saved {png}")


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
