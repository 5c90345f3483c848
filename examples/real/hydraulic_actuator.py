"""The hydraulic robot-arm actuator (../shared/data/real/hydraulic_actuator, Sjöberg et al.
1995): valve opening u -> oil pressure p, as a hydromech model *without* the arm resonance.

Both signals are scaled (no units) and the sampling interval is not given: the recording is
put on Ts = 1 s per sample, so every frequency here is in cycles/sample (= Hz) and every time
constant in samples (= s).  The valve's flow fills the actuator's oil volume, whose
compressibility and leakage make the pressure a first-order lag of the valve opening:

    T p' + p = K u,        (the lightly damped arm mode seen through the oil: LEFT OUT)

K [-] and T [s = samples] default to an output-error least-squares fit of this law on the
estimation half (samples 1-512), as a user would set them: K = -1.71 (p rises when u goes
negative), T = 0.93 samples.

What the diagnosis has to find: a lightly damped pole pair at ~0.035 cycles/sample (ARX(2,2,1)
of SOURCE.md: f 0.035, zeta 0.33; an output-error fit of lag x mode puts it at 0.044,
zeta 0.05; the first transient rings with a period of ~25 samples, 0.04 cycles/sample), and
possibly a dead band / delay at the first valve move (u moves at sample 12, p at 20).

Channels: input u [-] (valve opening); output p [-] (oil pressure).
"""
import os

import numpy as np
from sympy import Eq

import _playback
from hydromech import System
from hydromech.core import Component, Param
from hydromech.diagnose.recording import Recording

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared",
                    "data", "real", "hydraulic_actuator", "actuator.mat")
#: the ARX(2,2,1) pole pair of SOURCE.md [cycles/sample], [-]
REFERENCE = dict(f=0.035, zeta=0.33)
INPUTS, OUTPUTS = ["u"], ["p"]


class PressureLag(Component):
    """Oil pressure of a compressible, leaking actuator volume filled through a valve:
    T p' + p = K u (p, u scaled, no unit).

    Parameters: K [-] static gain (valve flow gain times leakage resistance), T [s] time
    constant (oil volume over bulk modulus times leakage resistance, > 0).
    Ports: u (signal input), y (signal output: p).  Variables: p [-]"""
    K = Param(-1.71, "", "static gain from valve opening to pressure")
    T = Param(0.93, "s", "time constant of the pressure build-up", min=0.0,
              min_inclusive=False)

    def setup(self):
        self.u = self.input("u", "", "valve opening")
        self.y = self.output("y", "", "oil pressure")
        self.p = self.variable("p", "", "oil pressure (scaled)", state_select="prefer")

    def equations(self):
        return [Eq(self.T * self.der(self.p), self.K * self.u.v - self.p),
                Eq(self.y.v, self.p)]


def build(K=-1.71, T=0.93) -> System:
    """First-order (compressibility only) valve-to-pressure model.  Input u; output p."""
    s = System("hydraulic_actuator", "valve opening -> oil pressure, first order, no arm mode")
    u = s.add_input("u", description="valve opening (scaled)")
    lag = s.add(PressureLag("chamber", K=K, T=T))
    s.connect(u, lag.u)
    s.add_output("p", lag.y, description="oil pressure (scaled)")
    return s


def recording(path=None, t0=None, t1=None) -> Recording:
    """u and p (scaled) of the 1024 samples, on t = 0, 1, 2 ... s (Ts unknown: 1 s per
    sample).  The undocumented channel x is left out.  t0, t1 [s = samples]: excerpt."""
    from scipy.io import loadmat
    path = path or DATA
    d = loadmat(path)
    u, p = d["u"].ravel().astype(float), d["p"].ravel().astype(float)
    rec = Recording(np.arange(u.size, dtype=float), {"u": u, "p": p}, path,
                    ["Ts not given: 1 s per sample, frequencies in cycles/sample"])
    return _playback.excerpt(rec, t0, t1)


def arx_modes(u, y, na=2, nb=2, nk=1, n=512):
    """Complex pole pairs [(f [cycles/sample], zeta [-])] of ARX(na, nb, nk) by numpy least
    squares on samples 1..n (see _playback.arx_modes)."""
    return _playback.arx_modes(u, y, na, nb, nk, n)


def lag_and_mode_fit(rec: Recording, n=512):
    """Output-error least squares (scipy lsim) of p = K w^2 / ((T s + 1)(s^2 + 2 zeta w s +
    w^2)) u, w = 2 pi f, on samples 1..n: the first-order model with the arm mode added.
    Returns dict(K, T, f [cycles/sample], zeta, nrmse) (nrmse [-] over the whole record)."""
    import scipy.signal as ss
    from scipy.optimize import least_squares
    t, u, p = rec.time, rec["u"], rec["p"]

    def sim(x):
        K, T, f, z = x
        w = 2 * np.pi * f
        return ss.lsim(ss.lti([K * w * w], np.polymul([T, 1], [1, 2 * z * w, w * w])), u, t)[1]

    r = least_squares(lambda x: sim(x)[:n] - p[:n], [-1.7, 0.9, 0.035, 0.3],
                      bounds=([-50, 0.01, 0.005, 0.001], [50, 200, 0.3, 2]))
    K, T, f, z = r.x
    return dict(K=float(K), T=float(T), f=float(f), zeta=float(z),
                nrmse=float(np.sqrt(np.mean((sim(r.x) - p) ** 2)) / np.std(p)))
