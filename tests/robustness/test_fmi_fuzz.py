"""FMI API misuse: random call sequences on a real hydromech FMU never crash the importer, and
every wrong call is refused with fmi2Error (fmi2Discard where the standard says so) and a
logged reason.  fmi_fuzz.py holds the strategies and the oracle, fmi_ops.py the calls.

Freed instances: calling into one is undefined behaviour by the standard.  The runtime keeps a
registry of its live instances and FMU states and refuses any other pointer with fmi2Error
before touching it, so a stale handle or a double free is harmless (it cannot be logged: the
logger belonged to the freed instance).  Those sequences run in a child process (fmi_driver.py)
so that, should the registry fail, the crash is a test failure rather than the end of pytest.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import fmi_ops
from fmi_fuzz import Oracle, sequences
from fmi_ops import CS, DISCARD, ERROR, ME, OK, Runner

HERE = Path(__file__).parent
COUNTS = {"sequences": 0, "calls": 0, "child_sequences": 0}


@pytest.fixture(scope="module")
def lib(fuzz_lib_path):
    return fmi_ops.load(str(fuzz_lib_path))


def run_checked(lib, meta, seq, unsafe=False):
    runner = Runner(lib, meta, unsafe=unsafe)
    try:
        trace = runner.run(seq)
    finally:
        runner.close()
    oracle = Oracle(meta)
    oracle.check(trace)
    COUNTS["sequences"] += 1
    COUNTS["calls"] += oracle.calls
    return trace


@pytest.mark.slow
@settings(max_examples=250, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_random_call_sequences_are_refused_or_served_never_crash(lib, fuzz_meta, data):
    run_checked(lib, fuzz_meta, data.draw(sequences(fuzz_meta), label="sequence"))


def run_in_child(lib_path, meta, seqs, env=None, timeout=120):
    """Run the sequences with unsafe=True in a fresh interpreter; returns (traces, process)."""
    proc = subprocess.run(
        [sys.executable, str(HERE / "fmi_driver.py"), str(lib_path)],
        input=json.dumps({"meta": meta, "sequences": seqs}), capture_output=True, text=True,
        timeout=timeout, env=env)
    traces = json.loads(proc.stdout) if proc.returncode == 0 and proc.stdout else None
    return traces, proc


FREE_THEN_USE = st.sampled_from([
    ["free", 0], ["free", 0], ["get_real", 0, [0]], ["do_step", 0, ["now", 0.0], 0.01],
    ["reset", 0], ["set_real", 0, [0], [1.0]], ["exit_init", 0], ["get_state", 0, 0],
    ["set_state", 0, 0], ["free_state", 0, 0], ["debug_logging", 0, True, []],
    ["me_arrays", 0, "der", 3], ["terminate", 0]])


@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_freed_instances_and_states_are_refused_not_used(fuzz_lib_path, fuzz_meta, data):
    """Double free, calls on a freed instance and on FMU states that died with it."""
    seq = data.draw(sequences(fuzz_meta, max_chunks=8), label="before")
    seq += [["instantiate", CS, True, "fuzz", False], ["get_state", 0, 0]]
    seq += data.draw(st.lists(FREE_THEN_USE, min_size=2, max_size=10), label="after")
    traces, proc = run_in_child(fuzz_lib_path, fuzz_meta, [seq])
    assert proc.returncode == 0, f"the driver died ({proc.returncode}):\n{proc.stderr[-3000:]}"
    Oracle(fuzz_meta).check(traces[0])
    COUNTS["child_sequences"] += 1


def test_a_stale_handle_is_refused_even_when_its_memory_is_reused(fuzz_lib_path, fuzz_meta):
    """Free an instance, make and free many more (the allocator hands the same memory out
    again and again), then call the stale handle: fmi2Error every time, and a double free is
    harmless.  (Were the memory a live instance again, the stale handle would be that instance:
    the one case a registry of pointers cannot tell apart.)"""
    seq = [["instantiate", CS, True, "a", False], ["free", 0]]
    for _ in range(5):
        seq += [["instantiate", ME, True, "b", False], ["instantiate", CS, True, "c", False],
                ["free", 1], ["free", 2]]
    seq += [["get_real", 0, [0]], ["free", 0], ["reset", 0], ["free", 0]]
    traces, proc = run_in_child(fuzz_lib_path, fuzz_meta, [seq])
    assert proc.returncode == 0, proc.stderr[-3000:]
    stale = [r for r in traces[0] if r.get("stale") and r["op"][0] != "free"]
    assert stale and all(r["status"] == ERROR for r in stale)


def test_a_sequence_of_a_real_master_runs_to_the_end(lib, fuzz_meta):
    """The oracle's own sanity: the canonical CS and ME sequences succeed call by call."""
    nx = fuzz_meta["n_states"]
    seq = [["instantiate", CS, True, "cs", True], ["setup", 0, True, 1e-6, 0.0, True, 1.0],
           ["enter_init", 0], ["set_real", 0, [fuzz_meta["inputs"][0]], [50.0]], ["exit_init", 0]]
    seq += [["do_step", 0, ["now", 0.0], 0.1]] * 10
    seq += [["get_real", 0, fuzz_meta["outputs"]], ["terminate", 0], ["free", 0],
            ["instantiate", ME, True, "me", False], ["setup", 0, False, 0.0, 0.0, False, 0.0],
            ["enter_init", 0], ["exit_init", 0], ["new_discrete_states", 0],
            ["enter_continuous", 0], ["set_time", 0, 0.01], ["me_arrays", 0, "der", nx],
            ["completed_step", 0], ["terminate", 0]]
    trace = run_checked(lib, fuzz_meta, seq)
    assert [r["status"] for r in trace if "status" in r] == [OK] * (len(seq) - 3)
    assert trace[15]["values"][0] > 1e-3        # the 50 N push moved the mass


# ---- regressions: what the fuzzer found, one fact each ------------------------------------------

def start_cs(stop=10.0):
    return [["instantiate", CS, True, "r", False], ["setup", 0, True, 1e-6, 0.0, True, stop],
            ["enter_init", 0], ["exit_init", 0]]


def statuses(trace):
    return [r.get("status") for r in trace]


def test_a_step_past_the_stop_time_is_an_error(lib, fuzz_meta):
    """FMI 2.0 (fmi2SetupExperiment): computing past a defined stopTime is fmi2Error; a last
    step that overshoots it by round-off is not."""
    trace = run_checked(lib, fuzz_meta, start_cs(stop=0.05) + [
        ["do_step", 0, ["now", 0.0], 0.03], ["do_step", 0, ["now", 0.0], 0.03],
        ["do_step", 0, ["now", 0.0], 0.02 * (1 + 1e-12)]])
    assert statuses(trace)[-3:] == [OK, ERROR, OK]
    assert "would pass stopTime = 0.050000000000000003 s" in trace[-2]["log"][0][2]


def test_huge_steps_whose_end_is_not_finite_are_refused(lib, fuzz_meta):
    trace = run_checked(lib, fuzz_meta, [
        ["instantiate", CS, True, "r", False], ["setup", 0, False, 0.0, 1e308, False, 0.0],
        ["enter_init", 0], ["exit_init", 0], ["do_step", 0, ["now", 0.0], 1e308]])
    assert trace[-1]["status"] == ERROR and "not finite" in trace[-1]["log"][0][2]


def test_infinite_values_are_refused_like_nan(lib, fuzz_meta):
    """An inf parameter, input or start value only shows up later, as a NaN somewhere else."""
    m, F = 0, fuzz_meta["inputs"][0]
    trace = run_checked(lib, fuzz_meta, [
        ["instantiate", CS, True, "r", False], ["set_real", 0, [m], [float("inf")]],
        ["set_real", 0, [F], [float("-inf")]], ["set_real", 0, [m], [3.0]]])
    assert statuses(trace)[1:] == [ERROR, ERROR, OK]
    assert "value for m.m (vr 0) is inf; values must be finite" in trace[1]["log"][0][2]


def test_a_tiny_communication_step_does_not_poison_the_next(lib, fuzz_meta):
    """A step of 5e-324 s (a master landing on an event) takes no solver step; its step-size
    estimate was carried into the next communication step, which then started below the
    step-size floor and was discarded."""
    trace = run_checked(lib, fuzz_meta, start_cs() + [
        ["do_step", 0, ["now", 0.0], 5e-324], ["do_step", 0, ["now", 0.0], 0.01],
        ["do_step", 0, ["now", 0.0], 1e-13], ["do_step", 0, ["now", 0.0], 0.01]])
    assert statuses(trace)[-4:] == [OK] * 4


def test_a_saved_state_cannot_bring_bad_parameters_past_initialization(lib, fuzz_meta):
    trace = run_checked(lib, fuzz_meta, [
        ["instantiate", CS, True, "r", False], ["set_real", 0, [0], [-1.0]], ["get_state", 0, 0],
        ["set_real", 0, [0], [2.0]], ["setup", 0, False, 0.0, 0.0, False, 0.0],
        ["enter_init", 0], ["exit_init", 0], ["set_state", 0, 0],
        ["do_step", 0, ["now", 0.0], 0.01]])
    assert statuses(trace)[-2:] == [ERROR, OK]
    assert "parameter m.m = -1, outside its valid range [0, inf]" in trace[-2]["log"][0][2]


def test_corrupt_serialized_states_are_refused(lib, fuzz_meta):
    """The state field (bytes 16..19), the time (32..39) and the statistics of a serialized
    state come from outside; garbage there used to set an arbitrary FMI state or cast NaN to
    long (undefined behaviour)."""
    nan = [(b, m) for b, m in zip(range(32, 40), (0, 0, 0, 0, 0, 0, 0xF8, 0x7F))]
    # state = 0x40 (no such state), two states at once, time = NaN, a negative evaluation count
    for flips in ([[16, 0x40]], [[17, 0x01]], [list(f) for f in nan], [[95, 0x80]]):
        trace = run_checked(lib, fuzz_meta, start_cs() + [
            ["get_state", 0, 0], ["serialize_roundtrip", 0, 0, flips]])
        assert trace[-1]["status"] == ERROR and trace[-1]["stage"] == "deserialize", flips
        assert "is corrupt" in trace[-1]["log"][0][2]


def test_fmu_states_are_freed_with_their_instance(fuzz_lib_path, fuzz_meta):
    """fmi2FreeInstance frees all the instance allocated (FMI 2.0, 2.1.5), its FMU states
    too; one of them handed to another instance afterwards is refused, not read."""
    seq = [["instantiate", CS, True, "a", False], ["instantiate", CS, True, "b", False],
           ["get_state", 0, 0], ["free", 0], ["set_state", 1, 0], ["free_state", 1, 0]]
    traces, proc = run_in_child(fuzz_lib_path, fuzz_meta, [seq])
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert statuses(traces[0])[-2:] == [ERROR, ERROR]
    assert "is not a state of model 'fuzz_rig'" in traces[0][-2]["log"][0][2]


def test_a_failed_integrator_step_leaves_the_instance_in_the_error_state(lib, fuzz_meta):
    """fmi2CompletedIntegratorStep at a point outside the valid range (cavitation: a pressure of
    -1e300 Pa set as a state) is fmi2Error, and after fmi2Error only the error state's calls
    remain (FMI 2.0, 2.1.3): continuing the integration is refused, fmi2Reset is served.  The
    oracle used to keep such an instance in continuous-time mode and demand fmi2OK of the next
    fmi2SetTime, so the fuzz test failed whenever it drew this sequence."""
    nx = fuzz_meta["n_states"]
    p = next(k for k, vr in enumerate(fuzz_meta["states"])
             if fuzz_meta["vars"][vr]["name"] == "vol.p")
    x = [1e-3, 0.0, 1e5][:nx]
    x[p] = -1e300
    trace = run_checked(lib, fuzz_meta, [
        ["instantiate", ME, True, "r", False], ["setup", 0, False, 0.0, 0.0, False, 0.0],
        ["enter_init", 0], ["exit_init", 0], ["new_discrete_states", 0],
        ["enter_continuous", 0], ["set_states", 0, x, nx], ["completed_step", 0],
        ["set_time", 0, 0.01], ["enter_event", 0], ["get_real", 0, [0]], ["reset", 0]])
    assert statuses(trace)[-5:] == [ERROR, ERROR, ERROR, OK, OK]
    assert "left its valid range" in trace[-5]["log"][0][2]
    assert "may not be called in state error" in trace[-4]["log"][0][2]


def test_the_oracle_follows_an_error_into_the_error_state(fuzz_meta):
    """The oracle itself: after a valid call that failed with fmi2Error it demands fmi2Error of
    a call the error state does not allow; after a call refused for a bad argument it does
    not (the instance is as it was)."""
    nx = fuzz_meta["n_states"]
    ok = {"status": OK, "log": []}
    err = {"status": ERROR, "log": [(ERROR, "logStatusError", "refused")]}
    start = [["instantiate", ME, True, "r", False], ["setup", 0, False, 0.0, 0.0, False, 0.0],
             ["enter_init", 0], ["exit_init", 0], ["new_discrete_states", 0],
             ["enter_continuous", 0], ["set_states", 0, [-1e300] * nx, nx]]   # no more benign

    def trace(failing, then_status):
        recs = [{"op": start[0], "handle": True, "slot": 0, "log": []}]
        recs += [dict(ok, op=op) for op in start[1:]]
        return recs + [dict(err, op=failing), dict(then_status, op=["set_time", 0, 0.01])]

    served_after_error = trace(["completed_step", 0], ok)
    with pytest.raises(AssertionError, match="must be fmi2Error"):
        Oracle(fuzz_meta).check(served_after_error)
    Oracle(fuzz_meta).check(trace(["completed_step", 0], err))
    # a wrong array length is refused, the instance stays in continuous-time mode
    Oracle(fuzz_meta).check(trace(["set_states", 0, [0.0] * (nx + 1), nx + 1], ok))
    with pytest.raises(AssertionError, match="must be fmi2OK"):
        Oracle(fuzz_meta).check(trace(["set_states", 0, [0.0] * (nx + 1), nx + 1], err))
    # fmi2Discard of a Model Exchange evaluation: the integrator may retry, no state change
    discard = {"status": DISCARD, "log": [(DISCARD, "logStatusDiscard", "retry")]}
    recs = trace(["completed_step", 0], ok)
    recs[-2] = dict(discard, op=["completed_step", 0])
    Oracle(fuzz_meta).check(recs)


@pytest.fixture(scope="module", autouse=True)
def report_counts():
    yield
    print(f"\nFMI fuzzing: {COUNTS['sequences']} sequences ({COUNTS['calls']} calls) in "
          f"process, {COUNTS['child_sequences']} with freed instances in a child process")
