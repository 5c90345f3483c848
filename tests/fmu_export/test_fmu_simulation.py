"""The mass-spring-damper FMU against the closed-form damped oscillation, in both interfaces."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

M, C, D, S0 = 1.0, (2 * math.pi) ** 2, 0.5, 0.1   # the model's start values (hm_fmu_models)


def free_response(t, m=M, c=C, d=D, s0=S0, v0=0.0, s_inf=0.0):
    """Underdamped m s'' + d s' + c s = c s_inf with s(0) = s0, s'(0) = v0 [m]."""
    w0 = math.sqrt(c / m)
    zeta = d / (2 * math.sqrt(c * m))
    wd = w0 * math.sqrt(1 - zeta**2)
    a = s0 - s_inf
    b = (v0 + zeta * w0 * a) / wd
    return s_inf + np.exp(-zeta * w0 * t) * (a * np.cos(wd * t) + b * np.sin(wd * t))


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_free_oscillation_matches_closed_form(msd_fmu, fmi_type):
    r = simulate_fmu(str(msd_fmu), fmi_type=fmi_type, stop_time=2.0, output_interval=1e-3,
                     relative_tolerance=1e-9)
    exact = free_response(r["time"])
    assert len(r) == 2001
    assert np.max(np.abs(r["s"] - exact)) < 1e-6 * S0
    # the second output is the spring force c s [N]
    assert np.max(np.abs(r["spring.f"] - C * exact)) < 1e-6 * C * S0


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_changed_parameters_change_the_oscillation_without_rebuilding(msd_fmu, fmi_type):
    m, c, d, s0 = 2.0, 100.0, 3.0, 0.02
    r = simulate_fmu(str(msd_fmu), fmi_type=fmi_type, stop_time=1.0, output_interval=1e-3,
                     relative_tolerance=1e-9, start_values={"m": m, "c": c, "d": d, "s": s0})
    assert np.max(np.abs(r["s"] - free_response(r["time"], m, c, d, s0))) < 1e-6 * s0


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_constant_force_settles_at_static_deflection(msd_fmu, fmi_type):
    """A force applied from t = 0 shifts the equilibrium to F/c; the input is held over steps."""
    force = 5.0
    signal = np.array([(0.0, force), (3.0, force)], dtype=[("time", float), ("F", float)])
    r = simulate_fmu(str(msd_fmu), fmi_type=fmi_type, stop_time=3.0, output_interval=1e-3,
                     relative_tolerance=1e-9, input=signal)
    exact = free_response(r["time"], s_inf=force / C)
    assert np.max(np.abs(r["s"] - exact)) < 1e-6 * S0


def test_co_simulation_and_model_exchange_agree(msd_fmu):
    kw = dict(stop_time=2.0, output_interval=1e-2, relative_tolerance=1e-10,
              start_values={"d": 2.0})
    cs = simulate_fmu(str(msd_fmu), fmi_type="CoSimulation", **kw)
    me = simulate_fmu(str(msd_fmu), fmi_type="ModelExchange", **kw)
    assert np.array_equal(cs["time"], me["time"])
    assert np.max(np.abs(cs["s"] - me["s"])) < 1e-7 * S0


def test_co_simulation_error_follows_the_requested_tolerance(msd_fmu):
    """fmpy passes relative_tolerance to fmi2SetupExperiment; it becomes solver.rtol."""
    errors = {}
    for rtol in (1e-4, 1e-7, 1e-10):
        r = simulate_fmu(str(msd_fmu), fmi_type="CoSimulation", stop_time=2.0, output_interval=0.5,
                         relative_tolerance=rtol)
        errors[rtol] = np.max(np.abs(r["s"] - free_response(r["time"]))) / S0
        assert errors[rtol] < 100 * rtol
    assert errors[1e-4] > 10 * errors[1e-7] > 100 * errors[1e-10]


def test_solver_rtol_start_value_is_used_when_no_tolerance_is_passed(msd_fmu):
    coarse = simulate_fmu(str(msd_fmu), fmi_type="CoSimulation", stop_time=2.0, output_interval=1.0,
                          start_values={"solver.rtol": 1e-3})
    fine = simulate_fmu(str(msd_fmu), fmi_type="CoSimulation", stop_time=2.0, output_interval=1.0,
                        start_values={"solver.rtol": 1e-10})
    err = lambda r: np.max(np.abs(r["s"] - free_response(r["time"]))) / S0
    assert err(fine) < 1e-8 < err(coarse)


def test_solver_rtol_start_value_overrides_the_tolerance_fmpy_passes(msd_fmu):
    """fmpy calls fmi2SetupExperiment(tolerance) before it applies start values, so an explicit
    solver.rtol wins: the last value written is the one used."""
    r = simulate_fmu(str(msd_fmu), fmi_type="CoSimulation", stop_time=2.0, output_interval=1.0,
                     relative_tolerance=1e-10, start_values={"solver.rtol": 1e-3})
    assert np.max(np.abs(r["s"] - free_response(r["time"]))) / S0 > 1e-8
