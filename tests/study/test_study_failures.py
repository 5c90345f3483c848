"""A failed run is recorded with its error and never stops the study: a metric that raises, a
simulation the FMU refuses, a worker process that dies, a run past its timeout."""
import sys

import numpy as np
import pytest

from hydromech import study
from study_models import crash_for_heavy_masses, fails_for_heavy_masses, x_peak

SIM = dict(stop_time=0.5, output=["x"], output_interval=1e-3)


def test_failed_metric_and_refused_parameter_are_recorded_with_their_errors(msd_fmu,
                                                                          tmp_path):
    points = [{"m.m": 1.0}, {"m.m": 3.0}, {"m.m": -1.0}, {"m.m": 2.0}]
    out = tmp_path / "failures.csv"
    table = study.run(msd_fmu, points, {"x_peak": x_peak, "x_final": fails_for_heavy_masses},
                      **SIM, workers=2, out=out)
    assert list(table["status"]) == ["ok", "failed", "failed", "ok"]
    # a failing metric leaves the others of that run
    assert table[1]["x_peak"] == 0.01 and np.isnan(table[1]["x_final"])
    assert table[1]["error"] == "metric x_final: ValueError: no metric for m = 3.0 kg"
    # the FMU refused m = -1 kg: its own message is quoted
    assert table[2]["error"].startswith("SimulationError: simulation of msd.fmu failed")
    assert "parameter m.m = -1 is outside its valid range" in table[2]["error"]
    assert np.isnan(table[2]["x_peak"])
    written = study.load(out, metrics=table.metrics)
    assert {r["key"]: r["error"] for r in written} == {r["key"]: r["error"] for r in table}


def test_a_worker_that_dies_costs_only_its_point(msd_fmu):
    points = [{"m.m": m} for m in (1.0, 3.0, 1.5, 2.0, 2.9)]
    table = study.run(msd_fmu, points, {"x_final": crash_for_heavy_masses}, **SIM, workers=2)
    assert list(table["status"]) == ["ok", "crashed", "ok", "ok", "crashed"]
    assert "worker process died (exit code 3)" in table[1]["error"]


def test_a_run_past_its_timeout_is_stopped_and_recorded(msd_fmu):
    table = study.run(msd_fmu, [{"m.m": 1.0}], {"x_peak": x_peak}, stop_time=1e5,
                      output=["x"], output_interval=1e-3, timeout=0.3, backend="serial")
    assert table[0]["status"] == "timeout"
    assert table[0]["error"].startswith("timed out: 0.3 s of wall time reached at t = ")
    assert table[0]["elapsed_s"] >= 0.3
    # stopped early, in simulated time (a wall-clock bound would fail by chance on a busy host)
    reached = float(table[0]["error"].split("reached at t = ")[1].split()[0].rstrip("s,;"))
    assert reached < 1e5


def test_an_unknown_parameter_without_an_experiment_is_refused_by_name(msd_fmu):
    with pytest.raises(study.StudyError, match=r"\['mass.m'\] are not variables .* m\.m"):
        study.run(msd_fmu, [{"mass.m": 1.0}], {"x_peak": x_peak}, **SIM, backend="serial")


def test_a_lambda_metric_reaches_the_worker_processes(msd_fmu):
    # plain pickle cannot name a lambda; cloudpickle (installed with dask) carries it
    pytest.importorskip("cloudpickle")
    table = study.run(msd_fmu, [{"m.m": 1.0}, {"m.m": 2.0}],
                      {"x0": lambda run: run["x"][0]}, **SIM, workers=2)
    assert list(table["x0"]) == [0.01, 0.01]


def test_the_progress_bar_shows_only_on_a_terminal(msd_fmu, capsys, monkeypatch):
    study.run(msd_fmu, [{"m.m": 1.0}], {"x_peak": x_peak}, **SIM, backend="serial")
    assert capsys.readouterr().err == ""                # pytest's stderr is not a TTY
    try:
        import tqdm  # noqa: F401
    except ImportError:
        pass
    else:
        study.run(msd_fmu, [{"m.m": 1.0}], {"x_peak": x_peak}, **SIM, backend="serial",
                  progress=True)
        assert "1/1" in capsys.readouterr().err
    # without tqdm: no bar, no error
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    table = study.run(msd_fmu, [{"m.m": 1.0}], {"x_peak": x_peak}, **SIM, backend="serial",
                      progress=True)
    assert list(table["status"]) == ["ok"] and capsys.readouterr().err == ""
