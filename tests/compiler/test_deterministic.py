"""Compilation is deterministic: the generated C and the modelDescription.xml (GUID included)
do not depend on PYTHONHASHSEED, which orders every set of sympy symbols and of networkx nodes.

Each seed runs in its own interpreter (the seed is fixed at start-up): the demonstration rig
and a small lever model, whose two masses tie in the choice of the dummy derivative.

Within one process, the same System gives the same FMU however many tables (interpolation
data, identified by their content) were made before it."""
import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy
import pytest
import sympy

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SEEDS = ("1", "2")

SCRIPT = r'''
import sys
from pathlib import Path

from hydromech import System
from hydromech.codegen.c_model import generate
from hydromech.components import translational as tr

sys.path.insert(0, sys.argv[1])
from demo_rig import build_rig  # noqa: E402

out = Path(sys.argv[2])


def lever_model():
    s = System("lever", "two masses on a lever, with a spring and Stribeck friction")
    m1 = s.add(tr.Mass("m1", m=1.0, s0=0.01))
    m2 = s.add(tr.Mass("m2", m=0.5))
    k = s.add(tr.Spring("k", c=100.0))
    fx = s.add(tr.Fixed("fx"))
    fr = s.add(tr.StribeckFriction("fr"))
    lv = s.add(tr.Lever("lv", n=2.0))
    f = s.add(tr.Force("f"))
    s.connect(k.flange_a, fx.flange, fr.flange_a)
    s.connect(k.flange_b, m1.flange, lv.flange_a)
    s.connect(lv.flange_b, m2.flange, fr.flange_b, f.flange)
    s.connect(s.add_input("F", "N"), f.f)
    s.add_output("x", m2.s, "m")
    return s


build_rig("updated", interface="play").export_fmu(out / "demo_rig.fmu")
lever = lever_model()
lever.export_fmu(out / "lever.fmu")
# the sparse-tangent hm_jacobian of large models too (not built: the C is what is compared)
(out / "lever_vector.c").write_text(generate(lever.compile(), jacobian="vector").model_c)
'''


def _export(seed, out):
    out.mkdir()
    env = dict(os.environ, PYTHONHASHSEED=seed)
    res = subprocess.run([sys.executable, "-c", SCRIPT, str(EXAMPLES), str(out)], env=env,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    files = {"lever_vector.c": (out / "lever_vector.c").read_bytes()}
    for fmu in ("demo_rig", "lever"):
        with zipfile.ZipFile(out / f"{fmu}.fmu") as z:
            for name in ("sources/model.c", "modelDescription.xml"):
                files[f"{fmu}: {name}"] = z.read(name)
    return files


@pytest.mark.slow
def test_generated_code_does_not_depend_on_the_hash_seed(tmp_path):
    first, second = (_export(seed, tmp_path / f"seed{seed}") for seed in SEEDS)
    different = [name for name in first if first[name] != second[name]]
    assert not different, f"differ between PYTHONHASHSEED={SEEDS[0]} and {SEEDS[1]}: {different}"


# ---- within one process: tables are identified by their content, not by creation order ----
def _fmu_files(path):
    with zipfile.ZipFile(path) as z:
        files = {name: z.read(name) for name in ("sources/model.c", "modelDescription.xml")}
    guid = re.search(rb'guid="([^"]+)"', files["modelDescription.xml"]).group(1)
    return files, guid


def _unrelated_table():
    from hydromech.core.functions import table
    table([0.0, 1.0, 2.0], [5.0, -5.0, 5.0], sympy.Symbol("x"), "linear", name="unrelated")


def _driven_rig():
    """The demonstration rig with its reference played by a fatigue load profile (a table)."""
    from demo_rig import build_rig, fatigue_reference
    from hydromech.components import signal as sg
    s = build_rig("updated", interface="play")
    times, loads = fatigue_reference()
    prof = s.add(sg.FatigueProfile("profile", loads, t_step=times[1] - times[0]))
    s.drive_input("reference", prof.y)
    return s


@pytest.mark.slow
def test_the_rig_built_twice_in_one_process_gives_the_same_fmu(tmp_path):
    first, guid1 = _fmu_files(_driven_rig().export_fmu(tmp_path / "a.fmu"))
    _unrelated_table()
    second, guid2 = _fmu_files(_driven_rig().export_fmu(tmp_path / "b.fmu"))
    assert b"hm_table_0(" in first["sources/model.c"]      # the profile is in the C
    different = [name for name in first if first[name] != second[name]]
    assert not different, f"differ between two builds in one process: {different}"
    assert guid1 == guid2


def _playback_model():
    from hydromech import System
    from hydromech.components import signal as sg
    s = System("playback", "two recordings played back")
    a = s.add(sg.TablePlayback("a", [0.0, 1.0, 2.0], [0.0, 2.0, -1.0]))
    b = s.add(sg.TablePlayback("b", [0.0, 0.5, 1.5], [3.0, 4.0, 7.0], kind="hold"))
    s.add_output("y_a", a.y)
    s.add_output("y_b", b.y)
    return s


def test_a_playback_model_built_twice_in_one_process_gives_the_same_fmu(tmp_path):
    import hydromech
    first, guid1 = _fmu_files(_playback_model().export_fmu(tmp_path / "a.fmu"))
    _unrelated_table()
    _unrelated_table()
    path = _playback_model().export_fmu(tmp_path / "b.fmu")
    second, guid2 = _fmu_files(path)
    different = [name for name in first if first[name] != second[name]]
    assert not different, f"differ between two builds in one process: {different}"
    assert guid1 == guid2
    # and each output plays its own recording (the C numbering maps to the right data)
    res = hydromech.simulate(path, stop_time=2.0, output=["y_a", "y_b"], output_interval=0.125)
    t = res["time"]
    assert numpy.allclose(res["y_a"], numpy.interp(t, [0.0, 1.0, 2.0], [0.0, 2.0, -1.0]),
                          atol=1e-9)
    hold = numpy.select([t >= 1.5, t >= 0.5], [7.0, 4.0], 3.0)
    assert numpy.allclose(res["y_b"], hold, atol=1e-9)
