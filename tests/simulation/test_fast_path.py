"""simulate(fast=True): the whole Co-Simulation run in one call into the FMU (hm_run_table)
must give exactly fmpy's result - same communication points, same inputs, same calls."""
from __future__ import annotations

import numpy as np
import pytest

import hydromech
from hydromech.core.errors import SimulationError

# examples/ and tests/pipeline are on pytest's pythonpath (pyproject.toml)
from demo_rig import build_rig, fatigue_reference, profile_signal
from pipeline_models import mass_spring_damper


@pytest.fixture(scope="module")
def rig_fmu(tmp_path_factory):
    return build_rig("updated", interface="play").export_fmu(
        tmp_path_factory.mktemp("fast") / "rig.fmu")


@pytest.fixture(scope="module")
def msd_fmu(tmp_path_factory):
    return mass_spring_damper().export_fmu(tmp_path_factory.mktemp("fast") / "msd.fmu")


def same(a, b):
    assert a.dtype.names == b.dtype.names
    for name in a.dtype.names:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_fast_path_gives_fmpys_result_bit_for_bit_with_an_input_table(rig_fmu):
    times, loads = fatigue_reference(n=6)
    t = np.arange(0.0, 1.0005, 1e-3)
    signals = {"reference": (t, profile_signal(times, loads, t))}
    kw = dict(stop_time=0.7, input=signals, output_interval=2e-3,
              output=["x_piston", "F_loadcell", "p_A"])
    same(hydromech.simulate(rig_fmu, **kw), hydromech.simulate(rig_fmu, fast=True, **kw))


def test_fast_path_cuts_the_last_step_at_the_stop_time_and_takes_start_values(msd_fmu):
    """A stop time off the output grid and changed parameters, without inputs."""
    kw = dict(stop_time=0.1234, output_interval=0.01, start_values={"m.m": 3.0, "k.c": 500.0},
              tolerance=1e-8)
    a, b = hydromech.simulate(msd_fmu, **kw), hydromech.simulate(msd_fmu, fast=True, **kw)
    same(a, b)
    assert b["time"][-1] == pytest.approx(0.1234)


def test_fast_path_reports_a_failed_step_as_a_simulation_error(msd_fmu):
    with pytest.raises(SimulationError, match="msd.fmu"):
        hydromech.simulate(msd_fmu, stop_time=0.1, output_interval=0.01, fast=True,
                           start_values={"m.m": -1.0})
    with pytest.raises(ValueError, match="Co-Simulation"):
        hydromech.simulate(msd_fmu, stop_time=0.1, fmi_type="ModelExchange", fast=True)
