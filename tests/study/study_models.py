"""Small systems for the study tests, and the functions the studies call.

The metric and experiment functions live here, at module level, so that worker processes
(spawned locally or on Dask) can import them by name."""
import os
import time

import numpy as np

from hydromech import System
from hydromech.components import signal as sg
from hydromech.components import translational as tr


def mass_spring_damper(m=2.0, c=800.0, d=4.0, x0=0.01):
    """Mass m [kg] on a spring c [N/m] and damper d [N s/m], released from x0 [m], pushed by
    the input force ``F`` [N].  Output x [m]."""
    s = System("msd", "mass-spring-damper released from x0, force input F")
    F_in = s.add_input("F", unit="N", description="force on the mass")
    mass = s.add(tr.Mass("m", m=m, s0=x0))
    k = s.add(tr.Spring("k", c=c))
    dmp = s.add(tr.Damper("d", d=d))
    fx = s.add(tr.Fixed("fx"))
    push = s.add(tr.Force("push"))
    s.connect(F_in, push.f)
    s.connect(mass.flange, k.flange_b, dmp.flange_b, push.flange)
    s.connect(fx.flange, k.flange_a, dmp.flange_a)
    s.add_output("x", mass.s, unit="m", description="position of the mass")
    return s


def servo(m=2.0, c=800.0, d=40.0, k_s=50.0):
    """A mass-spring-damper positioned by the thesis controller: reference [V] -> controller ->
    force [N] = 1 N/V times the controller output (the unit gain ``amp``, so that the units
    agree) -> mass; feedback k_s [V/m] times the position.  Open loop (controller output -> x):
    1 / (m s^2 + d s + c)."""
    s = System("servo", "mass-spring-damper under the thesis controller")
    ref = s.add_input("reference", unit="V")
    mass = s.add(tr.Mass("m", m=m))
    k = s.add(tr.Spring("k", c=c))
    dmp = s.add(tr.Damper("d", d=d))
    fx = s.add(tr.Fixed("fx"))
    push = s.add(tr.Force("push"))
    pos = s.add(tr.PositionSensor("pos"))
    gain = s.add(sg.Gain("K_s", k=k_s))
    ctrl = s.add(sg.ThesisController("ctrl", error_input=False, K_p=1.0, K_i=0.5, K_d=0.0))
    amp = s.add(sg.Gain("amp", k=1.0))
    s.connect(mass.flange, k.flange_b, dmp.flange_b, push.flange, pos.flange)
    s.connect(fx.flange, k.flange_a, dmp.flange_a)
    s.connect(pos.y, gain.u)
    s.connect(gain.y, ctrl.u_m)
    s.connect(ref, ctrl.u_s)
    s.connect(ctrl.y, amp.u)
    s.connect(amp.y, push.f)
    s.add_output("x", mass.s, unit="m")
    s.add_output("u_valve", ctrl.y.v, unit="V")
    return s


# ---- metrics and experiments -------------------------------------------------------------

def x_peak(run):
    """Largest |x| [m] of the run."""
    return float(np.max(np.abs(run["x"])))


def x_final(run):
    return float(run["x"][-1])


def peak_and_time(run):
    i = int(np.argmax(np.abs(run["x"])))
    return {"peak": float(abs(run["x"][i])), "t_peak": float(run.time[i])}


def fails_for_heavy_masses(run):
    """Raises for m > 2.5 kg (a metric that fails on some points)."""
    if run.point["m.m"] > 2.5:
        raise ValueError(f"no metric for m = {run.point['m.m']} kg")
    return x_final(run)


def step_force(point):
    """Study variable F0 [N]: a constant force from t = 0, for stop_time [s] = t_end."""
    t = np.array([0.0, point["t_end"]])
    inp = np.zeros(2, dtype=[("time", float), ("F", float)])
    inp["time"], inp["F"] = t, point["F0"]
    return {"input": inp, "stop_time": point["t_end"]}


def slow_logged_x_final(run):
    """x_final, slowly (0.15 s), logging the point's key to $HM_STUDY_LOG: lets a test see
    which points were computed in which process."""
    from hydromech.study import point_key
    time.sleep(0.15)
    with open(os.environ["HM_STUDY_LOG"], "a") as fh:
        fh.write(f"{os.environ.get('HM_STUDY_PHASE', '?')} {point_key(run.point)}\n")
    return x_final(run)


def crash_for_heavy_masses(run):
    """Kills its own worker process (as a segfault in an FMU would) for m > 2.5 kg."""
    if run.point["m.m"] > 2.5:
        os._exit(3)
    return x_final(run)


def no_simulation(point):
    """An experiment that runs no time simulation (metrics see run.result = None)."""
    return None


def natural_frequency(run):
    """Undamped natural frequency [Hz] of the linearised FMU at the run's start values."""
    from hydromech.analysis import linearise
    f, _ = linearise(run.fmu, start_values=run.start_values).eig(oscillatory_only=True)
    return float(f[0])
