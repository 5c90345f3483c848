"""FMUs the pipeline generates run in two independent importers besides fmpy: OSP libcosim
(in a subprocess: it segfaults on FMUs it dislikes) and the FMU Manipulation Toolbox."""
import importlib.util
import os
import shutil
import subprocess

import numpy as np
import pytest

import hydromech
from pipeline_models import cylinder_oscillator, mass_spring_damper

_TOOLS = os.path.join(os.path.dirname(__file__), "..", "fmu_export", "test_fmu_tools.py")


def _run_libcosim():
    spec = importlib.util.spec_from_file_location("fmu_tools", _TOOLS)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.run_libcosim


@pytest.mark.parametrize("build, output, t_end", [(mass_spring_damper, "x", 1.0),
                                                  (cylinder_oscillator, "x", 0.05)])
def test_libcosim_and_fmutool_run_generated_fmus_like_fmpy(export, build, output, t_end):
    pytest.importorskip("libcosimpy")
    fmu = export(build())
    from fmpy import read_model_description
    vr = next(v.valueReference for v in read_model_description(str(fmu)).modelVariables
              if v.name == output)
    step = t_end / 1000
    got = _run_libcosim()(fmu, vr, step, t_end)
    ref = hydromech.simulate(fmu, stop_time=t_end, output=[output], output_interval=step)
    t, y = np.array(got["t"]), np.array(got["y"])
    assert len(t) >= 999
    assert np.max(np.abs(y - np.interp(t, ref["time"], ref[output]))) < 1e-9 * np.max(np.abs(y))
    if shutil.which("fmutool") is not None:
        proc = subprocess.run(["fmutool", "-input", str(fmu), "-check"], capture_output=True,
                              text=True, timeout=120)
        out = proc.stdout + proc.stderr
        assert proc.returncode == 0 and "No semantic error" in out, out
