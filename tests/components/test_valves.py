"""Valves (4/3 directional valve with lap, pressure-reducing valve, datasheet servo valve)
against closed forms: the orifice law beyond the overlap and nothing inside it, Merritt's
centre leakage of an underlapped valve, the reduced pressure held within its regulation range
against a varying supply, and the datasheet's rated flow, internal leakage and -90 deg
frequency.  Simulations run through the whole pipeline (System -> C -> FMU -> fmpy)."""
import numpy as np
import pytest
from scipy.optimize import brentq
from sympy import Eq

import hydromech
from hydromech import ModelError, System
from hydromech.analysis import linearise
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import valves as va
from hydromech.core import Component, HydraulicPort
from component_helpers import evaluate, value

RHO = 855.6


def orifice(Cd, A, dp, dp_lam=1e3):
    """The regularised orifice law of hydraulic.turbulent_flow."""
    return Cd * A * np.sqrt(2 / RHO) * dp / (dp**2 + dp_lam**2) ** 0.25


class SignalPressure(Component):
    """Test helper: a pressure source following the signal p [Pa]."""

    def setup(self):
        self.port = self.add_port(HydraulicPort, "port")
        self.p = self.input("p", "Pa", "source pressure", nominal=1e7)

    def equations(self):
        return [Eq(self.port.p, self.p.v)]


# ---- 4/3 directional valve -------------------------------------------------------------------
def valve_flows(valve, u, p_P=200e5, p_T=0.0, p_A=120e5, p_B=60e5):
    n = valve.name
    known = evaluate(valve, {f"{n}.u": u, f"{n}.port_P.p": p_P, f"{n}.port_T.p": p_T,
                             f"{n}.port_A.p": p_A, f"{n}.port_B.p": p_B})
    return {k: value(known, f"{n}.q_{k}") for k in ("PA", "AT", "PB", "BT")}


def test_overlapped_4_3_valve_passes_nothing_inside_the_lap_and_the_orifice_law_beyond():
    w, x_max, lap, Cd = 4e-3, 1e-3, 0.2e-3, 0.65
    valve = va.DirectionalValve43("dv", w=w, x_max=x_max, lap=lap, C_d=Cd, dp_lam=1.0)
    for u in (0.0, 0.1, -0.15, 0.2, -0.2):             # |x| <= lap: all four lands shut
        assert all(q == 0.0 for q in valve_flows(valve, u).values())
    for u in (0.5, 1.0, 1.7):                          # 1.7: the command saturates at x_max
        x = x_max * min(u, 1.0)
        q = valve_flows(valve, u)
        A = w * (x - lap)
        assert q["PA"] == pytest.approx(Cd * A * np.sqrt(2 * 80e5 / RHO), rel=1e-9)
        assert q["BT"] == pytest.approx(Cd * A * np.sqrt(2 * 60e5 / RHO), rel=1e-9)
        assert q["PB"] == q["AT"] == 0.0
    q = valve_flows(valve, -0.6)                       # the other way: P->B, A->T
    A = w * (0.6e-3 - lap)
    assert q["PB"] == pytest.approx(Cd * A * np.sqrt(2 * 140e5 / RHO), rel=1e-9)
    assert q["AT"] == pytest.approx(Cd * A * np.sqrt(2 * 120e5 / RHO), rel=1e-9)
    assert q["PA"] == q["BT"] == 0.0


def test_4_3_valve_clearance_leakage_is_laminar_on_every_land():
    G = 2e-13
    valve = va.DirectionalValve43("dv", lap=0.2e-3, G_leak=G)
    q = valve_flows(valve, 0.0)
    assert q == pytest.approx({"PA": G * 80e5, "AT": G * 120e5, "PB": G * 140e5,
                               "BT": G * 60e5}, rel=1e-12)


def load_rig(name, command, **valve):
    """Supply -> 4/3 valve -> volumes at A and B joined by a laminar load -> tank."""
    s = System(name)
    sup, tank = s.add(hy.PressureSource("sup", p=200e5)), s.add(hy.Tank("tank"))
    dv = s.add(va.DirectionalValve43("dv", **valve))
    vol_A = s.add(hy.Volume("vol_A", V=2e-7, p0=100e5))
    vol_B = s.add(hy.Volume("vol_B", V=2e-7, p0=100e5))
    load = s.add(hy.LaminarResistance("load", R=2e11))
    cmd = s.add(command)
    s.connect(cmd.y, dv.u)
    s.connect(sup.port, dv.port_P)
    s.connect(tank.port, dv.port_T)
    s.connect(dv.port_A, vol_A.port, load.port_a)
    s.connect(dv.port_B, vol_B.port, load.port_b)
    s.add_output("q_load", load.q, unit="m3/s", nominal=1e-5)
    s.add_output("x", dv.y, unit="m", nominal=1e-3)
    return s


def test_overlapped_valve_on_a_load_has_a_dead_band_then_merritts_load_flow(export):
    """A slow command ramp through the lap: no load flow while |x| <= lap, beyond it the
    symmetric valve's load flow q = Cd w (x - lap) sqrt((p_s - p_L) / rho) with p_L = R q."""
    w, x_max, lap, Cd, R, p_s = 4e-3, 1e-3, 0.3e-3, 0.611, 2e11, 200e5
    # a quarter period of a 0.25 Hz sine: the spool travels 0 -> x_max in one second
    s = load_rig("dv_load", sg.Sine("cmd", amplitude=1.0, f=0.25), w=w, x_max=x_max, lap=lap,
                 C_d=Cd)
    res = hydromech.simulate(export(s), stop_time=1.0, output=["q_load", "x"],
                             output_interval=1e-3, tolerance=1e-10)
    x, q = res["x"], res["q_load"]
    assert x == pytest.approx(x_max * np.sin(2 * np.pi * 0.25 * res["time"]), abs=1e-12)
    inside = x < lap - 1e-6
    assert np.max(np.abs(q[inside])) < 1e-12        # only the decay of the initial volumes
    beyond = x > lap + 0.05e-3

    def load_flow(xk):
        k = Cd * w * (xk - lap) / np.sqrt(RHO)
        return brentq(lambda Q: Q - k * np.sqrt(p_s - R * Q), 0.0, p_s / R)

    exact = np.array([load_flow(xk) for xk in x[beyond]])
    # the chambers' lag behind the quasi-static flow is below 4e-4 here
    assert q[beyond] == pytest.approx(exact, rel=2e-3)


def test_underlapped_valve_leaks_merritts_centre_flow_with_A_and_B_blocked(export):
    w, u_lap, Cd, p_s = 4e-3, 20e-6, 0.611, 200e5
    s = System("dv_centre")
    sup, tank = s.add(hy.PressureSource("sup", p=p_s)), s.add(hy.Tank("tank"))
    dv = s.add(va.DirectionalValve43("dv", w=w, lap=-u_lap, C_d=Cd))
    vol_A = s.add(hy.Volume("vol_A", V=1e-5, p0=50e5))
    vol_B = s.add(hy.Volume("vol_B", V=1e-5, p0=150e5))
    zero = s.add(sg.Constant("zero", k=0.0))
    s.connect(zero.y, dv.u)
    s.connect(sup.port, dv.port_P)
    s.connect(tank.port, dv.port_T)
    s.connect(dv.port_A, vol_A.port)
    s.connect(dv.port_B, vol_B.port)
    s.add_output("q_P", dv.port_P.q, unit="m3/s", nominal=1e-5)
    s.add_output("p_A", vol_A.p, unit="Pa", nominal=1e7)
    s.add_output("p_B", vol_B.p, unit="Pa", nominal=1e7)
    res = hydromech.simulate(export(s), stop_time=0.2, output=["q_P", "p_A", "p_B"],
                             output_interval=1e-3, tolerance=1e-10)
    # the blocked ports settle at half the supply, the supply leaks to the tank through both
    assert res["p_A"][-1] == pytest.approx(p_s / 2, rel=1e-6)
    assert res["p_B"][-1] == pytest.approx(p_s / 2, rel=1e-6)
    assert res["q_P"][-1] == pytest.approx(2 * Cd * w * u_lap * np.sqrt(p_s / RHO), rel=1e-6)


def test_4_3_valve_refuses_a_lap_beyond_its_travel():
    with pytest.raises(ModelError, match=r"\|lap\| = 0.001 m must be below the spool travel"):
        va.DirectionalValve43("dv", x_max=1e-3, lap=-1e-3)
    with pytest.raises(ModelError, match="parameter w = 0 m must be > 0"):
        va.DirectionalValve43("dv", w=0.0)


def test_4_3_valve_spool_lag_is_first_order():
    valve = va.DirectionalValve43("dv", spool_dynamics=True, T_s=8e-3, x_max=1e-3)
    known = evaluate(valve, {"dv.u": 0.5, "dv.x": 0.2e-3, "dv.port_P.p": 0, "dv.port_T.p": 0,
                             "dv.port_A.p": 0, "dv.port_B.p": 0})
    assert value(known, "der(dv.x)") == pytest.approx((0.5e-3 - 0.2e-3) / 8e-3, rel=1e-12)


# ---- pressure-reducing valve ----------------------------------------------------------------
def prv_outlet(p_s, p_set, dp_reg, A_max, A_load, Cd=0.7, Cd_load=0.611):
    """Static outlet pressure: the valve's opening passes what the load orifice draws."""
    def area(p):
        return A_max * (1 - np.clip((p - p_set) / dp_reg, 0, 1))

    def balance(p):
        return (Cd * area(p) * np.sqrt(2 * (p_s - p) / RHO)
                - Cd_load * A_load * np.sqrt(2 * p / RHO))
    return brentq(balance, 1.0, p_s - 1.0, xtol=1e-6)


def test_pressure_reducing_valve_holds_its_set_pressure_against_a_varying_supply(export):
    p_set, dp_reg, A_max, A_load = 50e5, 4e5, 2e-5, 1e-6
    s = System("prv")
    sup = s.add(SignalPressure("sup"))
    swing = s.add(sg.Sine("swing", amplitude=90e5, f=0.5, offset=150e5))
    prv = s.add(va.PressureReducingValve("prv", p_set=p_set, dp_reg=dp_reg, A_max=A_max,
                                         A_leak=0.0))
    out = s.add(hy.Volume("out", V=1e-5, p0=p_set))
    load = s.add(hy.Orifice("load", area=A_load))
    tank = s.add(hy.Tank("tank"))
    s.connect(swing.y, sup.p)
    s.connect(sup.port, prv.port_a)
    s.connect(prv.port_b, out.port, load.port_a)
    s.connect(load.port_b, tank.port)
    s.add_output("p_s", sup.port.p, unit="Pa", nominal=1e7)
    s.add_output("p_out", out.p, unit="Pa", nominal=1e7)
    res = hydromech.simulate(export(s), stop_time=2.0, output=["p_s", "p_out"],
                             output_interval=1e-3, tolerance=1e-10)
    t, p_s, p_out = res["time"], res["p_s"], res["p_out"]
    settled = t > 0.05
    # supply 60 .. 240 bar: the outlet stays inside [p_set, p_set + dp_reg] throughout
    assert np.all(p_out[settled] >= p_set) and np.all(p_out[settled] <= p_set + dp_reg)
    # and equals the static balance of the valve opening and the load at each supply
    exact = np.array([prv_outlet(ps, p_set, dp_reg, A_max, A_load) for ps in p_s[settled]])
    assert p_out[settled] == pytest.approx(exact, rel=2e-4)
    # the higher the supply, the less opening passes the load: the outlet pressure that
    # closes the valve creeps up its gradient (a direct-acting valve's droop)
    assert p_set < p_out[np.argmin(p_s)] < p_out[np.argmax(p_s)] < p_set + dp_reg


def test_pressure_reducing_valve_is_open_below_set_and_shut_above_its_range():
    prv = va.PressureReducingValve("prv", p_set=50e5, dp_reg=4e5, A_max=2e-5, A_leak=1e-11,
                                   C_d=0.7, dp_lam=1.0)
    for p_out, A in ((30e5, 2e-5), (52e5, 2e-5 - (2e-5 - 1e-11) * 0.5), (60e5, 1e-11)):
        known = evaluate(prv, {"prv.port_a.p": 100e5, "prv.port_b.p": p_out})
        assert value(known, "prv.A") == pytest.approx(A, rel=1e-12)
        assert value(known, "prv.q") == pytest.approx(
            0.7 * A * np.sqrt(2 * (100e5 - p_out) / RHO), rel=1e-9)


# ---- datasheet servo valve ------------------------------------------------------------------
Q_N, DP_N = 10e-3 / 60, 35e5         # 10 l/min at 70 bar valve drop, i.e. 35 bar per land


def test_datasheet_servo_valve_passes_the_rated_flow_at_the_rated_land_drop():
    sv = va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=DP_N, f_90=120.0, D_v=0.7)
    for x_v, dp in ((1.0, DP_N), (0.5, DP_N), (1.0, 4 * DP_N), (-1.0, DP_N)):
        fed, held = ("A", "B") if x_v > 0 else ("B", "A")     # the land P -> fed is open
        known = evaluate(sv, {"sv.x_v": x_v, "sv.port_P.p": dp, f"sv.port_{fed}.p": 0.0,
                              f"sv.port_{held}.p": dp, "sv.port_T.p": 0.0})
        land = f"sv.q_P{fed}"
        assert value(known, land) == pytest.approx(Q_N * abs(x_v) * np.sqrt(dp / DP_N),
                                                   rel=1e-9 if dp == DP_N else 1e-7)
    # the regularisation is inside the area: exact at the rating even with a large dp_lam
    sv = va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=DP_N, f_90=120.0, dp_lam=5e5)
    known = evaluate(sv, {"sv.x_v": 1.0, "sv.port_P.p": DP_N, "sv.port_A.p": 0.0,
                          "sv.port_B.p": 0.0, "sv.port_T.p": 0.0})
    assert value(known, "sv.q_PA") == pytest.approx(Q_N, rel=1e-12)


def short_circuit_rig(name, u, **valve):
    """Supply 2 dp_N, tank 0, ports A and B joined (no load): each open land drops dp_N."""
    s = System(name)
    sup, tank = s.add(hy.PressureSource("sup", p=2 * DP_N)), s.add(hy.Tank("tank"))
    sv = s.add(va.DatasheetServoValve("sv", **valve))
    node = s.add(hy.Volume("node", V=1e-6, p0=DP_N))
    cmd = s.add(sg.Constant("cmd", k=u))
    s.connect(cmd.y, sv.u)
    s.connect(sup.port, sv.port_P)
    s.connect(tank.port, sv.port_T)
    s.connect(sv.port_A, sv.port_B, node.port)
    s.add_output("q_P", sv.port_P.q, unit="m3/s", nominal=1e-4)
    return s


def test_datasheet_servo_valve_at_full_command_delivers_Q_N_plus_its_leakage(export):
    Q_i, p_i = 0.5e-3 / 60, 210e5
    s = short_circuit_rig("sv_rated", 1.0, Q_N=Q_N, dp_N=DP_N, f_90=120.0, D_v=0.7, Q_i=Q_i,
                          p_i=p_i)
    res = hydromech.simulate(export(s), stop_time=0.1, output=["q_P"], output_interval=1e-3,
                             tolerance=1e-10)
    # open land P->A: Q_N + G dp_N; shut land P->B: its leakage G dp_N
    G = Q_i / p_i
    assert res["q_P"][-1] == pytest.approx(Q_N + 2 * G * DP_N, rel=1e-6)


def test_datasheet_servo_valve_leaks_its_rated_internal_leakage_at_null(export):
    Q_i, p_i, p_s = 0.6e-3 / 60, 210e5, 140e5
    s = System("sv_null")
    sup, tank = s.add(hy.PressureSource("sup", p=p_s)), s.add(hy.Tank("tank"))
    sv = s.add(va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=DP_N, f_90=120.0, Q_i=Q_i, p_i=p_i))
    vol_A = s.add(hy.Volume("vol_A", V=1e-6, p0=30e5))
    vol_B = s.add(hy.Volume("vol_B", V=1e-6, p0=100e5))
    zero = s.add(sg.Constant("zero", k=0.0))
    s.connect(zero.y, sv.u)
    s.connect(sup.port, sv.port_P)
    s.connect(tank.port, sv.port_T)
    s.connect(sv.port_A, vol_A.port)
    s.connect(sv.port_B, vol_B.port)
    s.add_output("q_P", sv.port_P.q, unit="m3/s", nominal=1e-5)
    s.add_output("p_A", vol_A.p, unit="Pa", nominal=1e7)
    res = hydromech.simulate(export(s), stop_time=1.0, output=["q_P", "p_A"],
                             output_interval=1e-3, tolerance=1e-10)
    # G (p_P - p_T) = Q_i at p_i, scaled to the supply it runs at; A and B at half supply
    assert res["q_P"][-1] == pytest.approx(Q_i * p_s / p_i, rel=1e-6)
    assert res["p_A"][-1] == pytest.approx(p_s / 2, rel=1e-6)


@pytest.mark.parametrize("damping", [dict(D_v=0.5), dict(ar_90=-4.0),
                                     dict(f_ar=95.0, ar=-3.0)])
def test_datasheet_servo_valve_has_its_minus_90_deg_phase_at_f_90(damping):
    f_90 = 120.0
    s = System("sv_bode")
    u = s.add_input("u", unit="V")
    sup, tank = s.add(hy.PressureSource("sup", p=210e5)), s.add(hy.Tank("tank"))
    sv = s.add(va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=DP_N, f_90=f_90, **damping))
    s.connect(u, sv.u)
    s.connect(sup.port, sv.port_P)
    s.connect(tank.port, sv.port_T, sv.port_A, sv.port_B)
    s.add_output("x_v", sv.y, unit="")
    lin = linearise(s, inputs=["u"], outputs=["x_v"])
    H = lin.freqresp(np.array([f_90]))[0]
    assert np.degrees(np.angle(H)) == pytest.approx(-90.0, abs=1e-6)
    D_v = sv.datasheet["D_v"]
    assert abs(H) == pytest.approx(1 / (2 * D_v), rel=1e-6)
    if "ar_90" in damping:
        assert 20 * np.log10(abs(H)) == pytest.approx(damping["ar_90"], abs=1e-6)
    if "f_ar" in damping:
        H_ar = lin.freqresp(np.array([damping["f_ar"]]))[0]
        assert 20 * np.log10(abs(H_ar)) == pytest.approx(damping["ar"], abs=1e-6)
    # the low-frequency gain is K_v, the phase runs through -90 deg only at f_90
    f = np.array([0.3 * f_90, 3 * f_90])
    phase = np.degrees(np.angle(lin.freqresp(f)))
    assert phase[0] > -90 > phase[1]
    assert lin.dcgain() == pytest.approx(1.0, rel=1e-9)


def test_datasheet_servo_valve_is_a_servo_valve_and_refuses_contradictions():
    sv = va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=DP_N, f_90=120.0, ar_90=0.0)
    assert isinstance(sv, hy.ServoValve4Way)
    assert sv.params["D_v"].value == pytest.approx(0.5, rel=1e-12)
    assert sv.params["f_v"].value == 120.0
    with pytest.raises(ModelError, match="give one of D_v, ar_90, f_ar"):
        va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=DP_N, f_90=120.0, D_v=0.7, ar_90=-3.0)
    with pytest.raises(ModelError, match="A_port follows from the datasheet"):
        va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=DP_N, f_90=120.0, A_port=1e-6)
    with pytest.raises(ModelError, match="no second-order spool has -3 dB at 2"):
        va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=DP_N, f_90=120.0, f_ar=240.0)
    with pytest.raises(ModelError, match="dp_N = 0 Pa must be > 0"):
        va.DatasheetServoValve("sv", Q_N=Q_N, dp_N=0.0, f_90=120.0)
