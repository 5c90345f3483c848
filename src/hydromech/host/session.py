"""FmuHost: one fmpy instance of an FMI 2.0 FMU (or, where the user allows it, an FMI 3.0
one), from extraction to removal."""
from __future__ import annotations

import ctypes
import itertools
import os
import shutil
import tempfile

from ..core.errors import SimulationError
from .fmi_log import callbacks, dispatch, forget, keep_logger_alive, listen, messages_of

__all__ = ["FmuHost", "unique_name"]

_SERIAL = itertools.count()
_INTERFACES = {"cosimulation": "CoSimulation", "cs": "CoSimulation",
               "modelexchange": "ModelExchange", "me": "ModelExchange"}
# what fmpy's own loop reads from the extracted folder (sources/ and documentation stay zipped)
_EXTRACT = ("binaries/", "resources/")


def unique_name(prefix: str = "hydromech") -> str:
    """An instance name no other instance of this process (or of another process) has:
    ``<prefix>-<pid>-<serial>``.  Messages are routed to their sink by this name."""
    return f"{prefix}-{os.getpid()}-{next(_SERIAL)}"


class FmuHost:
    """One instance of the FMU file ``fmu``, as a context manager::

        with FmuHost("rig.fmu", "ModelExchange", name="steady") as host:
            host.fmu.setupExperiment(startTime=0.0)
            ...
            host.event_iteration()

    interface: 'CoSimulation' (FMU2Slave) or 'ModelExchange' (FMU2Model); name: the prefix of
    the instance name (a serial number and the process id make it unique); model_description:
    fmpy's ModelDescription if already read; max_event_iterations: the bound of
    event_iteration(); on_message: also called as fn(status, category, text) for every message
    the FMU logs; visible, logging_on, fmi_call_logger: passed to fmpy's instantiate / FMU
    class (fmi_call_logger traces every FMI call); allow_fmi3: also open FMI 3.0 FMUs (as
    fmpy's FMU3Slave / FMU3Model, ``fmi_version`` 3), for users that call only what both
    versions share (hydromech.simulate); without it an FMI 3.0 FMU is a SimulationError.

    On entry (or open()): the FMU is extracted (binaries/, resources/, modelDescription.xml) to
    a temporary folder, its model description read and the instance created with the
    permanent fmpy logger (hydromech.host.fmi_log).  ``messages`` collects what the instance
    logs [(status, category, text)].  terminate() ends a run (fmi2Terminate, once); ``failed``
    marks an instance that may be in the error state (set when an exception leaves the block,
    when event_iteration or run_table fails, or by the caller), which terminate(quiet=True)
    then leaves alone.  On exit (or close(), idempotent): fmi2FreeInstance, the message sink
    dropped and the folder removed, also after an exception.  Raises SimulationError when the file is missing, the interface is
    absent or instantiation fails (with the FMU's messages)."""

    def __init__(self, fmu, interface: str = "CoSimulation", *, name: str = "hydromech",
                 model_description=None, max_event_iterations: int = 100, on_message=None,
                 visible: bool = False, logging_on: bool = False, fmi_call_logger=None,
                 allow_fmi3: bool = False):
        self.path = os.fspath(fmu)
        self.allow_fmi3 = bool(allow_fmi3)
        self.fmi_version = None     # 2 or 3 once open
        self.file = os.path.basename(self.path)
        try:
            self.interface = _INTERFACES[str(interface).replace("_", "").replace(" ", "").lower()]
        except KeyError:
            raise ValueError(f"FmuHost: interface must be 'CoSimulation' or 'ModelExchange', "
                             f"not {interface!r}") from None
        self.md = model_description
        self.name = unique_name(name)
        self.max_event_iterations = int(max_event_iterations)
        self.on_message = on_message
        self.visible, self.logging_on, self.fmi_call_logger = visible, logging_on, fmi_call_logger
        self.fmu = None             # fmpy's FMU2Slave / FMU2Model once open
        self.unzipdir = None
        self.messages: list = []
        self.failed = False         # set when the instance may be in the error state
        self.terminated = False
        self._instantiated = False
        self._closed = False
        self._callbacks = None
        self._table = False         # hm_run_table, looked up on first use
        self._runs = 0              # runs started by fresh_run()

    # ---- life cycle ------------------------------------------------------------------------
    def open(self) -> "FmuHost":
        """Extract, read the model description, instantiate; returns self."""
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Model, FMU2Slave

        if self.fmu is not None or self._closed:
            raise RuntimeError(f"FmuHost {self.name}: open() once per host")
        if not os.path.isfile(self.path):
            raise SimulationError(f"FMU file {self.path} does not exist")
        try:
            if self.md is None:
                self.md = read_model_description(self.path)
            version = str(self.md.fmiVersion)
            if version.startswith("3.") and self.allow_fmi3:
                self.fmi_version = 3
            elif version.startswith("2."):
                self.fmi_version = 2
            else:
                # the callers drive FMI 2 functions; say so instead of failing on a path
                raise SimulationError(
                    f"{self.file} is an FMI {version} FMU; this part of hydromech runs FMI 2.0 "
                    f"FMUs (export_fmu(..., fmi_version=2), the default); hydromech.simulate "
                    f"and fmpy.simulate_fmu also run FMI 3.0 ones")
            cs = self.interface == "CoSimulation"
            iface = self.md.coSimulation if cs else self.md.modelExchange
            if iface is None:
                raise SimulationError(f"{self.file} has no "
                                      f"{'Co-Simulation' if cs else 'Model Exchange'} interface")
            self.unzipdir = tempfile.mkdtemp(prefix="hydromech_fmu_")
            extract(self.path, unzipdir=self.unzipdir,
                    include=lambda n: n.startswith(_EXTRACT) or n == "modelDescription.xml")
            if self.fmi_version == 3:
                from fmpy.fmi3 import FMU3Model, FMU3Slave
                cls = FMU3Slave if cs else FMU3Model
            else:
                cls = FMU2Slave if cs else FMU2Model
            self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzipdir,
                           modelIdentifier=iface.modelIdentifier, instanceName=self.name,
                           fmiCallLogger=self.fmi_call_logger)
            self.messages = messages_of(self.name)
            del self.messages[:]
            listen(self.name, self.on_message)
            try:
                if self.fmi_version == 3:
                    # FMI 3 messages are plain strings (no variadic proxy): a Python callback
                    # into the same sink, kept alive by fmpy's instance
                    name = self.name.encode()
                    self.fmu.instantiate(visible=self.visible, loggingOn=self.logging_on,
                                         logMessage=lambda env, status, category, message:
                                         dispatch(None, name, status, category, message))
                else:
                    self._callbacks = callbacks(self.name)   # must outlive the instance
                    self.fmu.instantiate(visible=self.visible, callbacks=self._callbacks,
                                         loggingOn=self.logging_on)
            except Exception as exc:        # fmpy raises a plain Exception
                said = self.said(3)
                raise SimulationError(f"{self.file}: instantiation failed: {exc}"
                                      + (f"; the FMU says: {said}" if said else "")) from None
            self._instantiated = True
        except BaseException:
            self.failed = True
            self.close()
            raise
        return self

    def __enter__(self) -> "FmuHost":
        return self.open()

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            self.failed = True
        self.close()
        return False

    def terminate(self, quiet: bool = False) -> None:
        """fmi2Terminate (once; not after a failure, when only freeing is allowed).
        quiet: ignore a refusal (e.g. at clean-up of an instance never initialised)."""
        if self.terminated or (quiet and self.failed):
            return
        try:
            self.fmu.terminate()
            self.terminated = True
        except Exception:                   # noqa: BLE001
            if not quiet:
                raise

    def reset(self) -> None:
        """fmi2Reset: back to the state after instantiation (messages are kept)."""
        self.fmu.reset()
        self.failed = self.terminated = False

    def close(self) -> None:
        """Free the instance (fmi2FreeInstance, allowed in every state; call terminate()
        first for an orderly end of a run), drop the message sink and remove the extraction
        folder; the collected ``messages`` stay readable."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._instantiated:
                self._instantiated = False
                try:
                    self.fmu.freeInstance()
                except Exception:           # noqa: BLE001 - nothing more to free
                    pass
            elif self.fmu is not None:
                try:
                    self.fmu.freeLibrary()
                except Exception:           # noqa: BLE001
                    pass
        finally:
            self.messages = list(self.messages)
            forget(self.name)
            if self.unzipdir is not None:
                shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __del__(self):
        try:
            self.close()
        except Exception:                   # noqa: BLE001
            pass

    @property
    def closed(self) -> bool:
        """True once close() ran."""
        return self._closed

    def fresh_run(self, on_message=None) -> "FmuHost":
        """Make the open instance ready for one more run: fmi2Reset when it ran before, the
        messages cleared, ``on_message`` the listener of this run (replacing the last one).
        Returns self."""
        if self.fmu is None or self._closed:
            raise RuntimeError(f"FmuHost {self.name} is not open")
        if self._runs:
            self.reset()
        self._runs += 1
        self.clear_messages()
        self.on_message = on_message
        listen(self.name, on_message)
        keep_logger_alive()
        return self

    # ---- messages ----------------------------------------------------------------------------
    def clear_messages(self) -> None:
        """Forget the messages collected so far (e.g. before another run)."""
        del self.messages[:]

    def said(self, last: int = 2, min_status: int = 1) -> str:
        """The texts of the last ``last`` messages of status >= min_status (1: warning),
        joined by '; ' ('' when none)."""
        return "; ".join(text for status, _, text in self.messages[-last:]
                         if status >= min_status)

    @staticmethod
    def relog() -> None:
        """Point fmpy's log proxy back at the permanent logger (after anything in this process
        that let fmpy build callbacks of its own)."""
        keep_logger_alive()

    # ---- calls ---------------------------------------------------------------------------------
    def event_iteration(self):
        """fmi2NewDiscreteStates until no new discrete states are needed, at most
        ``max_event_iterations`` rounds; returns fmpy's last answer (newDiscreteStatesNeeded,
        terminateSimulation, nominalsChanged, valuesChanged, nextEventTimeDefined,
        nextEventTime).  Raises SimulationError naming the FMU when it does not settle."""
        update = (self.fmu.updateDiscreteStates if self.fmi_version == 3
                  else self.fmu.newDiscreteStates)
        for _ in range(self.max_event_iterations):
            info = update()
            if not info[0]:
                return info
        self.failed = True
        raise SimulationError(f"{self.file}: the event iteration did not settle: the FMU still "
                              f"asked for new discrete states after {self.max_event_iterations} "
                              f"rounds of fmi2NewDiscreteStates (instance {self.name})")

    def _counters(self, fn: str, n: int) -> tuple[int, ...]:
        """The n counters a hydromech runtime's ``fn`` (int fn(instance, long *...)) reports
        for this instance; SimulationError for an FMU without it, or when it refuses."""
        f = getattr(self.fmu.dll, fn, None)
        if f is None:
            raise SimulationError(f"{self.file}: no {fn} (not a hydromech FMU)")
        f.argtypes = [ctypes.c_void_p] + [ctypes.POINTER(ctypes.c_long)] * n
        f.restype = ctypes.c_int
        vals = [ctypes.c_long() for _ in range(n)]
        if f(self.fmu.component, *[ctypes.byref(v) for v in vals]) != 0:
            raise SimulationError(f"{self.file}: {fn} failed (instance {self.name})")
        return tuple(int(v.value) for v in vals)

    def solver_stats(self) -> tuple[int, int, int]:
        """(accepted steps, rejected steps, events) of the Co-Simulation solver so far
        (a hydromech FMU's hm_get_stats)."""
        return self._counters("hm_get_stats", 3)

    def lu_stats(self) -> tuple[int, int]:
        """(factorisations of the iteration matrix made by the sparse LU, factorisations that
        failed its pivot test and were redone by the dense LU) so far (a hydromech FMU's
        hm_get_lu_stats; both 0 for a model without a sparse LU)."""
        return self._counters("hm_get_lu_stats", 2)

    def table_stepper(self):
        """The FMU's ``hm_run_table`` (a hydromech FMU: every communication step in one call)
        with its C signature set, or None for another FMU."""
        if self._table is False:
            fn = getattr(self.fmu.dll, "hm_run_table", None)
            if fn is not None:
                fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p, ctypes.c_size_t,
                               ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                               ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(ctypes.c_long)]
                fn.restype = ctypes.c_int
            self._table = fn
        return self._table

    def run_table(self, times, out_vr, out, in_vr=(), values=None):
        """Co-Simulation steps between the communication points ``times`` [s] (contiguous
        float64, n + 1 of them) in one hm_run_table call: before step k the inputs ``in_vr``
        are set to values[k] (n x len(in_vr), float64), after it the outputs ``out_vr`` are
        read into out[k + 1]; out[0] is read at times[0].  out: (n + 1, len(out_vr)) float64,
        C order.  out_vr / in_vr: value references (a ctypes c_uint array may be passed to save
        its conversion).  Returns ``out``; raises SimulationError with the time of the failed
        step."""
        fn = self.table_stepper()
        if fn is None:
            raise SimulationError(f"{self.file} has no hm_run_table (not a hydromech FMU)")
        if not isinstance(out_vr, ctypes.Array):
            out_vr = (ctypes.c_uint * max(len(out_vr), 1))(*out_vr)
        n_in = len(in_vr)
        if n_in and not isinstance(in_vr, ctypes.Array):
            in_vr = (ctypes.c_uint * n_in)(*in_vr)
        done = ctypes.c_long(0)
        status = fn(self.fmu.component, len(times) - 1, times.ctypes.data, n_in,
                    in_vr if n_in else None, values.ctypes.data if n_in else None,
                    out.shape[1] if out.ndim == 2 else 0, out_vr, out.ctypes.data,
                    ctypes.byref(done))
        if status != 0:
            self.failed = status >= 3           # fmi2Error / fmi2Fatal: only free it
            raise SimulationError(f"the FMU returned status {status} in the communication step "
                                  f"from t = {times[max(done.value - 1, 0)]:.9g} s")
        return out
