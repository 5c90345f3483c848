"""Performance and scale of hydromech, measured in one run on this machine, printed as one table.

    python benchmarks/run.py [--sizes 1,2,4,8,16,32] [--baseline-span 1.0] [--out DIR]

1. compile time (System -> FMU on disk: symbolic / C generation / C compile, from
   ``system.last_export_timings``) of the demonstration rig (examples/demo_rig.py) and of the
   multi-actuator rig (examples/multi_actuator_rig.py) for N actuators, with the fitted
   growth exponent of the total in N;
2. simulation speed of the rig's FMU through fmpy (Co-Simulation) on 10 s of a fatigue load
   profile, rigid interface and play, both with friction: wall time, real-time factor, solver
   steps, events, steps per stick-slip transition and per impact (hm_get_stats and
   hm_get_event_counts through ctypes), with fmpy's loop and with ``simulate(fast=True)``, at
   output intervals of 1 ms and 10 ms;
3. the same model written by hand for scipy (benchmarks/baseline.py: RIG_SPEC §3 in plain
   Python, solve_ivp Radau, rtol 1e-6, finite-difference Jacobian), timed on a shorter span
   and scaled to 10 s, as a speed ratio;
4. accuracy at the default tolerance against the FMU at rtol 1e-10 (max and RMS error of
   x_piston and F_loadcell), and the hand-written scipy model against the FMU;
5. peak memory (maximum resident set) of every compile and simulation, each measured in a
   subprocess of its own (the C compiler's separately);
6. the iteration matrix's LU on the multi-actuator rig (codegen/sparse_lu.py): for each N the
   FMU as exported (the generated sparse LU where sparse_lu.use_sparse chooses it) and the
   same model forced dense (export_fmu(..., sparse_lu=False)), each on MULTI_SPAN s of the
   fatigue profile on every actuator: per-step cost, steps per simulated second, wall time per
   simulated second, and the growth exponents of the latter in N.  Both take the same steps
   (the factors differ by round-off only), so the dense FMU runs a shorter span where it is
   slow (MULTI_DENSE_SPAN) and its wall time per simulated second is its per-step cost times
   the steps per simulated second of the full span.  ``--lu-only`` runs this part alone.

Each measurement runs in a fresh Python subprocess (``--worker``), so timings and memory do not
depend on what ran before.  Wall times are the minimum of a few repetitions where a run is
short; other work on the machine inflates them (the load average is printed).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
if not __package__:
    # run as a script (python benchmarks/run.py, and each --worker): the examples and the
    # benchmarks package importable; imported as benchmarks.run, the caller's path has them
    sys.path.insert(0, os.path.join(ROOT, "examples"))
    sys.path.insert(0, ROOT)

SPAN = 10.0                 # [s] of fatigue profile simulated
PROFILE = dict(t_step=0.2, n=51)
TIGHT = 1e-10               # relative tolerance of the accuracy reference
MB = 1024.0                 # ru_maxrss is in kB on Linux
MULTI_SPAN = 1.0            # [s] of the fatigue profile simulated by the multi rig (item 6)
#: [s] simulated by the multi rig forced to the dense LU, by N (the dense LU at 640 states
#: costs tens of ms per step): enough steps for a per-step cost
MULTI_DENSE_SPAN = {16: 0.25, 32: 0.05, 64: 0.01}
#: repetitions (the minimum is kept) of the multi rig's runs, by N: short runs vary most
MULTI_REPS = {1: 5, 2: 5, 4: 5, 8: 3}


# ---- the models ----------------------------------------------------------------------------
def build(case: str):
    """System of a case: 'rigid', 'play', 'rigid_nofriction' (demo rig, updated parameters,
    position control) or 'multi_<N>' (also 'multi_<N>_dense', the same system)."""
    if case.startswith("multi_"):
        from multi_actuator_rig import build_multi_rig
        return build_multi_rig(int(case.split("_")[1]))
    from demo_rig import build_rig
    interface = "play" if case == "play" else "rigid"
    return build_rig("updated", interface=interface, friction=case != "rigid_nofriction",
                     name=f"rig_{case}")


def event_kinds(system) -> list[str]:
    """What each event indicator of a compiled system switches: 'stick-slip' (friction),
    'impact' (play contact), or another component's name."""
    kinds = []
    for z in system.compile().indicators:
        names = " ".join(str(s) for s in z.free_symbols)
        kinds.append("stick-slip" if "friction" in names else
                     "impact" if "play" in names else names.split(".")[0] or "?")
    return kinds


def reference_input(dt: float, span: float = SPAN):
    import numpy as np
    from demo_rig import fatigue_reference, profile_signal
    times, loads = fatigue_reference(**PROFILE)
    t = np.arange(0.0, span + dt / 2, dt)
    table = np.zeros(t.size, dtype=[("time", float), ("reference", float)])
    table["time"], table["reference"] = t, profile_signal(times, loads, t)
    return table


def _rss():
    """(peak RSS of this process, peak RSS of its largest child) [MB]."""
    return (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / MB,
            resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / MB)


# ---- workers (one per subprocess) ---------------------------------------------------------
def work_compile(case, out, reps=1):
    import shutil

    import demo_rig  # noqa: F401  (imports outside the timings)
    import multi_actuator_rig  # noqa: F401
    from fmpy import read_model_description

    from hydromech.fmu_export.build import find_compiler
    # the C compiler's peak memory, through GNU time wrapped around it ($CC may carry a wrapper)
    cc_log = os.path.join(out, f"{case}.ccmem")
    if os.path.exists(cc_log):
        os.remove(cc_log)
    gnu_time = shutil.which("time") or ("/usr/bin/time" if os.path.exists("/usr/bin/time") else None)
    if gnu_time:
        os.environ["CC"] = f"{gnu_time} -a -o {cc_log} -f %M {' '.join(find_compiler())}"
    best = None
    for _ in range(reps):
        t0 = time.perf_counter()
        system = build(case)
        t_build = time.perf_counter() - t0
        rss_built = _rss()[0]
        path = os.path.join(out, f"{case}.fmu")
        # 'multi_<N>_dense': the runtime's dense LU whatever sparse_lu.use_sparse says
        system.export_fmu(path, overwrite=True,
                          sparse_lu=False if case.endswith("_dense") else "auto")
        tim = system.last_export_timings
        if best is None or sum(tim.values()) < sum(best[1].values()):
            best = (t_build, dict(tim))
    rss_self = _rss()[0]
    rss_cc = None
    if gnu_time and os.path.exists(cc_log):
        with open(cc_log) as f:
            vals = [int(x) for x in f.read().split() if x.isdigit()]
        rss_cc = max(vals) / MB if vals else None
    md = read_model_description(path)
    n_states = sum(1 for v in md.modelVariables if v.derivative is not None)
    res = dict(case=case, build=best[0], **best[1], states=n_states,
               indicators=md.numberOfEventIndicators, rss_built=rss_built, rss=rss_self,
               rss_cc=rss_cc, fmu=path)
    if not case.startswith("multi_"):
        res["kinds"] = event_kinds(system)
    return res


def work_simulate(case, fmu, kinds, reps=2):
    """Wall time of hydromech.simulate on SPAN s of the profile, fmpy loop and fast path, at
    1 ms and 10 ms, and the solver statistics of the run."""
    import ctypes

    import hydromech
    from hydromech.host import FmuHost
    rss0 = _rss()[0]
    out = dict(case=case, wall={})
    for dt in (1e-3, 1e-2):
        inp = reference_input(dt)
        for fast in (False, True):
            best = math.inf
            for _ in range(reps):
                t0 = time.perf_counter()
                hydromech.simulate(fmu, stop_time=SPAN, input=inp, output_interval=dt,
                                   output=["x_piston", "F_loadcell"], fast=fast)
                best = min(best, time.perf_counter() - t0)
            out["wall"][f"{'fast' if fast else 'fmpy'} {dt * 1e3:g} ms"] = best
    # statistics: fmpy's own loop on the one host layer's instance, kept open so that its
    # counters can be read (the host frees it and removes its folder)
    with FmuHost(fmu, "CoSimulation", name="benchmark") as host:
        hydromech.simulate(fmu, stop_time=SPAN, input=reference_input(1e-3),
                           output_interval=1e-3, output=["x_piston"], host=host)
        inst = host.fmu
        stats = host.solver_stats()
        counts = (ctypes.c_long * max(len(kinds), 1))()
        inst.dll.hm_get_event_counts.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
        inst.dll.hm_get_event_counts(inst.component, counts, len(kinds))
    out["steps"], out["rejected"], out["events"] = stats
    out["flips"] = {}
    for k, n in zip(kinds, counts):
        out["flips"][k] = out["flips"].get(k, 0) + int(n)
    out["rss_before"], out["rss"] = rss0, _rss()[0]
    return out


def work_multi(case, fmu, n, span, reps=1):
    """The multi rig's FMU on ``span`` s of the fatigue profile, on every one of its ``n``
    references (simulate(fast=True): the run in one call), output every 1 ms: wall time
    (minimum of ``reps``), accepted and rejected steps, and the LU statistics
    (hm_get_lu_stats: sparse factorisations, and those redone densely)."""
    import numpy as np

    import hydromech
    from hydromech.host import FmuHost
    base = reference_input(1e-3, span)
    inp = np.zeros(base.size, dtype=[("time", float)]
                   + [(f"reference_{k}", float) for k in range(1, n + 1)])
    inp["time"] = base["time"]
    for k in range(1, n + 1):
        inp[f"reference_{k}"] = base["reference"]
    best = math.inf
    for _ in range(reps):
        with FmuHost(fmu, "CoSimulation", name="benchmark") as host:
            t0 = time.perf_counter()
            hydromech.simulate(fmu, stop_time=span, input=inp, output_interval=1e-3,
                               output=["x_piston_1"], host=host, fast=True)
            wall = time.perf_counter() - t0
            st = host.solver_stats() + host.lu_stats()
        best = min(best, wall)
    steps, rejected, events, lu_sparse, lu_fallback = st
    return dict(case=case, span=span, wall=best, steps=steps, rejected=rejected, events=events,
                lu_sparse=lu_sparse, lu_fallback=lu_fallback)


def work_scipy(case, span):
    """The hand-written model with solve_ivp (Radau, rtol 1e-6, atol 1e-6 x the FMU's state
    nominals, finite-difference Jacobian, continuous reference, no event handling)."""
    from benchmarks import baseline
    from demo_rig import GAINS, PARAMETERS, fatigue_reference
    model = baseline.RigODE(PARAMETERS["updated"], GAINS[("updated", "position")],
                            "play" if case == "play" else "rigid",
                            friction=case != "rigid_nofriction")
    reference = baseline.fatigue_profile(*fatigue_reference(**PROFILE))
    t0 = time.perf_counter()
    sol, _, _ = baseline.simulate(model, reference, span, rtol=1e-6)
    wall = time.perf_counter() - t0
    return dict(case=case, span=span, wall=wall, steps=len(sol.t) - 1, nfev=sol.nfev,
                njev=sol.njev, nlu=sol.nlu, rss=_rss()[0])


def work_accuracy(case, fmu):
    """FMU at its default tolerance against the FMU at TIGHT, over SPAN and over the first
    second; and the scipy model (sampled input, rtol 1e-8) against the FMU (rtol 1e-8) on
    0.3 s, the check that both are the same equations."""
    import numpy as np

    from benchmarks import baseline
    import hydromech
    from demo_rig import GAINS, PARAMETERS
    dt = 1e-3
    inp = reference_input(dt)
    out = dict(case=case)
    runs = {}
    for tol in (None, TIGHT):
        t0 = time.perf_counter()
        runs[tol] = hydromech.simulate(fmu, stop_time=SPAN, input=inp, output_interval=dt,
                                       output=["x_piston", "F_loadcell"], tolerance=tol,
                                       fast=True)
        out[f"wall_{tol}"] = time.perf_counter() - t0
    t = runs[None]["time"]
    for label, mask in (("10 s", t <= SPAN), ("1 s", t <= 1.0)):
        for var in ("x_piston", "F_loadcell"):
            e = runs[None][var][mask] - runs[TIGHT][var][mask]
            out[f"{var} max {label}"] = float(np.abs(e).max())
            out[f"{var} rms {label}"] = float(np.sqrt(np.mean(e**2)))
    # the scipy model against the FMU, same sampled input, both at rtol 1e-8
    short = inp[inp["time"] <= 0.3 + dt / 2]
    model = baseline.RigODE(PARAMETERS["updated"], GAINS[("updated", "position")],
                            "play" if case == "play" else "rigid",
                            friction=case != "rigid_nofriction")
    _, x_s, F_s = baseline.simulate_sampled(model, short["time"], short["reference"], rtol=1e-8)
    fm = hydromech.simulate(fmu, stop_time=float(short["time"][-1]), input=short,
                            output_interval=dt, output=["x_piston", "F_loadcell"],
                            tolerance=1e-8, fast=True)
    out["scipy x max"] = float(np.abs(fm["x_piston"] - x_s).max())
    out["scipy F max"] = float(np.abs(fm["F_loadcell"] - F_s).max())
    out["rss"] = _rss()[0]
    return out


WORKERS = {"compile": work_compile, "simulate": work_simulate, "scipy": work_scipy,
           "accuracy": work_accuracy, "multi": work_multi}


def run_worker(name, **kw):
    """One worker in a fresh interpreter; returns its JSON result."""
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", name, json.dumps(kw)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"worker {name} {kw} failed:\n{proc.stderr[-4000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ---- the table -----------------------------------------------------------------------------
def growth_exponent(ns, ts):
    """Least-squares slope of log t against log N."""
    import numpy as np
    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0])


def fmt_s(x):
    return f"{x:.3g} s" if x < 100 else f"{x:.0f} s"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1,2,4,8,16,32", help="actuator counts N of the multi rig")
    ap.add_argument("--baseline-span", type=float, default=1.0,
                    help="seconds of profile the scipy baseline integrates (scaled to 10 s)")
    ap.add_argument("--out", default=None, help="directory for the FMUs (default: a temp dir)")
    ap.add_argument("--lu-only", action="store_true",
                    help="only item 6, the multi rig's sparse against dense LU")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args, rest = ap.parse_known_args(argv)
    if args.worker:
        print(json.dumps(WORKERS[args.worker](**json.loads(rest[0]))))
        return 0
    out = args.out or tempfile.mkdtemp(prefix="hydromech-bench-")
    os.makedirs(out, exist_ok=True)
    sizes = [int(n) for n in args.sizes.split(",") if n]
    load0 = os.getloadavg()
    t_start = time.time()
    rows = []

    def row(item, case, value, target="", met=None):
        rows.append((item, case, value, target, "" if met is None else ("yes" if met else "**no**")))

    if args.lu_only:
        sparse_lu_rows(sizes, out, row)
        return print_table(rows, load0, t_start, out)

    # 1. compile
    comp = {c: run_worker("compile", case=c, out=out, reps=2)
            for c in ("rigid", "play", "rigid_nofriction")}
    multi = {n: run_worker("compile", case=f"multi_{n}", out=out, reps=2 if n <= 16 else 1)
             for n in sizes}

    def total(r):
        return r["symbolic"] + r["codegen"] + r["compile"]

    def split(r):
        return (f"{fmt_s(total(r))} ({r['symbolic']:.2f} / {r['codegen']:.2f} / "
                f"{r['compile']:.2f})")

    for c in ("rigid", "play"):
        r = comp[c]
        row("1 compile: total (symbolic / C generation / C compile)",
            f"demo rig, {c}, {r['states']} states, {r['indicators']} event indicators",
            split(r), "< 5 s", total(r) < 5)
    for n, r in multi.items():
        row("1 compile: total (symbolic / C generation / C compile)",
            f"multi rig N = {n}: {r['states']} states, {r['indicators']} indicators "
            f"(building the System: {r['build']:.2f} s)", split(r),
            "< 60 s" if n == 32 else "", total(r) < 60 if n == 32 else None)
    if len(sizes) >= 2:
        ns = sorted(multi)
        k_all = growth_exponent(ns, [total(multi[n]) for n in ns])
        big = [n for n in ns if n >= 4] or ns
        k_big = growth_exponent(big, [total(multi[n]) for n in big]) if len(big) >= 2 else k_all
        row("1 compile: growth exponent of the total in N (least squares, log-log)",
            f"N = {ns[0]}..{ns[-1]} (and N >= 4 only)", f"{k_all:.2f} ({k_big:.2f})", "<= 1.3",
            k_all <= 1.3)

    # 2. simulation
    sims = {c: run_worker("simulate", case=c, fmu=comp[c]["fmu"], kinds=comp[c]["kinds"])
            for c in ("rigid", "play")}
    for c, s in sims.items():
        for path, w in s["wall"].items():
            met = SPAN / w >= 100
            row("2 simulate 10 s: wall time, real-time factor", f"{c} + friction, {path} "
                "output interval", f"{w:.3f} s, {SPAN / w:.0f}x real time", ">= 100x", met)
        trans = s["flips"].get("stick-slip", 0)
        impacts = s["flips"].get("impact", 0) // 2
        ev = (f"{s['steps']} steps ({s['rejected']} rejected), {s['events']} events: "
              f"{trans} stick-slip transitions"
              + (f", {impacts} impacts" if c == "play" else ""))
        per = f"{s['steps'] / max(trans, 1):.0f} steps per stick-slip transition"
        if c == "play":
            per += f", {s['steps'] / max(impacts, 1):.0f} per impact"
        row("2 simulate 10 s: solver work (hm_get_stats, hm_get_event_counts)",
            f"{c} + friction", ev + "; " + per)
        row("5 peak memory: simulation (max RSS of the process)", f"{c} + friction",
            f"{s['rss']:.0f} MB ({s['rss_before']:.0f} MB after the imports)")

    # 3. scipy baseline
    for c in ("rigid", "play"):
        b = run_worker("scipy", case=c, span=args.baseline_span)
        scaled = b["wall"] * SPAN / b["span"]
        for path in ("fmpy 1 ms", "fast 1 ms"):
            w = sims[c]["wall"][path]
            row("3 scipy solve_ivp Radau (rtol 1e-6) by hand vs the FMU",
                f"{c} + friction, FMU {path}",
                f"scipy {b['wall']:.1f} s for {b['span']:g} s, scaled to 10 s: {scaled:.0f} s "
                f"({b['steps']} steps, {b['nfev']} f-evaluations, {b['njev']} Jacobians); "
                f"FMU {scaled / w:.0f}x faster", ">= 100x", scaled / w >= 100)
        row("5 peak memory: scipy baseline", f"{c} + friction", f"{b['rss']:.0f} MB")

    # 4. accuracy
    for c in ("rigid", "rigid_nofriction", "play"):
        a = run_worker("accuracy", case=c, fmu=comp[c]["fmu"])
        name = {"rigid": "rigid + friction", "rigid_nofriction": "rigid, no friction",
                "play": "play + friction"}[c]
        for label in ("10 s", "1 s"):
            tx, tF = (1e-6, 1.0) if c != "play" else (None, None)
            ok = (a[f"x_piston rms {label}"] < tx and a[f"F_loadcell rms {label}"] < tF) \
                if tx else None
            row("4 accuracy: default rtol 1e-6 vs rtol 1e-10, max / RMS error",
                f"{name}, first {label}",
                f"x_piston {a[f'x_piston max {label}']:.2e} / {a[f'x_piston rms {label}']:.2e} m,"
                f" F_loadcell {a[f'F_loadcell max {label}']:.2e} / "
                f"{a[f'F_loadcell rms {label}']:.2e} N",
                "RMS < 1e-6 m, < 1 N" if tx else "", ok)
        row("4 accuracy: hand-written scipy model vs FMU, 0.3 s, both rtol 1e-8", name,
            f"x_piston {a['scipy x max']:.1e} m, F_loadcell {a['scipy F max']:.1e} N max")

    # 5. memory of the compiles
    for case, r in [("demo rig, rigid", comp["rigid"])] + \
            [(f"multi rig N = {n}", multi[n]) for n in sizes]:
        cc = f"{r['rss_cc']:.0f} MB" if r.get("rss_cc") else "n/a (no GNU time)"
        row("5 peak memory: compile (max RSS: Python process / C compiler)", case,
            f"{r['rss']:.0f} MB / {cc}")

    # 6. the multi rig's LU, sparse against dense
    sparse_lu_rows(sizes, out, row, multi)
    return print_table(rows, load0, t_start, out)


def sparse_lu_rows(sizes, out, row, multi=None):
    """Item 6 (module docstring): the rows of the multi rig's LU, as exported (sparse where
    chosen) and forced dense.  ``multi``: the compile results of the exported FMUs, if any."""
    res = {}
    for n in sizes:
        auto = (multi or {}).get(n) or run_worker("compile", case=f"multi_{n}", out=out)
        dense = run_worker("compile", case=f"multi_{n}_dense", out=out)
        a = run_worker("multi", case=f"multi_{n}", fmu=auto["fmu"], n=n, span=MULTI_SPAN,
                       reps=MULTI_REPS.get(n, 1))
        d_span = MULTI_DENSE_SPAN.get(n, MULTI_SPAN)
        d = run_worker("multi", case=f"multi_{n}_dense", fmu=dense["fmu"], n=n, span=d_span,
                       reps=MULTI_REPS.get(n, 1))
        res[n] = (auto, a, d)
        steps_per_s = a["steps"] / a["span"]
        # per step: wall / (accepted + rejected), every one of which factors the matrix
        cost_a = a["wall"] / max(a["steps"] + a["rejected"], 1)
        cost_d = d["wall"] / max(d["steps"] + d["rejected"], 1)
        wall_a = a["wall"] / a["span"]
        wall_d = cost_d * (a["steps"] + a["rejected"]) / a["span"]
        lu = ("sparse" if a["lu_sparse"] else "dense (by the rule)")
        fb = (f", {a['lu_fallback']} of {a['lu_sparse'] + a['lu_fallback']} factorisations "
              f"redone densely" if a["lu_sparse"] else "")
        row("6 multi rig LU: per-step cost as exported / dense, steps per simulated second, "
            "wall time per simulated second as exported / dense",
            f"N = {n}: {auto['states']} states, exported {lu}{fb}",
            f"{cost_a * 1e6:.0f} us / {cost_d * 1e6:.0f} us per step ({cost_d / cost_a:.1f}x); "
            f"{steps_per_s:.0f} steps/s ({a['rejected']} rejected in {a['span']:g} s); "
            f"{wall_a:.3g} s / {wall_d:.3g} s per simulated s ({realtime_word(wall_a)})",
            ">= 1x real time" if n == 32 else "", wall_a <= 1.0 if n == 32 else None)
    ns = sorted(res)
    if len(ns) >= 2:
        wa = [res[n][1]["wall"] / res[n][1]["span"] for n in ns]
        wd = [res[n][2]["wall"] / max(res[n][2]["steps"] + res[n][2]["rejected"], 1)
              * (res[n][1]["steps"] + res[n][1]["rejected"]) / res[n][1]["span"] for n in ns]
        sps = [res[n][1]["steps"] / res[n][1]["span"] for n in ns]
        k_a, k_d, k_s = (growth_exponent(ns, v) for v in (wa, wd, sps))
        row("6 multi rig LU: growth exponent in N of the wall time per simulated second "
            "(least squares, log-log)",
            f"N = {ns[0]}..{ns[-1]}: as exported / dense (steps per simulated second alone)",
            f"{k_a:.2f} / {k_d:.2f} ({k_s:.2f})", "<= 1.3", k_a <= 1.3)
    return res


def realtime_word(wall_per_s):
    """'3.2x real time' or '0.4x real time' from the wall time per simulated second."""
    return f"{1.0 / wall_per_s:.2g}x real time"


def print_table(rows, load0, t_start, out):
    load1 = os.getloadavg()
    from benchmarks import machine
    print(f"hydromech benchmarks on {machine()}; "
          f"load average {load0[0]:.1f} at the start, "
          f"{load1[0]:.1f} at the end; {time.time() - t_start:.0f} s in all; FMUs in {out}\n")
    head = ("item", "case", "measured", "target", "met")
    width = [max(len(str(r[i])) for r in rows + [head]) for i in range(5)]
    print("| " + " | ".join(h.ljust(w) for h, w in zip(head, width)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in width) + "|")
    for r in rows:
        print("| " + " | ".join(str(x).ljust(w) for x, w in zip(r, width)) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
