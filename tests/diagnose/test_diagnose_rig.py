"""The diagnosis on recordings of the demonstration rig with an effect concealed in them
(made by examples/rig_recordings.py; the diagnosis only sees the CSV).  The friction-free rig
keeps these CI cases fast; examples/diagnose_demo.py and benchmarks/diagnose_cases.py run the
full set with friction on."""
import pytest

import hydromech
from demo_rig import build_rig
from rig_recordings import make_recording

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]


def run(effect, tmp_path, candidates, kind="fatigue"):
    rec = make_recording(effect, tmp_path / f"{effect}.csv", kind=kind, T=8.0, friction=False)
    model = build_rig("updated", friction=False)
    return hydromech.diagnose(model, rec, inputs=["reference"], outputs=CHANNELS,
                              candidates=candidates, max_effects=1, workdir=tmp_path / "w",
                              progress=False)


def test_missing_friction_is_found_and_fitted(tmp_path):
    d = run("friction", tmp_path, ["friction", "leakage", "gain", "parameter"])
    print(d.summary())
    top = d.missing[0]
    assert top.effect == "friction"
    assert top.parameters["coulomb"] == pytest.approx(300.0, rel=0.2)
    # the chamber pressures carry the friction force: the most affected channels
    worst = max(d.channels, key=lambda c: d.nrmse_before[c])
    assert worst in ("p_A", "p_B")
    assert d.nrmse_after[worst] < d.nrmse_before[worst] / 5
    assert all(d.nrmse_after[c] < d.nrmse_before[c] for c in d.channels)


def test_nothing_is_reported_when_nothing_is_missing(tmp_path):
    d = run("none", tmp_path, ["friction", "leakage", "gain", "parameter"])
    print(d.summary())
    assert d.missing == []
    assert d.to_json()["missing"][0]["effect"] == "none"
