"""Hypothesis strategies for FMI 2.0 call sequences and the oracle that judges their traces.

The oracle keeps a shadow of every instance's FMI state (section 3.2.3 for Model Exchange,
4.2.4 for Co-Simulation) and checks each call of a trace (fmi_ops.Runner.run) against it:

  - the status is one of ok/warning/discard/error, never fatal, pending or garbage;
  - a non-ok status comes with a message of that status through the logger;
  - a call the standard does not allow in the current state, or with an invalid argument
    (unknown value reference, NaN/inf value, non-positive or non-finite step, wrong array
    length, a step past the stop time) returns fmi2Error;
  - a valid call on a *benign* instance (only sensible values set since the last reset)
    returns fmi2OK, and the Reals it reports are finite;
  - a call on a NULL or freed instance returns fmi2Error.

Every status moves the shadow as the standard's state machine prescribes (Oracle.settle):
fmi2OK and fmi2Warning to the call's next state; fmi2Error on a call the oracle judged valid
to the error state, where only fmi2Reset, fmi2FreeInstance, the FMU-state functions and the
getters (for debugging) remain (FMI 2.0, 2.1.3 and the state tables of 3.2.3 and 4.2.4); a
call refused as wrong (state, interface or argument) leaves the instance as it was (the
runtime's documented extension, fmi2.c, so that an importer can recover); fmi2Discard of
fmi2DoStep to stepFailed, of a Model Exchange evaluation nowhere (the integrator retries with
a smaller step).

An instance stops being benign once it has accepted a value the fuzzer calls wild (zero,
negative, huge or tiny parameters, huge inputs or states, a corrupted FMU state): from then on
the oracle demands only the rules that hold whatever the numbers do.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from hypothesis import strategies as st

from fmi_ops import CS, DISCARD, ERROR, ME, N_SLOTS, N_STATE_SLOTS, OK, STATUS_NAMES, WARNING

NAN, INF = math.nan, math.inf
WILD = (0.0, -1.0, -1e300, 1e300, INF, -INF, NAN, 5e-324, 1e-300, 1e30)
LOG_CATEGORIES = ("logStatusError", "logStatusDiscard", "logStatusWarning", "logEvents",
                  "logSolver", "logCalls")
COMM_TOL = 1e-9       # the runtime's tolerance on currentCommunicationPoint, relative


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


# ---------------------------------------------------------------------------------------------
# strategies

def benign_value(meta: dict, vr: int):
    """A value of variable vr that keeps the fuzz rig well-behaved."""
    v = meta["vars"][vr]
    if v["name"] == "solver.rtol":
        return st.sampled_from([1e-8, 1e-6, 1e-4])
    if v["kind"] in ("fixed", "tunable") and v["start"]:
        return st.floats(0.5, 2.0).map(lambda f, s=v["start"]: s * f)
    if v["kind"] == "input":
        return st.floats(-200.0, 200.0)
    if v["name"] == "m.s":
        return st.floats(-4e-3, 4e-3)
    if v["name"] == "m.v":
        return st.floats(-0.1, 0.1)
    if v["name"] == "vol.p":
        return st.floats(0.0, 1e7)
    return st.just(v["start"] if v["start"] is not None else 0.0)


STEP_SIZES = (1e-3, 0.01, 0.05, 0.2, 1.0, 0.0, -1e-3, NAN, INF, -INF, 1e300, 5e-324, 1e-12,
              100.0)
NULL_CALLS = ("fmi2FreeInstance", "fmi2Reset", "fmi2DoStep", "fmi2GetReal", "fmi2SetReal",
              "fmi2ExitInitializationMode", "fmi2GetFMUstate", "fmi2GetDerivatives",
              "fmi2SetupExperiment", "fmi2NewDiscreteStates")

_CACHE: dict = {}


def _pieces(meta):
    """The argument strategies, built once per FMU (building them is the slow part)."""
    key = meta["guid"]
    if key in _CACHE:
        return _CACHE[key]
    nx, n = meta["n_states"], meta["n_reals"]
    settable = meta["fuzz_params"] + meta["inputs"] + meta["states"]
    calculated = [vr for vr, v in enumerate(meta["vars"]) if v and v["kind"] == "calculated"]
    benign_pair = st.sampled_from(settable).flatmap(
        lambda vr: st.tuples(st.just(vr), benign_value(meta, vr)))
    any_pair = st.one_of(
        benign_pair,
        st.tuples(st.sampled_from(settable), st.sampled_from(WILD)),
        st.tuples(st.sampled_from(calculated), st.floats(-1.0, 1.0)),
        st.tuples(st.sampled_from([n, n + 7, 2**31, 2**32 - 1]), st.just(1.0)))
    inputs_pair = st.sampled_from(meta["inputs"]).flatmap(
        lambda vr: st.tuples(st.just(vr), benign_value(meta, vr)))
    p = {
        "benign_pairs": st.lists(benign_pair, min_size=1, max_size=3),
        "wild_pairs": st.lists(st.tuples(st.sampled_from(settable), st.sampled_from(WILD)),
                               min_size=1, max_size=2),
        "wild_input": st.lists(st.tuples(st.sampled_from(meta["inputs"]), st.sampled_from(WILD)),
                               min_size=1, max_size=1),
        "any_pairs": st.lists(any_pair, min_size=1, max_size=3),
        "input_pairs": st.lists(inputs_pair, min_size=1, max_size=1),
        "get_vrs": st.lists(st.one_of(st.integers(0, n - 1), st.integers(0, n - 1),
                                      st.sampled_from([n, 2**32 - 1])), max_size=4),
        "good_vrs": st.lists(st.integers(0, n - 1), min_size=1, max_size=4),
        "tol": st.sampled_from([1e-6, 1e-4, 0.0, -1.0, NAN, 1e-20, 0.5]),
        "start": st.sampled_from([0.0, 0.0, 0.0, 1.0, -1.0, NAN, INF, 1e300]),
        "stop": st.sampled_from([10.0, 10.0, 1.0, 0.05, -5.0, NAN, INF]),
        "t_spec": st.sampled_from([["now", 0.0]] * 4 + [["now", 1e-3], ["now", -0.5], NAN, INF,
                                                         0.0]),
        "h": st.sampled_from(STEP_SIZES),
        "sane_h": st.sampled_from([1e-3, 0.01, 0.05, 0.2]),
        "status_kind": st.sampled_from([0, 1, 2, 3, 99]),
        "time": st.sampled_from([0.0, 0.01, 0.1, 1.0, NAN, INF, -1.0]),
        "states": st.one_of(st.just([1e-3, 0.0, 1e5][:nx]),
                            st.lists(st.sampled_from(WILD), min_size=nx, max_size=nx)),
        "n_states": st.sampled_from([nx, nx, 0, nx + 1]),
        "which": st.sampled_from(["der", "ind", "x", "nom"]),
        "n_array": st.sampled_from([None, None, 0, 1000]),
        "flips": st.lists(st.tuples(st.integers(0, 4096), st.integers(1, 255)).map(list),
                          max_size=3),
        "unknowns": st.lists(st.sampled_from(meta["derivatives"] + meta["outputs"] + [0, n]),
                             min_size=1, max_size=3),
        "knowns": st.lists(st.sampled_from(meta["states"] + meta["inputs"] + [0, n]), max_size=3),
        "categories": st.lists(st.sampled_from(LOG_CATEGORIES + ("logEverything", None)),
                               max_size=3),
        "sslot": st.integers(0, N_STATE_SLOTS - 1),
        "kind": st.sampled_from([CS, CS, ME, ME, 7]),
        "iname": st.sampled_from(["fuzz", "fuzz", "fuzz", "", None]),
        "null_cb": st.sampled_from([False] * 7 + [True]),
        "null_call": st.sampled_from(NULL_CALLS),
        "wild_any": st.sampled_from(WILD),
    }
    _CACHE[key] = p
    return p


def _random_op(draw, p, meta, s):
    """Any operation on slot s, with any arguments."""
    nx, nz = meta["n_states"], meta["n_events"]
    name = draw(st.sampled_from([
        "instantiate", "free", "setup", "enter_init", "exit_init", "terminate", "reset",
        "set_real", "get_real", "do_step", "cs_status", "cancel_step", "enter_event",
        "new_discrete_states", "enter_continuous", "completed_step", "set_time", "set_states",
        "me_arrays", "get_state", "set_state", "free_state", "serialize_roundtrip",
        "serialize_garbage", "foreign_state", "directional", "debug_logging", "other_types",
        "null_call"]))
    if name == "instantiate":
        return [name, draw(p["kind"]), draw(st.booleans()) or draw(st.booleans()),
                draw(p["iname"]), draw(st.booleans()), draw(p["null_cb"])]
    if name == "setup":
        return [name, s, draw(st.booleans()), draw(p["tol"]), draw(p["start"]),
                draw(st.booleans()), draw(p["stop"])]
    if name == "set_real":
        pairs = draw(p["any_pairs"])
        return [name, s, [a for a, _ in pairs], [b for _, b in pairs]]
    if name == "get_real":
        return [name, s, draw(p["get_vrs"])]
    if name == "do_step":
        return [name, s, draw(p["t_spec"]), draw(p["h"])]
    if name == "cs_status":
        return [name, s, draw(p["status_kind"])]
    if name == "set_time":
        return [name, s, draw(p["time"])]
    if name == "set_states":
        x, k = draw(p["states"]), draw(p["n_states"])
        return [name, s, x + [0.0] * max(0, k - len(x)), k]
    if name == "me_arrays":
        which, k = draw(p["which"]), draw(p["n_array"])
        return [name, s, which, k if k is not None else (nz if which == "ind" else nx)]
    if name in ("get_state", "set_state", "free_state"):
        return [name, s, draw(p["sslot"])]
    if name == "serialize_roundtrip":
        return [name, s, draw(p["sslot"]), draw(p["flips"])]
    if name == "serialize_garbage":
        return [name, s, draw(st.sampled_from([0, 8, 64, 4096])), draw(st.integers(0, 255))]
    if name == "directional":
        return [name, s, draw(p["unknowns"]), draw(p["knowns"])]
    if name == "debug_logging":
        return [name, s, draw(st.booleans()), draw(p["categories"])]
    if name == "other_types":
        return [name, s, draw(st.sampled_from([0, meta["n_reals"] + 1]))]
    if name == "null_call":
        return [name, draw(p["null_call"])]
    return [name, s]


def _likely_op(draw, p, meta, s, kind, state, t):
    """An operation a master could send next to an instance of this kind in this state (the
    generator's guess of it): sequences go deep into the state machine, not only bounce off
    its first state."""
    nx = meta["n_states"]

    def pairs(which):
        ps = draw(p[which])
        return [[a for a, _ in ps], [b for _, b in ps]]

    if state == "I":
        return draw(st.sampled_from([
            ["setup", s, True, 1e-6, 0.0, True, 10.0], ["setup", s, False, 0.0, 0.0, False, 0.0],
            ["enter_init", s], ["set_real", s, *pairs("benign_pairs")],
            ["set_real", s, *pairs("wild_pairs")], ["get_state", s, draw(p["sslot"])]]))
    if state == "N":
        return draw(st.sampled_from([
            ["exit_init", s], ["exit_init", s], ["set_real", s, *pairs("benign_pairs")],
            ["set_real", s, *pairs("any_pairs")], ["set_real", s, *pairs("wild_pairs")],
            ["get_real", s, draw(p["good_vrs"])],
            ["directional", s, draw(p["unknowns"]), draw(p["knowns"])]]))
    if kind == CS and state == "C":
        return draw(st.sampled_from([
            ["do_step", s, ["now", 0.0], draw(p["sane_h"])],
            ["do_step", s, ["now", 0.0], draw(p["sane_h"])],
            ["do_step", s, draw(p["t_spec"]), draw(p["h"])],
            ["get_real", s, draw(p["good_vrs"])], ["set_real", s, *pairs("input_pairs")],
            ["set_real", s, *pairs("wild_input")], ["set_real", s, *pairs("any_pairs")],
            ["cs_status", s, draw(p["status_kind"])], ["get_state", s, draw(p["sslot"])],
            ["set_state", s, draw(p["sslot"])], ["terminate", s],
            ["serialize_roundtrip", s, draw(p["sslot"]), draw(p["flips"])],
            ["directional", s, draw(p["unknowns"]), draw(p["knowns"])]]))
    if kind == ME and state == "V":
        return draw(st.sampled_from([
            ["new_discrete_states", s], ["enter_continuous", s], ["enter_continuous", s],
            ["set_time", s, t], ["get_real", s, draw(p["good_vrs"])], ["terminate", s]]))
    if kind == ME and state == "O":
        return draw(st.sampled_from([
            ["set_time", s, t + 0.01], ["me_arrays", s, "der", nx], ["completed_step", s],
            ["me_arrays", s, "ind", meta["n_events"]], ["me_arrays", s, "x", nx],
            ["set_states", s, [1e-3, 0.0, 1e5][:nx], nx], ["enter_event", s],
            ["set_real", s, *pairs("input_pairs")], ["set_real", s, *pairs("wild_input")],
            ["get_real", s, draw(p["good_vrs"])], ["set_time", s, draw(p["time"])],
            ["get_state", s, draw(p["sslot"])], ["set_state", s, draw(p["sslot"])],
            ["terminate", s]]))
    return draw(st.sampled_from([["reset", s], ["get_real", s, draw(p["good_vrs"])],
                                 ["cs_status", s, 2], ["free", s], ["set_state", s, 0]]))


def _predict(kind, state, op):
    """The state after op if it succeeds (the generator's model; the oracle's is exact)."""
    name = op[0]
    go = {"enter_init": ("I", "N"), "terminate": ("CFVO", "T"), "enter_event": ("VO", "V"),
          "enter_continuous": ("V", "O")}
    if name in go and state in go[name][0]:
        return go[name][1]
    if name == "exit_init" and state == "N":
        return "C" if kind == CS else "V"
    if name == "reset":
        return "I"
    return state


@st.composite
def _sequence(draw, meta, max_ops):
    p = _pieces(meta)
    first = draw(st.sampled_from([
        [["instantiate", CS, True, "fuzz", False], ["setup", 0, True, 1e-6, 0.0, True, 10.0],
         ["enter_init", 0], ["exit_init", 0]],
        [["instantiate", ME, True, "fuzz", False], ["setup", 0, False, 0.0, 0.0, False, 0.0],
         ["enter_init", 0], ["exit_init", 0], ["new_discrete_states", 0], ["enter_continuous", 0]],
        [["instantiate", CS, True, "fuzz", True]], [["instantiate", ME, True, "fuzz", True]],
        [["instantiate", CS, True, "fuzz", False], ["instantiate", ME, True, "two", False]]]))
    seq = [list(op) for op in first]
    # the generator's guess of each slot's (kind, state, time)
    slots = [None] * N_SLOTS
    for op in seq:
        if op[0] == "instantiate":
            slots[slots.index(None)] = [op[1], "I", 0.0]
        else:
            slots[op[1]][1] = _predict(slots[op[1]][0], slots[op[1]][1], op)
    for _ in range(draw(st.integers(6, max_ops))):
        live = [k for k, v in enumerate(slots) if v is not None]
        s = draw(st.sampled_from(live)) if live and draw(st.integers(0, 9)) < 8 \
            else draw(st.integers(0, N_SLOTS - 1))
        if slots[s] is not None and draw(st.integers(0, 9)) < 6:
            op = _likely_op(draw, p, meta, s, *slots[s])
        else:
            op = _random_op(draw, p, meta, s)
        seq.append(op)
        if op[0] == "instantiate" and None in slots and op[1] in (CS, ME) and op[2] and op[3] \
                and not op[5]:
            slots[slots.index(None)] = [op[1], "I", 0.0]
        elif op[0] == "free":
            slots[s] = None
        elif slots[s] is not None and op[0] != "null_call":
            slots[s][1] = _predict(slots[s][0], slots[s][1], op)
            if op[0] == "set_time" and _finite(op[2]):
                slots[s][2] = op[2]
            if op[0] == "reset":
                slots[s][2] = 0.0
    return seq


def sequences(meta, max_chunks: int = 24):
    """A call sequence: a list of operations, starting with an instantiation (a master's full
    start-up or a bare one), then a mix of calls a master could make next and random ones."""
    return _sequence(meta, max_chunks)


# ---------------------------------------------------------------------------------------------
# the oracle

CS_ALLOWED = {
    "setup": "I", "enter_init": "I", "exit_init": "N", "terminate": "CF", "reset": "INCFTE",
    "get_real": "NCFTE", "set_real": "INC", "do_step": "C", "cs_status": "CFT",
    "directional": "NCFTE", "cancel_step": "",
}
ME_ALLOWED = {
    "setup": "I", "enter_init": "I", "exit_init": "N", "terminate": "VO", "reset": "INVOTE",
    "get_real": "NVOTE", "set_real": "INVO", "directional": "NVOTE",
    "enter_event": "VO", "new_discrete_states": "V", "enter_continuous": "V",
    "completed_step": "O", "set_time": "VO", "set_states": "O",
    "der": "VOTE", "ind": "NVOTE", "x": "NVOTE", "nom": "IVOTE",
}
CS_ONLY = {"do_step", "cs_status", "cancel_step"}
ME_ONLY = {"enter_event", "new_discrete_states", "enter_continuous", "completed_step",
           "set_time", "set_states", "me_arrays"}


@dataclass
class Shadow:
    """What the oracle knows of one instance."""
    kind: int
    state: str = "I"               # I N C F T E (CS) / I N V O T E (ME)
    benign: bool = True            # only sensible values since the last reset
    bad: frozenset = frozenset()   # vrs of parameters outside their range: init must fail
    stop: float | None = None      # stop time [s] when defined
    known: bool = True             # False after an FMU state of unknown origin was set


@dataclass
class Snapshot:
    shadow: Shadow
    owner: int


@dataclass
class Oracle:
    meta: dict
    shadows: list = field(default_factory=lambda: [None] * N_SLOTS)
    snaps: list = field(default_factory=lambda: [None] * N_STATE_SLOTS)
    calls: int = 0

    # -- helpers ---------------------------------------------------------------------------
    def fail(self, i, rec, why):
        st = rec.get("status")
        name = STATUS_NAMES[st] if isinstance(st, int) and 0 <= st < 6 else st
        raise AssertionError(f"call {i} {rec['op']!r}: {why}\n  status {name}, "
                             f"log {rec.get('log')!r}")

    def benign_value(self, vr, value) -> bool:
        v = self.meta["vars"][vr]
        if not math.isfinite(value):
            return False
        if v["name"] == "solver.rtol":
            return 1e-10 <= value <= 1e-3
        if v["kind"] in ("fixed", "tunable") and v["start"]:
            return 0.4 * abs(v["start"]) <= abs(value) <= 2.5 * abs(v["start"]) \
                and value * v["start"] > 0
        if v["kind"] == "input":
            return abs(value) <= 1e3
        if v["name"] in ("m.s",):
            return abs(value) < 5e-3
        if v["name"] in ("m.v",):
            return abs(value) <= 1.0
        if v["name"] in ("vol.p",):
            return 0.0 <= value <= 2e7
        return value == v["start"]

    @staticmethod
    def settable(kind, state) -> bool:
        if state in "IN":
            return kind != "calculated"
        if state in "VC":
            return kind in ("tunable", "input")
        if state == "O":
            return kind == "input"
        return False

    # -- the check -------------------------------------------------------------------------
    def check(self, trace) -> None:
        for i, rec in enumerate(trace):
            if rec.get("skipped"):
                continue
            self.calls += 1
            self.check_one(i, rec)

    def check_one(self, i, rec):
        name, args = rec["op"][0], rec["op"][1:]
        status = rec.get("status")
        if status is not None and status not in (OK, WARNING, DISCARD, ERROR):
            self.fail(i, rec, "status is not ok/warning/discard/error")
        if name == "instantiate":
            return self.on_instantiate(i, rec, *args)
        if name == "null_call":
            if status != ERROR:
                self.fail(i, rec, "a NULL instance must give fmi2Error")
            return
        slot = args[0]
        sh = self.shadows[slot]
        if rec.get("stale") or sh is None:
            # a freed instance: refused without a crash; nothing to log with
            if name != "free" and status != ERROR:
                self.fail(i, rec, "a call on a freed instance must give fmi2Error")
            return
        statuses = rec.get("statuses", [status] if status is not None else [])
        bad = [s for s in statuses if s != OK]
        logged = [m for m in rec["log"] if m[0] != OK]
        if len(logged) < len(bad) or any(not any(m[0] == s for m in logged) for s in bad):
            self.fail(i, rec, "a non-ok status without a message of that status in the log")
        if any(m[0] in (DISCARD, ERROR) and not m[2].strip() for m in logged):
            self.fail(i, rec, "an empty error message")
        getattr(self, "on_" + name)(i, rec, sh, *args)

    def allowed(self, sh, fname) -> bool:
        table = CS_ALLOWED if sh.kind == CS else ME_ALLOWED
        return sh.state in table.get(fname, "INCFTEVO")

    def wrong_interface(self, sh, name) -> bool:
        return (sh.kind == CS and name in ME_ONLY) or (sh.kind == ME and name in CS_ONLY)

    def expect(self, i, rec, ok_when, error_when=False, lenient=False):
        """error_when: the call must fail with fmi2Error; ok_when: it must succeed."""
        s = rec["status"]
        if error_when:
            if s != ERROR:
                self.fail(i, rec, "must be fmi2Error")
        elif ok_when and not lenient and s != OK:
            self.fail(i, rec, "must be fmi2OK")

    @staticmethod
    def served(rec) -> bool:
        return rec["status"] in (OK, WARNING)

    def settle(self, sh, rec, success=None, refused=False):
        """Move the shadow as FMI 2.0 prescribes for the call's status: fmi2OK / fmi2Warning
        to ``success`` (None: the state is unchanged); fmi2Error to the error state "E" unless
        the call was ``refused`` as wrong (then the instance is as it was); fmi2Discard: as it
        was (callers with a discard state, fmi2DoStep, handle it themselves)."""
        status = rec["status"]
        if status in (OK, WARNING):
            if success is not None:
                sh.state = success
        elif status == ERROR and not refused:
            sh.state = "E"

    def gate(self, i, rec, sh, name, row=None) -> bool:
        """Common precondition: interface and state (row of the state table, default the
        operation's name).  True when the call may proceed."""
        if self.wrong_interface(sh, name) or not self.allowed(sh, row or name):
            if sh.known:
                self.expect(i, rec, False, error_when=True)
            return False
        return True

    # -- per operation -----------------------------------------------------------------------
    def on_instantiate(self, i, rec, kind, guid_ok, iname, logging_on, null_callbacks=False):
        if "handle" not in rec:
            return
        valid = kind in (CS, ME) and guid_ok and bool(iname) and not null_callbacks
        if rec["handle"] != valid:
            self.fail(i, rec, f"instantiate gave {'a' if rec['handle'] else 'no'} instance")
        if not valid and not null_callbacks and not any(m[0] == ERROR for m in rec["log"]):
            self.fail(i, rec, "a refused instantiation must say why")
        if valid:
            self.shadows[rec["slot"]] = Shadow(kind)

    def on_free(self, i, rec, sh, slot):
        # fmi2FreeInstance frees everything the instance allocated, its FMU states included
        self.shadows[slot] = None
        for k, snap in enumerate(self.snaps):
            if snap is not None and snap.owner == slot:
                self.snaps[k] = Snapshot(snap.shadow, None)

    def on_setup(self, i, rec, sh, slot, tol_def, tol, start, stop_def, stop):
        if not self.gate(i, rec, sh, "setup"):
            return
        valid = _finite(start) and (not stop_def or stop >= start) \
            and (not tol_def or (_finite(tol) and tol > 0))
        self.expect(i, rec, valid, error_when=not valid)
        self.settle(sh, rec, refused=not valid)
        if self.served(rec):
            sh.stop = stop if stop_def else None
            if tol_def:     # the tolerance is written into the parameter solver.rtol
                rtol = self.rtol_vr()
                sh.bad = (sh.bad - {rtol}) | ({rtol} if not 1e-14 <= tol <= 0.1 else set())
            if tol_def and not (1e-10 <= tol <= 1e-3) or abs(start) > 1e6:
                sh.benign = False

    def on_enter_init(self, i, rec, sh, slot):
        if self.gate(i, rec, sh, "enter_init"):
            self.expect(i, rec, True)
            self.settle(sh, rec, "N")

    def on_exit_init(self, i, rec, sh, slot):
        if not self.gate(i, rec, sh, "exit_init"):
            return
        self.expect(i, rec, sh.benign and not sh.bad, error_when=bool(sh.bad) and sh.known)
        # a refusal of the parameters is an error of the model, not of the call: state error
        self.settle(sh, rec, "C" if sh.kind == CS else "V")

    def on_terminate(self, i, rec, sh, slot):
        if self.gate(i, rec, sh, "terminate"):
            self.expect(i, rec, True)
            self.settle(sh, rec, "T")

    def on_reset(self, i, rec, sh, slot):
        self.expect(i, rec, True)
        if self.served(rec):
            self.shadows[slot] = Shadow(sh.kind)
        else:
            self.settle(sh, rec)

    def on_debug_logging(self, i, rec, sh, slot, on, cats):
        invalid = any(c not in LOG_CATEGORIES for c in cats)
        self.expect(i, rec, not invalid, error_when=invalid)
        self.settle(sh, rec, refused=invalid)

    def on_get_real(self, i, rec, sh, slot, vrs):
        if not self.gate(i, rec, sh, "get_real"):
            return
        invalid = any(vr >= self.meta["n_reals"] for vr in vrs)
        self.expect(i, rec, sh.benign and sh.known and sh.state != "E", error_when=invalid)
        if rec["status"] == OK and sh.benign and sh.known and sh.state != "E" \
                and not all(map(math.isfinite, rec["values"])):
            self.fail(i, rec, f"fmi2OK with non-finite values {rec['values']}")
        # the model failed to evaluate: fmi2Discard in continuous-time mode, else fmi2Error
        self.settle(sh, rec, refused=invalid)

    def on_set_real(self, i, rec, sh, slot, vrs, values):
        if not self.gate(i, rec, sh, "set_real"):
            return
        meta = self.meta
        invalid = False
        for vr, x in zip(vrs, values):
            if vr >= meta["n_reals"] or meta["vars"][vr] is None:
                invalid = True
                continue
            v = meta["vars"][vr]
            if not self.settable(v["kind"], sh.state) or not math.isfinite(x):
                invalid = True
            elif v["kind"] == "tunable" and sh.state not in "IN" and not v["min"] <= x <= v["max"]:
                invalid = True
        self.expect(i, rec, not invalid, error_when=invalid and sh.known)
        self.settle(sh, rec, refused=invalid)
        if self.served(rec):
            for vr, x in zip(vrs, values):
                v = meta["vars"][vr]
                if v["kind"] in ("fixed", "tunable"):
                    bad = not v["min"] <= x <= v["max"]
                    sh.bad = (sh.bad - {vr}) | ({vr} if bad else set())
                if not self.benign_value(vr, x):
                    sh.benign = False

    def on_other_types(self, i, rec, sh, slot, vr):
        if rec["statuses"] != [ERROR, ERROR]:
            self.fail(i, rec, "the model has no Integer or Boolean variables: both must fail")

    def on_directional(self, i, rec, sh, slot, unknowns, knowns):
        if not self.gate(i, rec, sh, "directional"):
            return
        m = self.meta
        invalid = any(u not in m["derivatives"] + m["outputs"] for u in unknowns) \
            or any(k not in m["states"] + m["inputs"] for k in knowns)
        self.expect(i, rec, sh.benign and sh.known and sh.state != "E", error_when=invalid)
        self.settle(sh, rec, refused=invalid)

    def on_do_step(self, i, rec, sh, slot, t_spec, h):
        if not self.gate(i, rec, sh, "do_step"):
            return
        t, t_now = rec["t"], rec["t_now"]
        invalid = not (_finite(t) and _finite(h) and h > 0)
        if not invalid and t_now is not None \
                and abs(t - t_now) > COMM_TOL * max(1.0, abs(t_now)):
            invalid = True
        if not invalid and (not math.isfinite(t + h)
                            or (sh.stop is not None
                                and t + h > sh.stop + COMM_TOL * max(1.0, abs(sh.stop)))):
            invalid = True
        sane = sh.benign and sh.known and t_now is not None and h <= 10.0
        self.expect(i, rec, sane, error_when=invalid and sh.known)
        # with an explicit communication point the FMU's time is not known (t_now None): an
        # fmi2Error may be the refusal of a point that is not the FMU's time
        self.settle(sh, rec, refused=invalid or t_now is None)
        if rec["status"] == DISCARD:        # only part of the step computed (4.2.4)
            sh.state = "F"

    def on_cs_status(self, i, rec, sh, slot, kind):
        if not self.gate(i, rec, sh, "cs_status"):
            return
        real, boolean, _ = rec["statuses"]
        if (real == OK) != (kind == 2) or (boolean == OK) != (kind == 3):
            self.fail(i, rec, "fmi2GetRealStatus answers fmi2LastSuccessfulTime, "
                      "fmi2GetBooleanStatus fmi2Terminated, the rest is fmi2Discard")

    def on_cancel_step(self, i, rec, sh, slot):
        self.expect(i, rec, False, error_when=True)

    def on_enter_event(self, i, rec, sh, slot):
        if self.gate(i, rec, sh, "enter_event"):
            self.expect(i, rec, True)
            self.settle(sh, rec, "V")

    def on_new_discrete_states(self, i, rec, sh, slot):
        if self.gate(i, rec, sh, "new_discrete_states"):
            self.expect(i, rec, sh.benign and sh.known)
            self.settle(sh, rec)

    def on_enter_continuous(self, i, rec, sh, slot):
        if self.gate(i, rec, sh, "enter_continuous"):
            self.expect(i, rec, True)
            self.settle(sh, rec, "O")

    def on_completed_step(self, i, rec, sh, slot):
        if self.gate(i, rec, sh, "completed_step"):
            self.expect(i, rec, sh.benign and sh.known)
            # fmi2Discard (the step's end could not be evaluated): the integrator retries;
            # fmi2Error (the accepted point itself is invalid, e.g. cavitation): state error
            self.settle(sh, rec)

    def on_set_time(self, i, rec, sh, slot, t):
        if self.gate(i, rec, sh, "set_time"):
            self.expect(i, rec, _finite(t), error_when=not _finite(t))
            self.settle(sh, rec, refused=not _finite(t))
            if self.served(rec) and abs(t) > 100:
                sh.benign = False

    def on_set_states(self, i, rec, sh, slot, x, n):
        if self.gate(i, rec, sh, "set_states"):
            wrong = n != self.meta["n_states"]
            self.expect(i, rec, not wrong, error_when=wrong)
            self.settle(sh, rec, refused=wrong)
            if self.served(rec) and not all(
                    self.benign_value(vr, v) for vr, v in zip(self.meta["states"], x)):
                sh.benign = False

    def on_me_arrays(self, i, rec, sh, slot, which, n):
        if not self.gate(i, rec, sh, "me_arrays", which):
            return
        want = self.meta["n_events"] if which == "ind" else self.meta["n_states"]
        wrong = n != want
        self.expect(i, rec, (sh.benign and sh.known and sh.state != "E") or which in ("x", "nom"),
                    error_when=wrong)
        self.settle(sh, rec, refused=wrong)
        if rec["status"] == OK and which == "der" and sh.benign and sh.known \
                and not all(map(math.isfinite, rec["values"])):
            self.fail(i, rec, "fmi2OK with non-finite derivatives")

    def on_get_state(self, i, rec, sh, slot, k):
        self.expect(i, rec, True)
        if self.served(rec):
            self.snaps[k] = Snapshot(replace(sh), slot)
        self.settle(sh, rec)

    def on_set_state(self, i, rec, sh, slot, k):
        snap = self.snaps[k]
        if not rec["state_given"] or (snap is not None and snap.owner is None):
            self.expect(i, rec, False, error_when=True)
            return
        smuggles = snap is not None and bool(snap.shadow.bad) and sh.state not in "IN"
        self.expect(i, rec, not smuggles, error_when=smuggles and sh.known)
        if self.served(rec) and snap is not None:
            self.restore(sh, snap.shadow)
        # a state of unknown origin (snap None) may be refused as foreign: not an error state
        self.settle(sh, rec, refused=smuggles or snap is None)

    def rtol_vr(self) -> int:
        return next(vr for vr, v in enumerate(self.meta["vars"])
                    if v and v["name"] == "solver.rtol")

    def restore(self, sh, saved):
        steps = "CF"
        if sh.kind == CS and sh.state in steps and saved.state in steps and saved.kind == CS:
            sh.state = saved.state
        sh.benign = sh.benign and saved.benign
        sh.bad = saved.bad            # every real comes back, the parameters included
        if saved.kind != sh.kind:
            sh.benign = False

    def on_free_state(self, i, rec, sh, slot, k):
        dead = self.snaps[k] is not None and self.snaps[k].owner is None
        self.expect(i, rec, not dead)
        self.settle(sh, rec, refused=dead)
        if self.served(rec) and self.snaps[k] is not None and self.snaps[k].owner is not None:
            self.snaps[k] = Snapshot(self.snaps[k].shadow, None)      # freed: never valid again

    def on_serialize_roundtrip(self, i, rec, sh, slot, k, flips):
        snap = self.snaps[k]
        if snap is None or snap.owner is None:
            if rec["status"] != ERROR:
                self.fail(i, rec, "serializing no state (or a freed one) must fail")
            return
        if not flips:
            smuggles = bool(snap.shadow.bad) and sh.state not in "IN"
            self.expect(i, rec, not smuggles, error_when=smuggles and sh.known)
            if self.served(rec):
                self.restore(sh, snap.shadow)
            self.settle(sh, rec, refused=smuggles)
        elif self.served(rec):
            # corrupted but accepted: the numbers may be anything now
            self.restore(sh, snap.shadow)
            sh.benign = False

    def on_serialize_garbage(self, i, rec, sh, slot, size, fill):
        if rec["status"] != ERROR:
            self.fail(i, rec, "bytes that were never a state must be refused")

    def on_foreign_state(self, i, rec, sh, slot):
        self.expect(i, rec, False, error_when=True)
