"""State events: located roots against closed-form event times and trajectories."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from scipy.optimize import brentq

# zone ball (models/zone_ball.c): free fall from H0 into a zone below H_ZONE with extra upward
# acceleration A_UP
G, A_UP, H_ZONE, H0 = 9.81, 30.0, 1.0, 3.0


def zone_ball_exact(t: float) -> tuple[float, float]:
    """(h [m], v [m/s]) of the ball: parabolic arcs alternating above and inside the zone."""
    t1 = math.sqrt(2 * (H0 - H_ZONE) / G)
    speed = G * t1
    net = A_UP - G
    t_in, t_out = 2 * speed / net, 2 * speed / G
    if t < t1:
        return H0 - G * t * t / 2, -G * t
    tau = (t - t1) % (t_in + t_out)
    if tau < t_in:
        return H_ZONE - speed * tau + net * tau * tau / 2, -speed + net * tau
    tau -= t_in
    return H_ZONE + speed * tau - G * tau * tau / 2, speed - G * tau


def zone_ball_event_times(t_end: float) -> list[float]:
    t1 = math.sqrt(2 * (H0 - H_ZONE) / G)
    speed = G * t1
    times, k = [t1], 0
    while True:
        nxt = times[-1] + (2 * speed / (A_UP - G) if k % 2 == 0 else 2 * speed / G)
        if nxt > t_end:
            return times
        times.append(nxt)
        k += 1


def test_co_simulation_locates_zone_crossings_to_1e_8_s(zone_ball_fmu, instance):
    """A crossing found dt late leaves a velocity error a_up dt (the zone's acceleration is
    missing for dt), so the velocity error bounds the event time error.  The motion is
    piecewise quadratic, which Rodas4 and the Hermite interpolant reproduce exactly."""
    r = simulate_fmu(str(zone_ball_fmu), fmi_type="CoSimulation", stop_time=6.0,
                     output_interval=1e-3, relative_tolerance=1e-8)
    exact = np.array([zone_ball_exact(t) for t in r["time"]])
    assert len(zone_ball_event_times(6.0)) == 6
    assert np.max(np.abs(r["v"] - exact[:, 1])) / A_UP < 1e-8
    assert np.max(np.abs(r["h"] - exact[:, 0])) < 1e-8


def test_co_simulation_counts_each_crossing_once(zone_ball_fmu, instance):
    inst = instance(zone_ball_fmu, "CS")
    inst.fmu.setupExperiment(tolerance=1e-8, startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    t, dt = 0.0, 0.25    # several crossings per communication step are fine too
    while t < 6.0 - 1e-12:
        inst.fmu.doStep(t, dt)
        t += dt
    steps, rejected, events = inst.stats()
    assert events == len(zone_ball_event_times(6.0))
    assert steps < 200
    h, v = inst.get("h", "v")
    assert abs(v - zone_ball_exact(6.0)[1]) < A_UP * 1e-8


def test_model_exchange_reports_events_at_the_crossings(zone_ball_fmu):
    """fmpy records the outputs twice at each event; CVode finds the roots, our runtime switches
    the modes in fmi2NewDiscreteStates."""
    r = simulate_fmu(str(zone_ball_fmu), fmi_type="ModelExchange", stop_time=6.0,
                     output_interval=1e-3, relative_tolerance=1e-10)
    t = r["time"]
    event_times = t[1:][np.diff(t) == 0]
    expected = zone_ball_event_times(6.0)
    assert len(event_times) == len(expected)
    assert np.max(np.abs(event_times - expected)) < 1e-7
    exact = np.array([zone_ball_exact(x) for x in t])
    assert np.max(np.abs(r["v"] - exact[:, 1])) < 1e-6


# stiff stop (models/stiff_stop.c): mass dropped from X0 onto a spring-damper stop
M, K, DAMP, X0 = 1.0, 1e7, 200.0, 0.05


def stiff_stop_exact():
    """Closed form of drop, contact and rebound: returns x(t) [m] and the contact end time."""
    t_contact = math.sqrt(2 * X0 / G)
    speed = G * t_contact
    w0 = math.sqrt(K / M)
    zeta = DAMP / (2 * math.sqrt(K * M))
    wd = w0 * math.sqrt(1 - zeta**2)
    sigma = zeta * w0
    x_static = -M * G / K
    a = -x_static
    b = (-speed + sigma * a) / wd

    def x_contact(tau):
        return x_static + math.exp(-sigma * tau) * (a * math.cos(wd * tau) + b * math.sin(wd * tau))

    def v_contact(tau):
        return math.exp(-sigma * tau) * ((-sigma * a + wd * b) * math.cos(wd * tau)
                                         - (sigma * b + wd * a) * math.sin(wd * tau))

    tau_end = brentq(x_contact, 0.5 * math.pi / wd, 1.5 * math.pi / wd, xtol=1e-16)
    t_leave = t_contact + tau_end
    rebound = v_contact(tau_end)

    def x(t):
        if t < t_contact:
            return X0 - G * t * t / 2
        if t < t_leave:
            return x_contact(t - t_contact)
        return rebound * (t - t_leave) - G * (t - t_leave) ** 2 / 2
    return x, t_leave, rebound


def test_mass_rebounds_from_stiff_stop_as_the_closed_form(stiff_stop_fmu):
    """Contact lasts ~1 ms against a flight of ~0.1 s; the solver must find both ends of the
    contact and follow the 500 Hz contact oscillation in between."""
    x, t_leave, rebound = stiff_stop_exact()
    t_end = t_leave + 0.99 * 2 * rebound / G          # just before the second impact
    r = simulate_fmu(str(stiff_stop_fmu), fmi_type="CoSimulation", stop_time=t_end,
                     output_interval=1e-4, relative_tolerance=1e-8)
    exact = np.array([x(t) for t in r["time"]])
    assert np.max(np.abs(r["x"] - exact)) < 1e-7 * X0
    # the apex of the rebound flight, v_r^2 / (2 g): restitution from the damping
    assert abs(np.max(r["x"][r["time"] > t_leave]) - rebound**2 / (2 * G)) < 1e-6 * X0


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_contact_force_is_zero_in_flight_and_pushes_in_contact(stiff_stop_fmu, fmi_type):
    x, t_leave, _ = stiff_stop_exact()
    r = simulate_fmu(str(stiff_stop_fmu), fmi_type=fmi_type, stop_time=t_leave + 0.01,
                     output_interval=1e-5, relative_tolerance=1e-8)
    in_flight = r["x"] > 1e-9
    assert np.all(r["stop.f"][in_flight] == 0.0)
    # peak of a lightly damped impact: impact speed times sqrt(k m)
    peak = math.sqrt(2 * G * X0) * math.sqrt(K * M)
    assert 0.9 * peak < np.max(r["stop.f"]) < peak
