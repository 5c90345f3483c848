"""The benchmark's own code (benchmarks/run.py, benchmarks/baseline.py and the multi-actuator
rig of examples/): it must measure the right thing before its numbers mean anything.  No timed
assertions: timings depend on the machine."""
from __future__ import annotations

import numpy as np
import pytest

# the repository root and examples/ are on pytest's pythonpath (pyproject.toml)
import hydromech
from benchmarks import baseline
from benchmarks import run
from demo_rig import GAINS, PARAMETERS, build_rig, fatigue_reference, profile_signal
from multi_actuator_rig import build_multi_rig

pytestmark = pytest.mark.slow     # the benchmark's rigs, compiled and simulated


@pytest.mark.parametrize("N", [1, 2])
def test_each_actuator_of_the_multi_rig_follows_its_own_reference(N, export):
    """N actuators on one structure compile, simulate, and each holds its reference / K_sx
    (position control with integral action), pushing in the sign its reference asks for."""
    fmu = export(build_multi_rig(N))
    refs = {f"reference_{k}": (0.08 if k % 2 else -0.08) for k in range(1, N + 1)}
    t = np.array([0.0, 0.6])
    res = hydromech.simulate(fmu, stop_time=0.6, output_interval=1e-3, fast=True,
                             input={k: (t, [v, v]) for k, v in refs.items()})
    for k, v in refs.items():
        x = res[f"x_piston_{k[-1]}"]
        target = v / PARAMETERS["updated"]["K_sx"]
        assert np.all(np.isfinite(x))
        assert abs(x[-1] - target) < 0.1 * abs(target)
        assert np.isfinite(res[f"F_loadcell_{k[-1]}"]).all()


def test_multi_rig_of_one_actuator_has_the_demo_rigs_states():
    """One actuator: valve (2), chambers (2), controller (2) and 2 modes x 2 - the demo rig's
    states with 2 instead of 4 modes."""
    m = build_multi_rig(1).compile()
    assert len(m.states) == 2 + 2 + 2 + 4
    assert len(build_multi_rig(3).compile().states) == 3 * 6 + 4 * 3


@pytest.mark.parametrize("friction", [False, True])
def test_hand_written_scipy_model_matches_the_fmu(friction, export):
    """benchmarks/baseline.py (RIG_SPEC §3 by hand) and the FMU built from the component
    library give the same x_piston and F_loadcell on the same sampled reference, both at rtol
    1e-8: the baseline integrates the same equations, so its speed is a fair comparison."""
    fmu = export(build_rig("updated", friction=friction))
    dt, span = 1e-3, 0.15
    times, loads = fatigue_reference(**run.PROFILE)
    t = np.arange(0.0, span + dt / 2, dt)
    ref = profile_signal(times, loads, t)
    model = baseline.RigODE(PARAMETERS["updated"], GAINS[("updated", "position")], "rigid",
                            friction=friction)
    _, x_s, F_s = baseline.simulate_sampled(model, t, ref, rtol=1e-8)
    res = hydromech.simulate(fmu, stop_time=span, input={"reference": (t, ref)},
                             output_interval=dt, tolerance=1e-8, fast=True)
    assert np.max(np.abs(res["x_piston"] - x_s)) < 1e-9
    assert np.max(np.abs(res["F_loadcell"] - F_s)) < 1e-2
    assert np.max(np.abs(x_s)) > 1e-5          # the rig moved


def test_baseline_profile_and_modes_are_the_rigs():
    """The baseline's own fatigue profile and beam modes equal the rig's (thesis eq. 2.2;
    RIG_SPEC §4: 11.99, 75.15, 210.43, 412.37 Hz for the updated beam without tip mass)."""
    times, loads = fatigue_reference(**run.PROFILE)
    r = baseline.fatigue_profile(times, loads)
    t = np.linspace(-0.5, 11.0, 2001)
    assert np.allclose([r(x) for x in t], profile_signal(times, loads, t), atol=1e-14)
    p = PARAMETERS["updated"]
    w, _ = baseline.beam_modes(p["L"], p["E_b"], p["I"], p["rho_b"], p["A_b"], 60, 0.0, 4)
    assert np.allclose(w / (2 * np.pi), [11.99, 75.15, 210.43, 412.37], rtol=2e-3)


def test_growth_exponent_is_the_log_log_slope():
    ns = np.array([1, 2, 4, 8, 16, 32])
    assert run.growth_exponent(ns, 3.0 * ns**1.2) == pytest.approx(1.2)


def test_event_kinds_name_friction_and_play_indicators():
    kinds = run.event_kinds(build_rig("updated", interface="play"))
    assert kinds.count("stick-slip") == 2 and kinds.count("impact") == 2


def test_the_monte_carlo_metrics_are_the_tracking_error_of_the_rig(export):
    """benchmarks/study_backends.py's metrics on one run of the rig equal the tracking
    error computed here from the same simulation (x_piston against reference / K_sx), and
    RMS <= peak, as for any signal."""
    from benchmarks import study_backends
    from rig_recordings import excitation
    t, ref = excitation("fatigue", 0.3, 1000.0)
    table = np.array(list(zip(t, ref)), dtype=[("time", float), ("reference", float)])
    res = hydromech.simulate(export(build_rig("updated", friction=True)), stop_time=t[-1],
                             input=table, output=["x_piston", "F_loadcell"],
                             output_interval=1e-3)
    run = type("R", (), {"time": res["time"], "input": table,
                         "__getitem__": lambda self, k: res[k]})()
    m = study_backends.metrics(PARAMETERS["updated"]["K_sx"])
    e = res["x_piston"] - np.interp(res["time"], t, ref) / PARAMETERS["updated"]["K_sx"]
    assert m["rms_error"](run) == pytest.approx(np.sqrt(np.mean(e**2)), rel=1e-12)
    assert m["peak_error"](run) == pytest.approx(np.max(np.abs(e)), rel=1e-12)
    assert m["peak_force"](run) == pytest.approx(np.max(np.abs(res["F_loadcell"])), rel=1e-12)
    assert 0 < m["rms_error"](run) <= m["peak_error"](run)
