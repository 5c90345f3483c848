"""The rotational components through the whole pipeline (System -> C -> FMU -> fmpy), against
closed forms: pendulum period and energy, damped torsion oscillator, Coulomb decay; the ideal
gear's torque ratio and energy balance, the backlash gear's gap and static contact, the
hydraulic motor's Q / D speed, D dp stall torque and leakage, the rotary actuator's hydraulic
natural frequency."""
import numpy as np
import pytest

import hydromech
from hydromech import ModelError, System
from hydromech.analysis import linearise
from hydromech.components import hydraulic as hy
from hydromech.components import power_unit as pu
from hydromech.components import rotational as ro
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from component_helpers import evaluate, value

M, L, G = 0.49, 0.1, 9.80665


def pendulum(J, phi0):
    s = System("pendulum")
    body = s.add(ro.Inertia("body", J=J, phi0=phi0))
    grav = s.add(ro.Pendulum("grav", m=M, l=L, g=G))
    s.connect(body.flange, grav.flange)
    s.add_output("phi", body.phi, unit="rad")
    s.add_output("w", body.w, unit="rad/s")
    return s


def crossings(t, x):
    """Times [s] of the upward zero crossings of x, linearly interpolated."""
    k = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    return t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])


def test_small_angle_pendulum_period_is_2_pi_sqrt_J_over_m_g_l(export):
    J = M * L**2 + 0.00164
    fmu = export(pendulum(J, 0.01))
    res = hydromech.simulate(fmu, stop_time=4.0, output=["phi"], output_interval=1e-3,
                             tolerance=1e-9)
    period = np.mean(np.diff(crossings(res["time"], res["phi"])))
    assert period == pytest.approx(2 * np.pi * np.sqrt(J / (M * G * L)), rel=5e-3)


def test_undamped_pendulum_keeps_its_energy_at_large_amplitude(export):
    J = M * L**2
    fmu = export(pendulum(J, 2.5))          # 143 degrees: far from the linear range
    res = hydromech.simulate(fmu, stop_time=3.0, output=["phi", "w"], output_interval=1e-3,
                             tolerance=1e-10)
    energy = 0.5 * J * res["w"]**2 + M * G * L * (1 - np.cos(res["phi"]))
    e0 = M * G * L * (1 - np.cos(2.5))
    assert np.max(np.abs(energy - e0)) < 1e-5 * e0
    assert np.min(res["phi"]) == pytest.approx(-2.5, abs=1e-4)


def test_damped_torsion_oscillator_follows_the_analytic_decay(export):
    J, c, d, phi0 = 0.02, 8.0, 0.04, 0.3
    s = System("torsion")
    body = s.add(ro.Inertia("body", J=J, phi0=phi0))
    spring = s.add(ro.RotationalSpring("spring", c=c))
    damper = s.add(ro.RotationalDamper("damper", d=d))
    ground = s.add(ro.Fixed("ground"))
    s.connect(ground.flange, spring.flange_a, damper.flange_a)
    s.connect(body.flange, spring.flange_b, damper.flange_b)
    s.add_output("phi", body.phi, unit="rad")
    fmu = export(s)
    res = hydromech.simulate(fmu, stop_time=3.0, output=["phi"], output_interval=1e-3,
                             tolerance=1e-10)
    wn, zeta = np.sqrt(c / J), d / (2 * np.sqrt(c * J))
    wd, t = wn * np.sqrt(1 - zeta**2), res["time"]
    exact = phi0 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    assert np.max(np.abs(res["phi"] - exact)) < 1e-5 * phi0


def test_coulomb_friction_takes_2_tau_c_over_c_off_every_half_swing(export):
    """Spring-inertia with pure Coulomb friction: each half period (pi sqrt(J/c)) the
    amplitude falls by exactly 2 tau_c / c (the classic linear decay)."""
    J, c, tau_c, phi0 = 0.01, 2.0, 0.02, 0.2
    s = System("coulomb")
    body = s.add(ro.Inertia("body", J=J, phi0=phi0))
    spring = s.add(ro.RotationalSpring("spring", c=c))
    fr = s.add(ro.CoulombFriction("fr", tau_c_pos=tau_c, tau_c_neg=tau_c, w_th=1e-5))
    ground = s.add(ro.Fixed("ground"))
    s.connect(ground.flange, spring.flange_a, fr.flange_a)
    s.connect(body.flange, spring.flange_b, fr.flange_b)
    s.add_output("phi", body.phi, unit="rad")
    fmu = export(s)
    half = np.pi * np.sqrt(J / c)
    res = hydromech.simulate(fmu, stop_time=4 * half, output=["phi"], output_interval=1e-5,
                             tolerance=1e-9)
    t, phi = res["time"], res["phi"]
    peaks = [np.max(np.abs(phi[(t > (k - 0.5) * half) & (t < (k + 0.5) * half)]))
             for k in (1, 2, 3)]
    drops = -np.diff([phi0] + peaks)
    assert drops == pytest.approx(2 * tau_c / c, rel=5e-3)
    # the extremes alternate in sign: a free swing, not a creep
    assert phi[np.argmin(np.abs(t - half))] < 0 < phi[np.argmin(np.abs(t - 2 * half))]


def test_torque_source_accelerates_an_inertia_and_the_sensors_read_it(export):
    J, T = 0.5, 0.2
    s = System("spin")
    src = s.add(sg.Constant("T", k=T))
    drive = s.add(ro.Torque("drive"))
    meter = s.add(ro.TorqueSensor("meter"))
    body = s.add(ro.Inertia("body", J=J))
    angle, speed = s.add(ro.AngleSensor("angle")), s.add(ro.SpeedSensor("speed"))
    s.connect(src.y, drive.tau)
    s.connect(drive.flange, meter.flange_a)
    s.connect(meter.flange_b, body.flange, angle.flange, speed.flange)
    s.add_output("phi", angle.y, unit="rad")
    s.add_output("w", speed.y, unit="rad/s")
    s.add_output("tau", meter.y, unit="N m")
    fmu = export(s)
    res = hydromech.simulate(fmu, stop_time=2.0, output=["phi", "w", "tau"],
                             output_interval=0.01, tolerance=1e-9)
    t = res["time"]
    assert res["phi"] == pytest.approx(T * t**2 / (2 * J), abs=1e-7)
    assert res["w"] == pytest.approx(T * t / J, abs=1e-7)
    assert res["tau"] == pytest.approx(np.full(t.size, T), abs=1e-9)


@pytest.mark.parametrize("w, expected", [(0.5, 0.03 + 0.01 * 0.5), (-0.5, -0.02 - 0.005),
                                         (5e-4, 0.5 * (0.03 + 1e-5)),
                                         (-5e-4, -0.5 * (0.02 + 1e-5)), (0.0, 0.0)])
def test_rotational_coulomb_law_is_the_translational_one_with_torques(w, expected):
    fr = ro.CoulombFriction("fr", tau_c_pos=0.03, tau_c_neg=0.02, d_v=0.01, w_th=1e-3)
    known = evaluate(fr, {"der(fr.phi_rel)": w})
    assert value(known, "fr.tau") == pytest.approx(expected, rel=1e-12, abs=1e-15)
    lin = tr.CoulombFriction("lin", F_c_pos=0.03, F_c_neg=0.02, F_v=0.01, v_th=1e-3)
    assert value(evaluate(lin, {"der(lin.s_rel)": w}), "lin.f") == pytest.approx(
        value(known, "fr.tau"), rel=1e-12, abs=1e-15)


def test_pendulum_gravity_torque_and_its_offset():
    p = ro.Pendulum("p", m=M, l=L, phi_offset=0.02)
    known = evaluate(p, {"p.flange.phi": 0.5})
    assert value(known, "p.T") == pytest.approx(-M * G * L * np.sin(0.52), rel=1e-12)
    assert value(known, "p.flange.tau") == pytest.approx(M * G * L * np.sin(0.52), rel=1e-12)


def test_rotational_and_translational_flanges_do_not_connect():
    s = System("mixed")
    body = s.add(ro.Inertia("body"))
    mass = s.add(tr.Mass("mass"))
    with pytest.raises(ModelError, match="incompatible domains"):
        s.connect(body.flange, mass.flange)


def test_inertia_refuses_a_non_positive_moment_of_inertia():
    with pytest.raises(ModelError):
        ro.Inertia("body", J=0.0)


# ---- gears --------------------------------------------------------------------------------
def test_ideal_gear_reflects_the_output_inertia_and_conserves_energy(export):
    """A torque T on the input inertia J_a driving J_b through the ratio r: the input
    accelerates at T / (J_a + J_b / r^2), the output torque is r times what enters the gear,
    and the work T phi_a equals the kinetic energy of both inertias."""
    J_a, J_b, r, T = 0.01, 0.4, 4.0, 0.5
    s = System("gear")
    src = s.add(sg.Constant("T", k=T))
    drive = s.add(ro.Torque("drive"))
    inp = s.add(ro.Inertia("inp", J=J_a))
    gear = s.add(ro.IdealGear("gear", ratio=r))
    meter = s.add(ro.TorqueSensor("meter"))
    out = s.add(ro.Inertia("out", J=J_b))
    s.connect(src.y, drive.tau)
    s.connect(drive.flange, inp.flange, gear.flange_a)
    s.connect(gear.flange_b, meter.flange_a)
    s.connect(meter.flange_b, out.flange)
    s.add_output("phi_a", inp.phi, unit="rad")
    s.add_output("w_a", inp.w, unit="rad/s")
    s.add_output("w_b", out.w, unit="rad/s")
    s.add_output("tau_b", meter.y, unit="N m")
    res = hydromech.simulate(export(s), stop_time=1.0, output=["phi_a", "w_a", "w_b", "tau_b"],
                             output_interval=0.01, tolerance=1e-10)
    t = res["time"]
    a_a = T / (J_a + J_b / r**2)
    assert res["w_a"] == pytest.approx(a_a * t, rel=1e-8, abs=1e-10)
    assert res["w_b"] == pytest.approx(res["w_a"] / r, rel=1e-8, abs=1e-10)
    # torque ratio: the output gets r times the input torque left after accelerating J_a
    assert res["tau_b"] == pytest.approx(np.full(t.size, r * (T - J_a * a_a)), rel=1e-8)
    energy = 0.5 * J_a * res["w_a"]**2 + 0.5 * J_b * res["w_b"]**2
    assert energy == pytest.approx(T * res["phi_a"], rel=1e-8, abs=1e-12)


def test_ideal_gear_torque_and_angle_laws():
    gear = ro.IdealGear("gear", ratio=3.0)
    known = evaluate(gear, {"gear.flange_b.phi": 0.2, "gear.flange_a.tau": 1.5})
    assert value(known, "gear.flange_a.phi") == pytest.approx(0.6, rel=1e-12)
    assert value(known, "gear.flange_b.tau") == pytest.approx(-4.5, rel=1e-12)
    with pytest.raises(ModelError, match="parameter ratio = 0 must be > 0"):
        ro.IdealGear("gear", ratio=0.0)


@pytest.mark.parametrize("phi_rel, w_rel, expected", [
    (0.0, 0.3, 0.0), (0.9e-3, -2.0, 0.0), (-0.9e-3, 5.0, 0.0),          # inside the gap
    (1.5e-3, 0.0, 1e5 * 0.5e-3), (1.5e-3, 0.01, 1e5 * 0.5e-3 + 20.0 * 0.01),
    (-1.2e-3, -0.02, 1e5 * (-0.2e-3) - 20.0 * 0.02)])
def test_backlash_gear_passes_no_torque_inside_its_gap_and_the_contact_law_beyond(
        phi_rel, w_rel, expected):
    gear = ro.GearWithBacklash("gear", ratio=2.5, b=2e-3, c=1e5, d=20.0)
    known = evaluate(gear, {"gear.phi_rel": phi_rel, "gear.w_rel": w_rel,
                            "gear.flange_a.phi": 0.0})
    assert value(known, "gear.tau") == pytest.approx(expected, rel=1e-12, abs=0.0)
    assert value(known, "gear.flange_b.tau") == pytest.approx(expected, rel=1e-12, abs=0.0)
    assert value(known, "gear.flange_a.tau") == pytest.approx(-expected / 2.5, rel=1e-12,
                                                              abs=0.0)


def test_backlash_gear_coasts_through_its_gap_then_engages(export):
    """The input spins at w0 with the output at rest and the teeth centred: nothing passes
    until the input has turned r b/2, at t_c = r b / (2 w0); then the output is dragged along."""
    J_a, J_b, r, b, w0 = 0.01, 0.05, 2.0, 4e-3, 1.0
    s = System("backlash_coast")
    inp = s.add(ro.Inertia("inp", J=J_a, w0=w0))
    gear = s.add(ro.GearWithBacklash("gear", ratio=r, b=b, c=2e3, d=0.5))
    out = s.add(ro.Inertia("out", J=J_b))
    s.connect(inp.flange, gear.flange_a)
    s.connect(gear.flange_b, out.flange)
    s.add_output("w_a", inp.w, unit="rad/s")
    s.add_output("w_b", out.w, unit="rad/s")
    s.add_output("tau", gear.tau, unit="N m")
    res = hydromech.simulate(export(s), stop_time=0.1, output=["w_a", "w_b", "tau"],
                             output_interval=1e-4, tolerance=1e-10)
    t = res["time"]
    t_c = r * b / (2 * w0)
    free = t < t_c * (1 - 1e-6)
    assert np.all(res["tau"][free] == 0.0)
    assert np.all(res["w_a"][free] == w0) and np.all(res["w_b"][free] == 0.0)
    # engaged: the output moves, and the angular momentum seen from the input,
    # J_a w_a + (J_b / r^2) (r w_b), is conserved through the contact (no torque on the ground)
    late = t > 2 * t_c
    assert np.all(res["w_b"][late] > 0.0)
    momentum = J_a * res["w_a"] + J_b * res["w_b"] / r
    assert momentum == pytest.approx(np.full(t.size, J_a * w0), rel=1e-7)


def test_backlash_gear_holds_a_static_load_at_its_closed_form_angles(export):
    """A torque T on the input against a torsion spring c_s on the output: at rest the spring
    carries r T, the teeth are in contact r T / c beyond the half gap, and the input angle is
    phi_a = r (r T / c_s + b / 2 + r T / c)."""
    J_a, J_b, r, b, c, c_s, T = 0.002, 0.01, 3.0, 2e-3, 4e3, 50.0, 0.2
    s = System("backlash_static")
    src = s.add(sg.Constant("T", k=T))
    drive = s.add(ro.Torque("drive"))
    inp = s.add(ro.Inertia("inp", J=J_a))
    gear = s.add(ro.GearWithBacklash("gear", ratio=r, b=b, c=c, d=2.0))
    out = s.add(ro.Inertia("out", J=J_b))
    spring = s.add(ro.RotationalSpringDamper("spring", c=c_s, d=0.5))
    ground = s.add(ro.Fixed("ground"))
    s.connect(src.y, drive.tau)
    s.connect(drive.flange, inp.flange, gear.flange_a)
    s.connect(gear.flange_b, out.flange, spring.flange_b)
    s.connect(spring.flange_a, ground.flange)
    s.add_output("phi_a", inp.phi, unit="rad")
    s.add_output("phi_b", out.phi, unit="rad")
    s.add_output("tau", gear.tau, unit="N m")
    res = hydromech.simulate(export(s), stop_time=3.0, output=["phi_a", "phi_b", "tau"],
                             output_interval=1e-3, tolerance=1e-10)
    assert res["tau"][-1] == pytest.approx(-r * T, rel=1e-6)
    assert res["phi_b"][-1] == pytest.approx(r * T / c_s, rel=1e-6)
    assert res["phi_a"][-1] == pytest.approx(r * (r * T / c_s + b / 2 + r * T / c), rel=1e-6)


def test_backlash_rebounds_elastically_off_a_fixed_flank_at_its_closed_form_times(export):
    """An inertia J spinning at w0 from the centre of a Backlash b to a fixed flange, d = 0:
    free flight to the flank at t_1 = b / (2 w0), a half period pi sqrt(J/c) of the contact
    with the deepest penetration w0 sqrt(J/c), then back out at -w0 (energy conserved)."""
    J, b, c, w0 = 0.01, 0.2, 100.0, 1.0
    s = System("backlash_rebound")
    ground = s.add(ro.Fixed("ground"))
    gap = s.add(ro.Backlash("gap", b=b, c=c, d=0.0))
    body = s.add(ro.Inertia("body", J=J, w0=w0))
    s.connect(ground.flange, gap.flange_a)
    s.connect(gap.flange_b, body.flange)
    s.add_output("phi", body.phi, unit="rad")
    s.add_output("w", body.w, unit="rad/s")
    s.add_output("tau", gap.tau, unit="N m")
    res = hydromech.simulate(export(s), stop_time=0.3, output=["phi", "w", "tau"],
                             output_interval=1e-4, tolerance=1e-10)
    t, phi, w = res["time"], res["phi"], res["w"]
    t_1, t_c = b / (2 * w0), np.pi * np.sqrt(J / c)
    free = t < t_1 * (1 - 1e-6)
    assert np.all(res["tau"][free] == 0.0)
    assert phi[free] == pytest.approx(w0 * t[free], rel=1e-9, abs=1e-12)
    assert phi.max() == pytest.approx(b / 2 + w0 * np.sqrt(J / c), rel=1e-6)
    out = t > (t_1 + t_c) * (1 + 1e-3)
    assert w[out] == pytest.approx(np.full(out.sum(), -w0), rel=1e-6)
    assert phi[out] == pytest.approx(b / 2 - w0 * (t[out] - t_1 - t_c), rel=1e-6, abs=1e-8)


# ---- hydraulic motor and rotary actuator --------------------------------------------------
def motor_rig(name, Q, p_T=30e5, J=1e-5, V=1e-5, **motor):
    """A flow source Q (an ideal pump) into a small volume on the motor's port A, port B to
    the tank (at p_T: high enough that the start-up swing stays above vacuum), the shaft on
    an inertia J and nothing else."""
    s = System(name)
    tank = s.add(hy.Tank("tank", p=p_T))
    pump = s.add(pu.Pump("pump", D=10e-6))
    speed = s.add(sg.Constant("speed", k=Q * 2 * np.pi / 10e-6))
    vol = s.add(hy.Volume("vol", V=V, p0=p_T))
    mot = s.add(ro.RotaryHydraulicMotor("mot", **motor))
    shaft = s.add(ro.Inertia("shaft", J=J))
    s.connect(speed.y, pump.w_in)
    s.connect(tank.port, pump.port_a, mot.port_B)
    s.connect(pump.port_b, vol.port, mot.port_A)
    s.connect(mot.flange, shaft.flange)
    s.add_output("w", shaft.w, unit="rad/s", nominal=10.0)
    s.add_output("p", vol.p, unit="Pa", nominal=1e7)
    s.add_output("q_leak", mot.q_leak, unit="m3/s", nominal=1e-6)
    return s


Q_MOTOR, D_MOTOR = 5e-3 / 60, 1.6e-6       # 5 l/min into 10 cm3/rev


def test_lossless_unloaded_motor_swings_about_Q_over_D_at_its_hydraulic_frequency(export):
    """Started at rest, the oil column V and the inertia J make an undamped LC pair:
    w = Q/D (1 - cos w_n t), p - p_T = J Q w_n / D^2 sin w_n t, w_n^2 = E D^2 / (V J)."""
    Q, D, J, V, E, p_T = Q_MOTOR, D_MOTOR, 1e-5, 1e-5, 1.295e9, 30e5
    s = motor_rig("motor_lc", Q, p_T=p_T, J=J, V=V, D=D)
    res = hydromech.simulate(export(s), stop_time=0.02, output=["w", "p"],
                             output_interval=1e-5, tolerance=1e-10)
    t, w_n = res["time"], np.sqrt(E * D**2 / (V * J))
    assert res["w"] == pytest.approx(Q / D * (1 - np.cos(w_n * t)), abs=1e-5 * Q / D)
    amp = J * Q * w_n / D**2
    assert res["p"] - p_T == pytest.approx(amp * np.sin(w_n * t), abs=1e-5 * amp)
    period = t > t[-1] - 2 * np.pi / w_n
    assert np.mean(res["w"][period]) == pytest.approx(Q / D, rel=2e-2)


def test_unloaded_motor_with_losses_settles_at_its_closed_form_speed(export):
    """Steady: eta_m D dp = d_v w and Q = D w + C_leak dp, so w = Q / (D + C_leak d_v /
    (eta_m D)); the leakage is C_leak dp and the volumetric efficiency below one."""
    Q, D, C_leak, d_v, eta_m = Q_MOTOR, D_MOTOR, 2e-13, 1e-2, 0.9
    s = motor_rig("motor_free", Q, D=D, C_leak=C_leak, d_v=d_v, eta_m=eta_m)
    res = hydromech.simulate(export(s), stop_time=0.5, output=["w", "p", "q_leak"],
                             output_interval=1e-3, tolerance=1e-10)
    w, p = res["w"][-1], res["p"][-1] - 30e5        # dp over the motor, B at the tank
    assert w == pytest.approx(Q / (D + C_leak * d_v / (eta_m * D)), rel=1e-6)
    assert w < Q / D * (1 - 5e-4)               # the losses are visible: 8.7e-4 below Q/D
    assert p == pytest.approx(d_v * w / (eta_m * D), rel=1e-6)
    assert res["q_leak"][-1] == pytest.approx(C_leak * p, rel=1e-9)
    assert res["q_leak"][-1] + D * w == pytest.approx(Q, rel=1e-6)


def test_stalled_hydraulic_motor_holds_D_dp_and_leaks_C_leak_dp(export):
    D, dp, C_leak, eta_m = 1.6e-6, 150e5, 3e-13, 0.92
    s = System("motor_stall")
    sup, tank = s.add(hy.PressureSource("sup", p=dp)), s.add(hy.Tank("tank"))
    mot = s.add(ro.RotaryHydraulicMotor("mot", D=D, C_leak=C_leak, eta_m=eta_m))
    meter = s.add(ro.TorqueSensor("meter"))
    ground = s.add(ro.Fixed("ground"))
    s.connect(sup.port, mot.port_A)
    s.connect(tank.port, mot.port_B)
    s.connect(mot.flange, meter.flange_a)
    s.connect(meter.flange_b, ground.flange)
    s.add_output("tau", meter.y, unit="N m")
    s.add_output("q_A", mot.port_A.q, unit="m3/s", nominal=1e-6)
    res = hydromech.simulate(export(s), stop_time=0.1, output=["tau", "q_A"],
                             output_interval=1e-2, tolerance=1e-10)
    assert res["tau"] == pytest.approx(np.full(res["time"].size, eta_m * D * dp), rel=1e-12)
    assert res["q_A"] == pytest.approx(np.full(res["time"].size, C_leak * dp), rel=1e-12)


def test_blocked_rotary_actuator_rings_at_its_hydraulic_natural_frequency():
    """Ports blocked at the centre: the hydraulic spring 2 D^2 E / V_0 on the inertia J."""
    D, V_0, E, J = 2e-5, 1e-4, 1.295e9, 0.05
    s = System("vane")
    act = s.add(ro.RotaryActuator("act", D=D, V_0=V_0, E=E, p_A0=50e5, p_B0=50e5))
    body = s.add(ro.Inertia("body", J=J))
    s.connect(act.flange, body.flange)
    s.add_output("phi", body.phi, unit="rad")
    f, zeta = linearise(s).eig(oscillatory_only=True)
    assert f[0] == pytest.approx(np.sqrt(2 * D**2 * E / V_0 / J) / (2 * np.pi), rel=1e-9)
    assert zeta[0] == pytest.approx(0.0, abs=1e-9)


def test_rotary_actuator_torque_stops_and_leakage_laws():
    act = ro.RotaryActuator("act", D=2e-5, V_0=1e-4, phi_max=2.0, K_stop=1e6, D_stop=50.0,
                            C_leak=1e-13)
    known = evaluate(act, {"act.flange.phi": 2.01, "der(act.phi)": 0.1,
                           "act.p_A": 80e5, "act.p_B": 20e5, "act.port_A.q": 0.0,
                           "act.port_B.q": 0.0})
    T_stop = -1e6 * 0.01 - 50.0 * 0.1
    assert value(known, "act.T_stop") == pytest.approx(T_stop, rel=1e-12)
    assert value(known, "act.flange.tau") == pytest.approx(-(60e5 * 2e-5 + T_stop), rel=1e-12)
    assert value(known, "act.q_leak") == pytest.approx(1e-13 * 60e5, rel=1e-12)
    assert value(known, "der(act.p_A)") == pytest.approx(
        1.295e9 / (1e-4 + 2e-5 * 2.01) * (-2e-5 * 0.1 - 6e-7), rel=1e-12)
    with pytest.raises(ModelError, match="V_0 = 1e-05 m3 must exceed D phi_max = 4e-05 m3"):
        ro.RotaryActuator("act", D=2e-5, V_0=1e-5, phi_max=2.0)
