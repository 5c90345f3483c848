"""Other FMI tools accept the FMUs: libcosim (OSP) runs them, FMU Manipulation Toolbox checks
them against the XSD and the standard's semantic rules."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fmpy import simulate_fmu

# libcosim segfaults on FMUs it dislikes, so it runs in its own process.
LIBCOSIM_SCRIPT = textwrap.dedent("""
    import json, sys
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    fmu, vr, step, t_end = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
    execution = CosimExecution.from_step_size(step_size=round(step * 1e9))      # [ns]
    slave = CosimLocalSlave(fmu_path=fmu, instance_name="model")
    assert slave.ptr(), "libcosim could not load the FMU"
    index = execution.add_local_slave(local_slave=slave)
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer=observer)
    observer.start_time_series(index, value_reference=vr, variable_type=CosimVariableType.REAL)
    assert execution.simulate_until(target_time=round(t_end * 1e9))
    n = round(t_end / step) + 10
    times, steps, values = observer.time_series_real_samples(index, vr, from_step=0, sample_count=n)
    print(json.dumps({"t": [t * 1e-9 for t in times], "y": list(values)}))
""")


def run_libcosim(fmu, vr, step, t_end):
    proc = subprocess.run([sys.executable, "-c", LIBCOSIM_SCRIPT, str(fmu), str(vr), str(step),
                           str(t_end)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"libcosim failed ({proc.returncode}):\n{proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("fixture, output", [("msd_fmu", "s"), ("zone_ball_fmu", "v")])
def test_libcosim_runs_the_co_simulation_fmu_like_fmpy(fixture, output, request):
    pytest.importorskip("libcosimpy")
    fmu = request.getfixturevalue(fixture)
    from fmpy import read_model_description
    vr = next(v.valueReference for v in read_model_description(str(fmu)).modelVariables
              if v.name == output)
    got = run_libcosim(fmu, vr, 1e-3, 2.0)
    # libcosim sets no tolerance: both use the solver.rtol start value
    ref = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=2.0, output_interval=1e-3)
    t, y = np.array(got["t"]), np.array(got["y"])
    # (libcosimpy's sample trimming drops the last sample, hence 1.999 s)
    assert len(t) >= 1999 and t[-1] >= 1.999 - 1e-12
    assert np.max(np.abs(y - np.interp(t, ref["time"], ref[output]))) < 1e-9 * np.max(np.abs(y))


@pytest.mark.parametrize("fixture", ["msd_fmu", "zone_ball_fmu", "stiff_stop_fmu"])
def test_fmu_manipulation_toolbox_check_passes(fixture, request):
    if shutil.which("fmutool") is None:
        pytest.skip("fmutool (fmu-manipulation-toolbox) is not installed")
    fmu = request.getfixturevalue(fixture)
    proc = subprocess.run(["fmutool", "-input", str(fmu), "-check"], capture_output=True,
                          text=True, timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert "compliant with FMI-2.0" in out and "No semantic error" in out
