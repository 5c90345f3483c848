"""The FMI 2.0 interface of the runtime, call by call: Jacobians, state machine, bad arguments,
FMU states, failures and logging.  fmpy raises FMICallException for fmi2Discard and fmi2Error;
the point of most tests is that the call fails with a message and the instance stays usable."""
from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2LastSuccessfulTime, fmi2Terminated

M, C, D = 1.0, (2 * math.pi) ** 2, 0.5


def start_cs(inst, tolerance=1e-8):
    inst.fmu.setupExperiment(tolerance=tolerance, startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()


def start_me(inst):
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.fmu.exitInitializationMode()
    assert inst.fmu.newDiscreteStates()[:4] == (False, False, False, False)
    inst.fmu.enterContinuousTimeMode()


def raw(inst, name, *argtypes):
    """An FMI function straight from the binary, also one fmpy does not load for this type."""
    f = getattr(inst.fmu.dll, name)
    f.argtypes = [ctypes.c_void_p, *argtypes]
    f.restype = ctypes.c_int
    return f


def msd_jacobian(m, c, d):
    """d(der(s), der(v), s, spring.f) / d(s, v, F) of m der(v) = F - c s - d v."""
    return np.array([[0, 1, 0], [-c / m, -d / m, 1 / m], [1, 0, 0], [c, 0, 0]], dtype=float)


def directional_jacobian(inst):
    unknowns = [inst.vr[n] for n in ("der(s)", "der(v)", "s", "spring.f")]
    knowns = [inst.vr[n] for n in ("s", "v", "F")]
    cols = [inst.fmu.getDirectionalDerivative(unknowns, knowns, list(e)) for e in np.eye(3)]
    return np.array(cols).T


def test_directional_derivatives_equal_the_analytic_jacobian_in_co_simulation(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.set(m=2.0, c=50.0, d=3.0)
    inst.fmu.exitInitializationMode()
    inst.fmu.doStep(0.0, 0.1)
    assert np.allclose(directional_jacobian(inst), msd_jacobian(2.0, 50.0, 3.0), rtol=1e-15)
    # a seed combination is the same combination of columns
    vrs = [inst.vr["der(v)"]]
    combo = inst.fmu.getDirectionalDerivative(vrs, [inst.vr["s"], inst.vr["v"]], [2.0, -1.0])
    assert combo[0] == pytest.approx(2 * (-50.0 / 2.0) - (-3.0 / 2.0), rel=1e-15)


def test_directional_derivatives_equal_the_analytic_jacobian_in_model_exchange(msd_fmu, instance):
    inst = instance(msd_fmu, "ME")
    start_me(inst)
    inst.fmu.setContinuousStates((ctypes.c_double * 2)(0.03, -0.2), 2)
    inst.set(F=4.0)
    assert np.allclose(directional_jacobian(inst), msd_jacobian(M, C, D), rtol=1e-15)
    dx = (ctypes.c_double * 2)()
    inst.fmu.getDerivatives(dx, 2)
    assert list(dx) == pytest.approx([-0.2, (4.0 - C * 0.03 - D * -0.2) / M], rel=1e-15)


def test_directional_derivative_rejects_a_parameter_as_known(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    start_cs(inst)
    with pytest.raises(FMICallException):
        inst.fmu.getDirectionalDerivative([inst.vr["der(v)"]], [inst.vr["m"]], [1.0])
    assert "known vr 0 (m) is neither a state nor an input" in inst.log()
    with pytest.raises(FMICallException):
        inst.fmu.getDirectionalDerivative([inst.vr["v"]], [inst.vr["s"]], [1.0])
    assert "unknown vr 5 (v) is neither a state derivative nor an output" in inst.log()


def test_calls_in_the_wrong_state_fail_and_the_instance_recovers(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    with pytest.raises(FMICallException):
        inst.get("s")                                # instantiated: no getters yet
    with pytest.raises(FMICallException):
        inst.fmu.doStep(0.0, 0.1)                    # not initialized
    with pytest.raises(FMICallException):
        inst.fmu.exitInitializationMode()
    assert "fmi2DoStep may not be called in state instantiated" in inst.log()
    start_cs(inst)
    with pytest.raises(FMICallException):
        inst.fmu.setupExperiment(startTime=0.0)       # too late
    set_time = raw(inst, "fmi2SetTime", ctypes.c_double)
    assert set_time(inst.fmu.component, 1.0) == fmi2Error   # a Model Exchange function
    assert "fmi2SetTime is a Model Exchange function" in inst.log()
    with pytest.raises(FMICallException):
        inst.fmu.cancelStep()                        # no asynchronous step to cancel
    inst.fmu.doStep(0.0, 0.1)                        # and it still works
    assert inst.get("s")[0] == pytest.approx(0.1 * math.cos(2 * math.pi * 0.1), rel=0.05)
    inst.fmu.terminate()
    with pytest.raises(FMICallException):
        inst.fmu.doStep(0.1, 0.1)
    inst.get("s")                                    # getters stay allowed after terminate


def test_model_exchange_calls_in_the_wrong_state_fail(msd_fmu, instance):
    inst = instance(msd_fmu, "ME")
    dx = (ctypes.c_double * 2)()
    with pytest.raises(FMICallException):
        inst.fmu.getDerivatives(dx, 2)
    inst.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        inst.fmu.setContinuousStates(dx, 2)          # only in continuous-time mode
    inst.fmu.exitInitializationMode()
    do_step = raw(inst, "fmi2DoStep", ctypes.c_double, ctypes.c_double, ctypes.c_int)
    assert do_step(inst.fmu.component, 0.0, 0.1, 1) == fmi2Error   # a Co-Simulation function
    with pytest.raises(FMICallException):
        inst.fmu.getDerivatives(dx, 3)               # wrong nx
    assert "nx = 3, but model 'MassSpringDamper' has 2" in inst.log()


def test_null_component_is_an_error_not_a_crash(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    f = inst.fmu._functions
    value = (ctypes.c_double * 1)()
    vr = (ctypes.c_uint * 1)(0)
    assert f["fmi2GetReal"](None, vr, 1, value) == fmi2Error
    assert f["fmi2DoStep"](None, 0.0, 0.1, 1) == fmi2Error
    assert f["fmi2EnterInitializationMode"](None) == fmi2Error
    assert f["fmi2Terminate"](None) == fmi2Error
    f["fmi2FreeInstance"](None)


def test_bad_value_references_are_named(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    start_cs(inst)
    with pytest.raises(FMICallException):
        inst.fmu.getReal([4, 1234])
    assert "value reference 1234 is not a variable of model 'MassSpringDamper'" in inst.log()
    with pytest.raises(FMICallException):
        inst.fmu.setReal([99], [1.0])
    assert "value reference 99" in inst.log()
    # the model has only Reals: no Integer/Boolean/String access, except of nothing
    assert inst.fmu.getInteger([]) == [] and inst.fmu.getBoolean([]) == []
    inst.fmu.setInteger([], [])
    with pytest.raises(FMICallException):
        inst.fmu.getInteger([0])
    with pytest.raises(FMICallException):
        inst.fmu.setString([0], ["x"])
    assert "has no Integer variables" in inst.log()


def test_what_may_be_set_when(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    start_cs(inst)
    with pytest.raises(FMICallException):
        inst.set(**{"solver.rtol": 1e-3})          # fixed parameter after initialization
    assert "solver.rtol (vr 3) is a fixed parameter and cannot be set in state stepComplete" \
        in inst.log()
    with pytest.raises(FMICallException):
        inst.set(s=0.5)                            # a state: only before initialization ends
    with pytest.raises(FMICallException):
        inst.set(**{"spring.f": 1.0})              # calculated
    with pytest.raises(FMICallException):
        inst.set(c=-1.0)                           # tunable, but outside its range
    assert "parameter c = -1 is outside its valid range [0, inf]" in inst.log()
    inst.set(F=1.0, c=10.0)                        # input and tunable parameter between steps
    inst.fmu.doStep(0.0, 50.0)                     # long enough to settle at F / c
    assert inst.get("s")[0] == pytest.approx(1.0 / 10.0, rel=1e-6)


def test_do_step_rejects_bad_step_sizes_and_communication_points(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    start_cs(inst)
    for h in (0.0, -0.1, float("nan"), float("inf")):
        with pytest.raises(FMICallException):
            inst.fmu.doStep(0.0, h)
    assert "the size must be finite and > 0" in inst.log()
    with pytest.raises(FMICallException):
        inst.fmu.doStep(0.5, 0.1)
    assert "currentCommunicationPoint = 0.5 s, but the FMU is at t = 0 s" in inst.log()
    inst.fmu.doStep(0.0, 0.1)
    assert inst.fmu.getRealStatus(fmi2LastSuccessfulTime) == 0.1


def test_guid_mismatch_refuses_to_instantiate(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    inst.fmu.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="Failed to instantiate"):
        inst.fmu.instantiate(callbacks=inst.fmu.callbacks)
    assert "GUID '{00000000-0000-0000-0000-000000000000}' does not match" in inst.log()
    inst.fmu.guid = inst.md.guid


def test_parameter_outside_its_range_fails_initialization_naming_it(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.set(m=-2.0)
    with pytest.raises(FMICallException):
        inst.fmu.exitInitializationMode()
    assert "parameter m = -2 is outside its valid range [1e-06, inf]" in inst.log()
    inst.fmu.reset()                          # back to the start values
    start_cs(inst)
    assert inst.get("m") == [1.0]


def test_setup_experiment_tolerance_becomes_solver_rtol(msd_fmu, instance):
    inst = instance(msd_fmu, "CS")
    with pytest.raises(FMICallException):
        inst.fmu.setupExperiment(tolerance=-1.0, startTime=0.0)
    inst.fmu.setupExperiment(tolerance=3e-9, startTime=0.0)
    inst.fmu.enterInitializationMode()
    assert inst.get("solver.rtol") == [3e-9]


def test_restoring_an_fmu_state_replays_the_same_trajectory(zone_ball_fmu, instance):
    inst = instance(zone_ball_fmu, "CS")
    start_cs(inst)
    inst.fmu.doStep(0.0, 0.5)
    saved = inst.fmu.getFMUstate()
    serialized = inst.fmu.serializeFMUstate(saved)

    def run():
        t, out = 0.5, []
        while t < 2.0 - 1e-12:
            inst.fmu.doStep(t, 0.25)             # crosses the zone twice
            t += 0.25
            out.append(inst.get("h", "v"))
        return out

    first = run()
    inst.fmu.setFMUstate(saved)
    assert run() == first
    restored = inst.fmu.deSerializeFMUstate(serialized)
    inst.fmu.setFMUstate(restored)
    assert run() == first
    inst.fmu.freeFMUstate(restored)
    inst.fmu.freeFMUstate(saved)
    with pytest.raises(FMICallException):
        inst.fmu.deSerializeFMUstate(serialized[:-8])
    with pytest.raises(FMICallException):
        inst.fmu.deSerializeFMUstate(b"\0" * len(serialized))
    assert "not a serialized state of model 'ZoneBall'" in inst.log()


def test_failed_integration_discards_the_step_and_says_where(blowup_fmu, instance):
    """der(y) = y^2 reaches y_max = 1e6 at t = 1 - 1e-6; the step fails there, cleanly."""
    inst = instance(blowup_fmu, "CS")
    start_cs(inst, tolerance=1e-6)
    with pytest.raises(FMICallException) as e:
        inst.fmu.doStep(0.0, 2.0)
    assert e.value.status == fmi2Discard
    t_last = inst.fmu.getRealStatus(fmi2LastSuccessfulTime)
    assert 0.9999 < t_last < 1.0
    (y,) = inst.get("y")
    assert 0.5e6 < y <= 1e6                          # crept up to y_max, never past it
    assert not inst.fmu.getBooleanStatus(fmi2Terminated)
    log = inst.log()
    assert "fmi2DoStep from t = 0 s to 2 s stopped at t = 0.99" in log
    assert "exceeds y_max" in log
    with pytest.raises(FMICallException):
        inst.fmu.doStep(t_last, 0.1)                 # stepFailed: no more steps
    inst.fmu.terminate()


def test_modes_without_a_consistent_value_are_reported_as_chattering(chatter_fmu, instance):
    inst = instance(chatter_fmu, "CS")
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        inst.fmu.exitInitializationMode()
    assert "chattering" in inst.log()


def test_debug_log_reports_events_and_statistics(zone_ball_fmu, instance):
    inst = instance(zone_ball_fmu, "CS", logging_on=True)
    inst.fmu.setDebugLogging(True, ["logEvents", "logSolver"])
    with pytest.raises(FMICallException):
        inst.fmu.setDebugLogging(True, ["logEverything"])
    start_cs(inst)
    inst.fmu.doStep(0.0, 1.0)
    inst.fmu.terminate()
    log = inst.log()
    assert log.count("state event at t = 0.6385508568") == 1   # sqrt(2 (3 - 1) / 9.81)
    assert "mode +1 -> -1" in log
    assert "events" in log and "Jacobians" in log
    assert "fmi2DoStep" not in log                               # logCalls is off
    quiet = instance(zone_ball_fmu, "CS", logging_on=False)
    start_cs(quiet)
    quiet.fmu.doStep(0.0, 1.0)
    assert quiet.messages == []


def test_step_size_carries_across_communication_points(msd_fmu, instance):
    """Cutting [0, 2] s into 20 communication steps costs barely more integrator steps than one
    doStep over it: each step starts from the last step size, not from a tiny new guess."""
    def steps_for(n):
        inst = instance(msd_fmu, "CS")
        start_cs(inst, tolerance=1e-8)
        for k in range(n):
            inst.fmu.doStep(k * 2.0 / n, 2.0 / n)
        steps, rejected, _ = inst.stats()
        assert rejected == 0
        return steps

    one = steps_for(1)
    assert 50 < one < 500
    assert steps_for(20) <= one + 20
    assert steps_for(2000) == 2000      # shorter than the natural step: one step per interval
