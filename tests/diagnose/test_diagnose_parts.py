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


@pytest.mark.slow
def test_a_directional_valve_whose_lands_leak_is_named_with_its_look_alike(tmp_path):
    """Truth: a DirectionalValve43 whose four lands leak 2e-12 m3/(s Pa) each (a clearance
    the model lacks), 4 s of the fatigue profile.  While p_A + p_B stays at the supply
    pressure (a symmetric valve on an equal-area piston), the lands' net flow into chamber A,
    G (p_P - p_A) - G (p_A - p_T), is G (p_B - p_A): a cross-piston leak of C = G.  The
    recorded channels cannot tell the two apart, so the answer must be one of them at the
    value 2e-12 with the other named as explaining the data as well."""
    rec = record(parts_rig(valve="directional", G_leak=2e-12), tmp_path / "lands.csv",
                 kind="fatigue", T=4.0)
    d = hydromech.diagnose(parts_rig(valve="directional"), rec, inputs=["reference"],
                           outputs=CHANNELS, workdir=tmp_path / "w", progress=False)
    print(d.summary())
    (e,) = d.missing
    named = {(e.effect, e.component)} | {(a["effect"], a["component"]) for a in e.alternatives}
    assert {("leakage", "piston"), ("valve_underlap", "valve")} <= named
    value = e.parameters.get("coefficient", e.parameters.get("clearance_leakage"))
    assert value == pytest.approx(2e-12, rel=0.05)
    assert d.verdict == "explained"
