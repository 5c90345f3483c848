"""Fast repeated simulation of one FMU with different parameter values.

The diagnosis simulates the same compiled model hundreds of times while fitting.  A Runner
extracts the FMU once, instantiates it once, and for every run resets it, sets the
parameters and steps it through the sample times, reading the requested variables.
"""
from __future__ import annotations

import itertools
import os
import shutil

import numpy as np

from ..core.errors import SimulationError
from ..fmi_log import callbacks, forget, keep_logger_alive, messages_of


_SERIAL = itertools.count()


class Runner:
    """Simulate ``fmu`` on the time grid ``times`` [s] (uniform, from times[0]) and return
    the variables ``outputs``.  The model must need no inputs (recorded inputs are played
    back inside it)."""

    def __init__(self, fmu, outputs, times, rtol: float | None = None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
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
        self._dir = extract(self.path)
        # a name of its own, so messages reach this runner's sink and no other one's
        self.name = f"diagnosis-{os.getpid()}-{next(_SERIAL)}"
        self._fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self._dir,
                              modelIdentifier=self.md.coSimulation.modelIdentifier,
                              instanceName=self.name)
        self._callbacks = callbacks(self.name)        # must outlive the instance
        self._messages = messages_of(self.name)
        self._fmu.instantiate(callbacks=self._callbacks)
        self._fresh = True
        self._closed = False
        self._table = self._run_table()
        self._out_vr_c = None

    def _run_table(self):
        """hm_run_table of a hydromech FMU (every communication step in one call, the same
        fmi2DoStep/fmi2GetReal calls as the loop below), or None for another FMU."""
        import ctypes
        fn = getattr(self._fmu.dll, "hm_run_table", None)
        if fn is None:
            return None
        fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p, ctypes.c_size_t,
                       ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p,
                       ctypes.c_void_p, ctypes.POINTER(ctypes.c_long)]
        fn.restype = ctypes.c_int
        return fn

    def has(self, name: str) -> bool:
        return name in self.vr

    def run(self, params: dict | None = None, stop: float | None = None,
            rtol: float | None = None) -> np.ndarray:
        """Array (n_times, n_outputs) for the parameter values ``params`` {name: value}.
        Raises SimulationError when the FMU fails (with its message)."""
        f = self._fmu
        if not self._fresh:
            f.reset()
        self._fresh = False
        t = self.times
        if stop is not None:
            t = t[t <= stop + 1e-12]
        keep_logger_alive()     # an fmpy call elsewhere in this process may have moved it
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
            said = "; ".join(text for status, _, text in self._messages[-2:] if status > 0)
            raise SimulationError(f"{os.path.basename(self.path)} failed with {params}: "
                                  f"{said or exc}") from None
        return out

    def _run_in_fmu(self, t, out):
        """Every communication step of ``t`` in one hm_run_table call; raises on failure."""
        import ctypes
        if self._out_vr_c is None:
            self._out_vr_c = (ctypes.c_uint * len(self.out_vr))(*self.out_vr)
        times = np.ascontiguousarray(t, dtype=float)
        done = ctypes.c_long(0)
        status = self._table(self._fmu.component, t.size - 1, times.ctypes.data, 0, None,
                             None, len(self.out_vr), self._out_vr_c, out.ctypes.data,
                             ctypes.byref(done))
        if status != 0:
            raise RuntimeError(f"status {status} in the communication step from t = "
                               f"{t[max(done.value - 1, 0)]:.9g} s")
        return out

    def close(self):
        """Terminate and free the instance (once) and remove the extraction folder."""
        if getattr(self, "_closed", True):
            return
        self._closed = True
        try:
            self._fmu.terminate()
        except Exception:       # terminate in a failed state is refused; free anyway
            pass
        try:
            self._fmu.freeInstance()
        finally:
            forget(self.name)
            shutil.rmtree(self._dir, ignore_errors=True)

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
