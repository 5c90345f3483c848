"""Run an FMU through fmpy: ``hydromech.simulate``."""
from __future__ import annotations

import os

import numpy as np

from .core.errors import SimulationError


def simulate(fmu, stop_time: float = 1.0, *, start_time: float = 0.0, start_values=None,
             output=None, input=None, fmi_type: str = "CoSimulation", step_size=None,
             output_interval=None, tolerance=None, solver: str = "CVode", **kwargs):
    """Simulate an FMU file with fmpy and return fmpy's structured array (field ``time`` [s]
    and one field per requested output).

    fmu: path of the .fmu; start_values: {variable name: value} (parameters included: no
    recompilation needed); output: variable names to record (default: the FMU's outputs);
    input: a structured array with a ``time`` field and one field per input, or a dict
    {name: (times, values)}; fmi_type: 'CoSimulation' (the FMU's embedded stiff solver) or
    'ModelExchange' (fmpy's solver, ``solver``); output_interval / step_size [s]: the
    communication step; tolerance: relative tolerance (for CS it is passed to
    fmi2SetupExperiment and so overrides the FMU's solver.rtol)."""
    import fmpy

    path = os.fspath(fmu)
    if not os.path.isfile(path):
        raise SimulationError(f"FMU file {path} does not exist")
    if isinstance(input, dict):
        input = _input_table(input)
    if output_interval is None and step_size is not None:
        output_interval = step_size
    try:
        return fmpy.simulate_fmu(path, start_time=start_time, stop_time=stop_time,
                                 start_values=start_values or {}, output=output, input=input,
                                 fmi_type=fmi_type, output_interval=output_interval,
                                 step_size=step_size, relative_tolerance=tolerance,
                                 solver=solver, **kwargs)
    except Exception as exc:     # fmpy raises plain Exceptions for FMI errors
        raise SimulationError(f"simulation of {os.path.basename(path)} failed: {exc}") from exc


def _input_table(signals: dict) -> np.ndarray:
    """{name: (times, values)} on a common time grid -> structured array for fmpy."""
    grids = [np.asarray(t, float) for t, _ in signals.values()]
    t_all = np.unique(np.concatenate(grids))
    dtype = [("time", float)] + [(name, float) for name in signals]
    out = np.zeros(t_all.size, dtype=dtype)
    out["time"] = t_all
    for name, (t, v) in signals.items():
        out[name] = np.interp(t_all, np.asarray(t, float), np.asarray(v, float))
    return out
