"""The diagnosis on data nobody here simulated: the EMPS positioning system (Janot et al.
2019), modelled without Coulomb friction, whose friction is the known missing physics."""
import json
import os
import subprocess
import sys

import pytest

from conftest import SHARED

EMPS = os.path.join(SHARED, "data", "real", "emps", "DATA_EMPS.mat")
MODEL = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "emps_model.py")


@pytest.mark.skipif(not os.path.exists(EMPS), reason="shared data not beside the repository")
def test_cli_finds_the_friction_of_the_real_emps_recording(tmp_path):
    out = tmp_path / "report"
    proc = subprocess.run([sys.executable, "-m", "hydromech.cli", "diagnose", MODEL, EMPS,
                           "--inputs", "qg", "--outputs", "qm,vir", "--report", str(out),
                           "--max-effects", "1"], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / "report.json").read_text())
    assert {"nrmse_before", "nrmse_after", "located", "missing"} <= set(report)
    top = report["missing"][0]
    assert top["effect"] in ("friction", "friction_asymmetric")
    coulomb = top["parameters"].get("coulomb") or 0.5 * (top["parameters"]["coulomb_pos"]
                                                         + top["parameters"]["coulomb_neg"])
    # published IDIM-LS value Fc = 20.39 N (SOURCE.md)
    assert coulomb == pytest.approx(20.39, rel=0.25)
    assert report["nrmse_after"]["vir"] < report["nrmse_before"]["vir"] / 3
    assert (out / "report.html").stat().st_size > 10_000        # plots embedded
    assert list(out.glob("*_improved.fmu"))
    print(proc.stdout)
