"""Fast repeated simulation of one FMU with different parameter values.

The diagnosis simulates the same compiled model hundreds of times while fitting.  A Runner
extracts the FMU once, instantiates it once, and for every run resets it, sets the
parameters and steps it through the sample times, reading the requested variables.
"""
from __future__ import annotations

import os

import numpy as np

from ..core.errors import SimulationError
from ..host import FmuHost


class Runner:
    """Simulate ``fmu`` on the time grid ``times`` [s] (uniform, from times[0]) and return
    the variables ``outputs``.  The model must need no inputs (recorded inputs are played
    back inside it)."""

    def __init__(self, fmu, outputs, times, rtol: float | None = None):
        from fmpy import read_model_description
        self.path = os.fspath(fmu)
        self.md = read_model_description(self.path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        missing = [o for o in outputs if o not in self.vr]
        if missing:
            raise SimulationError(f"{os.path.basename(self.path)} has no variable(s) "
                                  f"{', '.join(missing)}")
        self.outputs = list(outputs)
        self.out_vr = [self.vr[o] for o in outputs]
        self.times = np.asarray(times, dtype=float)
        self.rtol = rtol
        # a name of its own (diagnosis-<pid>-<serial>), so messages reach this runner's sink
        self._host = FmuHost(self.path, "CoSimulation", name="diagnosis",
                             model_description=self.md).open()
        self.name = self._host.name
        self._fmu = self._host.fmu
        self._dir = self._host.unzipdir
        self._messages = self._host.messages
        self._fresh = True
        self._closed = False
        self._table = self._host.table_stepper()
        self._out_vr_c = None

    def has(self, name: str) -> bool:
        """Whether the FMU has a variable ``name``."""
        return name in self.vr

    def run(self, params: dict | None = None, stop: float | None = None,
            rtol: float | None = None) -> np.ndarray:
        """Array (n_times, n_outputs) for the parameter values ``params`` {name: value}.
        Raises SimulationError when the FMU fails (with its message)."""
        f = self._fmu
        if not self._fresh:
            self._host.reset()
        self._fresh = False
        t = self.times
        if stop is not None:
            t = t[t <= stop + 1e-12]
        self._host.relog()      # an fmpy call elsewhere in this process may have moved it
        del self._messages[:]
        try:
            f.setupExperiment(tolerance=rtol or self.rtol, startTime=float(t[0]))
            if params:
                f.setReal([self.vr[k] for k in params], [float(v) for v in params.values()])
            f.enterInitializationMode()
            f.exitInitializationMode()
            out = np.empty((t.size, len(self.out_vr)))
            if self._table is not None:
                out = self._run_in_fmu(t, out)
            else:
                out[0] = f.getReal(self.out_vr)
                now = float(t[0])
                for i in range(1, t.size):
                    h = float(t[i]) - now       # recorded time stamps may jitter: follow them
                    f.doStep(now, h)
                    now += h                    # the same sum the FMU forms, so they agree
                    out[i] = f.getReal(self.out_vr)
        except Exception as exc:
            said = self._host.said(2)
            raise SimulationError(f"{os.path.basename(self.path)} failed with {params}: "
                                  f"{said or exc}") from None
        return out

    def _run_in_fmu(self, t, out):
        """Every communication step of ``t`` in one hm_run_table call; raises on failure."""
        import ctypes
        if self._out_vr_c is None:
            self._out_vr_c = (ctypes.c_uint * len(self.out_vr))(*self.out_vr)
        return self._host.run_table(np.ascontiguousarray(t, dtype=float), self._out_vr_c, out)

    def close(self):
        """Terminate and free the instance (once) and remove the extraction folder."""
        if getattr(self, "_closed", True):
            return
        self._closed = True
        self._host.terminate(quiet=True)    # refused in a failed state; freed anyway
        self._host.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
