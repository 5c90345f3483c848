"""Design studies of exported FMUs: tolerance sweeps, Monte Carlo, controller tuning::

    from hydromech import study

    def x_max(run):                       # module level: worker processes import it by name
        return abs(run["x"]).max()

    points = study.grid({"m.m": [1.0, 2.0, 3.0], "d.d": [2.0, 4.0]})
    table = study.run("msd.fmu", points, {"x_max": x_max}, stop_time=2.0, output=["x"],
                      out="msd_study.csv")           # rerun: skips the points already done
    table["x_max"], table.failed

- points: grid, sample (Latin hypercube / Sobol / Halton / random via scipy.stats.qmc),
  product, point_key (the stable identity of a parameter set)
- runner: run (one FMU over a table of points; local process pool, this process, or Dask;
  results streamed to CSV, resumable), Run (what a metric function sees)
- table: StudyTable (the result, pandas-free), load (read a study CSV back)
- metrics: tracking_error, rms_error, peak_overshoot, near_crossings, rainflow, count_cycles
- tuning: controller gains of the thesis controller that minimise a time-domain error subject
  to gain and phase margins of the linearised loop
"""
from .metrics import (count_cycles, near_crossings, peak_overshoot, rainflow, reversals,
                      rms_error, tracking_error)
from .points import grid, latin_hypercube, monte_carlo, point_key, product, sample
from .runner import Run, StudyError, run
from .table import StudyTable, load
from .tuning import LoopAssessment, Tuning, assess_loop, loop_plant, thesis_controller, \
    tune_controller

__all__ = ["run", "Run", "StudyError", "StudyTable", "load", "grid", "sample",
           "latin_hypercube", "monte_carlo", "product", "point_key", "tracking_error",
           "rms_error", "peak_overshoot", "near_crossings", "reversals", "rainflow",
           "count_cycles", "tune_controller", "Tuning", "loop_plant", "assess_loop",
           "LoopAssessment", "thesis_controller"]
