"""The embedded Rodas4 integrator on stiff problems, against scipy's Radau at rtol 1e-11."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from scipy.integrate import solve_ivp

RTOL = 1e-6


@pytest.fixture(scope="module")
def vdp_reference():
    eps = 1e-6

    def f(t, y):
        return [y[1], ((1 - y[0] ** 2) * y[1] - y[0]) / eps]

    def jac(t, y):
        return [[0.0, 1.0], [(-2 * y[0] * y[1] - 1) / eps, (1 - y[0] ** 2) / eps]]

    return solve_ivp(f, (0.0, 2.0), [2.0, -0.66], method="Radau", rtol=1e-11, atol=1e-12,
                     jac=jac, dense_output=True)


@pytest.mark.slow
def test_van_der_pol_follows_radau_through_its_jumps(vdp_fmu, vdp_reference):
    """Hairer's VDPOL with eps = 1e-6 (mu = 1000): slow drift, then a jump where y reaches
    ~1e6 in ~1e-6 s.  The global error stays within 10 rtol of the solution's magnitude."""
    r = simulate_fmu(str(vdp_fmu), fmi_type="CoSimulation", stop_time=2.0, output_interval=0.01,
                     relative_tolerance=RTOL)
    ref = vdp_reference.sol(r["time"])
    assert np.max(np.abs(vdp_reference.y[1])) > 1e6   # a jump lies inside the interval
    assert np.max(np.abs(r["x"] - ref[0])) < 10 * RTOL * np.max(np.abs(ref[0]))
    assert np.max(np.abs(r["y"] - ref[1])) < 10 * RTOL * np.max(np.abs(ref[1]))


def test_van_der_pol_takes_implicit_sized_steps(vdp_fmu, instance):
    """An explicit method would need |lambda| h < ~3, i.e. ~1e6 steps per time unit here; an
    L-stable method steps over the fast mode and needs only what accuracy asks for."""
    inst = instance(vdp_fmu, "CS")
    inst.fmu.setupExperiment(tolerance=RTOL, startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    inst.fmu.doStep(0.0, 2.0)
    steps, rejected, events = inst.stats()
    assert steps < 2000 and rejected < steps / 2 and events == 0


@pytest.fixture(scope="module")
def robertson_reference():
    def f(t, y):
        return [-0.04 * y[0] + 1e4 * y[1] * y[2],
                0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2,
                3e7 * y[1] ** 2]

    def jac(t, y):
        return [[-0.04, 1e4 * y[2], 1e4 * y[1]],
                [0.04, -1e4 * y[2] - 6e7 * y[1], -1e4 * y[1]],
                [0.0, 6e7 * y[1], 0.0]]

    return solve_ivp(f, (0.0, 1e5), [1.0, 0.0, 0.0], method="Radau", rtol=1e-11,
                     atol=[1e-14, 1e-18, 1e-14], jac=jac, dense_output=True)


def test_robertson_kinetics_follow_radau_over_five_decades(robertson_fmu, robertson_reference):
    r = simulate_fmu(str(robertson_fmu), fmi_type="CoSimulation", stop_time=1e5,
                     output_interval=250.0, relative_tolerance=RTOL)
    ref = robertson_reference.sol(r["time"])
    for i, name in enumerate(("y1", "y2", "y3")):
        scale = np.max(np.abs(ref[i]))
        assert np.max(np.abs(r[name] - ref[i])) < 10 * RTOL * scale, name


def test_robertson_conserves_total_mass_to_round_off(robertson_fmu):
    """Rosenbrock methods preserve linear invariants: y1 + y2 + y3 = 1 exactly, whatever the
    tolerance."""
    r = simulate_fmu(str(robertson_fmu), fmi_type="CoSimulation", stop_time=1e5,
                     output_interval=1e3, relative_tolerance=1e-3)
    assert np.max(np.abs(r["total"] - 1.0)) < 1e-13
