"""The DaISy flexible robot arm (../shared/data/real/flexible_robot_arm): reaction torque u ->
arm acceleration y, as a hydromech model of a *rigid* arm (the two lightly damped structural
modes LEFT OUT).

Units and sampling interval are not given: the recording is put on Ts = 1 s per sample, so
frequencies are in cycles/sample (= Hz).  A rigid arm of inertia J driven by the motor
torque, which is minus the measured reaction torque of the structure on the ground, has the
angular acceleration

    J a = -u,      y = a        (a static gain -1/J: the flexible modes are missing)

J defaults to the least-squares static gain of samples 1-512 (-0.254, J = 3.94 in the
recording's scaled units).

What the diagnosis has to find: two structural modes at 0.058 and 0.127 cycles/sample with
damping ratios below 0.01 (ARX(6,7) of SOURCE.md; ARX(4,5): 0.056 / 0.009, 0.127 / 0.004).

Channels: input u [scaled N m] (reaction torque); output y [scaled rad/s2] (acceleration).
"""
import os

import numpy as np

import _playback
from hydromech import System
from hydromech.components import rotational as ro
from hydromech.components import signal as sg
from hydromech.diagnose.recording import Recording

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared",
                    "data", "real", "flexible_robot_arm", "robot_arm.dat")
#: the two modes of SOURCE.md (ARX(6,7)) [cycles/sample]
REFERENCE = dict(f1=0.058, f2=0.127, zeta_max=0.01)
INPUTS, OUTPUTS = ["u"], ["y"]
J_RIGID = 1 / 0.2538


def build(J=J_RIGID) -> System:
    """Rigid arm: y = -u / J.  J [scaled kg m2] inertia (> 0).  Input u; output y."""
    s = System("robot_arm", "DaISy flexible arm modelled as a rigid inertia")
    u = s.add_input("u", unit="N m", description="reaction torque on the ground (scaled)")
    react = s.add(sg.Gain("reaction", k=-1.0))    # torque on the arm = - reaction on the ground
    motor = s.add(ro.Torque("motor"))
    arm = s.add(ro.Inertia("arm", J=J))
    s.connect(u, react.u)
    s.connect(react.y, motor.tau)
    s.connect(motor.flange, arm.flange)
    s.add_output("y", arm.a, unit="rad/s2", description="arm acceleration (scaled)")
    return s


def recording(path=None, t0=None, t1=None) -> Recording:
    """u, y of the 1024 rows on t = 0, 1, 2 ... s (Ts unknown: 1 s per sample).
    t0, t1 [s = samples]: excerpt."""
    path = path or DATA
    d = np.loadtxt(path)
    rec = Recording(np.arange(d.shape[0], dtype=float), {"u": d[:, 0], "y": d[:, 1]}, path,
                    ["Ts not given: 1 s per sample, frequencies in cycles/sample"])
    return _playback.excerpt(rec, t0, t1)


def arx_modes(u, y, na=6, nb=7, nk=0, n=512):
    """Complex pole pairs [(f [cycles/sample], zeta [-])] of ARX(na, nb, nk) by numpy least
    squares on samples 1..n (see _playback.arx_modes)."""
    return _playback.arx_modes(u, y, na, nb, nk, n)


def two_mode_fit(rec: Recording, n=512):
    """Output-error least squares (scipy lsim) of the rigid gain plus two modes,
    y = (k + sum_i (b_i s + c_i) / (s^2 + 2 zeta_i w_i s + w_i^2)) u, w_i = 2 pi f_i, on
    samples 1..n.  Returns dict(f1, zeta1, f2, zeta2 [cycles/sample, -], rel_err [-] =
    std(error) / std(y) on samples n+1..)."""
    import scipy.signal as ss
    from scipy.optimize import least_squares
    t, u, y = rec.time, rec["u"], rec["y"]

    def sim(x):
        out = x[0] * u
        for i in range(2):
            f, z, b, c = x[1 + 4 * i:5 + 4 * i]
            w = 2 * np.pi * f
            out = out + ss.lsim(ss.lti([b, c], [1, 2 * z * w, w * w]), u, t)[1]
        return out

    x0 = [-0.25, 0.058, 0.01, 0.1, 0.0, 0.127, 0.005, 0.1, 0.0]
    lo = [-10, 0.03, 1e-4, -10, -10, 0.1, 1e-4, -10, -10]
    hi = [10, 0.09, 0.2, 10, 10, 0.16, 0.2, 10, 10]
    r = least_squares(lambda x: sim(x)[:n] - y[:n], x0, bounds=(lo, hi))
    x = r.x
    return dict(f1=float(x[1]), zeta1=float(x[2]), f2=float(x[5]), zeta2=float(x[6]),
                rel_err=float(np.std(sim(x)[n:] - y[n:]) / np.std(y[n:])))
