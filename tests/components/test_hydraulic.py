"""Orifice, servo valve and cylinder laws against closed forms and the thesis' valve rating,
evaluated from the components' own equations."""
import numpy as np
import pytest

from hydromech import ModelError, System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from component_helpers import evaluate, value

RHO, CD = 855.6, 0.611
Q_N = 10e-3 / 60               # rated flow 10 l/min at 70 bar valve drop


def orifice_flow(orifice, pa, pb):
    return value(evaluate(orifice, {"o.port_a.p": pa, "o.port_b.p": pb}), "o.q")


@pytest.mark.parametrize("dp", [5e5, 35e5, 80e5, -120e5])
def test_orifice_flow_is_the_turbulent_closed_form_away_from_zero(dp):
    o = hy.Orifice("o", area=2e-6)
    exact = np.sign(dp) * CD * 2e-6 * np.sqrt(2 * abs(dp) / RHO)
    assert orifice_flow(o, 20e5 + dp, 20e5) == pytest.approx(exact, rel=1e-6)


def test_orifice_flow_is_linear_and_finite_sloped_at_zero_pressure_drop():
    o = hy.Orifice("o", area=2e-6, dp_lam=1e3)
    slope = CD * 2e-6 * np.sqrt(2 / RHO) / np.sqrt(1e3)     # q / dp for |dp| << dp_lam
    assert orifice_flow(o, 1.0, 0.0) == pytest.approx(slope, rel=1e-6)
    assert orifice_flow(o, 0.0, 0.0) == 0.0


def valve_flows(valve, x_v, p_P, p_T, p_A, p_B, **params):
    known = evaluate(valve, {"sv.x_v": x_v, "sv.port_P.p": p_P, "sv.port_T.p": p_T,
                             "sv.port_A.p": p_A, "sv.port_B.p": p_B, "sv.u": 0.0,
                             "sv.v_v": 0.0},
                     params={f"sv.{k}": v for k, v in params.items()})
    return {k: value(known, f"sv.port_{k}.q") for k in "PTAB"}


@pytest.mark.parametrize("dp_valve", [70e5, 140e5, 210e5])
@pytest.mark.parametrize("x_v", [1.0, -1.0])
def test_fully_open_valve_passes_1_1_rated_flow_times_sqrt_of_dp_over_70_bar(dp_valve, x_v):
    # A and B joined (no load): the flow crosses two lands in series, half the drop each
    sv = hy.ServoValve4Way("sv")
    q = valve_flows(sv, x_v, dp_valve, 0.0, dp_valve / 2, dp_valve / 2)
    Q = 1.1 * Q_N * np.sqrt(dp_valve / 70e5)
    assert q["P"] == pytest.approx(Q, rel=1e-2)
    assert q["T"] == pytest.approx(-Q, rel=1e-2)
    # the flow leaves through A into B for x_v > 0, the other way for x_v < 0
    assert -q["A"] == pytest.approx(np.sign(x_v) * Q, rel=1e-2)
    assert q["A"] + q["B"] == pytest.approx(0.0, abs=1e-12)


def test_valve_flow_is_proportional_to_the_opening_and_conserves_volume():
    sv = hy.ServoValve4Way("sv")
    full = valve_flows(sv, 1.0, 210e5, 0.0, 150e5, 40e5)
    part = valve_flows(sv, 0.3, 210e5, 0.0, 150e5, 40e5)
    for k in "PTAB":
        assert part[k] == pytest.approx(0.3 * full[k], rel=1e-12)
    assert sum(full.values()) == pytest.approx(0.0, abs=1e-15)
    # chamber A is fed from P at (210 - 150) bar, chamber B drains at 40 bar
    assert -full["A"] == pytest.approx(CD * 3.3175e-6 * np.sqrt(2 * 60e5 / RHO), rel=1e-6)
    assert full["B"] == pytest.approx(CD * 3.3175e-6 * np.sqrt(2 * 40e5 / RHO), rel=1e-6)


def test_critically_centred_valve_has_no_null_flow_and_underlap_gives_null_leakage():
    closed = valve_flows(hy.ServoValve4Way("sv"), 0.0, 210e5, 0.0, 105e5, 105e5)
    assert all(q == 0.0 for q in closed.values())
    A_leak = 1e-8
    leak = valve_flows(hy.ServoValve4Way("sv", A_leak=A_leak), 0.0, 210e5, 0.0, 105e5, 105e5)
    # P -> A -> T and P -> B -> T, each land at 105 bar
    q_land = CD * A_leak * np.sqrt(2 * 105e5 / RHO)
    assert leak["P"] == pytest.approx(2 * q_land, rel=1e-6)
    assert leak["A"] == pytest.approx(0.0, abs=1e-15) and leak["B"] == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("u, K_v, cmd", [(0.4, 1.0, 0.4), (0.4, 1.25, 0.5), (0.9, 1.25, 1.0),
                                         (-3.0, 1.0, -1.0)])
def test_spool_command_is_the_gain_times_the_input_saturated_at_full_stroke(u, K_v, cmd):
    sv = hy.ServoValve4Way("sv", K_v=K_v)
    known = evaluate(sv, {"sv.u": u, "sv.x_v": cmd, "sv.v_v": 0.0, "sv.port_P.p": 0,
                          "sv.port_T.p": 0, "sv.port_A.p": 0, "sv.port_B.p": 0})
    assert value(known, "sv.x_cmd") == pytest.approx(cmd)
    assert value(known, "der(sv.v_v)") == pytest.approx(0.0, abs=1e-9)   # at rest there


def test_cylinder_chamber_pressures_follow_the_compliance_of_the_displaced_volume():
    E, V0, A = 1.295e9, 1.37e-4, 5.497e-4
    cyl = hy.DoubleActingCylinder("c", p_A0=1e7, p_B0=1e7)
    x, v, QA, QB = 0.05, 0.02, 3e-5, -1e-5
    known = evaluate(cyl, {"c.flange.s": x, "der(c.x)": v, "c.p_A": 120e5, "c.p_B": 80e5,
                           "c.port_A.q": QA, "c.port_B.q": QB})
    assert value(known, "der(c.p_A)") == pytest.approx(E / (V0 + A * x) * (QA - A * v))
    assert value(known, "der(c.p_B)") == pytest.approx(E / (V0 - A * x) * (QB + A * v))
    # the rod is pushed with (p_A - p_B) A: the force into the flange is its reaction
    assert value(known, "c.flange.f") == pytest.approx(-(40e5 * A))


def test_cylinder_leakage_flows_from_the_high_to_the_low_chamber():
    E, V0, C = 1.295e9, 1.37e-4, 1e-12
    cyl = hy.DoubleActingCylinder("c", C_leak=C)
    known = evaluate(cyl, {"c.flange.s": 0.0, "der(c.x)": 0.0, "c.p_A": 150e5, "c.p_B": 50e5,
                           "c.port_A.q": 0.0, "c.port_B.q": 0.0})
    assert value(known, "der(c.p_A)") == pytest.approx(-E / V0 * C * 100e5)
    assert value(known, "der(c.p_B)") == pytest.approx(E / V0 * C * 100e5)


@pytest.mark.parametrize("x, v, F", [(0.1, 0.5, 0.0), (0.126, 0.0, -1e9 * 0.001),
                                     (-0.127, -0.01, 1e9 * 0.002 + 1e5 * 0.01)])
def test_cylinder_end_stops_act_only_beyond_the_stroke(x, v, F):
    cyl = hy.DoubleActingCylinder("c")
    known = evaluate(cyl, {"c.flange.s": x, "der(c.x)": v, "c.p_A": 0, "c.p_B": 0,
                           "c.port_A.q": 0, "c.port_B.q": 0})
    assert value(known, "c.F_stop") == pytest.approx(F)


def test_cylinder_whose_chamber_would_vanish_inside_the_stroke_is_rejected():
    with pytest.raises(ModelError, match=r"cylinder 'c': V_0 = 5e-05 m3 must exceed A_p S"):
        hy.DoubleActingCylinder("c", V_0=5e-5)
    with pytest.raises(ModelError, match=r"'c'.*parameter V_0 = -0.0001 m3 must be > 0"):
        hy.DoubleActingCylinder("c", V_0=-1e-4)


def test_valve_and_cylinder_compile_with_states_for_spool_and_chambers():
    s = System("act")
    ps, tk = s.add(hy.PressureSource("ps")), s.add(hy.Tank("tk"))
    sv = s.add(hy.ServoValve4Way("sv"))
    cyl = s.add(hy.DoubleActingCylinder("cyl", p_A0=105e5, p_B0=105e5))
    m = s.add(tr.Mass("m", m=10.0))
    u = s.add(sg.Constant("u", k=0.1))
    s.connect(ps.port, sv.port_P)
    s.connect(tk.port, sv.port_T)
    s.connect(sv.port_A, cyl.port_A)
    s.connect(sv.port_B, cyl.port_B)
    s.connect(cyl.flange, m.flange)
    s.connect(u.y, sv.u)
    model = s.compile()
    states = {str(x) for x in model.states}
    assert len(states) == 6      # spool 2, chambers 2, rod position (m.s or its alias cyl.x), m.v
    assert {"sv.x_v", "sv.v_v", "cyl.p_A", "cyl.p_B", "m.v"} <= states
    # saturation (2), the opening sign shared by the four lands (1), the two stops (2)
    assert len(model.indicators) == 5


def test_variable_orifice_passes_the_orifice_flow_of_its_area_signal_and_none_when_negative():
    vo = hy.VariableOrifice("o")
    fixed = hy.Orifice("o", area=3e-6)
    for A, expected in ((3e-6, orifice_flow(fixed, 50e5, 10e5)), (-1e-6, 0.0)):
        known = evaluate(vo, {"o.A": A, "o.port_a.p": 50e5, "o.port_b.p": 10e5})
        assert value(known, "o.q") == pytest.approx(expected, rel=1e-12)
