"""The Co-Simulation solver's real-time mode on the demonstration rig, at a 1 ms communication
step: wall time per fmi2DoStep (median, 99.9th percentile, worst case), solver steps per
fmi2DoStep, and the error against a tight variable-step reference, printed as one table.

    python benchmarks/realtime.py [--span 2.0] [--reps 3] [--out DIR]

For each case (the rig with its rigid interface without friction, with Stribeck friction, and
with the play interface and friction; updated parameters, position control) the FMU is driven
by the fatigue profile of benchmarks/run.py through fmpy's FMU2Slave on the project's host
layer (hydromech.host.FmuHost), in a loop of fmi2SetReal(reference), fmi2DoStep(1 ms),
fmi2GetReal(x_piston, F_loadcell), the reference held over each step.  time.perf_counter
brackets each fmi2DoStep call alone (the fmpy wrapper included: about 2 us).  Settings:
solver.fixed_step = 1, 0.5 and 0.25 ms, and the default adaptive solver (rtol 1e-6, no step
limit).  The reference is the adaptive solver at rtol 1e-9 on the same 1 ms grid and held
inputs; the errors are the RMS and max over the grid of x_piston [m] and F_loadcell [N], and
the RMS over the first 0.3 s (with friction the stick-slip sequence is chaotic: over seconds
any two solvers part, whatever their accuracy).  A failed run's errors and times are those
of the steps it completed.

Each setting runs ``reps`` times; the median and percentiles are of each step's fastest
repetition (a step slow in every repetition is slow; one slow once was interrupted by the
machine), and "worst single" is the slowest step of any repetition, interruptions included.
The solver steps per fmi2DoStep (hm_get_stats after each call) are the machine-independent
measure of the cost: constant in the real-time mode, except for events inside a step, each
adding one step (at most 4 per fixed step, solver.c).
"""
from __future__ import annotations

import argparse
import ctypes
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
if not __package__:
    sys.path.insert(0, os.path.join(ROOT, "examples"))
    sys.path.insert(0, ROOT)

H = 1e-3                                 # [s] communication step
FIXED = (1e-3, 5e-4, 2.5e-4)             # [s] solver.fixed_step settings
TIGHT = 1e-9                             # relative tolerance of the reference
PROFILE = dict(t_step=0.2, n=51)         # the fatigue profile of benchmarks/run.py
EARLY = 0.3     # [s] the errors also over the first EARLY s: with friction the stick-slip
                # sequence is chaotic, so later any two solvers part (README, Benchmarks)
CASES = {"rigid without friction": dict(interface="rigid", friction=False),
         "rigid + friction": dict(interface="rigid", friction=True),
         "play + friction": dict(interface="play", friction=True)}


def reference_signal(span: float):
    """(communication points [s], reference [V] at each) over span s of the fatigue profile."""
    from demo_rig import fatigue_reference, profile_signal
    n = int(round(span / H))
    t = H * np.arange(n + 1)
    times, loads = fatigue_reference(**PROFILE)
    return t, profile_signal(times, loads, t)


def run_once(fmu: str, t, ref, start: dict):
    """One run of the FMU over the grid t with the reference ref held over each step and the
    start values ``start``.  Returns (x_piston [m], F_loadcell [N] at t, wall time of each
    fmi2DoStep [s], solver steps of each, None or the failure message)."""
    from hydromech.host import FmuHost
    n = len(t) - 1
    x, F = np.full(n + 1, np.nan), np.full(n + 1, np.nan)
    wall, steps = np.full(n, np.nan), np.zeros(n, dtype=int)
    with FmuHost(fmu, "CoSimulation", name="realtime") as host:
        inst = host.fmu
        vr = {v.name: v.valueReference for v in host.md.modelVariables}
        vr_ref, out = [vr["reference"]], [vr["x_piston"], vr["F_loadcell"]]
        get_stats = inst.dll.hm_get_stats
        get_stats.argtypes = [ctypes.c_void_p] + [ctypes.POINTER(ctypes.c_long)] * 3
        s_steps, s_rej, s_ev = ctypes.c_long(), ctypes.c_long(), ctypes.c_long()
        inst.setupExperiment(startTime=0.0)
        inst.setReal([vr[k] for k in start], list(start.values()))
        inst.setReal(vr_ref, [float(ref[0])])
        inst.enterInitializationMode()
        inst.exitInitializationMode()
        x[0], F[0] = inst.getReal(out)
        do_step, perf = inst.doStep, time.perf_counter
        last = 0
        try:
            for k in range(n):
                inst.setReal(vr_ref, [float(ref[k])])
                t0 = perf()
                do_step(currentCommunicationPoint=float(t[k]), communicationStepSize=H)
                wall[k] = perf() - t0
                x[k + 1], F[k + 1] = inst.getReal(out)
                get_stats(inst.component, ctypes.byref(s_steps), ctypes.byref(s_rej),
                          ctypes.byref(s_ev))
                steps[k], last = s_steps.value - last, s_steps.value
        except Exception as exc:                      # a failed step: report, do not hide
            host.failed = True
            return x, F, wall, steps, f"{exc}: {host.said(3)}"
        host.terminate()
    return x, F, wall, steps, None


def measure(fmu: str, span: float, reps: int) -> list[dict]:
    """The rows of one case: the reference, then the adaptive default and each fixed step."""
    t, ref = reference_signal(span)
    x_ref, F_ref, _, ref_steps, fail = run_once(fmu, t, ref, {"solver.rtol": TIGHT})
    if fail:
        raise RuntimeError(f"the reference run failed: {fail}")
    rows = [dict(setting=f"adaptive, rtol {TIGHT:g} (reference)", steps=ref_steps)]
    settings = [("adaptive, rtol 1e-6 (default)", {})] + \
        [(f"fixed_step {hf * 1e3:g} ms", {"solver.fixed_step": hf}) for hf in FIXED]
    for label, start in settings:
        walls, res = [], None
        for _ in range(reps):
            x, F, wall, steps, fail = run_once(fmu, t, ref, start)
            walls.append(wall)
            res = (x, F, steps, fail)
        x, F, steps, fail = res
        done = int(np.sum(np.isfinite(walls[-1])))      # steps completed (all, unless failed)
        steps = steps[:done]
        wall_all = np.array(walls)[:, :done]
        best = np.min(wall_all, axis=0)               # each step's fastest repetition
        ok = np.isfinite(x)
        early = ok & (t <= EARLY + H / 2)
        row = dict(setting=label, steps=steps, fail=fail,
                   median=float(np.nanmedian(best)), p999=float(np.nanpercentile(best, 99.9)),
                   worst=float(np.nanmax(best)), worst_single=float(np.nanmax(wall_all)),
                   total=float(np.nansum(best)))
        for name, v, v_ref in (("x", x, x_ref), ("F", F, F_ref)):
            e = (v - v_ref)[ok]
            row[f"{name}_rms"] = float(np.sqrt(np.mean(e ** 2)))
            row[f"{name}_max"] = float(np.max(np.abs(e)))
            e = (v - v_ref)[early]
            row[f"{name}_rms_early"] = float(np.sqrt(np.mean(e ** 2)))
        row["F_scale"] = float(np.max(np.abs(F_ref)))
        row["x_scale"] = float(np.max(np.abs(x_ref)))
        rows.append(row)
    return rows


def fmt_us(s: float) -> str:
    """A wall time s [s] as microseconds below 10 ms, else milliseconds."""
    return f"{s * 1e6:.0f} us" if s < 1e-2 else f"{s * 1e3:.1f} ms"


def main(argv=None):
    """Build each case's FMU, measure it (measure) and print the table; returns 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--span", type=float, default=2.0, help="seconds of profile per run")
    ap.add_argument("--reps", type=int, default=3, help="repetitions of each timed run")
    ap.add_argument("--out", default=None, help="directory for the FMUs (default: a temp dir)")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    args = ap.parse_args(argv)
    from demo_rig import build_rig
    out = args.out or tempfile.mkdtemp(prefix="hydromech-realtime-")
    os.makedirs(out, exist_ok=True)
    load0 = os.getloadavg()
    t_start = time.time()
    head = ("case", "solver", "wall per step: median / 99.9 % / worst (worst single run)",
            "solver steps per step: median / max", "x_piston error RMS / max",
            "F_loadcell error RMS / max", f"RMS error, first {EARLY:g} s: x_piston, F_loadcell")
    lines, fails = [], []
    for case in [c.strip() for c in args.cases.split(",") if c.strip()]:
        kw = CASES[case]
        name = "rt_" + case.replace(" + ", "_").replace(" ", "_")
        fmu = str(build_rig("updated", name=name, **kw).export_fmu(
            os.path.join(out, f"{name}.fmu"), overwrite=True))
        rows = measure(fmu, args.span, args.reps)
        for r in rows:
            st = r["steps"]
            steps = f"{int(np.median(st))} / {int(st.max())}"
            if "median" not in r:
                lines.append((case, r["setting"], "", steps, "", "", ""))
                continue
            wall = (f"{fmt_us(r['median'])} / {fmt_us(r['p999'])} / {fmt_us(r['worst'])} "
                    f"({fmt_us(r['worst_single'])})")
            err_x = f"{r['x_rms']:.1e} / {r['x_max']:.1e} m"
            err_F = f"{r['F_rms']:.2g} / {r['F_max']:.2g} N"
            early = f"{r['x_rms_early']:.1e} m, {r['F_rms_early']:.2g} N"
            if r["fail"]:
                err_F += f" **failed at t = {len(st) * H:.3f} s**"
                fails.append(f"{case}, {r['setting']}: {r['fail']}")
            lines.append((case, r["setting"], wall, steps, err_x, err_F, early))
        lines.append((case, f"(|x_piston| <= {rows[1]['x_scale']:.1e} m, "
                      f"|F_loadcell| <= {rows[1]['F_scale']:.0f} N)", "", "", "", "", ""))
    load1 = os.getloadavg()
    from benchmarks import machine
    print(f"real-time mode on {machine()}; "
          f"{args.span:g} s of profile at a {H * 1e3:g} ms "
          f"communication step, {args.reps} repetitions; load average {load0[0]:.1f} at the "
          f"start, {load1[0]:.1f} at the end; {time.time() - t_start:.0f} s in all\n")
    width = [max(len(str(r[i])) for r in lines + [head]) for i in range(len(head))]
    print("| " + " | ".join(h.ljust(w) for h, w in zip(head, width)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in width) + "|")
    for r in lines:
        print("| " + " | ".join(str(x).ljust(w) for x, w in zip(r, width)) + " |")
    for f in fails:
        print(f"\nfailed: {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
