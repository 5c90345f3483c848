"""Models that blow up end their step with fmi2Discard (or fmi2Error) and a message naming the
time and the state or variable at fault, within bounded work; hydromech.simulate raises
SimulationError carrying that message and never hands back NaN as a result."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Discard, fmi2LastSuccessfulTime
from sympy import Eq

import hydromech
from hydromech import Component, SimulationError, System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import translational as tr

P_ATM = 101325.0     # [Pa] gauge pressure of absolute vacuum is -P_ATM


class Runaway(Component):
    """dx/dt = k x^2 [1/s]: x(t) = x0 / (1 - k x0 t) reaches infinity at t = 1 / (k x0).

    Parameters: k [1/s] growth rate.  Variables: x [-] (start x0 = 1)."""
    k = hydromech.Param(1.0, "1/s", "growth rate")

    def setup(self):
        self.x = self.variable("x", "", "runaway quantity", start=1.0, state_select="prefer")

    def equations(self):
        return [Eq(self.der(self.x), self.k * self.x**2)]


class NoRealRoot(Component):
    """y^2 + c = u: for c > u it has no real solution, so its Newton iteration cannot converge.

    Parameters: c [-] offset.  Ports: u (signal input).  Variables: y [-]."""
    c = hydromech.Param(1.0, "", "offset")

    def setup(self):
        self.u = self.input("u")
        self.y = self.variable("y", "", "root", start=0.5)

    def equations(self):
        return [Eq(self.y**2 + self.c, self.u.v)]


def cylinder_without_stops():
    """A 100 kg mass at 60 m/s on the rod of a cylinder without end stops, chamber A at 210
    bar: its kinetic energy (180 kJ) exceeds what chamber B can take (E V_B ~ 81 kJ), so
    V_B = V_0 - A_p x reaches zero and p_B' = E / V_B (...) goes to infinity at t = 2.265 ms
    (scipy LSODA at rtol 1e-10 on the same three equations, to p_B = 1e11 Pa)."""
    s = System("zero_volume")
    cyl = s.add(hy.DoubleActingCylinder("cyl", A_p=5e-4, V_0=6.26e-5, S=0.125, K_stop=0.0,
                                        D_stop=0.0))
    m = s.add(tr.Mass("m", m=100.0, v0=60.0))
    # chamber A is fed from a 210 bar supply: a closed volume would cavitate at once
    sa = s.add(hy.PressureSource("sa", p=210e5))
    vb = s.add(hy.Volume("vb", V=1e-6))
    s.connect(cyl.flange, m.flange)
    s.connect(cyl.port_A, sa.port)
    s.connect(cyl.port_B, vb.port)
    s.add_output("x", m.s, unit="m")
    s.add_output("p_B", cyl.p_B, unit="Pa")
    return s


def piston_pulling_a_volume(volume_cls):
    """A constant 2 kN pull on a piston whose chamber is a closed 10 cm3 volume at 1 bar: the
    volume expands and its pressure falls through vacuum within 0.05 ms."""
    s = System("cavitation")
    pist = s.add(hy.Piston("pist", A=1e-3))
    vol = s.add(volume_cls("vol", V=1e-5, p0=1e5))
    tank = s.add(hy.Tank("tank"))
    m = s.add(tr.Mass("m", m=1.0))
    f = s.add(tr.Force("f"))
    pull = s.add(sg.Constant("pull", k=2e3))
    s.connect(pist.port_A, vol.port)
    s.connect(pist.port_B, tank.port)
    s.connect(pist.flange, m.flange, f.flange)
    s.connect(pull.y, f.f)
    s.add_output("p", vol.p, unit="Pa")
    return s


def stiff_stop():
    """A 10 g mass at 100 m/s between hard stops of 1e15 N/m (contact time ~1e-8 s)."""
    s = System("stiff_stop")
    m = s.add(tr.Mass("m", m=0.01, v0=100.0))
    stop = s.add(tr.HardStop("stop", s_min=-0.01, s_max=0.01, K=1e15, D=0.0))
    s.connect(m.flange, stop.flange)
    s.add_output("x", m.s, unit="m")
    return s


def slave(fmu, tmp_path):
    md = read_model_description(str(fmu))
    inst = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(tmp_path / "x")),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName="s")
    inst.instantiate()
    return inst, {v.name: v.valueReference for v in md.modelVariables}


def test_zero_chamber_volume_fails_the_step_naming_time_and_state(export, tmp_path):
    fmu = export(cylinder_without_stops())
    # (bounded by the step-size floor, not by a wall-clock limit: speed is a benchmark's)
    with pytest.raises(SimulationError) as e:
        hydromech.simulate(fmu, stop_time=0.1, output=["x", "p_B"], output_interval=1e-4)
    msg = str(e.value)
    assert "stopped at t = 0.00226" in msg                   # when
    assert "cyl.p_B" in msg                                  # which state
    # the instance itself: fmi2Discard, and what it reports at its last good point is finite
    inst, vr = slave(fmu, tmp_path)
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.exitInitializationMode()
    with pytest.raises(FMICallException) as step:
        for k in range(100):
            inst.doStep(k * 1e-4, 1e-4)
    assert step.value.status == fmi2Discard
    t_last = inst.getRealStatus(fmi2LastSuccessfulTime)
    assert 0.00225 < t_last < 0.002266
    assert np.all(np.isfinite(inst.getReal([vr["x"], vr["p_B"]])))
    inst.terminate()
    inst.freeInstance()


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_pressure_below_vacuum_fails_where_the_range_is_declared(export, fmi_type):
    """The undeclared library Volume runs on to -41 bar, which is why a component states its
    range; with it, leaving the range is a failed step naming variable, value and time."""
    fmu = export(piston_pulling_a_volume(hy.Volume))
    with pytest.raises(SimulationError, match=r"vol\.p = -[0-9.e+]+ left its valid range "
                                              r"\[-101325, inf\] at t = [0-9.e-]+ s"):
        hydromech.simulate(fmu, stop_time=0.05, output=["p"], output_interval=1e-3,
                           fmi_type=fmi_type)


def test_declared_range_is_in_the_model_description(export):
    md = read_model_description(str(export(piston_pulling_a_volume(hy.Volume))))
    (p,) = [v for v in md.modelVariables if v.name == "vol.p"]
    assert float(p.min) == -P_ATM and p.max is None


def test_stiff_contact_with_a_tiny_tolerance_hits_the_step_floor_quickly(export):
    fmu = export(stiff_stop())
    with pytest.raises(SimulationError, match=r"fell below the floor.*largest in state m\.") as e:
        hydromech.simulate(fmu, stop_time=0.01, output=["x"], output_interval=1e-3,
                           tolerance=1e-14)
    assert "stopped at t = 0.0001" in str(e.value)           # at the first contact, 0.1 ms
    # with a sensible tolerance the same contact is simulated (it bounces between the stops)
    res = hydromech.simulate(fmu, stop_time=1e-3, output=["x"], output_interval=2e-5,
                             tolerance=1e-6)
    assert np.all(np.isfinite(res["x"])) and res["x"].min() < -9e-3 and res["x"].max() > 9e-3


def test_finite_time_blow_up_stops_at_the_singularity_naming_the_state(export):
    """x' = k x^2 with x(0) = 1 reaches infinity at t = 1/k = 0.95 s, inside a communication
    step; no step is rejected on the way, the steps only shrink, and the message still names
    the state.  (The integrated solution's pole lies within the tolerance of the exact one.)"""
    s = System("runaway")
    run = s.add(Runaway("run", k=1 / 0.95))
    s.add_output("x", run.x)
    with pytest.raises(SimulationError) as e:
        hydromech.simulate(export(s), stop_time=2.0, output=["x"], output_interval=0.1)
    msg = str(e.value)
    t_stop = float(msg.split("stopped at t = ")[1].split(" s")[0])
    assert t_stop == pytest.approx(0.95, abs=1e-6), msg
    assert "fastest-changing state run.x" in msg, msg


def test_algebraic_loop_without_solution_fails_initialization_in_bounded_iterations(export):
    s = System("no_root")
    blk = s.add(NoRealRoot("blk", c=1.0))
    src = s.add(sg.Constant("src", k=0.0))
    s.connect(src.y, blk.u)
    s.add_output("y", blk.y)
    with pytest.raises(SimulationError, match=r"Newton iteration for blk\.y did not converge"):
        hydromech.simulate(export(s), stop_time=1.0, output=["y"])


def test_simulate_never_returns_nan_as_a_result(monkeypatch, tmp_path):
    """Whatever the FMU: a NaN sample, or a run that ended early after the FMU refused a step,
    is a SimulationError (fmpy reports both as success)."""
    import fmpy
    import hydromech.simulation as sim
    fmu = tmp_path / "any.fmu"
    fmu.write_bytes(b"")
    hosts = []

    class AnyHost:
        """Stands in for the FMU host: no FMU to load, messages delivered by the test."""
        def __init__(self, path, interface, *, on_message=None, **kw):
            self.on_message, self.interface, self.name = on_message, interface, "i"
            self.unzipdir, self.md, self.fmu, self.terminated = str(tmp_path), None, None, False
            hosts.append(self)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

    monkeypatch.setattr(sim, "FmuHost", AnyHost)
    rows = np.zeros(3, dtype=[("time", float), ("y", float)])
    rows["time"] = [0.0, 0.5, 1.0]
    rows["y"] = [0.0, np.nan, 1.0]
    monkeypatch.setattr(fmpy, "simulate_fmu", lambda *a, **k: rows)
    with pytest.raises(SimulationError, match=r"returned y = nan at t = 0.5 s"):
        hydromech.simulate(fmu, stop_time=1.0)

    def cut_short(*a, **k):
        hosts[-1].on_message(2, "logStatusDiscard", "fmi2DoStep stopped at t = 0.5 s: x blew up")
        return rows[:2][["time"]]
    monkeypatch.setattr(fmpy, "simulate_fmu", cut_short)
    with pytest.raises(SimulationError, match=r"stopped at t = 0.5 s instead of 1 s: fmi2DoStep "
                                              r"stopped at t = 0.5 s: x blew up"):
        hydromech.simulate(fmu, stop_time=1.0)
