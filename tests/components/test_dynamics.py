"""The components through the whole pipeline (System -> C -> FMU -> fmpy), each against a
closed form or an independent solution."""
import numpy as np
import pytest
import scipy.optimize
import scipy.signal

import hydromech
from hydromech import System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import structure as st
from hydromech.components import translational as tr
from component_helpers import frequency

A_P, E_OIL = 5.497e-4, 1.295e9


def oil_column(V_0=1.37e-4, m=10.0):
    """Cylinder with closed ports carrying a mass: the two oil columns are its spring."""
    s = System("oil_column")
    cyl = s.add(hy.DoubleActingCylinder("cyl", V_0=V_0, p_A0=105e5, p_B0=105e5))
    mass = s.add(tr.Mass("m", m=m, v0=0.01))
    s.connect(cyl.flange, mass.flange)
    s.add_output("x", mass.s, unit="m")
    return s


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_cylinder_oil_column_frequency_is_sqrt_2_A2_E_over_V0_m(export, fmi_type):
    fmu = export(oil_column())
    for V_0, m, thesis_hz in ((1.37e-4, 10.0, 120.0), (1.0581e-4, 11.086, 130.0)):
        res = hydromech.simulate(fmu, stop_time=0.1, output=["x"], output_interval=2e-5,
                                 tolerance=1e-9, start_values={"cyl.V_0": V_0, "m.m": m},
                                 fmi_type=fmi_type)
        f = frequency(res["time"], res["x"])
        assert f == pytest.approx(np.sqrt(2 * A_P**2 * E_OIL / (V_0 * m)) / (2 * np.pi),
                                  rel=1e-5)
        assert f == pytest.approx(thesis_hz, rel=1e-2)        # sections 5.2.1, 6.2.3


def test_volume_with_entrained_air_charges_as_the_quadrature_of_its_air_law(export):
    """An EntrainedAirVolume charged from 0 bar through a laminar line from a 50 bar source:
    dp/dt = E_eff(p) (P_s - p) / (R V), so t(p) = R V int_0^p dp' / (E_eff(p') (P_s - p')),
    the integral by scipy quadrature (independent of the FMU's solver).  The air makes the
    volume soft at low pressure: it takes longer to charge than the air-free one."""
    import scipy.integrate
    P_s, R, V, alpha, n = 50e5, 1e11, 1e-4, 0.02, 1.2
    s = System("charge")
    src = s.add(hy.PressureSource("src", p=P_s))
    line = s.add(hy.LaminarResistance("line", R=R))
    vol = s.add(hy.EntrainedAirVolume("vol", V=V, air_fraction=alpha, n_poly=n, p0=0.0))
    s.connect(src.port, line.port_a)
    s.connect(line.port_b, vol.port)
    s.add_output("p", vol.p, unit="Pa")
    fmu = export(s)

    def t_of(p, alpha):
        def integrand(q):
            P = max(q + 101325.0, 1e3)
            a = alpha * (101325.0 / P) ** (1 / n)
            return (1 + a * E_OIL / (n * P)) / (E_OIL * (1 + a) * (P_s - q))
        return R * V * scipy.integrate.quad(integrand, 0.0, p, limit=200, epsabs=0)[0]

    res = hydromech.simulate(fmu, stop_time=0.2, output=["p"], output_interval=1e-3,
                             tolerance=1e-10)
    for i in (5, 20, 60, 150):
        assert t_of(res["p"][i], alpha) == pytest.approx(res["time"][i], rel=1e-5)
    # the air-free volume (air_fraction 0 as an FMU parameter) charges as Volume does
    dry = hydromech.simulate(fmu, stop_time=0.2, output=["p"], output_interval=1e-3,
                             tolerance=1e-10, start_values={"vol.air_fraction": 0.0})
    tau = R * V / E_OIL
    assert dry["p"][20] == pytest.approx(P_s * (1 - np.exp(-dry["time"][20] / tau)), rel=1e-6)
    assert res["p"][20] < 0.5 * dry["p"][20]


class CylinderFromParts(hydromech.Component):
    """A double-acting cylinder composed of two PistonChambers (one growing, one shrinking
    with the rod position) and EndStops, its values bound to its own parameters: the parts
    DoubleActingCylinder writes out by hand (C_leak = 0)."""
    A_p = hydromech.Param(5.497e-4, "m2", "piston area")
    V_0 = hydromech.Param(1.37e-4, "m3", "chamber volume at the centre")
    E = hydromech.Param(1.295e9, "Pa", "bulk modulus")
    S = hydromech.Param(0.125, "m", "half stroke")
    K_stop = hydromech.Param(1e9, "N/m", "end-stop stiffness")
    D_stop = hydromech.Param(1e5, "N s/m", "end-stop damping")
    p_A0 = hydromech.Option(0.0, "Pa", "start pressure of chamber A")
    p_B0 = hydromech.Option(0.0, "Pa", "start pressure of chamber B")

    def setup(self):
        a = self.add(hy.PistonChamber("chamber_A", A=self.A_p, V_0=self.V_0, E=self.E,
                                      grows=True, p0=self.p_A0))
        b = self.add(hy.PistonChamber("chamber_B", A=self.A_p, V_0=self.V_0, E=self.E,
                                      grows=False, p0=self.p_B0))
        stops = self.add(tr.EndStops("stops", S=self.S, K=self.K_stop, D=self.D_stop))
        self.connect(a.flange, b.flange, stops.flange)
        self.expose("port_A", a.port)
        self.expose("port_B", b.port)
        self.expose("flange", a.flange)


def _closed_cylinder(cyl, m=10.0, name="closed"):
    s = System(name)
    s.add(cyl)
    mass = s.add(tr.Mass("m", m=m))
    s.connect(cyl.flange, mass.flange)
    s.add_output("x", mass.s, unit="m")
    return s


@pytest.mark.parametrize("S", [0.125, 1e-3])
def test_a_cylinder_from_chambers_and_stops_moves_as_the_cylinder_class(export, S):
    """Chambers started at 150 / 60 bar with closed ports push a 10 kg rod: the composite
    of PistonChambers and EndStops follows DoubleActingCylinder's trajectory (the same
    physics, written once per part), through the large, nonlinear oil-column swing (S =
    0.125 m: a 1.7 mm swing) and into the end stop (S = 1 mm)."""
    kw = dict(p_A0=150e5, p_B0=60e5, S=S)
    ref = export(_closed_cylinder(hy.DoubleActingCylinder("cyl", **kw), name="by_class"))
    parts = export(_closed_cylinder(CylinderFromParts("cyl", **kw), name="by_parts"))
    opts = dict(stop_time=0.05, output=["x"], output_interval=1e-4, tolerance=1e-10)
    a, b = hydromech.simulate(ref, **opts), hydromech.simulate(parts, **opts)
    span = np.ptp(a["x"])
    assert span > (1e-3 if S < 0.01 else 1e-4)
    assert np.max(np.abs(a["x"] - b["x"])) < 1e-6 * span
    if S < 0.01:
        assert np.max(b["x"]) > S                   # pressed into the stop


def test_a_cylinder_from_chambers_rings_at_the_oil_column_frequency(export):
    """Small swing about the centre with equal chamber pressures: omega = sqrt(2 A^2 E /
    (V_0 m)), the closed form of the two oil columns in parallel."""
    fmu = export(_closed_cylinder(CylinderFromParts("cyl", p_A0=105e5, p_B0=105e5)))
    r = hydromech.simulate(fmu, stop_time=0.1, output=["x"], output_interval=2e-5,
                           tolerance=1e-9, start_values={"m.v": 0.01})
    f = frequency(r["time"], r["x"])
    assert f == pytest.approx(np.sqrt(2 * A_P**2 * E_OIL / (1.37e-4 * 10.0)) / (2 * np.pi),
                              rel=1e-5)


def cylinder_pushed_into_its_stop(F=1e5):
    """Rod pushed outwards with both chambers open to the tank: only the stop holds it."""
    s = System("stop")
    cyl = s.add(hy.DoubleActingCylinder("cyl"))
    ta, tb = s.add(hy.Tank("ta")), s.add(hy.Tank("tb"))
    mass = s.add(tr.Mass("m", m=10.0))
    f = s.add(tr.Force("f"))
    push = s.add(sg.Constant("push", k=F))
    s.connect(ta.port, cyl.port_A)
    s.connect(tb.port, cyl.port_B)
    s.connect(push.y, f.f)
    s.connect(f.flange, mass.flange, cyl.flange)
    s.add_output("x", mass.s, unit="m")
    return s


def test_cylinder_end_stop_holds_the_rod_at_the_stroke_plus_F_over_K(export):
    fmu = export(cylinder_pushed_into_its_stop())
    res = hydromech.simulate(fmu, stop_time=0.1, output=["x", "cyl.F_stop"],
                             output_interval=1e-4, tolerance=1e-9)
    reached = np.argmax(res["cyl.F_stop"] != 0.0)
    # free flight to the stop under 1e5 N on 10 kg: 0.125 m = a t^2 / 2
    assert res["time"][reached] == pytest.approx(np.sqrt(2 * 0.125 / 1e4), abs=2e-4)
    assert res["x"][-1] == pytest.approx(0.125 + 1e5 / 1e9, rel=1e-9)
    assert res["cyl.F_stop"][-1] == pytest.approx(-1e5, rel=1e-6)


def valve_on_short_circuit(p_s=70e5):
    """Fully open valve with A joined to B: supply -> P -> A -> B -> T -> tank."""
    s = System("valve_flow")
    ps, tk = s.add(hy.PressureSource("ps", p=p_s)), s.add(hy.Tank("tk"))
    sv = s.add(hy.ServoValve4Way("sv", x_v0=1.0))
    u = s.add(sg.Constant("u", k=1.0))
    s.connect(u.y, sv.u)
    s.connect(ps.port, sv.port_P)
    s.connect(tk.port, sv.port_T)
    s.connect(sv.port_A, sv.port_B)
    s.add_output("Q", -ps.port.q, unit="m3/s")
    s.add_output("p_A", sv.port_A.p, unit="Pa")
    return s


def test_fully_open_valve_flow_is_1_1_rated_flow_at_70_bar(export):
    fmu = export(valve_on_short_circuit())
    Q_N = 10e-3 / 60
    for p_s in (70e5, 210e5):
        res = hydromech.simulate(fmu, stop_time=0.01, output=["Q", "p_A"], output_interval=1e-3,
                                 start_values={"ps.p": p_s})
        assert res["Q"][-1] == pytest.approx(1.1 * Q_N * np.sqrt(p_s / 70e5), rel=1e-2)
        assert res["p_A"][-1] == pytest.approx(p_s / 2, rel=1e-9)     # two equal lands


def spool(step=0.2):
    s = System("spool")
    sv = s.add(hy.ServoValve4Way("sv"))
    u = s.add(sg.Step("u", height=step, t0=0.0))
    ps, tk = s.add(hy.PressureSource("ps")), s.add(hy.Tank("tk"))
    va, vb = s.add(hy.Volume("va", p0=105e5)), s.add(hy.Volume("vb", p0=105e5))
    s.connect(ps.port, sv.port_P)
    s.connect(tk.port, sv.port_T)
    s.connect(va.port, sv.port_A)
    s.connect(vb.port, sv.port_B)
    s.connect(u.y, sv.u)
    s.add_output("x_v", sv.y, unit="")
    return s


def test_spool_step_response_is_the_second_order_of_f_v_and_D_v_and_saturates(export):
    fmu = export(spool())
    res = hydromech.simulate(fmu, stop_time=0.04, output=["x_v"], output_interval=1e-4,
                             tolerance=1e-10)
    w, D = 2 * np.pi * 75.0, 0.8891
    _, ref = scipy.signal.step(([w**2], [1.0, 2 * D * w, w**2]), T=res["time"])
    np.testing.assert_allclose(res["x_v"], 0.2 * ref, atol=1e-6)
    # K_v u beyond full stroke: the command is clipped at 1
    res = hydromech.simulate(fmu, stop_time=0.1, output=["x_v"], output_interval=1e-3,
                             start_values={"u.height": 3.0, "sv.K_v": 1.25})
    assert res["x_v"][-1] == pytest.approx(1.0, abs=1e-6)


def pushed_against_friction():
    s = System("friction")
    mass = s.add(tr.Mass("m", m=10.0))
    fr = s.add(tr.StribeckFriction("fr"))
    fx = s.add(tr.Fixed("fx"))
    f = s.add(tr.Force("f"))
    push = s.add(sg.Constant("push", k=800.0))
    s.connect(push.y, f.f)
    s.connect(f.flange, mass.flange, fr.flange_b)
    s.connect(fr.flange_a, fx.flange)
    s.add_output("v", mass.v, unit="m/s")
    return s


def test_friction_holds_below_breakaway_and_balances_the_push_when_sliding(export):
    fmu = export(pushed_against_friction())
    # 800 N > F_s = 600 N: terminal speed where F_fric(v) = 800 N
    res = hydromech.simulate(fmu, stop_time=0.6, output=["v"], output_interval=1e-3)
    v_end = scipy.optimize.brentq(
        lambda v: 218.75 * v + 260.0 + 340.0 * np.exp(-25.0 * v) - 800.0, 0.1, 10.0)
    assert res["v"][-1] == pytest.approx(v_end, rel=1e-4)
    # 500 N < F_s: only the creep of the linear region, v = 500 / F(v_th) v_th
    res = hydromech.simulate(fmu, stop_time=0.3, output=["v"], output_interval=1e-3,
                             start_values={"push.k": 500.0})
    F_th = 218.75e-4 + 260.0 + 340.0 * np.exp(-25.0e-4)
    assert res["v"][-1] == pytest.approx(500.0 / F_th * 1e-4, rel=1e-4)


def colliding_through_play(v0=0.1):
    s = System("play")
    m1 = s.add(tr.Mass("m1", m=2.0, v0=v0))
    m2 = s.add(tr.Mass("m2", m=3.0))
    pl = s.add(tr.Play("pl", g=0.17e-3, K=1e6, D=50.0))
    s.connect(m1.flange, pl.flange_a)
    s.connect(pl.flange_b, m2.flange)
    for name, expr in (("x1", m1.s), ("x2", m2.s), ("v1", m1.v), ("v2", m2.v), ("F", pl.f)):
        s.add_output(name, expr)
    return s


def test_play_is_free_until_the_gap_closes_and_conserves_momentum(export):
    fmu = export(colliding_through_play())
    res = hydromech.simulate(fmu, stop_time=0.02, output=["x1", "x2", "v1", "v2", "F"],
                             output_interval=1e-5, tolerance=1e-10)
    t, x1 = res["time"], res["x1"]
    # m1 moves alone, at its initial speed, until it has crossed the half gap of 85 um:
    # the contact starts at t = 0.85 ms
    free = t < 0.85e-3 - 1e-5
    assert np.all(res["F"][free] == 0.0) and np.all(res["x2"][free] == 0.0)
    np.testing.assert_allclose(x1[free], 0.1 * t[free], rtol=1e-9, atol=1e-12)
    assert np.any(res["F"][t > 1e-3] != 0.0)
    # no external force: the momentum 2 kg * 0.1 m/s stays
    np.testing.assert_allclose(2.0 * res["v1"] + 3.0 * res["v2"], 0.2, rtol=1e-6)


def shaker(exact):
    s = System("shaker")
    src = s.add(sg.Sine("src", amplitude=0.01, f=5.0))
    drive = s.add(tr.PositionSource("drive", exact=exact, f_crit=200.0))
    mass = s.add(tr.Mass("m", m=2.0))
    sensor = s.add(tr.ForceSensor("lc"))
    s.connect(src.y, drive.s_ref)
    s.connect(drive.flange, sensor.flange_a)
    s.connect(sensor.flange_b, mass.flange)
    s.add_output("x", mass.s, unit="m")
    s.add_output("F", sensor.y, unit="N")
    return s


@pytest.mark.parametrize("exact", [True, False])
def test_position_source_shakes_a_mass_with_the_force_m_times_acceleration(export, exact):
    res = hydromech.simulate(export(shaker(exact)), stop_time=1.0, output=["x", "F"],
                             output_interval=1e-3, tolerance=1e-10)
    t = res["time"]
    w = 2 * np.pi * 5.0
    late = t > 0.1                  # the filter's start-up has died out
    if exact:
        x, F = 0.01 * np.sin(w * t), -2.0 * w**2 * 0.01 * np.sin(w * t)
    else:                           # through the critically damped filter at 200 Hz
        H = 1.0 / (1j * w / (2 * np.pi * 200.0) + 1.0) ** 2
        x = 0.01 * np.abs(H) * np.sin(w * t + np.angle(H))
        F = -2.0 * w**2 * x
    np.testing.assert_allclose(res["x"][late], x[late], atol=1e-8)
    np.testing.assert_allclose(res["F"][late], F[late], atol=2e-5 * 2.0 * w**2 * 0.01 + 1e-6)


def sweep_into_saturation():
    s = System("sweep")
    sw = s.add(sg.LinearSweep("sw", amplitude=2.0, f0=1.0, f1=5.0, T=1.0, t0=0.1))
    sat = s.add(sg.Saturation("sat", lower=-1.0, upper=1.5))
    s.connect(sw.y, sat.u)
    s.add_output("y", sat.y)
    return s


def test_saturated_sweep_is_the_clipped_chirp(export):
    res = hydromech.simulate(export(sweep_into_saturation()), stop_time=1.3, output=["y"],
                             output_interval=1e-3)
    t = res["time"]
    tau = t - 0.1
    chirp = np.where((tau >= 0) & (tau <= 1.0),
                     2.0 * np.sin(2 * np.pi * (tau + 4.0 / 2.0 * tau**2)), 0.0)
    np.testing.assert_allclose(res["y"], np.clip(chirp, -1.0, 1.5), atol=1e-9)


def beam_under_tip_force(F=100.0):
    s = System("beam")
    beam = s.add(st.EulerBernoulliBeam("beam", L=3.0, n_el=30, n_modes=4))
    f = s.add(tr.Force("f"))
    load = s.add(sg.Step("load", height=F, t0=0.0))
    s.connect(load.y, f.f)
    s.connect(f.flange, beam.tip)
    s.add_output("x_tip", beam.tip.s, unit="m")
    return s, beam


def test_beam_settles_to_the_static_deflection_and_rings_at_its_first_mode(export):
    sys_, beam = beam_under_tip_force()
    fmu = export(sys_)
    EI, L = 210e9 * 2.8658e-6, 3.0
    res = hydromech.simulate(fmu, stop_time=1.5, output=["x_tip"], output_interval=1e-3,
                             start_values={"beam.zeta": 0.3})
    # four modes keep almost all of the static flexibility F L^3 / 3 EI
    assert res["x_tip"][-1] == pytest.approx(100.0 * L**3 / (3 * EI), rel=3e-3)
    res = hydromech.simulate(fmu, stop_time=1.0, output=["x_tip"], output_interval=2e-4,
                             start_values={"beam.zeta": 0.0, "beam.f_scale": 1.1})
    # undamped: the tip rings mostly at the first mode, its frequency scaled by f_scale
    spectrum = np.abs(np.fft.rfft(res["x_tip"] - np.mean(res["x_tip"])))
    freqs = np.fft.rfftfreq(len(res["x_tip"]), 2e-4)
    assert freqs[np.argmax(spectrum)] == pytest.approx(1.1 * beam.frequencies[0], abs=1.0)


def filtered_step(num, den):
    s = System("tf")
    src = s.add(sg.Step("src", height=1.0, t0=0.0))
    tf = s.add(sg.TransferFunction("tf", num, den))
    s.connect(src.y, tf.u)
    s.add_output("y", tf.y)
    return s


@pytest.mark.parametrize("num, den", [([400.0], [1.0, 8.0, 400.0]),
                                      ([0.5, 2.0, 300.0], [1.0, 12.0, 200.0, 600.0])])
def test_transfer_function_step_response_matches_scipy(export, num, den):
    res = hydromech.simulate(export(filtered_step(num, den)), stop_time=1.0, output=["y"],
                             output_interval=1e-3, tolerance=1e-10)
    _, ref = scipy.signal.step((num, den), T=res["time"])
    np.testing.assert_allclose(res["y"], ref, atol=1e-6)


def delayed_sine(order=4, T=0.02, f=2.0):
    s = System("delay")
    src = s.add(sg.Sine("src", f=f))
    d = s.add(sg.TransportDelay("d", order=order, T=T))
    s.connect(src.y, d.u)
    s.add_output("y", d.y)
    return s


def test_pade_delay_output_is_the_delayed_sine(export):
    res = hydromech.simulate(export(delayed_sine()), stop_time=1.0, output=["y"],
                             output_interval=1e-3, tolerance=1e-10)
    t = res["time"]
    late = t > 0.3                  # after the start-up transient of the zero initial state
    np.testing.assert_allclose(res["y"][late], np.sin(2 * np.pi * 2.0 * (t[late] - 0.02)),
                               atol=1e-5)


def test_fatigue_profile_in_the_fmu_follows_thesis_eq_2_2(export):
    loads = [0.0, 4e3, -2e3, 6e3]
    s = System("fatigue")
    fp = s.add(sg.FatigueProfile("fp", loads, t_step=0.5))
    s.add_output("F", fp.y, unit="N")
    res = hydromech.simulate(export(s), stop_time=2.0, output=["F"], output_interval=0.01,
                             start_values={"fp.t_step": 0.4})
    t = res["time"]
    i = np.minimum((t // 0.4).astype(int), len(loads) - 2)
    tau = np.clip(t - i * 0.4, 0.0, 0.4)
    F0, F1 = np.array(loads)[i], np.array(loads)[i + 1]
    eq_2_2 = (F1 + F0) / 2 - (F1 - F0) / 2 * np.cos(np.pi * tau / 0.4)
    np.testing.assert_allclose(res["F"], eq_2_2, atol=1e-6)
