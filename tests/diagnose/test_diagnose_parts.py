"""The diagnosis on a circuit built from parts (examples/parts_rig.py: a servo valve, two
chamber Volumes, a Piston, no cylinder class): the hydraulic effects are placed on the parts
and found there with the full candidate library, as on the demonstration rig's cylinder."""
import pytest

import hydromech
from parts_rig import parts_rig
from rig_recordings import record

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]


@pytest.mark.slow
def test_a_leak_across_the_piston_of_a_circuit_from_parts_is_found_there(tmp_path):
    """Truth: a laminar leak of 3e-12 m3/(s Pa) from chamber A to chamber B (4 s of the
    fatigue profile).  Before the leakage candidate was placed across a Piston, the model had
    no such physics to offer: a cylinder class was the only place a leak could go."""
    rec = record(parts_rig(C_leak=3e-12), tmp_path / "leak.csv", kind="fatigue", T=4.0)
    d = hydromech.diagnose(parts_rig(), rec, inputs=["reference"], outputs=CHANNELS,
                           workdir=tmp_path / "w", progress=False)
    print(d.summary())
    assert [(e.effect, e.component) for e in d.missing] == [("leakage", "piston")]
    assert d.missing[0].parameters["coefficient"] == pytest.approx(3e-12, rel=0.05)
    assert d.verdict == "explained"


@pytest.mark.slow
def test_air_in_the_oil_of_a_circuit_from_parts_is_one_fraction_in_both_chambers(tmp_path):
    """Truth: 2 % entrained air in both chamber Volumes at 50 bar supply (the air shows where
    the pressure is low), 4 s of the wide sweep.  The air comes with the oil, so the answer
    is one fraction for every volume, not the air of one chamber."""
    rec = record(parts_rig(air=0.02, P_s=5e6), tmp_path / "air.csv", kind="wide_sweep", T=4.0)
    d = hydromech.diagnose(parts_rig(P_s=5e6), rec, inputs=["reference"], outputs=CHANNELS,
                           workdir=tmp_path / "w", progress=False)
    print(d.summary())
    assert [(e.effect, e.component) for e in d.missing] == [
        ("entrained_air", "chamber_A, chamber_B")]
    assert d.missing[0].parameters["air_fraction"] == pytest.approx(0.02, rel=0.05)
    assert d.verdict == "explained"
