"""The diagnosis on the demonstration rig as it really is: its own Stribeck friction on in
truth and model, so the rig chatters at 85-90 Hz and force and pressure above the
reproducible band are compared in band powers (README, 'With the rig's own friction').
Recordings from examples/rig_recordings.py (sensor noise, the proof case's excitation);
short records and the look-alike candidates only, to keep CI short
(benchmarks/diagnose_cases.py --friction runs every case with the full library)."""
import pytest

import hydromech
from demo_rig import build_rig
from rig_recordings import make_recording, proof_truth, proof_verdict

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]

#: effect -> (candidates offered, record length [s])
CASES = {
    "none": (["friction", "leakage", "gain", "parameter"], 4.0),
    # 8 s: on 4 s a valve underlap of a fifth of the land area fits the cross-piston
    # leakage better through the chatter (judged SSE over three realisations 1502 against
    # 1704); on 8 s the leakage is clear (2907 against 5262)
    "leakage": (["leakage", "valve_underlap"], 8.0),
    # friction in parallel with the rig's own, stronger pushing out: the added friction and
    # the refit of the rig's friction compete (the full library: benchmarks/diagnose_cases.py)
    "friction_asymmetric": (["friction_asymmetric"], 4.0),
    # a gain through the chatter: the gradient fit stops on the wall of the judged error's
    # bowl (8 s: 1.304 of 1.4); the bowl's vertex is the answer
    "gain": (["gain", "dead_time"], 4.0),
}


@pytest.mark.slow
@pytest.mark.parametrize("effect", list(CASES))
def test_through_the_chatter_the_concealed_effect_is_named_and_fitted(effect, tmp_path):
    kind, _, _, _, rig = proof_truth(effect)
    offered, T = CASES[effect]
    rec = make_recording(effect, tmp_path / f"{effect}.csv", kind=kind, T=T, friction=True,
                         **rig)
    model = build_rig("updated", friction=True, **rig)
    d = hydromech.diagnose(model, rec, inputs=["reference"], outputs=CHANNELS,
                           candidates=offered, max_effects=1, workdir=tmp_path / "w",
                           progress=False)
    print(d.summary())
    ok, why = proof_verdict(effect, d, friction=True)
    assert ok, why
    if effect == "none":
        assert d.verdict == "consistent"
    else:
        # the excess over the irreducible error falls on the channel the effect disturbs most
        before = {c: t.excess for c, t in d.tests_before.items()}
        worst = max(before, key=before.get)
        assert d.tests[worst].excess < before[worst] / 5
