"""The Co-Simulation solver's real-time settings, solver.fixed_step and solver.max_step, on
small generated FMUs with closed-form solutions: fixed steps converge with Rodas4's order 4,
also across a time event and a state event inside a step; max_step bounds the adaptive step;
bad values are refused with a message naming the parameter."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from hydromech import System
from hydromech.components import signal as sg
from hydromech.components import translational as tr

M, C, D, S0 = 1.0, (2 * math.pi) ** 2, 0.5, 0.1      # the free mass-spring-damper
V0, S_MAX, K_STOP = 0.1, 0.0123, 1e4                  # a mass coasting into a stop
T_STEP = 0.1234                                       # a force step off every grid


def _msd():
    s = System("rt_msd", "free mass-spring-damper from s0")
    mass = s.add(tr.Mass("m", m=M, s0=S0))
    k = s.add(tr.Spring("k", c=C))
    d = s.add(tr.Damper("d", d=D))
    fx = s.add(tr.Fixed("fx"))
    s.connect(mass.flange, k.flange_b, d.flange_b)
    s.connect(fx.flange, k.flange_a, d.flange_a)
    s.add_output("x", mass.s, unit="m")
    return s


def _stop():
    s = System("rt_stop", "a mass at V0 into an undamped stop at S_MAX")
    mass = s.add(tr.Mass("m", m=1.0, v0=V0))
    hs = s.add(tr.HardStop("hs", s_min=-1.0, s_max=S_MAX, K=K_STOP, D=0.0))
    s.connect(mass.flange, hs.flange)
    s.add_output("x", mass.s, unit="m")
    return s


def _step():
    s = System("rt_step", "a spring-mass pushed by a unit force step at T_STEP")
    mass = s.add(tr.Mass("m", m=1.0))
    k = s.add(tr.Spring("k", c=C))
    fx = s.add(tr.Fixed("fx"))
    f = s.add(tr.Force("f"))
    st = s.add(sg.Step("st", height=1.0, t0=T_STEP))
    s.connect(mass.flange, k.flange_b, f.flange)
    s.connect(fx.flange, k.flange_a)
    s.connect(st.y, f.f)
    s.add_output("x", mass.s, unit="m")
    return s


@pytest.fixture(scope="module")
def rt_fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("rt")
    return {name: make().export_fmu(out / f"{name}.fmu")
            for name, make in (("msd", _msd), ("stop", _stop), ("step", _step))}


def msd_exact(t):
    """Free underdamped m s'' + d s' + c s = 0, s(0) = S0, s'(0) = 0 [m]."""
    w0 = math.sqrt(C / M)
    z = D / (2 * math.sqrt(C * M))
    wd = w0 * math.sqrt(1 - z * z)
    return np.exp(-z * w0 * t) * (S0 * np.cos(wd * t) + z * w0 * S0 / wd * np.sin(wd * t))


def stop_exact(t):
    """Coasting at V0, a half period of sqrt(K_STOP) rad/s in the stop, coasting back [m]."""
    w = math.sqrt(K_STOP)
    t_hit = S_MAX / V0
    t_off = t_hit + math.pi / w
    return np.where(t < t_hit, V0 * t,
                    np.where(t < t_off, S_MAX + V0 / w * np.sin(w * (t - t_hit)),
                             S_MAX - V0 * (t - t_off)))


def step_exact(t):
    """Spring-mass at rest, unit force from T_STEP on [m]."""
    w0 = math.sqrt(C)
    return np.where(t < T_STEP, 0.0, (1 - np.cos(w0 * (t - T_STEP))) / C)


def _error(fmu, exact, stop_time, interval, **start):
    r = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop_time,
                     output_interval=interval, start_values=start, output=["x"])
    return float(np.max(np.abs(r["x"] - exact(r["time"]))))


def _order(e_coarse, e_fine, ratio):
    return math.log(e_coarse / e_fine) / math.log(ratio)


def test_fixed_steps_converge_with_the_order_of_rodas4(rt_fmus):
    """Halving solver.fixed_step divides the error against the closed form by 2^4."""
    e1 = _error(rt_fmus["msd"], msd_exact, 2.0, 0.1, **{"solver.fixed_step": 0.02})
    e2 = _error(rt_fmus["msd"], msd_exact, 2.0, 0.1, **{"solver.fixed_step": 0.01})
    assert 1e-9 < e2 < e1 < 1e-5 * S0
    assert 3.6 < _order(e1, e2, 2.0) < 4.4, (e1, e2)


def test_fixed_steps_land_on_a_time_event_inside_a_step(rt_fmus):
    """A force step at 0.1234 s, inside a fixed step: the step is split there, so the order
    stays 4 (switching at the grid point would leave an O(h) error)."""
    e1 = _error(rt_fmus["step"], step_exact, 1.0, 0.1, **{"solver.fixed_step": 0.02})
    e2 = _error(rt_fmus["step"], step_exact, 1.0, 0.1, **{"solver.fixed_step": 0.01})
    assert e2 < e1 < 1e-7
    assert 3.5 < _order(e1, e2, 2.0) < 4.5, (e1, e2)


def test_fixed_steps_locate_a_state_event_inside_a_step(rt_fmus):
    """A mass coasting into a stiff stop: the contact is located inside the fixed step on its
    interpolant and the rest of the step taken after it; the error stays far below the
    O(V0 h) of an event switched late, and still converges at high order."""
    e1 = _error(rt_fmus["stop"], stop_exact, 0.2, 0.01, **{"solver.fixed_step": 1e-3})
    e2 = _error(rt_fmus["stop"], stop_exact, 0.2, 0.01, **{"solver.fixed_step": 2.5e-4})
    assert e1 < 1e-3 * V0 * 1e-3
    assert _order(e1, e2, 4.0) > 3.0, (e1, e2)


def test_fixed_step_count_is_exactly_ceil_h_over_fixed_step(rt_fmus, instance):
    """Each communication step of 0.1 s with fixed_step 0.03 s takes ceil(3.33) = 4 equal
    steps, none rejected: the cost of a step is known in advance."""
    inst = instance(rt_fmus["msd"], "CS")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.set(**{"solver.fixed_step": 0.03})
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    x = []
    for k in range(20):
        inst.fmu.doStep(currentCommunicationPoint=0.1 * k, communicationStepSize=0.1)
        x.append(inst.get("x")[0])
    steps, rejected, events = inst.stats()
    assert (steps, rejected, events) == (80, 0, 0)
    # and 4 steps of 0.025 s are still an accurate oscillation
    assert np.max(np.abs(np.array(x) - msd_exact(0.1 * np.arange(1, 21)))) < 1e-5 * S0


def test_max_step_bounds_the_adaptive_steps(rt_fmus, instance):
    """At the coarsest tolerance the adaptive solver crosses a 1 s communication step in a few
    steps; solver.max_step = 0.01 s forces at least 100 per second and a far smaller error."""
    e_free = _error(rt_fmus["msd"], msd_exact, 2.0, 1.0, **{"solver.rtol": 0.1})
    e_capped = _error(rt_fmus["msd"], msd_exact, 2.0, 1.0,
                      **{"solver.rtol": 0.1, "solver.max_step": 0.01})
    assert e_capped < 1e-3 * e_free, (e_free, e_capped)
    counts = {}
    for max_step in (0.0, 0.01):
        inst = instance(rt_fmus["msd"], "CS")
        inst.fmu.setupExperiment(startTime=0.0)
        inst.set(**{"solver.rtol": 0.1, "solver.max_step": max_step})
        inst.fmu.enterInitializationMode()
        inst.fmu.exitInitializationMode()
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
        inst.fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=1.0)
        counts[max_step] = inst.stats()[0]
    assert counts[0.0] < 100 <= 2.0 / 0.01 <= counts[0.01], counts


def test_solver_settings_are_declared_with_units(rt_fmus):
    from fmpy import read_model_description
    md = read_model_description(str(rt_fmus["msd"]))
    v = {x.name: x for x in md.modelVariables}
    for name in ("solver.max_step", "solver.fixed_step"):
        assert v[name].causality == "parameter"
        assert v[name].unit == "s"
        assert float(v[name].start) == 0.0 and float(v[name].min) == 0.0
        assert "0:" in v[name].description


@pytest.mark.parametrize("name", ["solver.fixed_step", "solver.max_step"])
def test_negative_step_setting_is_refused_when_initialization_ends(rt_fmus, instance, name):
    from fmpy.fmi1 import FMICallException
    inst = instance(rt_fmus["msd"], "CS")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.set(**{name: -1e-3})
    inst.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        inst.fmu.exitInitializationMode()
    assert f"parameter {name} = -0.001 is outside its valid range [0, inf]" in inst.log()


@pytest.mark.parametrize("name", ["solver.fixed_step", "solver.max_step"])
def test_nan_step_setting_is_refused(rt_fmus, instance, name):
    from fmpy.fmi1 import FMICallException
    inst = instance(rt_fmus["msd"], "CS")
    with pytest.raises(FMICallException):
        inst.set(**{name: math.nan})
    assert f"value for {name} (vr {inst.vr[name]}) is nan; values must be finite" in inst.log()


def test_negative_step_setting_between_steps_is_refused(rt_fmus, instance):
    """solver.fixed_step is tunable like solver.rtol: checked when set between steps, and
    the instance goes on with the old value."""
    from fmpy.fmi1 import FMICallException
    inst = instance(rt_fmus["msd"], "CS")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
    with pytest.raises(FMICallException):
        inst.set(**{"solver.fixed_step": -0.01})
    assert "parameter solver.fixed_step = -0.01 is outside its valid range" in inst.log()
    inst.set(**{"solver.fixed_step": 0.01})                 # real time from here on
    before = inst.stats()[0]
    inst.fmu.doStep(currentCommunicationPoint=0.1, communicationStepSize=0.1)
    assert inst.stats()[0] - before == 10


def test_too_many_fixed_steps_per_communication_step_is_an_error(rt_fmus, instance):
    from fmpy.fmi1 import FMICallException
    inst = instance(rt_fmus["msd"], "CS")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.set(**{"solver.fixed_step": 1e-9})
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    assert "parameter solver.fixed_step = 1e-09 s would take 1000000000 steps" in inst.log()
    # nothing happened: the step can be taken with a sensible setting
    inst.set(**{"solver.fixed_step": 0.01})
    inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    assert abs(inst.get("x")[0] - float(msd_exact(np.array(1.0)))) < 1e-6 * S0
