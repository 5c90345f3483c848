"""Regularised friction against friction with a true stick state, measured on one machine.

    python benchmarks/stick_friction.py [--span 2.0] [--reps 3] [--out DIR]

Two models of the same Stribeck levels:

* ``regularised``: StribeckFriction, a linear region |v| < v_th replaces sticking (RIG_SPEC §3,
  the rig's default);
* ``stick``: MassWithStickFriction, sticking a discrete mode (stuck / forward / backward, two
  Latch modes), released when |F| > F_s.

Two cases:

1. the demonstration rig (examples/demo_rig.py, updated parameters, rigid interface, position
   control) on ``span`` s of the fatigue load profile of benchmarks/run.py, friction=True
   against friction='stick';
2. a block of 1 kg on a spring of 100 N/m with Coulomb friction F_s = F_c = 1 N released at
   x0 = 0.105 m, whose closed form is known: turning points 0.105, -0.085, 0.065, -0.045,
   0.025, rest at -0.005 m from t = pi/2 s on (the regularised law cannot hold it there: in its
   linear region the spring pulls it back to 0 with the time constant F_s / (v_th k) = 100 s).

For each model and case: wall time of hydromech.simulate (fast path, minimum of ``reps``
runs), the solver's steps, rejected steps and events (hm_get_stats), at the FMU's default
tolerance and at TIGHT; the error of the default-tolerance run against the model's own TIGHT
run (the solver's error); for the rig, the difference between the two friction models (the
modelling difference, both at TIGHT); for the block, the error against the closed form.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
if not __package__:
    sys.path.insert(0, os.path.join(ROOT, "examples"))
    sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

TIGHT = 1e-10
BLOCK = dict(m=1.0, k=100.0, F=1.0, x0=0.105, T=3.0)


def rig(friction):
    from demo_rig import build_rig
    name = "rig_stick" if friction == "stick" else "rig_regularised"
    return build_rig("updated", friction=friction, name=name)


def block(model):
    """The block on a spring (BLOCK), with StribeckFriction (v_th = 1e-4 m/s) or
    MassWithStickFriction, both pure Coulomb."""
    from hydromech import System
    from hydromech.components import translational as tr
    b = BLOCK
    s = System(f"block_{model}")
    fx, k = s.add(tr.Fixed("fx")), s.add(tr.Spring("k", c=b["k"]))
    s.connect(fx.flange, k.flange_a)
    levels = dict(F_s=b["F"], F_c=b["F"], F_v=0.0, c_v=0.0)
    if model == "stick":
        body = s.add(tr.MassWithStickFriction("b", m=b["m"], s0=b["x0"], **levels))
        s.connect(k.flange_b, body.flange_a)
    else:
        body = s.add(tr.Mass("b", m=b["m"], s0=b["x0"]))
        fr = s.add(tr.StribeckFriction("fr", v_th=1e-4, **levels))
        s.connect(fx.flange, fr.flange_a)
        s.connect(fr.flange_b, body.flange, k.flange_b)
    s.add_output("x", body.s, unit="m")
    return s


def block_exact(t):
    """Closed form of BLOCK: half swings about +-F/k, each 2 F/k shorter, until a turning point
    lies in the dead band |x| <= F/k."""
    b = BLOCK
    w, band = np.sqrt(b["k"] / b["m"]), b["F"] / b["k"]
    x = np.empty_like(t)
    amp, t0, sign, x_turn = b["x0"], 0.0, 1.0, b["x0"]
    done = np.zeros(t.shape, bool)
    while abs(x_turn) > band:
        centre = sign * band                      # friction opposes the motion towards -sign
        half = np.pi / w
        inside = (t >= t0) & (t < t0 + half) & ~done
        x[inside] = centre + (x_turn - centre) * np.cos(w * (t[inside] - t0))
        done |= inside
        x_turn = 2 * centre - x_turn
        t0, sign = t0 + half, -sign
    x[~done] = x_turn
    return x


def run(fmu, stop, inp, tol, out, dt):
    """(result, wall [s] of the best of reps, (steps, rejected, events))."""
    import hydromech
    from hydromech.host import FmuHost
    kw = dict(stop_time=stop, input=inp, output_interval=dt, output=out, tolerance=tol)
    best = np.inf
    for _ in range(ARGS.reps):
        t0 = time.perf_counter()
        res = hydromech.simulate(fmu, fast=True, **kw)
        best = min(best, time.perf_counter() - t0)
    with FmuHost(fmu, "CoSimulation", name="stick_benchmark") as host:
        hydromech.simulate(fmu, host=host, **kw)
        stats = host.solver_stats()
    return res, best, stats


def measure(case, build, models, stop, inp, channels, dt, tmp):
    rows, tight = {}, {}
    for model in models:
        fmu = build(model).export_fmu(os.path.join(tmp, f"{case}_{model}.fmu"))
        row = {}
        for tol in (None, TIGHT):
            res, wall, (steps, rejected, events) = run(fmu, stop, inp, tol, channels, dt)
            key = "default" if tol is None else "tight"
            row[key] = dict(wall=wall, steps=steps, rejected=rejected, events=events)
            if tol is None:
                default = res
            else:
                tight[model] = res
        for c in channels:
            row["default"][f"{c} err max"] = float(np.abs(default[c] - tight[model][c]).max())
        rows[model] = row
    return rows, tight


def main(argv=None):
    global ARGS
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--span", type=float, default=2.0, help="[s] of the rig's load profile")
    ap.add_argument("--reps", type=int, default=3, help="repetitions of each timed run")
    ap.add_argument("--out", default=None, help="folder for results.json")
    ARGS = ap.parse_args(argv)
    from benchmarks.run import reference_input
    out = {"load_before": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp:
        channels = ["x_piston", "F_loadcell"]
        rows, tight = measure("rig", rig, [True, "stick"], ARGS.span,
                              reference_input(1e-3, span=ARGS.span), channels, 1e-3, tmp)
        out["rig"] = {("regularised" if k is True else k): v for k, v in rows.items()}
        out["rig"]["model difference (tight)"] = {
            f"{c} max": float(np.abs(tight[True][c] - tight["stick"][c]).max()) for c in channels}
        rows, tight = measure("block", block, ["regularised", "stick"], BLOCK["T"], None,
                              ["x"], 1e-3, tmp)
        for model, res in tight.items():
            exact = block_exact(res["time"])
            rows[model]["tight"]["x err vs closed form max"] = float(
                np.abs(res["x"] - exact).max())
            rows[model]["tight"]["x at T"] = float(res["x"][-1])
        rows["closed form x at T"] = float(block_exact(np.array([BLOCK["T"]]))[0])
        out["block"] = rows
    out["load_after"] = os.getloadavg()[0]
    text = json.dumps(out, indent=2)
    print(text)
    if ARGS.out:
        os.makedirs(ARGS.out, exist_ok=True)
        with open(os.path.join(ARGS.out, "results.json"), "w") as f:
            f.write(text + "\n")


ARGS = None

if __name__ == "__main__":
    main()
