"""The rotational components through the whole pipeline (System -> C -> FMU -> fmpy), against
closed forms: pendulum period and energy, damped torsion oscillator, Coulomb decay."""
import numpy as np
import pytest

import hydromech
from hydromech import ModelError, System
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
