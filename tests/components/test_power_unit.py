"""Power-unit components (pump, relief valve, check valve, accumulator, pressure drop) against
closed forms: the pump's efficiency rating, a relief valve holding p_crack + Q/G against a
pump, a check valve blocking reverse flow, an accumulator charged slowly along p V^n = const
and discharged by the sizing formula.  Simulations run through the whole pipeline (System ->
C -> FMU, validated by fmpy -> simulate)."""
import numpy as np
import pytest

import hydromech
from hydromech import ModelError, System
from hydromech.components import hydraulic as hy
from hydromech.components import power_unit as pu
from hydromech.components import rotational as ro
from hydromech.components import signal as sg
from component_helpers import evaluate, value

RHO = 855.6
P_ATM = 101325.0


# ---- pump -----------------------------------------------------------------------------------
def pump_state(pump, w, p_a, p_b):
    return evaluate(pump, {"pump.w": w, "pump.port_a.p": p_a, "pump.port_b.p": p_b})


def test_pump_delivers_eta_v_times_displacement_at_its_rating_and_leaks_linearly():
    D, w_nom, p_nom, eta_v, eta_m = 16e-6, 157.08, 210e5, 0.92, 0.88
    pump = pu.Pump("pump", D=D, w_nom=w_nom, p_nom=p_nom, eta_v=eta_v, eta_m=eta_m)
    ideal = D * w_nom / (2 * np.pi)
    known = pump_state(pump, w_nom, 0.0, p_nom)
    assert value(known, "pump.q") == pytest.approx(eta_v * ideal, rel=1e-12)
    assert value(known, "pump.port_b.q") == pytest.approx(-eta_v * ideal, rel=1e-12)
    assert value(known, "pump.T") == pytest.approx(D * p_nom / (2 * np.pi * eta_m), rel=1e-12)
    # half speed, half pressure: ideal flow halves, the leakage (linear in dp) halves too
    known = pump_state(pump, w_nom / 2, 2e5, 2e5 + p_nom / 2)
    assert value(known, "pump.q") == pytest.approx(ideal / 2 - (1 - eta_v) * ideal / 2,
                                                   rel=1e-12)
    # stopped against pressure: the leakage flows back
    known = pump_state(pump, 0.0, 0.0, p_nom)
    assert value(known, "pump.q") == pytest.approx(-(1 - eta_v) * ideal, rel=1e-12)


def test_pump_on_a_flange_brakes_its_drive_inertia_with_D_dp_over_2_pi_eta_m(export):
    D, dp, eta_m, J, w0 = 20e-6, 100e5, 0.9, 0.05, 150.0
    s = System("pump_shaft")
    shaft = s.add(ro.Inertia("shaft", J=J, w0=w0))
    pump = s.add(pu.Pump("pump", drive="flange", D=D, eta_m=eta_m))
    tank, supply = s.add(hy.Tank("tank")), s.add(hy.PressureSource("supply", p=dp))
    s.connect(shaft.flange, pump.shaft)
    s.connect(tank.port, pump.port_a)
    s.connect(pump.port_b, supply.port)
    s.add_output("w", shaft.w, unit="rad/s")
    s.add_output("q", pump.q, unit="m3/s")
    res = hydromech.simulate(export(s), stop_time=1.0, output=["w", "q"], output_interval=0.01,
                             tolerance=1e-9)
    T = D * dp / (2 * np.pi * eta_m)
    t = res["time"]
    assert res["w"] == pytest.approx(w0 - T / J * t, rel=1e-6, abs=1e-6)
    assert res["q"] == pytest.approx(D * res["w"] / (2 * np.pi), rel=1e-6)


# ---- relief valve ----------------------------------------------------------------------------
def relief_rig(name, Q_target, spool_dynamics=False, **valve):
    """A pump of flow Q_target (eta_v = 1) dead-ended into a volume guarded by a relief valve."""
    s = System(name)
    tank = s.add(hy.Tank("tank"))
    pump = s.add(pu.Pump("pump", D=10e-6))
    speed = s.add(sg.Constant("speed", k=Q_target * 2 * np.pi / 10e-6))
    vol = s.add(hy.Volume("vol", V=0.5e-3))
    rv = s.add(pu.ReliefValve("rv", spool_dynamics=spool_dynamics, **valve))
    s.connect(speed.y, pump.w_in)
    s.connect(tank.port, pump.port_a, rv.port_b)
    s.connect(pump.port_b, vol.port, rv.port_a)
    s.add_output("p", vol.p, unit="Pa", nominal=1e7)
    s.add_output("q_relief", rv.q, unit="m3/s", nominal=1e-4)
    return s


@pytest.mark.parametrize("spool_dynamics", [False, True])
@pytest.mark.parametrize("Q, G, G_leak", [(25e-3 / 60, 1e-11, 0.0), (10e-3 / 60, 3e-11, 2e-13)])
def test_relief_valve_holds_cracking_pressure_plus_flow_over_gradient(export, spool_dynamics,
                                                                      Q, G, G_leak):
    p_crack = 180e5
    s = relief_rig("relief", Q, spool_dynamics, p_crack=p_crack, G=G, G_leak=G_leak, T_s=5e-3)
    res = hydromech.simulate(export(s), stop_time=2.0, output=["p", "q_relief"],
                             output_interval=1e-3, tolerance=1e-9)
    # steady state: Q = G (p - p_crack) + G_leak p
    p_exact = (Q + G * p_crack) / (G + G_leak)
    assert res["p"][-1] == pytest.approx(p_exact, rel=1e-5)
    assert res["q_relief"][-1] == pytest.approx(Q, rel=1e-5)
    if G_leak == 0.0:
        assert res["p"][-1] == pytest.approx(p_crack + Q / G, rel=1e-5)
    # below cracking the pressure rose at the pump flow against the volume's compliance
    t, p = res["time"], res["p"]
    early = t < 0.5 * p_crack / (1.295e9 / 0.5e-3 * Q)
    slope = np.polyfit(t[early], p[early], 1)[0]
    assert slope == pytest.approx(1.295e9 / 0.5e-3 * Q, rel=2e-2 if G_leak else 1e-6)


def test_relief_valve_with_spool_lag_overshoots_and_static_one_does_not(export):
    Q, G, p_crack = 25e-3 / 60, 1e-11, 180e5
    peaks = {}
    for dyn in (False, True):
        s = relief_rig(f"relief_{int(dyn)}", Q, dyn, p_crack=p_crack, G=G, T_s=20e-3)
        res = hydromech.simulate(export(s), stop_time=1.0, output=["p"], output_interval=1e-4,
                                 tolerance=1e-9)
        peaks[dyn] = res["p"].max()
    steady = p_crack + Q / G
    assert peaks[False] == pytest.approx(steady, rel=1e-4)
    assert peaks[True] > steady * 1.01


def test_relief_valve_law_is_closed_below_cracking_and_linear_above():
    rv = pu.ReliefValve("rv", p_crack=100e5, G=2e-11, G_leak=1e-14)
    for p_in, q in ((50e5, 1e-14 * 50e5), (130e5, 2e-11 * 30e5 + 1e-14 * 130e5),
                    (-5e5, -1e-14 * 5e5)):
        known = evaluate(rv, {"rv.port_a.p": p_in, "rv.port_b.p": 0.0})
        assert value(known, "rv.q") == pytest.approx(q, rel=1e-12)


# ---- check valve -----------------------------------------------------------------------------
def orifice(Cd, A, dp, dp_lam=1e3):
    """The regularised turbulent orifice law (hydraulic.turbulent_flow), Cd A sqrt(2|dp|/rho)
    sign(dp) to within (dp_lam/dp)^2 / 4."""
    return Cd * A * np.sqrt(2 / RHO) * dp / (dp**2 + dp_lam**2) ** 0.25


def check_flow(cv, p_a, p_b):
    return value(evaluate(cv, {"cv.port_a.p": p_a, "cv.port_b.p": p_b}), "cv.q")


def test_check_valve_passes_the_orifice_flow_forward_and_only_leakage_backward():
    A_max, A_leak, Cd, p_crack, dp_open = 2e-5, 1e-11, 0.7, 0.5e5, 2e5
    cv = pu.CheckValve("cv", A_max=A_max, A_leak=A_leak, C_d=Cd, p_crack=p_crack,
                       dp_open=dp_open)
    # fully open
    dp = 10e5
    assert check_flow(cv, dp, 0.0) == pytest.approx(Cd * A_max * np.sqrt(2 * dp / RHO),
                                                    rel=1e-6)
    # half open: area halfway (plus half the leakage area)
    dp = p_crack + dp_open / 2
    A_half = A_leak + (A_max - A_leak) / 2
    assert check_flow(cv, dp, 0.0) == pytest.approx(orifice(Cd, A_half, dp), rel=1e-9)
    # reverse: 200 bar backwards passes only the leakage
    q = check_flow(cv, 0.0, 200e5)
    assert q == pytest.approx(-Cd * A_leak * np.sqrt(2 * 200e5 / RHO), rel=1e-6)
    assert abs(q) < 1e-6 * Cd * A_max * np.sqrt(2 * 200e5 / RHO)


def check_rig(name, forward, p0=100e5, V=1e-4, **valve):
    """A charged volume connected to the tank through a check valve, the volume on its outlet
    (reverse, forward=False) or on its inlet (forward=True)."""
    s = System(name)
    vol = s.add(hy.Volume("vol", V=V, p0=p0))
    cv = s.add(pu.CheckValve("cv", **valve))
    tank = s.add(hy.Tank("tank"))
    if forward:
        s.connect(vol.port, cv.port_a)
        s.connect(cv.port_b, tank.port)
    else:
        s.connect(tank.port, cv.port_a)
        s.connect(cv.port_b, vol.port)
    s.add_output("p", vol.p, unit="Pa", nominal=1e7)
    return s


def test_check_valve_blocks_a_charged_volume_from_draining_backwards(export):
    E, V, p0, A_leak, Cd = 1.295e9, 1e-4, 100e5, 1e-12, 0.7
    fmu = export(check_rig("check_reverse", False, p0=p0, V=V, A_leak=A_leak, C_d=Cd))
    res = hydromech.simulate(fmu, stop_time=10.0, output=["p"], output_interval=0.01,
                             tolerance=1e-10)
    # p' = -E/V Cd A_leak sqrt(2 p / rho):  sqrt(p) = sqrt(p0) - E/V Cd A_leak t / sqrt(2 rho)
    t = res["time"]
    exact = (np.sqrt(p0) - E / V * Cd * A_leak * t / np.sqrt(2 * RHO)) ** 2
    assert res["p"] == pytest.approx(exact, rel=1e-4)
    assert res["p"][-1] > 0.99 * p0


def test_check_valve_lets_the_volume_drain_forward_down_to_its_cracking_pressure(export):
    p_crack = 3e5
    fmu = export(check_rig("check_forward", True, p_crack=p_crack, A_leak=0.0))
    res = hydromech.simulate(fmu, stop_time=0.5, output=["p"], output_interval=1e-3,
                             tolerance=1e-10)
    # once closed (dp <= p_crack) no flow passes: the volume keeps the cracking pressure
    assert res["p"][-1] == pytest.approx(p_crack, rel=1e-3)
    assert res["p"][-1] >= p_crack * (1 - 1e-6)


def test_check_valve_rejects_a_leakage_area_above_the_open_one():
    with pytest.raises(ModelError, match="A_leak = 3e-05 m2 must be below A_max"):
        pu.CheckValve("cv", A_leak=3e-5, A_max=2e-5)


# ---- accumulator -----------------------------------------------------------------------------
def charge_rig(name, Q, **acc):
    s = System(name)
    tank = s.add(hy.Tank("tank"))
    pump = s.add(pu.Pump("pump", D=10e-6))
    speed = s.add(sg.Constant("speed", k=Q * 2 * np.pi / 10e-6))
    accu = s.add(pu.Accumulator("acc", **acc))
    s.connect(speed.y, pump.w_in)
    s.connect(tank.port, pump.port_a)
    s.connect(pump.port_b, accu.port)
    s.add_output("p", accu.p, unit="Pa", nominal=1e7)
    s.add_output("V_f", accu.V_f, unit="m3", nominal=1e-3)
    return s


@pytest.mark.parametrize("n", [1.0, 1.4])
def test_accumulator_charged_slowly_follows_p_V_to_the_n_constant(export, n):
    V_g, p_pre, Q = 4e-3, 90e5, 1e-3 / 60          # 1 l/min into a 4 l bottle
    s = charge_rig("charge", Q, V_g=V_g, p_pre=p_pre, n=n, V_f_max=3.2e-3)
    res = hydromech.simulate(export(s), stop_time=150.0, output=["p", "V_f"],
                             output_interval=0.5, tolerance=1e-10)
    t, p, V_f = res["time"], res["p"], res["V_f"]
    assert V_f == pytest.approx(Q * t, rel=1e-6, abs=1e-12)
    inside = V_f < 3.2e-3
    invariant = (p[inside] + P_ATM) * (V_g - V_f[inside]) ** n
    assert invariant == pytest.approx((p_pre + P_ATM) * V_g ** n, rel=1e-6)
    # 2.5 l in: isothermal 4/1.5 times the absolute precharge, adiabatic that to the 1.4
    k = np.searchsorted(t, 150.0)
    assert p[k] + P_ATM == pytest.approx((p_pre + P_ATM) * (V_g / (V_g - 2.5e-3)) ** n,
                                         rel=1e-6)


def test_accumulator_fluid_volume_limits_are_stiff_stops(export):
    V_g, p_pre, V_max, K = 1e-3, 50e5, 0.8e-3, 1e14
    acc = pu.Accumulator("acc", V_g=V_g, p_pre=p_pre, V_f_max=V_max, K_stop=K, n=1.0)
    gas = lambda V: (p_pre + P_ATM) * V_g / (V_g - V) - P_ATM  # noqa: E731
    for V_f, p in ((0.5e-3, gas(0.5e-3)), (V_max + 1e-7, gas(V_max + 1e-7) + K * 1e-7),
                   (-2e-8, p_pre - K * 2e-8)):
        known = evaluate(acc, {"acc.V_f": V_f, "acc.port.q": 0.0})
        assert value(known, "acc.port.p") == pytest.approx(p, rel=1e-12)
    # charged past its limit the pressure climbs at the stop stiffness
    Q = 1e-4
    s = charge_rig("overcharge", Q, V_g=V_g, p_pre=p_pre, n=1.0, V_f_max=V_max, K_stop=K)
    res = hydromech.simulate(export(s), stop_time=8.1, output=["p", "V_f"],
                             output_interval=0.01, tolerance=1e-10)
    t, p = res["time"], res["p"]
    beyond = t > 8.02
    slope = np.polyfit(t[beyond], p[beyond], 1)[0]
    assert slope == pytest.approx(K * Q, rel=1e-2)


def test_accumulator_delivers_the_sizing_formula_volume_and_stops_empty(export):
    V_g, p_pre, n, p1 = 4e-3, 100e5, 1.4, 200e5
    s = System("discharge")
    acc = s.add(pu.Accumulator("acc", V_g=V_g, p_pre=p_pre, n=n, V_f_max=3.5e-3, p0=p1))
    valve = s.add(hy.Orifice("valve", area=2e-6))
    tank = s.add(hy.Tank("tank"))
    s.connect(acc.port, valve.port_a)
    s.connect(valve.port_b, tank.port)
    s.add_output("p", acc.p, unit="Pa", nominal=1e7)
    s.add_output("V_f", acc.V_f, unit="m3", nominal=1e-3)
    res = hydromech.simulate(export(s), stop_time=20.0, output=["p", "V_f"],
                             output_interval=1e-3, tolerance=1e-10)
    P0 = p_pre + P_ATM
    sizing = V_g * ((P0 / P0) ** (1 / n) - (P0 / (p1 + P_ATM)) ** (1 / n))
    assert res["V_f"][0] == pytest.approx(sizing, rel=1e-9)
    # the volume delivered down to 150 bar is the sizing formula between 200 and 150 bar
    k = np.flatnonzero(res["p"] <= 150e5)[0]
    delivered = res["V_f"][0] - res["V_f"][k]
    expected = V_g * ((P0 / (150e5 + P_ATM)) ** (1 / n) - (P0 / (p1 + P_ATM)) ** (1 / n))
    assert delivered == pytest.approx(expected, rel=2e-3)
    # emptied, the bladder sits on the poppet: V_f ends within p_pre / K_stop below zero
    assert res["V_f"][-1] < 0.0
    assert res["V_f"][-1] >= -p_pre / 1e14 * (1 + 1e-6)
    assert res["p"][-1] < 1e5


def test_accumulator_rejects_a_fluid_limit_beyond_its_gas_volume():
    with pytest.raises(ModelError, match="V_f_max = 0.005 m3 must be below V_g = 0.004"):
        pu.Accumulator("acc", V_g=4e-3, V_f_max=5e-3)
    with pytest.raises(ModelError, match="parameter n = 1.6 must be <= 1.4"):
        pu.Accumulator("acc", n=1.6)


# ---- pressure drop -------------------------------------------------------------------------
@pytest.mark.parametrize("law", ["linear", "quadratic"])
def test_pressure_drop_meets_its_rating_and_scales_by_its_law(law):
    dp_nom, q_nom = 1.5e5, 40e-3 / 60
    # dp_lam = 1 Pa: the regularisation of the square root is negligible (1e-11) at 0.4 bar
    pd = pu.PressureDrop("pd", law=law, dp_nom=dp_nom, q_nom=q_nom, dp_lam=1.0)
    for scale in (1.0, 0.5, -2.0):
        dp = dp_nom * (scale if law == "linear" else np.sign(scale) * scale**2)
        known = evaluate(pd, {"pd.port_a.p": 10e5 + dp, "pd.port_b.p": 10e5})
        assert value(known, "pd.q") == pytest.approx(scale * q_nom, rel=1e-6)


def test_pump_filter_relief_supply_exports_and_holds_its_setting(export):
    """A whole power unit: pump -> check valve -> accumulator node with relief valve ->
    filter -> consumer orifice; the steady supply pressure is the one where the consumer and
    the relief share the pump flow."""
    p_crack, G = 200e5, 5e-11
    s = System("hpu")
    tank = s.add(hy.Tank("tank"))
    pump = s.add(pu.Pump("pump", D=10e-6, eta_v=0.95))
    speed = s.add(sg.Constant("speed", k=157.08))
    cv = s.add(pu.CheckValve("cv"))
    outlet = s.add(hy.Volume("outlet", V=0.1e-3, p0=150e5))     # pump outlet passage
    acc = s.add(pu.Accumulator("acc", p0=150e5))
    rv = s.add(pu.ReliefValve("rv", p_crack=p_crack, G=G))
    filt = s.add(pu.PressureDrop("filter", dp_nom=2e5, q_nom=30e-3 / 60))
    load = s.add(hy.Orifice("load", area=0.4e-6))
    vol = s.add(hy.Volume("vol", V=1e-5, p0=150e5))
    s.connect(speed.y, pump.w_in)
    s.connect(tank.port, pump.port_a, rv.port_b, load.port_b)
    s.connect(pump.port_b, outlet.port, cv.port_a)
    s.connect(cv.port_b, acc.port, rv.port_a, filt.port_a)
    s.connect(filt.port_b, vol.port, load.port_a)
    s.add_output("p_acc", acc.p, unit="Pa", nominal=1e7)
    s.add_output("p_load", vol.p, unit="Pa", nominal=1e7)
    s.add_output("p_pump", pump.port_b.p, unit="Pa", nominal=1e7)
    s.add_output("q_pump", pump.q, unit="m3/s", nominal=1e-4)
    res = hydromech.simulate(export(s), stop_time=60.0,
                             output=["p_acc", "p_load", "p_pump", "q_pump"],
                             output_interval=0.01, tolerance=1e-9)
    p_acc, p_load, p_pump, q_pump = (res[k][-1] for k in ("p_acc", "p_load", "p_pump", "q_pump"))
    q_load = 0.611 * 0.4e-6 * np.sqrt(2 * p_load / RHO)
    q_relief = G * (p_acc - p_crack)
    # the pump leaks 5 % of its displacement flow at 210 bar, in proportion to its pressure
    D_flow = 10e-6 * 157.08 / (2 * np.pi)
    assert q_pump == pytest.approx(D_flow * (1 - 0.05 * p_pump / 210e5), rel=1e-9)
    assert p_acc > p_crack
    assert q_relief + q_load == pytest.approx(q_pump, rel=1e-3)
    assert p_acc - p_load == pytest.approx(2e5 * q_load / (30e-3 / 60), rel=1e-3)
