"""Raw FMI 2.0 calls on an FMU binary through ctypes, and an interpreter of call sequences.

Deliberately stdlib-only (ctypes, json, math, sys): ``fmi_driver.py`` runs it in a child
process, also one started with the sanitizer runtimes preloaded, where importing numpy or
fmpy would only slow the start and add noise to the sanitizer reports.

A sequence is a list of operations, each a JSON-able list ``[name, *arguments]`` (see
``Runner.OPS``).  Instances live in *slots* 0, 1, 2 (an ``instantiate`` fills the first free
slot); FMU states in *state slots*.  ``Runner.run`` returns one trace record per operation:
the status returned, the messages the FMU logged during the call, values read, and the
instance state the shadow model (``tests/robustness/fmi_oracle.py``) should check against.
"""
from __future__ import annotations

import ctypes

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")
ME, CS = 0, 1
N_SLOTS = 3
N_STATE_SLOTS = 2

# fmi2StatusKind
DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = range(4)

LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int,
                          ctypes.c_char_p, ctypes.c_char_p)
ALLOC = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)
FREE = ctypes.CFUNCTYPE(None, ctypes.c_void_p)
STEP_FINISHED = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int)


class Callbacks(ctypes.Structure):
    """fmi2CallbackFunctions."""
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                ("stepFinished", STEP_FINISHED), ("componentEnvironment", ctypes.c_void_p)]


class EventInfo(ctypes.Structure):
    """fmi2EventInfo."""
    _fields_ = [("newDiscreteStatesNeeded", ctypes.c_int), ("terminateSimulation", ctypes.c_int),
                ("nominalsOfContinuousStatesChanged", ctypes.c_int),
                ("valuesOfContinuousStatesChanged", ctypes.c_int),
                ("nextEventTimeDefined", ctypes.c_int), ("nextEventTime", ctypes.c_double)]


_P = ctypes.c_void_p
_D = ctypes.c_double
_I = ctypes.c_int
_S = ctypes.c_size_t
_VR = ctypes.POINTER(ctypes.c_uint)
_DP = ctypes.POINTER(ctypes.c_double)

SIGNATURES = {
    "fmi2Instantiate": (_P, [ctypes.c_char_p, _I, ctypes.c_char_p, ctypes.c_char_p,
                             ctypes.POINTER(Callbacks), _I, _I]),
    "fmi2FreeInstance": (None, [_P]),
    "fmi2SetDebugLogging": (_I, [_P, _I, _S, ctypes.POINTER(ctypes.c_char_p)]),
    "fmi2SetupExperiment": (_I, [_P, _I, _D, _D, _I, _D]),
    "fmi2EnterInitializationMode": (_I, [_P]),
    "fmi2ExitInitializationMode": (_I, [_P]),
    "fmi2Terminate": (_I, [_P]),
    "fmi2Reset": (_I, [_P]),
    "fmi2GetReal": (_I, [_P, _VR, _S, _DP]),
    "fmi2SetReal": (_I, [_P, _VR, _S, _DP]),
    "fmi2GetInteger": (_I, [_P, _VR, _S, ctypes.POINTER(ctypes.c_int)]),
    "fmi2SetBoolean": (_I, [_P, _VR, _S, ctypes.POINTER(ctypes.c_int)]),
    "fmi2GetFMUstate": (_I, [_P, ctypes.POINTER(_P)]),
    "fmi2SetFMUstate": (_I, [_P, _P]),
    "fmi2FreeFMUstate": (_I, [_P, ctypes.POINTER(_P)]),
    "fmi2SerializedFMUstateSize": (_I, [_P, _P, ctypes.POINTER(_S)]),
    "fmi2SerializeFMUstate": (_I, [_P, _P, ctypes.c_char_p, _S]),
    "fmi2DeSerializeFMUstate": (_I, [_P, ctypes.c_char_p, _S, ctypes.POINTER(_P)]),
    "fmi2GetDirectionalDerivative": (_I, [_P, _VR, _S, _VR, _S, _DP, _DP]),
    "fmi2DoStep": (_I, [_P, _D, _D, _I]),
    "fmi2CancelStep": (_I, [_P]),
    "fmi2GetRealStatus": (_I, [_P, _I, _DP]),
    "fmi2GetBooleanStatus": (_I, [_P, _I, ctypes.POINTER(ctypes.c_int)]),
    "fmi2GetStatus": (_I, [_P, _I, ctypes.POINTER(ctypes.c_int)]),
    "fmi2EnterEventMode": (_I, [_P]),
    "fmi2NewDiscreteStates": (_I, [_P, ctypes.POINTER(EventInfo)]),
    "fmi2EnterContinuousTimeMode": (_I, [_P]),
    "fmi2CompletedIntegratorStep": (_I, [_P, _I, ctypes.POINTER(ctypes.c_int),
                                         ctypes.POINTER(ctypes.c_int)]),
    "fmi2SetTime": (_I, [_P, _D]),
    "fmi2SetContinuousStates": (_I, [_P, _DP, _S]),
    "fmi2GetDerivatives": (_I, [_P, _DP, _S]),
    "fmi2GetEventIndicators": (_I, [_P, _DP, _S]),
    "fmi2GetContinuousStates": (_I, [_P, _DP, _S]),
    "fmi2GetNominalsOfContinuousStates": (_I, [_P, _DP, _S]),
}


def load(path: str):
    """The FMU's shared library with the argument and result types of the FMI functions."""
    lib = ctypes.CDLL(path)
    for name, (restype, argtypes) in SIGNATURES.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = restype, argtypes
    return lib


def _vrs(values):
    return (ctypes.c_uint * max(len(values), 1))(*values)


def _reals(values):
    return (ctypes.c_double * max(len(values), 1))(*values)


class Runner:
    """Interprets operation sequences on one loaded FMU binary.

    meta: {"guid": str, "n_reals": int, "n_states": int, "n_events": int} of the FMU.
    unsafe: let operations reach freed instances and states (double free, use after free);
    without it an operation on a freed slot is skipped, so the process stays within what the
    standard defines and may run inside pytest."""

    def __init__(self, lib, meta: dict, unsafe: bool = False):
        self.lib, self.meta, self.unsafe = lib, meta, unsafe
        self.slots: list = [None] * N_SLOTS          # handle (int) or None
        self.freed: list = [None] * N_SLOTS          # stale handle after fmi2FreeInstance
        self.states: list = [None] * N_STATE_SLOTS   # fmi2FMUstate (int) or None
        self.freed_states: list = [None] * N_STATE_SLOTS
        self.owner: list = [None] * N_STATE_SLOTS    # slot whose instance made the state
        self.messages: list = []
        # The callbacks must outlive every instance that copied them.
        self._logger = LOGGER(self._log)
        self.callbacks = Callbacks(self._logger, ALLOC(0), FREE(0), STEP_FINISHED(0), None)

    def _log(self, env, name, status, category, message):
        self.messages.append((int(status), (category or b"").decode(errors="replace"),
                              (message or b"").decode(errors="replace")))

    # ---- helpers -------------------------------------------------------------------------
    def _handle(self, slot):
        """Handle to call with: the live one, else (unsafe) the stale one, else None."""
        if self.slots[slot] is not None:
            return self.slots[slot]
        if self.unsafe and self.freed[slot] is not None:
            return self.freed[slot]
        return None

    def run(self, ops) -> list[dict]:
        trace = []
        for op in ops:
            name, args = op[0], op[1:]
            slot = args[0] if args and name not in ("instantiate", "null_call") else None
            if slot is not None and self._handle(slot) is None:
                trace.append({"op": op, "skipped": True})
                continue
            stale = slot is not None and self.slots[slot] is None
            if stale and self._handle(slot) in self.slots:
                # the allocator gave the freed memory to a live instance: the stale handle *is*
                # that instance now, which no registry can tell apart; nothing to test
                trace.append({"op": op, "skipped": True, "aliased": True})
                continue
            self.messages = []
            rec = {"op": op, "stale": stale}
            rec.update(getattr(self, "op_" + name)(*args) or {})
            rec["log"] = self.messages
            trace.append(rec)
        return trace

    def close(self):
        """Free what the sequence left alive (as an importer ending cleanly would)."""
        for k, s in enumerate(self.states):
            if s is not None and self.slots[self.owner[k]] is not None:
                p = ctypes.c_void_p(s)
                self.lib.fmi2FreeFMUstate(self.slots[self.owner[k]], ctypes.byref(p))
        for h in self.slots:
            if h is not None:
                self.lib.fmi2FreeInstance(h)
        self.slots = [None] * N_SLOTS

    # ---- operations: the instance life cycle ---------------------------------------------
    def op_instantiate(self, kind, guid_ok, name, logging_on, null_callbacks=False):
        free = [k for k, h in enumerate(self.slots) if h is None]
        if not free:
            return {"result": "no free slot"}
        slot = free[0]
        guid = self.meta["guid"] if guid_ok else "{00000000-0000-0000-0000-000000000000}"
        cb = None if null_callbacks else ctypes.byref(self.callbacks)
        h = self.lib.fmi2Instantiate(None if name is None else name.encode(), kind, guid.encode(),
                                     b"file:///nowhere", cb, 0, int(logging_on))
        if h:
            self.slots[slot], self.freed[slot] = h, None
        return {"slot": slot, "handle": bool(h)}

    def op_free(self, slot):
        h = self._handle(slot)
        self.lib.fmi2FreeInstance(h)
        if self.slots[slot] is not None:
            self.freed[slot], self.slots[slot] = h, None
        # fmi2FreeInstance frees the FMU states the instance made, too (FMI 2.0, 2.1.5)
        for k in range(N_STATE_SLOTS):
            if self.owner[k] == slot and self.states[k] is not None:
                self.freed_states[k], self.states[k] = self.states[k], None
        return {}

    def op_setup(self, slot, tol_defined, tol, start, stop_defined, stop):
        return {"status": self.lib.fmi2SetupExperiment(self._handle(slot), int(tol_defined), tol,
                                                       start, int(stop_defined), stop)}

    def op_enter_init(self, slot):
        return {"status": self.lib.fmi2EnterInitializationMode(self._handle(slot))}

    def op_exit_init(self, slot):
        return {"status": self.lib.fmi2ExitInitializationMode(self._handle(slot))}

    def op_terminate(self, slot):
        return {"status": self.lib.fmi2Terminate(self._handle(slot))}

    def op_reset(self, slot):
        return {"status": self.lib.fmi2Reset(self._handle(slot))}

    def op_debug_logging(self, slot, on, categories):
        arr = (ctypes.c_char_p * max(len(categories), 1))(
            *[None if c is None else c.encode() for c in categories])
        return {"status": self.lib.fmi2SetDebugLogging(self._handle(slot), int(on),
                                                       len(categories), arr)}

    # ---- values ------------------------------------------------------------------------------
    def op_get_real(self, slot, vrs):
        out = _reals([0.0] * len(vrs))
        st = self.lib.fmi2GetReal(self._handle(slot), _vrs(vrs), len(vrs), out)
        return {"status": st, "values": [out[i] for i in range(len(vrs))]}

    def op_set_real(self, slot, vrs, values):
        return {"status": self.lib.fmi2SetReal(self._handle(slot), _vrs(vrs), len(vrs),
                                               _reals(values))}

    def op_other_types(self, slot, vr):
        """Integer and Boolean access: the model has only Reals."""
        iv = (ctypes.c_int * 1)(0)
        a = self.lib.fmi2GetInteger(self._handle(slot), _vrs([vr]), 1, iv)
        b = self.lib.fmi2SetBoolean(self._handle(slot), _vrs([vr]), 1, iv)
        return {"status": max(a, b), "statuses": [a, b]}

    def op_directional(self, slot, unknowns, knowns):
        out = _reals([0.0] * len(unknowns))
        st = self.lib.fmi2GetDirectionalDerivative(
            self._handle(slot), _vrs(unknowns), len(unknowns), _vrs(knowns), len(knowns),
            _reals([1.0] * len(knowns)), out)
        return {"status": st, "values": [out[i] for i in range(len(unknowns))]}

    # ---- Co-Simulation ----------------------------------------------------------------------
    def op_do_step(self, slot, t, h):
        """t: a time [s], or ["now", offset] for the instance's current time plus offset, as
        fmi2GetRealStatus(fmi2LastSuccessfulTime) tells it (what a master would use)."""
        t_now = None
        if isinstance(t, list):
            d = ctypes.c_double()
            if self.lib.fmi2GetRealStatus(self._handle(slot), LAST_SUCCESSFUL_TIME,
                                          ctypes.byref(d)) == OK:
                t_now = d.value
            self.messages = []        # that call is not the one under test
            t = (t_now if t_now is not None else 0.0) + t[1]
        st = self.lib.fmi2DoStep(self._handle(slot), t, h, 0)
        return {"status": st, "t": t, "t_now": t_now}

    def op_cs_status(self, slot, kind):
        d, b, s = ctypes.c_double(), ctypes.c_int(), ctypes.c_int()
        h = self._handle(slot)
        st_real = self.lib.fmi2GetRealStatus(h, kind, ctypes.byref(d))
        st_bool = self.lib.fmi2GetBooleanStatus(h, kind, ctypes.byref(b))
        st_stat = self.lib.fmi2GetStatus(h, kind, ctypes.byref(s))
        return {"status": max(st_real, st_bool, st_stat), "statuses": [st_real, st_bool, st_stat],
                "values": [d.value]}

    def op_cancel_step(self, slot):
        return {"status": self.lib.fmi2CancelStep(self._handle(slot))}

    # ---- Model Exchange ---------------------------------------------------------------------
    def op_enter_event(self, slot):
        return {"status": self.lib.fmi2EnterEventMode(self._handle(slot))}

    def op_new_discrete_states(self, slot):
        info = EventInfo()
        return {"status": self.lib.fmi2NewDiscreteStates(self._handle(slot), ctypes.byref(info))}

    def op_enter_continuous(self, slot):
        return {"status": self.lib.fmi2EnterContinuousTimeMode(self._handle(slot))}

    def op_completed_step(self, slot):
        a, b = ctypes.c_int(), ctypes.c_int()
        return {"status": self.lib.fmi2CompletedIntegratorStep(self._handle(slot), 1,
                                                               ctypes.byref(a), ctypes.byref(b))}

    def op_set_time(self, slot, t):
        return {"status": self.lib.fmi2SetTime(self._handle(slot), t)}

    def op_set_states(self, slot, x, n):
        return {"status": self.lib.fmi2SetContinuousStates(self._handle(slot), _reals(x), n)}

    def op_me_arrays(self, slot, which, n):
        """fmi2GetDerivatives / EventIndicators / ContinuousStates / Nominals with n entries
        (the right count, or a wrong one)."""
        fname = {"der": "fmi2GetDerivatives", "ind": "fmi2GetEventIndicators",
                 "x": "fmi2GetContinuousStates", "nom": "fmi2GetNominalsOfContinuousStates"}[which]
        # The buffer is always large enough: a wrong n must be refused, never trusted.
        out = _reals([0.0] * (max(n, 0) + 8))
        st = getattr(self.lib, fname)(self._handle(slot), out, n)
        return {"status": st, "values": [out[i] for i in range(max(n, 0))]}

    # ---- FMU states ---------------------------------------------------------------------------
    def _state_ptr(self, k):
        if self.states[k] is not None:
            return self.states[k]
        return self.freed_states[k] if self.unsafe else None

    def op_get_state(self, slot, k):
        p = ctypes.c_void_p(self.states[k] if self.owner[k] == slot else None)
        if self.owner[k] != slot:
            self.states[k] = None          # a fresh state; the old one (if any) is abandoned
        st = self.lib.fmi2GetFMUstate(self._handle(slot), ctypes.byref(p))
        if st == OK and p.value:
            self.states[k], self.owner[k] = p.value, slot
        return {"status": st}

    def op_set_state(self, slot, k):
        ptr = self._state_ptr(k)
        st = self.lib.fmi2SetFMUstate(self._handle(slot), ptr)
        return {"status": st, "state_given": ptr is not None, "owner": self.owner[k]}

    def op_free_state(self, slot, k):
        ptr = self._state_ptr(k)
        p = ctypes.c_void_p(ptr)
        st = self.lib.fmi2FreeFMUstate(self._handle(slot), ctypes.byref(p))
        if st == OK and ptr is not None and self.states[k] is not None:
            self.freed_states[k], self.states[k] = ptr, None
        return {"status": st}

    def op_serialize_roundtrip(self, slot, k, flips):
        """Serialize state k, flip the given (byte index, xor mask) pairs, deserialize into a
        new state and set it: corrupted bytes must be refused or give a usable state."""
        ptr, h = self._state_ptr(k), self._handle(slot)
        size = ctypes.c_size_t()
        st = self.lib.fmi2SerializedFMUstateSize(h, ptr, ctypes.byref(size))
        if st != OK:
            return {"status": st, "stage": "size"}
        buf = ctypes.create_string_buffer(size.value)
        st = self.lib.fmi2SerializeFMUstate(h, ptr, buf, size.value)
        if st != OK:
            return {"status": st, "stage": "serialize"}
        raw = bytearray(buf.raw)
        for pos, mask in flips:
            if raw:
                raw[pos % len(raw)] ^= mask & 0xFF
        new = ctypes.c_void_p(None)
        st = self.lib.fmi2DeSerializeFMUstate(h, bytes(raw), len(raw), ctypes.byref(new))
        if st != OK:
            return {"status": st, "stage": "deserialize", "flipped": bool(flips)}
        st = self.lib.fmi2SetFMUstate(h, new)
        self.lib.fmi2FreeFMUstate(h, ctypes.byref(new))
        return {"status": st, "stage": "set", "flipped": bool(flips)}

    def op_serialize_garbage(self, slot, size, fill):
        """Deserialize bytes that were never a state (right or wrong size)."""
        raw = bytes([fill & 0xFF]) * size
        new = ctypes.c_void_p(None)
        st = self.lib.fmi2DeSerializeFMUstate(self._handle(slot), raw, size, ctypes.byref(new))
        if st == OK:
            self.lib.fmi2FreeFMUstate(self._handle(slot), ctypes.byref(new))
        return {"status": st}

    def op_foreign_state(self, slot):
        """fmi2SetFMUstate with a pointer to memory that is not a state (a live double)."""
        junk = ctypes.c_double(1.0)
        foreign = ctypes.cast(ctypes.byref(junk), ctypes.c_void_p)
        return {"status": self.lib.fmi2SetFMUstate(self._handle(slot), foreign)}

    # ---- no instance at all ----------------------------------------------------------------
    def op_null_call(self, fname):
        """An FMI function called with a NULL component."""
        f = getattr(self.lib, fname)
        if fname == "fmi2FreeInstance":
            f(None)
            return {"status": ERROR}          # returns nothing; surviving is the test
        argtypes = f.argtypes[1:]
        args = [None if t not in (_I, _D, _S) else t(0) for t in argtypes]
        return {"status": f(None, *args)}

