"""The unit check of compiler.dimensions: every equation dimensionally consistent from the
declared units of its variables and parameters (issue 13, item 4)."""
import inspect

import numpy as np
import pytest
import sympy as sp
from sympy import Eq, Max, Piecewise, sin, sqrt

from hydromech import Component, ModelError, Param, System
from hydromech import components
from hydromech.compiler import flatten
from hydromech.compiler.dimensions import (ONE, DimensionMismatch, DimensionWalker, agree,
                                           check_component, dim_text, unit_dimension)
from hydromech.components import line as ln
from hydromech.components import translational as tr
from hydromech.core import Flange


class Body(Component):
    """A test body: m [kg], x [m], v [m/s], p [Pa], q [m3/s], phi [rad], r [m]; its
    equations are whatever the test gives."""
    m = Param(1.0, "kg", "mass")
    r = Param(0.1, "m", "radius")

    def __init__(self, name, eqs, **params):
        self._eqs = eqs
        super().__init__(name, **params)

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.x = self.variable("x", "m")
        self.v = self.variable("v", "m/s")
        self.p = self.variable("p", "Pa")
        self.q = self.variable("q", "m3/s")
        self.phi = self.variable("phi", "rad")
        self.free = self.variable("free", "")

    def equations(self):
        return self._eqs(self)


def check(eqs):
    """Flatten a system of one Body with equations eqs(body)."""
    s = System("t")
    s.add(Body("body", eqs))
    return flatten(s)


def test_issue_example_newton_with_a_length_fails_naming_component_and_units():
    with pytest.raises(ModelError) as err:
        check(lambda b: [Eq(b.m * b.der(b.v), b.x)])
    msg = str(err.value)
    assert "component 'body' (Body)" in msg and "equation 1" in msg
    assert "body.m*der(body.v) = body.x" in msg
    assert "[kg m s-2]" in msg and "[m]" in msg


def test_newton_law_passes():
    check(lambda b: [Eq(b.der(b.x), b.v), Eq(b.m * b.der(b.v), b.flange.f)])


def test_sine_of_a_length_fails_and_of_an_angle_passes():
    with pytest.raises(ModelError, match=r"argument of sin must be dimensionless.*\[m\]"):
        check(lambda b: [Eq(b.flange.f, b.m * b.der(b.v) * sin(b.x))])
    check(lambda b: [Eq(b.flange.f, b.m * b.der(b.v) * sin(b.phi)),
                     Eq(b.flange.f, b.m * b.der(b.v) * sin(b.x / b.r))])


def test_sum_of_pressure_and_flow_fails():
    with pytest.raises(ModelError, match=r"terms of the sum .* disagree.*\[kg m-1 s-2\]"
                                         r".*\[m3 s-1\]|terms of the sum .* disagree.*"
                                         r"\[m3 s-1\].*\[kg m-1 s-2\]"):
        check(lambda b: [Eq(b.x, b.r * (b.p + b.q) / b.p)])


def test_piecewise_branches_with_different_units_fail():
    with pytest.raises(ModelError, match="branches of"):
        check(lambda b: [Eq(b.x, Piecewise((b.r, b.v > 0), (b.v, True)))])
    with pytest.raises(ModelError, match="two sides of the condition"):
        check(lambda b: [Eq(b.x, Piecewise((b.r, b.v > b.r), (-b.r, True)))])
    # a zero branch matches anything
    check(lambda b: [Eq(b.x, Piecewise((b.r, b.v > 0), (0, True)))])


def test_powers_functions_and_derivatives():
    check(lambda b: [
        Eq(b.v, sqrt(2 * b.p / (b.m / b.r**3))),            # sqrt: exponent 1/2
        Eq(b.x, Max(b.r, abs(b.x))),
        Eq(b.v * sp.exp(b.phi), b.der(b.x)),
        Eq(b.phi, sp.atan2(b.x, b.r)),
        Eq(b.der(b.der(b.x)), b.flange.f / b.m)])
    with pytest.raises(ModelError, match="Max"):
        check(lambda b: [Eq(b.x, Max(b.r, b.v))])
    with pytest.raises(ModelError, match="symbolic power"):
        check(lambda b: [Eq(b.phi, b.x ** b.phi)])
    with pytest.raises(ModelError, match=r"left side has the unit \[m s-2\]"):
        check(lambda b: [Eq(b.der(b.der(b.x)), b.v)])


def test_rad_counts_as_one_in_comparisons_but_a_length_is_no_angle():
    # J a = tau, phi = s / r, w = 2 pi f: rad has dimension 1 when compared (Modelica's rule)
    assert agree(unit_dimension("kg m2") * unit_dimension("rad/s2"), unit_dimension("N m"))
    assert agree(unit_dimension("rad/s"), unit_dimension("Hz"))
    assert dim_text(unit_dimension("rad/s")) == "s-1 rad"      # but it is carried and shown
    with pytest.raises(ModelError, match=r"left side has the unit \[rad\], the right side \[m\]"):
        check(lambda b: [Eq(b.phi, b.x)])


def test_undeclared_units_skip_the_equation_but_not_the_sums_inside():
    check(lambda b: [Eq(b.free, b.x), Eq(b.free * b.x, b.p)])      # undeclared: not checked
    with pytest.raises(ModelError, match="terms of the sum"):
        check(lambda b: [Eq(b.free, b.free * (b.x + b.v))])
    assert unit_dimension("") is None and unit_dimension("", parameter=True) is ONE
    assert unit_dimension("1") is ONE and unit_dimension("-") is ONE


def test_unreadable_unit_is_a_model_error_naming_the_variable():
    class Typo(Component):
        def setup(self):
            self.x = self.variable("x", "meter")

        def equations(self):
            return [Eq(self.der(self.x), 0)]
    s = System("t")
    s.add(Typo("typo"))
    with pytest.raises(ModelError, match="typo.x"):
        flatten(s)


def test_system_outputs_and_signal_connections_are_checked():
    s = System("t")
    m = s.add(tr.Mass("mass"))
    sen = s.add(tr.PositionSensor("sen"))
    s.connect(m.flange, sen.flange)
    s.add_output("x", sen.y, unit="N")
    with pytest.raises(ModelError, match=r"system output 'x'.*\[kg m s-2\].*\[m\]"):
        flatten(s)
    s = System("t")
    m = s.add(tr.Mass("mass"))
    force = s.add(tr.Force("force"))
    sen = s.add(tr.PositionSensor("sen"))
    s.connect(m.flange, sen.flange, force.flange)
    s.connect(sen.y, force.f)             # a position drives a force input
    with pytest.raises(ModelError, match=r"connection force.f \+ sen.y.*\[kg m s-2\].*\[m\]"):
        flatten(s)
    flatten(s, check_units=False)         # the check is part of flatten, and only of it


def test_walker_reports_both_terms():
    b = Body("b", lambda b: [])
    w = DimensionWalker({b.p: unit_dimension("Pa"), b.q: unit_dimension("m3/s")})
    with pytest.raises(DimensionMismatch) as err:
        w(b.p + b.q)
    assert {err.value.a, err.value.b} == {b.p, b.q}


# ---- every library component, default parameters and constructor variants ------------------
_ARGS = {
    "TransferFunction": [dict(num=[1.0, 2.0], den=[1.0, 3.0, 2.0])],
    "ModalStructure": [dict(M=np.eye(2), K=np.diag([1.0, 4.0]), attachments=[0], n_modes=2),
                       dict(M=np.eye(2), K=np.diag([1.0, 4.0]), attachments={"a": 0, "b": 1},
                            n_modes=2, per_mode_zeta=True, basis_masses={"a": 0.5})],
    "EulerBernoulliBeam": [dict(n_el=4, n_modes=2)],
    "FatigueProfile": [dict(loads=[0.0, 1.0, 0.5])],
    "TablePlayback": [dict(times=[0.0, 1.0], values=[0.0, 2.0])],
    "Pump": [{}, dict(drive="flange")],
    "ReliefValve": [{}, dict(spool_dynamics=True)],
    "PressureDrop": [{}, dict(law="quadratic")],
    "Line": [dict(n=2, ends=e, friction=f) for e in ln.END_LAYOUTS for f in ("blasius", "laminar")],
    "PositionSource": [{}, dict(exact=True)],
    "Play": [{}, dict(damping_pulls=False)],
    "PistonChamber": [{}, dict(grows=False, air_fraction=0.01)],
    # the build-time air law (from a Fluid or the option) with its pressures in Pa
    "Volume": [{}, dict(air_fraction=0.01, n_poly=1.2)],
    "DoubleActingCylinder": [{}, dict(air_fraction=0.01)],
    "PID": [{}, dict(error_input=False)],
    "ThesisController": [{}, dict(error_input=False)],
    # a Moog G761-like datasheet: 38 l/min at 35 bar per land, -90 deg at 120 Hz
    "DatasheetServoValve": [dict(Q_N=38 / 60e3, dp_N=35e5, f_90=120.0)],
}


def _library():
    out = []
    for modname in components.__all__:
        mod = getattr(components, modname)
        for name, cls in vars(mod).items():
            if (inspect.isclass(cls) and issubclass(cls, Component)
                    and cls.__module__ == mod.__name__ and not name.startswith("_")):
                for k, kw in enumerate(_ARGS.get(name, [{}])):
                    out.append(pytest.param(cls, kw, id=f"{modname}.{name}-{k}"))
    return out


@pytest.mark.parametrize("cls,kwargs", _library())
def test_every_library_component_passes(cls, kwargs):
    check_component(cls("c", **kwargs))


def test_the_library_is_covered():
    names = {p.id.split("-")[0].split(".")[1] for p in _library()}
    assert {"Mass", "Inertia", "DoubleActingCylinder", "ServoValve4Way", "Line", "Pump",
            "Accumulator", "EulerBernoulliBeam", "ThesisController", "Pendulum"} <= names


# ---- the rig and the examples (importable through pytest's pythonpath) ----------------------
@pytest.mark.parametrize("friction", [True, False, "viscous", "stick"])
@pytest.mark.parametrize("interface", ["rigid", "play"])
def test_demo_rig_passes(friction, interface):
    import demo_rig
    flat = flatten(demo_rig.build_rig(friction=friction, interface=interface))
    assert flat.unit_check_time >= 0.0      # the check ran (its cost: benchmarks, not here)


def test_demo_rig_compiles_with_the_check_timed():
    import demo_rig
    model = demo_rig.build_rig(control="force").compile()
    assert model.timings["units"] > 0


def test_other_examples_pass():
    import emps_model
    import hpu_rig
    import hydraulic_actuator
    import msd
    import multi_actuator_rig
    import pneumatic_seal
    import robot_arm
    import servo_pendulum
    for system in (multi_actuator_rig.build_multi_rig(2), hpu_rig.build_hpu_rig(segments=2),
                   emps_model.build(), msd.build(), hydraulic_actuator.build(),
                   pneumatic_seal.build(), robot_arm.build(), servo_pendulum.build()):
        flatten(system)
