"""The EMPS positioning system (../shared/data/real/emps, Janot et al. 2019): the model is
examples/emps_model.py (closed loop, viscous friction only, the Coulomb friction LEFT OUT);
this file adds the recording loader of examples/real.

What the diagnosis has to find: Coulomb friction, Fc = 20.39 N (symmetric IDIM-LS), or
Fc+ 20.14 / Fc- 20.63 N (asymmetric), with Fv 203.5 N s/m.

Channels (SI): input qg [m] (reference position); outputs qm [m] (motor position, load side),
vir [V] (controller output; the motor force is gtau vir).
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from emps_model import FV, GTAU, KP, KV, M, build  # noqa: E402,F401

import _playback
from hydromech.diagnose.recording import Recording  # noqa: E402

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared",
                    "data", "real", "emps")
REFERENCE = dict(M=95.1089, Fv=203.5034, Fc=20.3935, offset=-3.1648)
INPUTS, OUTPUTS = ["qg"], ["qm", "vir"]


def recording(path=None, t0=None, t1=None, pulses=False) -> Recording:
    """qg [m], qm [m], vir [V] of DATA_EMPS.mat (or DATA_EMPS_PULSES.mat with pulses=True,
    which adds pulses_N [N]), time t [s] at 1 kHz.  t0, t1 [s]: optional excerpt (time kept
    from 0)."""
    from scipy.io import loadmat
    path = path or os.path.join(DATA, "DATA_EMPS_PULSES.mat" if pulses else "DATA_EMPS.mat")
    d = loadmat(path)
    names = ["qg", "qm", "vir"] + (["pulses_N"] if "pulses_N" in d else [])
    rec = Recording(d["t"].ravel().astype(float),
                    {n: d[n].ravel().astype(float) for n in names}, path)
    return _playback.excerpt(rec, t0, t1)


def idim_ls(rec: Recording, coulomb=True):
    """The benchmark's IDIM-LS recipe, independently (numpy/scipy): 4th-order Butterworth at
    100 Hz (filtfilt) on qm, derivatives by np.gradient, first 49 samples dropped, decimated
    by 10; least squares of gtau vir = M qm'' + Fv qm' (+ Fc sign(qm')) + offset.
    Returns dict(M [kg], Fv [N s/m], Fc [N], offset [N], rel_err [-])."""
    from scipy.signal import butter, decimate, filtfilt
    fs = rec.fs
    b, a = butter(4, 100.0, fs=fs)
    q = filtfilt(b, a, rec["qm"])
    dq = np.gradient(q, rec.time)
    ddq = np.gradient(dq, rec.time)
    tau = GTAU * rec["vir"]
    cols = [ddq, dq] + ([np.sign(dq)] if coulomb else []) + [np.ones_like(dq)]
    X = np.column_stack([decimate(c[49:], 10) for c in cols])
    y = decimate(tau[49:], 10)
    th, *_ = np.linalg.lstsq(X, y, rcond=None)
    rel = float(np.linalg.norm(y - X @ th) / np.linalg.norm(y))
    out = dict(M=float(th[0]), Fv=float(th[1]), offset=float(th[-1]), rel_err=rel)
    out["Fc"] = float(th[2]) if coulomb else 0.0
    return out
