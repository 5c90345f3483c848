"""Simulate a model of examples/real against its recording, the recorded inputs played back
inside the model as the diagnosis does (signal.TablePlayback + System.drive_input), and the
NRMSE [-] of its outputs: rms(model - recording) / std(recording) per channel."""
import os
import tempfile

import numpy as np

import hydromech
from hydromech.diagnose import play_back as played_back


def excerpt(rec, t0=None, t1=None):
    """The part of ``rec`` from t0 to t1 [s] (None: its start / end), its time starting at
    0; ``rec`` itself when neither is given."""
    from hydromech.diagnose import Recording
    if t0 is None and t1 is None:
        return rec
    part = rec.segment(t0 or 0.0, rec.time[-1] if t1 is None else t1)
    return Recording(part.time - part.time[0], part.channels, part.source, part.notes)


def arx_modes(u, y, na, nb, nk, n=512):
    """Complex pole pairs [(f [cycles/sample], zeta [-])] of an ARX(na, nb, nk) model fitted by
    numpy least squares to samples 1..n: y_k + a_1 y_{k-1} + ... = b_1 u_{k-nk} + ..."""
    k0 = max(na, nb + nk - 1)
    rows = [np.r_[[-y[k - i] for i in range(1, na + 1)], [u[k - nk - j] for j in range(nb)]]
            for k in range(k0, n)]
    th, *_ = np.linalg.lstsq(np.array(rows), y[k0:n], rcond=None)
    out = []
    for z in np.roots(np.r_[1.0, th[:na]]):
        if z.imag > 0:
            s = np.log(z)
            out.append((float(abs(s.imag) / (2 * np.pi)), float(-s.real / abs(s))))
    return sorted(out)


def simulate_recording(system, rec, inputs, outputs, workdir=None, start_values=None,
                       tolerance=1e-6):
    """{output: array on rec.time} of the model driven by the recorded inputs."""
    workdir = workdir or tempfile.mkdtemp(prefix="hydromech_real_")
    fmu = played_back(system, rec, inputs).export_fmu(
        os.path.join(workdir, f"{system.name}.fmu"), overwrite=True)
    res = hydromech.simulate(fmu, start_time=float(rec.time[0]), stop_time=float(rec.time[-1]),
                             output=list(outputs), output_interval=float(rec.dt),
                             tolerance=tolerance, start_values=start_values or {}, fast=True)
    return {y: np.interp(rec.time, res["time"], res[y]) for y in outputs}


def nrmse(sim, rec, outputs):
    """{channel: rms(sim - rec) / std(rec)} [-]."""
    return {y: float(np.sqrt(np.mean((sim[y] - rec[y]) ** 2)) / np.std(rec[y])) for y in outputs}
