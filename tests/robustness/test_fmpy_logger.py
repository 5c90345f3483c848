"""fmpy's native log proxy has one global target, which each fmpy call with a logger of its own
points at that logger and leaves dangling when it returns.  An FMU that logs afterwards -- one
instantiated with fmpy's default callbacks, hydromech's diagnosis runner, a worker forked from
this process -- then called freed memory and crashed the host (found by the diagnosis tests:
a fit that drove a chamber below vacuum logged the refused step).  Each case runs in a child
interpreter, so a crash fails the test instead of ending the test run."""
import os
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent(r'''
    import gc, sys
    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    import hydromech
    from hydromech import SimulationError
    from hydromech.components import hydraulic as hy
    from hydromech.diagnose.runner import Runner

    sys.path.insert(0, sys.argv[2])
    from test_numerical_failure import piston_pulling_a_volume   # below vacuum within 0.05 ms

    out = sys.argv[1]
    fmu = piston_pulling_a_volume(hy.Volume).export_fmu(out + "/cav.fmu")
    for k in range(3):                      # each call leaves fmpy's proxy on its own logger
        try:
            hydromech.simulate(fmu, stop_time=1e-3, output_interval=1e-4)
        except SimulationError:
            pass
    gc.collect()
    # fmpy's default callbacks: the message goes through the global proxy
    md = read_model_description(fmu)
    inst = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plain")
    inst.instantiate()
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.exitInitializationMode()
    try:
        for i in range(10):
            inst.doStep(i * 1e-4, 1e-4)
    except Exception:
        pass
    # the diagnosis runner says why the FMU refused the step
    r = Runner(fmu, ["p"], np.arange(0, 1e-3, 1e-4))
    try:
        r.run({})
        raise SystemExit("the run below vacuum did not fail")
    except SimulationError as e:
        assert "vol.p" in str(e) and "valid range" in str(e), str(e)
    print("survived")
''')


@pytest.mark.slow
def test_fmus_that_log_after_an_fmpy_call_with_its_own_logger_do_not_crash_the_host(tmp_path):
    here = os.path.dirname(os.path.abspath(__file__))
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path), here],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, (proc.returncode, proc.stdout[-2000:], proc.stderr[-3000:])
    assert "survived" in proc.stdout
