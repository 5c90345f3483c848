"""Compilation is deterministic: the generated C and the modelDescription.xml (GUID included)
do not depend on PYTHONHASHSEED, which orders every set of sympy symbols and of networkx nodes.

Each seed runs in its own interpreter (the seed is fixed at start-up): the demonstration rig
and a small lever model, whose two masses tie in the choice of the dummy derivative."""
import os
import subprocess
import sys
import zipfile
from pathlib import Path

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


def test_generated_code_does_not_depend_on_the_hash_seed(tmp_path):
    first, second = (_export(seed, tmp_path / f"seed{seed}") for seed in SEEDS)
    different = [name for name in first if first[name] != second[name]]
    assert not different, f"differ between PYTHONHASHSEED={SEEDS[0]} and {SEEDS[1]}: {different}"
