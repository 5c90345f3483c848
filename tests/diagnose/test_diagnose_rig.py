"""The diagnosis on recordings of the demonstration rig with one effect concealed in each
(examples/rig_recordings.py: the truth rig simulated by hydromech, sensor noise added, the
excitation of PROOF_CASES; the diagnosis only sees the CSV).  Each passes the proof's verdict:
the top answer names the concealed effect, its principal parameter lands within 20 % of the
truth and the NRMSE drops at least 5x.  To keep CI short each case offers the concealed effect
with the candidates most easily mistaken for it; benchmarks/diagnose_cases.py runs every case
against the full library."""
import pytest

import hydromech
from demo_rig import build_rig
from rig_recordings import make_recording, proof_truth, proof_verdict

pytestmark = pytest.mark.slow     # a diagnosis of the rig per case, minutes each

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]

#: effect -> the candidates offered (the truth and its look-alikes)
RIVALS = {
    "friction": ["friction", "leakage", "gain", "parameter"],
    "none": ["friction", "leakage", "gain", "parameter"],
    "play": ["play", "structural_mode", "parameter"],
    "dead_time": ["dead_time", "gain", "parameter"],       # a slow valve (f_v) looks alike
    "gain": ["gain", "dead_time", "parameter"],
    "leakage": ["leakage", "valve_underlap", "parameter"],  # both add flow-pressure damping
    "friction_asymmetric": ["friction", "friction_asymmetric"],
    "parameter": ["parameter", "gain", "structural_mode"],
    "entrained_air": ["entrained_air", "parameter"],        # a low bulk modulus looks alike
    "supply_sag": ["supply_sag", "leakage", "parameter"],   # a lower supply pressure too
}


#: rounds offered: two, so that a half-found effect can be completed; one for play, whose
#: second round (a refit of the gap through the chaos the play brings) is half the case's
#: time and was judged within the chaos' own change in benchmarks/diagnose_cases.py
ROUNDS = {"play": 1}


def diagnose_case(effect, tmp_path):
    kind, _, _, _, rig = proof_truth(effect)
    rec = make_recording(effect, tmp_path / f"{effect}.csv", kind=kind, T=8.0, friction=False,
                         **rig)
    model = build_rig("updated", friction=False, **rig)
    return hydromech.diagnose(model, rec, inputs=["reference"], outputs=CHANNELS,
                              candidates=RIVALS[effect], max_effects=ROUNDS.get(effect, 2),
                              workdir=tmp_path / "w",
                              progress=False)


@pytest.mark.parametrize("effect", list(RIVALS))
def test_the_concealed_effect_is_named_fitted_and_explains_the_recording(effect, tmp_path):
    d = diagnose_case(effect, tmp_path)
    print(d.summary())
    ok, why = proof_verdict(effect, d)
    assert ok, why
    if effect == "none":
        assert d.to_json()["missing"][0]["effect"] == "none"
        return
    # the improved model is better on every channel, not traded between them
    assert all(d.nrmse_after[c] <= 1.05 * d.nrmse_before[c] for c in d.channels)
    if effect == "friction":
        # the friction force is carried by p_A - p_B: those channels are the most affected
        worst = max(d.channels, key=lambda c: d.nrmse_before[c])
        assert worst in ("p_A", "p_B")
        assert d.nrmse_after[worst] < d.nrmse_before[worst] / 5
