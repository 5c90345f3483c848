"""Friction with a true stick state (MassWithStickFriction, built on the Latch mode) through the
whole pipeline, against closed forms of a block with Coulomb friction; beside it the
regularised StribeckFriction, which creeps where the stuck block does not move at all."""
import numpy as np
import pytest
import sympy as sp
from sympy import Eq

import hydromech
from hydromech import Component, Param, System
from hydromech.compiler.events import mode_symbol
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from hydromech.core import Flange
from hydromech.core.functions import Latch


class RampForce(Component):
    """Force F = rate t [N] on flange (positive in +s)."""
    rate = Param(1.0, "N/s", "force rate")

    def setup(self):
        self.flange = self.add_port(Flange, "flange")

    def equations(self):
        return [Eq(self.flange.f, -self.rate * self.time)]


def block(name, force=None, k=None, **params):
    """A MassWithStickFriction pushed by ``force`` (a Component with a flange) and/or held by a
    spring of stiffness k [N/m] to the ground at s = 0."""
    s = System(name)
    b = s.add(tr.MassWithStickFriction("b", **params))
    if force is not None:
        s.add(force)
        s.connect(force.flange, b.flange_a)
    if k is not None:
        sp_ = s.add(tr.Spring("k", c=k))
        fx = s.add(tr.Fixed("fx"))
        s.connect(fx.flange, sp_.flange_a)
        s.connect(sp_.flange_b, b.flange_b)
    s.add_output("x", b.s, unit="m")
    return s


def pushed_block(name, F, regularised=False, **params):
    """A block under the constant force F [N]: MassWithStickFriction, or (regularised=True) a
    Mass with the regularised StribeckFriction against the ground, same levels."""
    s = System(name)
    push, level = s.add(tr.Force("push")), s.add(sg.Constant("F", k=F))
    s.connect(level.y, push.f)
    if regularised:
        v0 = params.pop("v0", 0.0)
        b = s.add(tr.Mass("b", m=params.pop("m"), v0=v0))
        fr = s.add(tr.StribeckFriction("fr", **params))
        fx = s.add(tr.Fixed("fx"))
        s.connect(fx.flange, fr.flange_a)
        s.connect(fr.flange_b, b.flange, push.flange)
    else:
        b = s.add(tr.MassWithStickFriction("b", **params))
        s.connect(push.flange, b.flange_a)
    s.add_output("v", b.v, unit="m/s")
    s.add_output("x", b.s, unit="m")
    return s


COULOMB = dict(F_s=5.0, F_c=5.0, F_v=0.0, c_v=0.0)


class Relay(Component):
    """A relay on x = sin(w t) [1]: y = Latch(x - 1/2, x + 1/2), latched from x >= -1/2 on
    until x < -1/2, latched again at x >= 1/2."""
    w = Param(1.0, "rad/s", "angular frequency")

    def setup(self):
        self.x = self.variable("x", "1", "input")
        self.y = self.variable("y", "1", "latched output")

    def equations(self):
        half = sp.Rational(1, 2)
        return [Eq(self.x, sp.sin(self.w * self.time)),
                Eq(self.y, Latch(self.x - half, self.x + half))]


def test_a_latch_is_one_indicator_that_reads_its_own_mode():
    s = System("relay")
    s.add(Relay("r"))
    model = s.compile()
    assert len(model.indicators) == 1
    z = model.indicators[0]
    m = mode_symbol(0)
    assert isinstance(z, sp.Piecewise) and m in z.free_symbols
    x = next(v for v in z.free_symbols if v.name == "r.x")
    # latched: z is the hold expression; released: the set expression
    assert z.subs({m: 1, x: -0.4}) == pytest.approx(0.1)
    assert z.subs({m: -1, x: -0.4}) == pytest.approx(-0.9)


def test_a_latch_switches_with_hysteresis_where_its_set_and_hold_expressions_cross_zero(
        export):
    """A relay on x = sin(w t): latched (+1) from the start while x >= -1/2, released when x
    falls below -1/2 (w t = 7 pi / 6), latched again when x reaches +1/2 (w t = 2 pi + pi/6)."""
    s = System("relay")
    s.add(Relay("r"))
    s.add_output("y", s["r"].y, unit="1")
    res = hydromech.simulate(export(s), stop_time=9.0, output=["y", "r.x"],
                             output_interval=1e-3, tolerance=1e-10)
    t, y = res["time"], res["y"]
    released = (t > 7 * np.pi / 6 + 1e-6) & (t < 2 * np.pi + np.pi / 6 - 1e-6)
    latched = (t < 7 * np.pi / 6 - 1e-6) | (t > 2 * np.pi + np.pi / 6 + 1e-6)
    assert np.all(y[released] == -1.0) and np.all(y[latched] == 1.0)
    # the hysteresis: at x = 0 the output depends on the history, +1 at t = pi, -1 at t = 2 pi
    assert y[np.argmin(np.abs(t - np.pi))] == 1.0 and y[np.argmin(np.abs(t - 2 * np.pi))] == -1.0


@pytest.mark.parametrize("levels", [COULOMB, dict(F_s=5.0, F_c=2.0, F_v=0.0, c_v=50.0)],
                         ids=["coulomb", "stribeck"])
def test_a_block_under_a_force_ramp_is_at_rest_until_the_force_reaches_F_s(export, levels):
    m, r = 2.0, 10.0                          # breakaway at t_b = F_s / r = 0.5 s
    fmu = export(block("ramp", RampForce("push", rate=r), m=m, **levels))
    res = hydromech.simulate(fmu, stop_time=1.0, output=["x", "b.v", "b.mode"],
                             output_interval=1e-3, tolerance=1e-10)
    t, v, x = res["time"], res["b.v"], res["x"]
    t_b = levels["F_s"] / r
    before, after = t < t_b - 1e-9, t > t_b + 1e-9
    assert np.all(v[before] == 0.0) and np.all(x[before] == 0.0)     # exactly at rest
    assert np.all(res["b.mode"][before] == 0.0) and np.all(res["b.mode"][after] == 1.0)
    assert np.all(v[after] > 0.0)
    if levels is COULOMB:
        # sliding against F_c = F_s: m v' = r (t - t_b), so v = r (t - t_b)^2 / (2 m), and the
        # breakaway time read back from every later sample is t_b
        t_from_v = t[after] - np.sqrt(2 * m * v[after] / r)
        assert np.max(np.abs(t_from_v[t[after] > t_b + 0.05] - t_b)) < 1e-6
        assert x[-1] == pytest.approx(r * (1.0 - t_b) ** 3 / (6 * m), rel=1e-6)


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("push", [0.0, 2.5])
def test_a_sliding_block_stops_at_m_v0_over_F_and_then_stays_exactly_stuck(export, push,
                                                                            fmi_type):
    m, v0 = 2.0, 0.5
    decel = COULOMB["F_c"] - push               # net force against the motion [N]
    t_stop, x_stop = m * v0 / decel, m * v0**2 / (2 * decel)          # 0.2 s, 0.05 m (push 0)
    fmu = export(pushed_block("slide", push, m=m, v0=v0, **COULOMB))
    res = hydromech.simulate(fmu, stop_time=2.0, output=["x", "v", "b.mode"],
                             output_interval=1e-3, tolerance=1e-10, fmi_type=fmi_type)
    t, v, x = res["time"], res["v"], res["x"]
    moving = t < t_stop - 1e-6
    assert v[moving] == pytest.approx(v0 - decel / m * t[moving], abs=1e-8)
    stuck = t > t_stop + 1e-6
    assert np.all(v[stuck] == 0.0) and np.all(res["b.mode"][stuck] == 0.0)
    assert x[stuck][0] == pytest.approx(x_stop, rel=1e-6)
    assert np.all(x[stuck] == x[stuck][0])                 # no creep: not one bit of motion
    # the stop time read from the last sliding sample
    i = np.flatnonzero(moving)[-1]
    assert t[i] + v[i] * m / decel == pytest.approx(t_stop, abs=1e-7)


def test_the_regularised_friction_creeps_where_the_stuck_block_holds(export):
    """Under a constant force below breakaway the regularised law slides at
    v = F v_th / F(v_th) (its linear region); the block with a stick state does not move."""
    F, T, v_th = 2.5, 50.0, 1e-4
    stick = export(pushed_block("hold", F, m=2.0, **COULOMB))
    reg = export(pushed_block("creep", F, regularised=True, m=2.0, v_th=v_th, **COULOMB))
    kw = dict(stop_time=T, output=["x", "v"], output_interval=0.05, tolerance=1e-10)
    a, b = hydromech.simulate(stick, **kw), hydromech.simulate(reg, **kw)
    assert np.all(a["x"] == 0.0) and np.all(a["v"] == 0.0)
    creep = F * v_th / COULOMB["F_s"]                           # 5e-5 m/s
    assert b["v"][-1] == pytest.approx(creep, rel=1e-6)
    assert b["x"][-1] == pytest.approx(creep * T, rel=1e-3)


def test_a_long_hold_under_a_force_just_below_F_s_never_moves(export):
    levels = dict(F_s=600.0, F_c=260.0, F_v=218.75, c_v=25.0)
    fmu = export(pushed_block("hold_long", -0.999 * levels["F_s"], m=20.0, **levels))
    res = hydromech.simulate(fmu, stop_time=1000.0, output=["x", "v", "b.F", "b.f"],
                             output_interval=1.0, tolerance=1e-8)
    assert np.all(res["x"] == 0.0) and np.all(res["v"] == 0.0)
    assert np.all(res["b.f"] == res["b.F"])          # the friction holds what is applied


def test_a_mass_spring_with_coulomb_friction_loses_4_F_c_over_k_a_cycle_and_stops_in_the_band(
        export):
    m, k, F_c, x0 = 1.0, 100.0, 1.0, 0.105       # w = 10 rad/s, dead band |x| <= 0.01 m
    fmu = export(block("spring", k=k, m=m, s0=x0, F_s=F_c, F_c=F_c, F_v=0.0, c_v=0.0))
    res = hydromech.simulate(fmu, stop_time=3.0, output=["x", "b.v", "b.mode"],
                             output_interval=1e-4, tolerance=1e-10)
    t, x, v = res["time"], res["x"], res["b.v"]
    w, half = np.sqrt(k / m), np.pi / np.sqrt(k / m)
    # each half cycle is a harmonic half swing about +-F_c/k: the turning points are
    # x_n = (-1)^n (x0 - 2 n F_c / k), 0.105, -0.085, 0.065, -0.045, 0.025, then -0.005,
    # inside the dead band |x| <= F_s / k = 0.01, where it sticks for good
    turns = [(-1) ** n * (x0 - 2 * n * F_c / k) for n in range(6)]
    for n in range(1, 6):
        near = np.abs(t - n * half) < 0.02
        got = x[near].min() if n % 2 else x[near].max()
        assert got == pytest.approx(turns[n], abs=1e-7)
    assert turns[0] - turns[2] == pytest.approx(4 * F_c / k)
    # at the four turning points outside the band it reverses at once, never stuck
    assert np.all(res["b.mode"][t < 5 * half - 1e-6] != 0.0)
    stuck = t > 5 * half + 1e-6
    assert np.all(v[stuck] == 0.0) and np.all(res["b.mode"][stuck] == 0.0)
    assert np.all(x[stuck] == x[stuck][0]) and x[stuck][0] == pytest.approx(-0.005, abs=1e-7)
    assert abs(x[stuck][0]) <= F_c / k
    # between the turning points it swings harmonically about the Coulomb offset
    swing = (t > 0.01) & (t < half - 0.01)
    assert x[swing] == pytest.approx(F_c / k + (x0 - F_c / k) * np.cos(w * t[swing]),
                                     abs=1e-7)


def test_the_rigs_rod_with_a_stick_state_holds_still_until_the_cylinder_force_reaches_F_s(
        export):
    import demo_rig
    F_s = demo_rig.PARAMETERS["updated"]["F_s"]
    fmu = export(demo_rig.build_rig("updated", friction="stick", name="rig_stick"))
    # a constant reference: the pressures build up, the rod breaks away after some 3 ms
    res = hydromech.simulate(fmu, stop_time=0.02, input={"reference": ([0.0, 0.02], [0.4, 0.4])},
                             output=["x_piston", "rod.F", "rod.mode"], output_interval=1e-5)
    moved = np.flatnonzero(res["rod.mode"] != 0)
    assert moved.size, "the rod never broke away"
    before = slice(0, moved[0])
    # held, no creep: the rod's position is the beam tip's, a sum over the modal states (the
    # states index reduction kept), so it is zero to their round-off only
    assert np.all(np.abs(res["x_piston"][before]) < 1e-20)
    assert np.all(np.abs(res["rod.F"][before]) <= F_s)
    # released where the applied force crosses F_s (it rises by about 5 N a sample), not before
    assert np.abs(res["rod.F"][moved[0] - 1]) > 0.99 * F_s
    assert np.abs(res["rod.F"][moved[0]]) >= F_s
