"""Simulate a model of examples/real against its recording, the recorded inputs played back
inside the model as the diagnosis does (signal.TablePlayback + System.drive_input), and the
NRMSE [-] of its outputs: rms(model - recording) / std(recording) per channel."""
import os
import tempfile

import numpy as np

import hydromech
from hydromech.components import signal as sg


def played_back(system, rec, inputs):
    """Copy of ``system`` with the recorded ``inputs`` (channel = model input name) played
    back from ``rec``; inputs not recorded stay at their start value."""
    s = system.copy()
    for u in inputs:
        pb = s.add(sg.TablePlayback(f"{u}_recorded", rec.time, rec[u]))
        s.drive_input(u, pb.y)
    for u in list(s.inputs):
        c = s.add(sg.Constant(f"{u}_constant", k=s.inputs[u].vars["v"].start))
        s.drive_input(u, c.y)
    return s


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
