"""Virtual controller tuning of the demonstration rig (thesis §4.3.3, §5.4.3, there done by
hand): the gains K_p, K_i, K_d of the thesis controller that minimise the load error on a
fatigue profile, subject to GM >= 6 dB and PM >= 45 deg of the linearised loop.

    python examples/tune_controller.py [--control position|force] [--t-step S] [--quick]
                                       [--out DIR]

The frequency-domain part screens thousands of gain sets on the loop linearised once from the
rig FMU (friction reduced to its viscous part, as in the thesis); the time-domain part runs the
best of them on the nonlinear rig FMU through hydromech.study (local processes, or Dask with
--dask ADDRESS).  The thesis' hand-tuned gains and the RIG_SPEC baseline are evaluated the same
way.  Writes tune_<control>_<t_step>s.csv (the time-domain runs, resumable) and .png.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

import hydromech
from demo_rig import GAINS, PARAMETERS
from hydromech import study
from hydromech.analysis import tf_response
from rig_studies import (LOAD_AMPLITUDE, add_common_options, backend_args, reference_input,
                         rig_fmu, volts_per_newton)

#: the thesis' hand-tuned gains (§5.4.3, nominal plant), for comparison
THESIS_GAINS = {"position": (3.5, 2.1, 0.0), "force": (5.0, 2.5, 0.3)}
T_STEP = 0.2            # [s] default step time of the tuning profile (content below 5 Hz)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--control", default="position", choices=["position", "force"])
    ap.add_argument("--t-step", type=float, default=T_STEP, help="step time [s] of the "
                    f"fatigue profile to tune on (default {T_STEP})")
    add_common_options(ap)
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    control = args.control
    fmu = rig_fmu(args.out, control=control, rebuild=args.rebuild)
    p = PARAMETERS["updated"]
    feedback, ks = ("x_piston", p["K_sx"]) if control == "position" else ("F_loadcell",
                                                                           p["K_sf"])
    inp = reference_input(args.t_step, volts_per_newton(control))
    tag = f"{control}_{args.t_step:g}s"
    out = os.path.join(args.out, f"tune_{tag}.csv")
    if args.fresh and os.path.exists(out):
        os.remove(out)
    bounds = ({"K_p": (1e-3, 10.0), "K_i": (1e-4, 10.0), "K_d": (0.0, 1.0)}
              if control == "position" else
              {"K_p": (1e-4, 1.0), "K_i": (1e-5, 1.0), "K_d": (0.0, 1.0)})
    baseline = {"RIG_SPEC/demo baseline": GAINS[("updated", control)],
                "thesis hand tuning": THESIS_GAINS[control]}
    t0 = time.perf_counter()
    tuning = study.tune_controller(
        fmu, (inp["time"], inp["reference"]), feedback=feedback, sensor_gain=ks,
        bounds=bounds, linear_start_values={"friction.F_s": 0.0, "friction.F_c": 0.0},
        baseline=baseline, n_screen=800 if args.quick else 3000,
        n_time=6 if args.quick else 12, rounds=2, out=out, timeout=120,
        **backend_args(args))
    print(f"{control} control, updated plant, fatigue profile of {args.t_step:g} s steps, "
          f"+-{LOAD_AMPLITUDE:g} N ({time.perf_counter() - t0:.0f} s)")
    s = tuning.screened
    print(f"frequency screen: {s.size} gain sets, {int(s['stable'].sum())} stable, "
          f"{int(s['feasible'].sum())} with GM >= 6 dB and PM >= 45 deg; "
          f"{len(tuning.runs)} run in the time domain")
    print(tuning)
    if tuning.error_pct >= 99.0:
        print("no gains that meet the margins track this profile: the best of them hardly "
              "move the rig (an error of 100 % is the error of applying no load)")
    plot(tuning, fmu, inp, feedback, ks, control, os.path.join(args.out, f"tune_{tag}.png"))
    return tuning


def plot(tuning, fmu, inp, feedback, ks, control, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = ["ctrl.K_p", "ctrl.K_i", "ctrl.K_d"]
    cases = {"tuned": tuning.gains, **{k: v[0] for k, v in tuning.baseline.items()}}
    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    s = tuning.screened
    a = ax[0, 0]
    a.loglog(s["K_p"][~s["stable"]], s["K_i"][~s["stable"]], ".", ms=2, color="0.8",
             label="unstable")
    st_inf = s["stable"] & ~s["feasible"]
    a.loglog(s["K_p"][st_inf], s["K_i"][st_inf], ".", ms=2, color="0.5",
             label="stable, margins not met")
    sc = a.scatter(s["K_p"][s["feasible"]], s["K_i"][s["feasible"]], s=4,
                   c=np.minimum(s["linear_err_pct"][s["feasible"]], 100), cmap="viridis")
    fig.colorbar(sc, ax=a, label="linear-loop load error [%]")
    for label, g in cases.items():
        a.loglog(g[0], g[1], "r*" if label == "tuned" else "k^", ms=10)
        a.annotate(label, (g[0], g[1]), fontsize=8)
    a.set_xlabel("K_p"), a.set_ylabel("K_i"), a.legend(fontsize=7, loc="lower left")
    a.set_title("frequency-domain screen (GM >= 6 dB, PM >= 45 deg)")

    f = np.logspace(-1, 3, 2000)
    P = tuning.plant.freqresp(f)
    for label, g in cases.items():
        L = tf_response(*study.thesis_controller(*g), f) * ks * P
        ax[0, 1].semilogx(f, 20 * np.log10(np.abs(L)), label=label)
    ax[0, 1].axhline(0, color="k", lw=0.5)
    ax[0, 1].set_ylim(-60, 60), ax[0, 1].set_xlabel("frequency [Hz]")
    ax[0, 1].set_ylabel("|L| [dB]"), ax[0, 1].legend(fontsize=8)
    ax[0, 1].set_title("open loop of the linearised rig")

    for label, g in list(cases.items())[:2]:
        res = hydromech.simulate(fmu, stop_time=float(inp["time"][-1]), input=inp,
                                 start_values=dict(zip(names, g)), output=[feedback],
                                 output_interval=1e-3)
        ref = np.interp(res["time"], inp["time"], inp["reference"]) / ks
        scale = 1e3 if control == "position" else 1.0
        ax[1, 0].plot(res["time"], res[feedback] * scale, label=f"{label}", lw=1)
        ax[1, 1].plot(res["time"], (res[feedback] - ref) / np.max(np.abs(ref)) * 100,
                      label=label, lw=1)
    ax[1, 0].plot(inp["time"], inp["reference"] / ks * scale, "k--", lw=1, label="reference")
    ax[1, 0].set_ylabel("x_piston [mm]" if control == "position" else "F_loadcell [N]")
    ax[1, 1].set_ylabel("load error [% of amplitude]")
    for a in ax[1]:
        a.set_xlabel("time [s]"), a.legend(fontsize=8)
    fig.suptitle(f"virtual tuning of the thesis controller, {control} control, updated rig, "
                 f"{inp['time'][-1]:.3g} s fatigue profile")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print(f"saved {png}")


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
