"""What an importer reads from a System's FMU besides the equations: nominals of outputs,
display units, aliases sharing a value reference, tunable parameters (FMI 2.0, section 2.2).

Each FMU is built from a small System through ``System.export_fmu`` and checked by reading
modelDescription.xml (with fmpy, which also validates it) or by running it."""
from __future__ import annotations

import math
from ctypes import c_double

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException

from hydromech import System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import translational as tr

P_S = 100e5            # supply [Pa]
R = 2e11               # laminar resistance [Pa s/m3]
V = 1e-4               # volume [m3]
E = 1e9                # bulk modulus [Pa]
TAU = R * V / E        # time constant of the filling [s]: 0.02


def filling(name="filling"):
    """A volume filled from a pressure source through a laminar resistance,
    p(t) = p_s (1 - exp(-t / tau)), tau = R V / E, and a mass on a spring beside it."""
    s = System(name, "a volume filled through a laminar resistance; a mass on a spring")
    src = s.add(hy.PressureSource("src", p=P_S))
    res = s.add(hy.LaminarResistance("res", R=R))
    vol = s.add(hy.Volume("vol", V=V, E=E, p0=0.0))
    s.connect(src.port, res.port_a)
    s.connect(res.port_b, vol.port)
    m = s.add(tr.Mass("m", m=1.0, s0=0.01))
    k = s.add(tr.Spring("k", c=100.0))
    fx = s.add(tr.Fixed("fx"))
    s.connect(fx.flange, k.flange_a)
    s.connect(k.flange_b, m.flange)
    s.add_output("p", vol.p, unit="Pa", nominal=1e7)
    s.add_output("q", res.q, unit="m3/s", nominal=1e-4)
    s.add_output("x", m.s, unit="m")          # no nominal declared: FMI's default 1
    return s


@pytest.fixture
def filling_fmu(export):
    return export(filling())


def _variables(path):
    return {v.name: v for v in read_model_description(str(path), validate=True).modelVariables}


def test_declared_output_nominals_are_in_the_model_description(filling_fmu):
    var = _variables(filling_fmu)
    assert var["p"].causality == "output" and float(var["p"].nominal) == 1e7
    assert float(var["q"].nominal) == 1e-4
    assert var["x"].nominal is None        # FMI 2.0 default (1.0) left implicit
    # component variables keep theirs too: the pressure state, the resistance's flow
    assert float(var["vol.p"].nominal) == 1e7
    assert float(var["res.q"].nominal) == 1e-4


def test_pressures_positions_and_flows_display_in_bar_mm_and_litres_per_minute(filling_fmu):
    md = read_model_description(str(filling_fmu), validate=True)
    units = {u.name: {d.name: (d.factor, d.offset) for d in u.displayUnits}
             for u in md.unitDefinitions}
    # value_display = factor * value_unit (FMI 2.0, 2.2.2), by the units' definitions:
    # 1 bar = 1e5 Pa, 1 mm = 1e-3 m, 1 l = 1e-3 m3 and 1 min = 60 s
    assert units["Pa"] == {"bar": (pytest.approx(1e-5, rel=1e-15), 0.0)}
    assert units["m"] == {"mm": (pytest.approx(1e3, rel=1e-15), 0.0)}
    assert units["m3/s"] == {"l/min": (pytest.approx(60e3, rel=1e-15), 0.0)}
    assert units["N"] == {}                         # no display unit of that dimension
    var = {v.name: v for v in md.modelVariables}
    assert (var["p"].displayUnit, var["vol.p"].displayUnit, var["res.dp"].displayUnit) \
        == ("bar", "bar", "bar")
    assert (var["x"].displayUnit, var["m.s"].displayUnit) == ("mm", "mm")
    assert var["q"].displayUnit == "l/min"
    assert var["m.v"].displayUnit is None           # m/s: none offered
    # a simulated pressure, position and flow shown in their display units
    res = simulate_fmu(str(filling_fmu), stop_time=0.05, output=["p", "q", "x"],
                       output_interval=0.01)
    p, q, x = res["p"][-1], res["q"][-1], res["x"][-1]
    assert p * units["Pa"]["bar"][0] == pytest.approx(p / 1e5, rel=1e-12)
    assert x * units["m"]["mm"][0] == pytest.approx(x / 1e-3, rel=1e-12)
    assert q * units["m3/s"]["l/min"][0] == pytest.approx(q / (1e-3 / 60), rel=1e-12)


def test_positive_aliases_share_a_value_reference_and_negated_ones_do_not(filling_fmu):
    """FMI 2.0, 2.2.7: variables with the same value reference are aliases, equal at all
    times.  The filling's connections make a = b aliases (the resistance's flow is the
    volume's inflow, the spring's end is at the mass) and a = -b ones (the flow out of the
    source); every name stays readable, and the values say which is which."""
    md = read_model_description(str(filling_fmu), validate=True)
    var = {v.name: v for v in md.modelVariables}
    vr = {name: v.valueReference for name, v in var.items()}
    assert vr["vol.port.p"] == vr["res.port_b.p"] == vr["vol.p"]          # the state itself
    assert vr["m.flange.s"] == vr["k.flange_b.s"] == vr["m.s"]
    assert vr["res.q"] == vr["res.port_a.q"] == vr["vol.port.q"]
    assert vr["src.port.q"] != vr["vol.port.q"]                            # src.port.q = -q
    assert vr["m.flange.f"] != vr["k.flange_b.f"]                          # m.flange.f = -f
    # outputs keep their own variable (ModelStructure lists each once) though x = m.s
    assert vr["x"] != vr["m.s"] and vr["p"] != vr["vol.p"]
    assert len(set(vr.values())) < len(vr)
    # within a set of aliases: one variability, at most one variable that may be set
    # (a parameter, an input or one with a start value), derivative= only once
    groups: dict[int, list] = {}
    for v in md.modelVariables:
        groups.setdefault(v.valueReference, []).append(v)
    for members in groups.values():
        assert len({v.variability for v in members}) == 1, [v.name for v in members]
        settable = [v for v in members if v.causality in ("parameter", "input")
                    or v.start is not None]
        assert len(settable) <= 1, [v.name for v in settable]
        assert sum(v.derivative is not None for v in members) <= 1
    # every name is reachable through fmpy, in both interfaces, with the values of the
    # equations a = b and a = -b
    names = ["vol.p", "vol.port.p", "res.port_b.p", "res.q", "vol.port.q", "src.port.q",
             "m.s", "m.flange.s", "k.flange_b.s", "k.flange_b.f", "m.flange.f", "x"]
    for fmi_type in ("CoSimulation", "ModelExchange"):
        res = simulate_fmu(str(filling_fmu), fmi_type=fmi_type, stop_time=0.05,
                           output_interval=0.005, output=names)
        for a, b in (("vol.port.p", "vol.p"), ("res.port_b.p", "vol.p"), ("res.q", "vol.port.q"),
                     ("m.flange.s", "m.s"), ("k.flange_b.s", "m.s"), ("x", "m.s")):
            assert np.array_equal(res[a], res[b]), (fmi_type, a, b)
        assert np.array_equal(res["src.port.q"], -res["vol.port.q"])
        assert np.array_equal(res["m.flange.f"], -res["k.flange_b.f"])
        # and they are the physics: the inflow fills the volume, the spring pulls the mass
        t = res["time"]
        assert np.allclose(res["vol.p"], P_S * (1 - np.exp(-t / TAU)), rtol=1e-3, atol=1e3)
        assert np.allclose(res["m.s"], 0.01 * np.cos(10.0 * t), rtol=0, atol=2e-6)
        assert np.allclose(np.abs(res["k.flange_b.f"]), 100.0 * np.abs(res["m.s"]), atol=1e-9)


def p_loop(name="ploop"):
    """A P controller on an integrating plant, y' = K_p (r - y), y(0) = 0, the set-point r
    a Step (height at t >= t0): y = r + (y_0 - r) exp(-K_p (t - t_0)) while K_p and r hold."""
    s = System(name, "proportional control of an integrator")
    r = s.add(sg.Step("r", height=1.0, t0=0.0))
    pid = s.add(sg.PID("pid", error_input=False, K_p=5.0))
    plant = s.add(sg.TransferFunction("plant", num=[1.0], den=[1.0, 0.0]))
    s.connect(r.y, pid.u_s)
    s.connect(plant.y, pid.u_m)
    s.connect(pid.y, plant.u)
    s.add_output("y", plant.y.v)
    return s


def _piecewise_first_order(times, pieces, y0=0.0):
    """y of y' = k (r - y), y(0) = y0, for pieces [(t_start, k, r), ...], each holding until
    the next one starts."""
    out = np.empty_like(times)
    ends = [p[0] for p in pieces[1:]] + [np.inf]
    for (t_a, k, r), t_b in zip(pieces, ends):
        sel = (times >= t_a) & (times <= t_b)
        out[sel] = r + (y0 - r) * np.exp(-k * (times[sel] - t_a))
        if t_b < np.inf:
            y0 = r + (y0 - r) * math.exp(-k * (t_b - t_a))
    return out


def test_gains_and_set_points_are_tunable_and_honoured_between_co_simulation_steps(
        export, instance):
    """K_p and the Step's height and time change between fmi2DoStep calls; the result is the
    closed form with those values piecewise.  Moving the step time t0 past the present turns
    the set-point off again (the indicator t - t0 changes sign at the communication point)
    and on at the new t0: a parameter inside an event condition is safe to tune."""
    fmu = export(p_loop())
    md = read_model_description(str(fmu))
    var = {v.name: v for v in md.modelVariables}
    for name in ("pid.K_p", "pid.K_i", "r.height", "r.t0", "solver.rtol"):
        assert (var[name].causality, var[name].variability) == ("parameter", "tunable"), name
    fmi = instance(fmu, "CS")
    fmi.fmu.setupExperiment(startTime=0.0, stopTime=1.0)
    fmi.fmu.enterInitializationMode()
    fmi.fmu.exitInitializationMode()
    h, times, ys = 0.01, [0.0], [fmi.get("y")[0]]
    changes = {30: {"pid.K_p": 20.0}, 60: {"r.height": 2.0, "r.t0": 0.8}}
    for k in range(100):
        if k in changes:
            fmi.set(**changes[k])
        fmi.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        times.append((k + 1) * h)
        ys.append(fmi.get("y")[0])
    expected = _piecewise_first_order(np.array(times), [(0.0, 5.0, 1.0), (0.3, 20.0, 1.0),
                                                        (0.6, 20.0, 0.0), (0.8, 20.0, 2.0)])
    assert np.max(np.abs(np.array(ys) - expected)) < 2e-5
    assert ys[80] == pytest.approx(expected[80], abs=2e-5)     # the step at t0 = 0.8 exactly
    # a tuned value outside its declared range is refused, the value kept
    with pytest.raises(FMICallException):
        fmi.set(**{"pid.T_f": -1.0})
    assert fmi.get("pid.T_f") == [1e-3]


def test_fmpy_drives_a_tunable_gain_from_its_input_signal(export):
    """fmpy's simulate_fmu takes tunable parameters as (discrete) inputs: a column for K_p in
    the input signal changes the gain at t = 0.3 of a Co-Simulation run."""
    fmu = export(p_loop())
    signal = np.array([(0.0, 5.0), (0.3, 5.0), (0.3, 20.0), (1.0, 20.0)],
                      dtype=[("time", float), ("pid.K_p", float)])
    res = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.01,
                       input=signal, output=["y"])
    expected = _piecewise_first_order(res["time"], [(0.0, 5.0, 1.0), (0.3, 20.0, 1.0)])
    assert np.max(np.abs(res["y"] - expected)) < 2e-5


def test_dependent_quantities_follow_a_tuned_parameter_in_model_exchange(export, instance):
    """In Model Exchange a tunable parameter is set in event mode: the filling's supply
    pressure (a set-point) and its resistance, on which the time constant tau = R V / E
    depends, change at t = 0.03; the volume then follows the new closed form."""
    fmu = export(filling())
    fmi = instance(fmu, "ME")
    m = fmi.fmu
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.exitInitializationMode()
    m.newDiscreteStates()
    m.enterContinuousTimeMode()
    states = [d.variable.derivative.name for d in fmi.md.derivatives]
    nx, i_p = len(states), states.index("vol.p")
    state = (c_double * nx)()
    m.getContinuousStates(state, nx)
    y = np.array(list(state))
    assert y[i_p] == 0.0
    dt, t, ts, ps = 1e-4, 0.0, [0.0], [y[i_p]]

    def set_states(v):
        m.setContinuousStates((c_double * nx)(*v), nx)

    def deriv(t, v):
        m.setTime(t)
        set_states(v)
        out = (c_double * nx)()
        m.getDerivatives(out, nx)
        return np.array(list(out))

    for k in range(600):
        if k == 300:                       # t = 0.03: event mode, tune, back
            m.enterEventMode()
            fmi.set(**{"src.p": 50e5, "res.R": 4 * R})
            m.newDiscreteStates()
            m.enterContinuousTimeMode()
        k1 = deriv(t, y)
        k2 = deriv(t + dt / 2, y + dt / 2 * k1)
        k3 = deriv(t + dt / 2, y + dt / 2 * k2)
        k4 = deriv(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t = (k + 1) * dt
        set_states(y)
        m.setTime(t)
        m.completedIntegratorStep()
        ts.append(t)
        ps.append(fmi.get("p")[0])
    ts, ps = np.array(ts), np.array(ps)
    p1 = P_S * (1 - math.exp(-0.03 / TAU))
    tau2 = 4 * R * V / E
    expected = np.where(ts <= 0.03, P_S * (1 - np.exp(-ts / TAU)),
                        50e5 + (p1 - 50e5) * np.exp(-(ts - 0.03) / tau2))
    assert np.max(np.abs(ps - expected)) < 1e-6 * P_S
    # in continuous-time mode even a tunable parameter may not change (FMI 2.0, 3.2.3)
    with pytest.raises(FMICallException):
        fmi.set(**{"src.p": 60e5})


def test_structural_parameters_stay_fixed(export, instance):
    """Fixed, from the evidence of the compiled model and the declarations: a lever's ratio
    (index reduction differentiated s_b = n s_a, assuming n constant), hard-stop positions
    (checked against each other when built: Param(tunable=False)); the rest is tunable."""
    s = System("stops", "two masses on a lever, one between hard stops")
    m1 = s.add(tr.Mass("m1", m=1.0, s0=0.01))
    m2 = s.add(tr.Mass("m2", m=0.5, s0=0.02))
    k = s.add(tr.Spring("k", c=100.0))
    fx = s.add(tr.Fixed("fx"))
    lv = s.add(tr.Lever("lv", n=2.0))
    stop = s.add(tr.HardStop("stop", s_min=-0.05, s_max=0.05))
    s.connect(fx.flange, k.flange_a)
    s.connect(k.flange_b, m1.flange, lv.flange_a)
    s.connect(lv.flange_b, m2.flange, stop.flange)
    s.add_output("x", m2.s, unit="m")
    path = export(s)
    var = _variables(path)
    variability = {n: v.variability for n, v in var.items() if v.causality == "parameter"}
    assert variability["lv.n"] == "fixed"
    assert variability["stop.s_min"] == variability["stop.s_max"] == "fixed"
    for name in ("m1.m", "m2.m", "k.c", "stop.K", "stop.D", "solver.rtol"):
        assert variability[name] == "tunable", name
    # the dummy derivative der(m1.v) (m1 follows m2 through the lever) is a local
    # acceleration, whose nominal is not m1.v's (1e-2 m/s)
    assert var["der(m1.v)"].derivative is None and var["der(m1.v)"].nominal is None
    # and the runtime holds to it: a fixed parameter is refused between steps
    fmi = instance(path, "CS")
    fmi.fmu.setupExperiment(startTime=0.0)
    fmi.fmu.enterInitializationMode()
    fmi.set(**{"lv.n": 3.0})                    # before initialization ends: allowed
    fmi.fmu.exitInitializationMode()
    fmi.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    with pytest.raises(FMICallException):
        fmi.set(**{"lv.n": 2.0})
    fmi.set(**{"k.c": 200.0})                   # a tunable one is accepted
    fmi.fmu.doStep(currentCommunicationPoint=0.01, communicationStepSize=0.01)


def step_and_table_loop(name="events"):
    """p_loop whose set-point is a Step at t0 = 0.35 plus a held table, played from
    t0 = 0.1, whose points at 0, 0.1, 0.5 fall at t = 0.1 (the first point: no change of the
    value), 0.2 (up by 1) and 0.6 (up by 2)."""
    s = System(name, "proportional control of an integrator, set-point with time events")
    r = s.add(sg.Step("r", height=1.0, t0=0.35))
    tab = s.add(sg.TablePlayback("tab", [0.0, 0.1, 0.5], [0.0, 1.0, 3.0], kind="hold", t0=0.1))
    add = s.add(sg.Add("add"))
    pid = s.add(sg.PID("pid", error_input=False, K_p=5.0))
    plant = s.add(sg.TransferFunction("plant", num=[1.0], den=[1.0, 0.0]))
    s.connect(r.y, add.u1)
    s.connect(tab.y, add.u2)
    s.connect(add.y, pid.u_s)
    s.connect(plant.y, pid.u_m)
    s.connect(pid.y, plant.u)
    s.add_output("y", plant.y.v)
    s.add_output("setpoint", add.y.v)
    return s


#: (start, gain, set-point) of the pieces of step_and_table_loop's closed form
EVENT_PIECES = [(0.0, 5.0, 0.0), (0.2, 5.0, 1.0), (0.35, 5.0, 2.0), (0.6, 5.0, 4.0)]


def test_time_events_are_announced_in_model_exchange(export, instance):
    fmu = export(step_and_table_loop())
    fmi = instance(fmu, "ME")
    m = fmi.fmu
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.exitInitializationMode()
    announced = []
    for t_next in (0.1, 0.2, 0.35, 0.6):
        info = m.newDiscreteStates()            # (..., nextEventTimeDefined, nextEventTime)
        assert info[4], f"no time event announced before {t_next}"
        announced.append(info[5])
        m.enterContinuousTimeMode()
        m.setTime(info[5])                      # (the states need no integration here)
        m.enterEventMode()
    # each a time of its own: no event is announced twice, none after it happened
    assert announced == [0.1, 0.2, 0.35, 0.6]
    info = m.newDiscreteStates()
    assert not info[4]                          # nothing after the last breakpoint
    # fmpy's Model Exchange integration stops at them: the closed form, kinks included
    res = simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=1.0,
                       output_interval=0.01, output=["y", "setpoint"])
    t = res["time"]
    assert np.max(np.abs(res["y"] - _piecewise_first_order(t, EVENT_PIECES))) < 1e-4


def test_co_simulation_steps_exactly_to_time_events(export, instance):
    """Inside a communication step the solver lands on t = 0.35 and on the breakpoints (the
    runtime logs each), so the result follows the closed form with its kinks there, whatever
    the communication grid (here 0.03 s: no communication point at 0.2, 0.35 or 0.6)."""
    fmu = export(step_and_table_loop())
    fmi = instance(fmu, "CS", logging_on=True)
    fmi.fmu.setDebugLogging(True, ["logEvents"])
    fmi.fmu.setupExperiment(startTime=0.0, stopTime=0.99)
    fmi.fmu.enterInitializationMode()
    fmi.fmu.exitInitializationMode()
    h, times, ys = 0.03, [0.0], [0.0]
    for k in range(33):
        fmi.fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        times.append((k + 1) * h)
        ys.append(fmi.get("y")[0])
    log = fmi.log()
    for t_event in (0.2, 0.35, 0.6):
        assert f"time event at t = {t_event:.17g} s" in log, log[-2000:]
    expected = _piecewise_first_order(np.array(times), EVENT_PIECES)
    assert np.max(np.abs(np.array(ys) - expected)) < 2e-5


def driven_mass(name="driven"):
    """A mass on a spring pushed by the input force F: m x'' = F - c x, x(0) = x'(0) = 0.
    For F = a t: x = a / c (t - sin(w t) / w), w = sqrt(c / m)."""
    s = System(name, "a mass on a spring, pushed by an input force")
    m = s.add(tr.Mass("m", m=1.0))
    k = s.add(tr.Spring("k", c=100.0))
    fx = s.add(tr.Fixed("fx"))
    f = s.add(tr.Force("f"))
    s.connect(fx.flange, k.flange_a)
    s.connect(k.flange_b, m.flange, f.flange)
    s.connect(s.add_input("F", "N"), f.f)
    s.add_output("x", m.s, unit="m")
    return s


def test_co_simulation_interpolates_inputs_with_their_derivatives(export, instance):
    """canInterpolateInputs: with fmi2SetRealInputDerivatives a ramp input is a ramp inside
    each communication step, not a staircase, so Co-Simulation on a coarse communication grid
    (0.1 s, a period of the mass being 0.63 s) matches the closed form; held inputs lag by
    half a step.  (fmpy 0.3's simulate_fmu(..., set_input_derivatives=True) sizes its
    derivative buffer for exactly 9 inputs, so the master loop is written out here with
    fmpy's low-level API.)"""
    fmu = export(driven_mass())
    md = read_model_description(str(fmu))
    assert md.coSimulation.canInterpolateInputs
    a, c, w, h = 50.0, 100.0, 10.0, 0.1
    times = h * np.arange(11)

    def run(with_derivatives):
        fmi = instance(fmu, "CS")
        fmi.fmu.setupExperiment(startTime=0.0, stopTime=1.0)
        fmi.fmu.enterInitializationMode()
        fmi.fmu.exitInitializationMode()
        xs = [fmi.get("x")[0]]
        for k in range(10):
            fmi.set(F=a * times[k])
            if with_derivatives:
                fmi.fmu.setRealInputDerivatives([fmi.vr["F"]], [1], [a])
            fmi.fmu.doStep(currentCommunicationPoint=times[k], communicationStepSize=h)
            xs.append(fmi.get("x")[0])
        return np.array(xs)

    cs, held = run(True), run(False)
    exact = a / c * (times - np.sin(w * times) / w)
    err_cs = np.max(np.abs(cs - exact))
    assert err_cs < 1e-6 * 0.5                  # 0.5 m: the largest x
    assert np.max(np.abs(held - exact)) > 100 * err_cs      # what interpolation removes
    # only inputs, only first order
    fmi = instance(fmu, "CS")
    with pytest.raises(FMICallException):
        fmi.fmu.setRealInputDerivatives([fmi.vr["m.s"]], [1], [1.0])
    with pytest.raises(FMICallException):
        fmi.fmu.setRealInputDerivatives([fmi.vr["F"]], [2], [1.0])
