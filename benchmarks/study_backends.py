"""Design studies at scale (issue 17 item 3): a Monte Carlo of the demonstration rig (its
Stribeck friction on, position control, the fatigue profile) through hydromech.study, run on
one process, on the local pool with 2 processes and on a Dask LocalCluster with 2 workers.
Prints each backend's wall time and throughput (runs per second) with the ratios against the
single process, all measured in this one run, and checks that every backend gives the same
table, value for value (only the wall-time column differs).

    python benchmarks/study_backends.py [--runs 200] [--T 1.0]

The tolerances drawn (supply pressure, bulk modulus, valve gain, Coulomb friction: the
spread a rig's data sheets leave) and the metrics (RMS and peak tracking error [m], peak
load-cell force [N]) are those of a fatigue-test robustness study.
"""
import argparse
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "examples"))
from demo_rig import PARAMETERS, build_rig  # noqa: E402
from rig_recordings import excitation  # noqa: E402

from hydromech import study  # noqa: E402


def space():
    """The parameter tolerances drawn: +-5 % supply and valve gain, +-20 % bulk modulus
    (entrained air, temperature), +-30 % Coulomb friction (seal wear)."""
    p = PARAMETERS["updated"]
    return {"supply.p": (0.95 * p["P_s"], 1.05 * p["P_s"]),
            "cyl.E": (0.8 * p["E"], 1.2 * p["E"]),
            "valve.K_v": (0.95 * p["K_v"], 1.05 * p["K_v"]),
            "friction.F_c": (0.7 * p["F_c"], 1.3 * p["F_c"])}


def metrics(K_sx):
    """{column: function(run)}: RMS and peak tracking error of the piston [m] against the
    reference over K_sx [V/m], and the peak load-cell force [N].  Closures (pickled by value
    with cloudpickle), so that every worker process, Dask's included, can run them without
    importing this script."""
    def error(run):
        x_ref = np.interp(run.time, run.input["time"], run.input["reference"]) / K_sx
        return run["x_piston"] - x_ref
    return {"rms_error": lambda run: float(np.sqrt(np.mean(error(run) ** 2))),
            "peak_error": lambda run: float(np.max(np.abs(error(run)))),
            "peak_force": lambda run: float(np.max(np.abs(run["F_loadcell"])))}


def comparable(table):
    """Rows without their wall time."""
    return [{k: v for k, v in r.items() if k != "elapsed_s"} for r in table]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="Monte Carlo runs")
    ap.add_argument("--T", type=float, default=1.0, help="simulated time per run [s]")
    args = ap.parse_args(argv)
    work = tempfile.mkdtemp(prefix="study_backends_")
    rig = build_rig("updated", friction=True)
    t, ref = excitation("fatigue", args.T, 1000.0)
    fmu = rig.export_fmu(os.path.join(work, "rig.fmu"))
    points = study.sample(space(), args.runs, method="lhs", seed=7)
    sim = dict(stop_time=float(t[-1]), output=["x_piston", "F_loadcell"],
               output_interval=1e-3,
               input=np.array(list(zip(t, ref)), dtype=[("time", float), ("reference", float)]))

    def timed(label, **kw):
        t0 = time.perf_counter()
        table = study.run(fmu, points, metrics(PARAMETERS["updated"]["K_sx"]), **sim, out=os.path.join(work, f"{label}.csv"),
                          **kw)
        return table, time.perf_counter() - t0

    results = {"1 process": timed("serial", backend="serial"),
               "local pool, 2 processes": timed("local", backend="local", workers=2)}
    try:
        import distributed
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            results["Dask LocalCluster, 2 workers"] = timed("dask", backend=client)
    except ImportError:
        print("(dask.distributed is not installed: no Dask row)")
    base_table, base_time = results["1 process"]
    load = os.getloadavg()[0]
    print(f"{args.runs} runs of {args.T:g} s of the rig with friction; load average "
          f"{load:.1f} at the end")
    print("| backend | wall time [s] | runs/s | throughput vs 1 process | failed | same table |")
    print("|---|---|---|---|---|---|")
    for label, (table, wall) in results.items():
        same = comparable(table) == comparable(base_table)
        print(f"| {label} | {wall:.1f} | {args.runs / wall:.1f} | {base_time / wall:.2f}x | "
              f"{len(table.failed)} | {'yes' if same else 'NO'} |")
    ok = base_table.ok
    for col, unit, k in (("rms_error", "mm", 1e3), ("peak_error", "mm", 1e3),
                         ("peak_force", "kN", 1e-3)):
        v = np.asarray(ok[col], float) * k
        print(f"{col}: {v.min():.4g} .. {v.max():.4g} {unit} over the runs")


if __name__ == "__main__":
    main()
