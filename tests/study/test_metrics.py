"""Fatigue metrics against hand counts and closed forms."""
import numpy as np
import pytest

from hydromech import study


def test_rainflow_counts_the_astm_e1049_example():
    # ASTM E1049-85 section 5.4.4, the example history -2, 1, -3, 5, -1, 3, -4, 4, -2:
    # ranges 3 (half), 4 (one and a half), 6 (half), 8 (one), 9 (half)
    c = study.rainflow([-2, 1, -3, 5, -1, 3, -4, 4, -2])
    counts = {}
    for r, _, n in c:
        counts[r] = counts.get(r, 0) + n
    assert counts == {3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5}
    assert study.count_cycles([-2, 1, -3, 5, -1, 3, -4, 4, -2], 5.0) == 2.0


def test_a_sine_has_one_cycle_per_period_of_twice_its_amplitude():
    t = np.linspace(0, 10, 20001)
    x = 3.0 * np.sin(2 * np.pi * t)
    c = study.rainflow(x)
    assert np.sum(c[:, 2]) == pytest.approx(10.0, abs=0.5)
    assert np.allclose(c[c[:, 2] == 1.0, 0], 6.0, rtol=1e-6)


def test_errors_are_percent_of_the_reference_amplitude():
    t = np.linspace(0, 1, 1001)
    ref = 2.0 * np.sin(2 * np.pi * t)
    meas = ref + 0.1 * np.cos(2 * np.pi * t)
    assert study.tracking_error(meas, ref) == pytest.approx(5.0, rel=1e-6)
    assert study.rms_error(meas, ref) == pytest.approx(5.0 / np.sqrt(2), rel=1e-3)
    assert study.peak_overshoot(1.1 * ref, ref) == pytest.approx(10.0)


def test_near_crossings_marks_the_samples_around_each_zero_crossing():
    t = np.linspace(0, 2, 2001)
    mask = study.near_crossings(t, np.sin(np.pi * t + 0.1), half_width=0.05)
    # zero crossings at t = k - 0.1/pi, k = 1, 2 (and t = 2 - ... is the end)
    crossings = np.array([1, 2]) - 0.1 / np.pi
    expected = np.any(np.abs(t[:, None] - crossings) <= 0.05, axis=1)
    assert np.array_equal(mask, expected)


def _signals():
    """Load histories [N]: a random walk, the same quantised to 5 N steps as an ADC records it
    (plateaus), and a noisy sine with a drifting mean."""
    rng = np.random.default_rng(16)
    walk = np.cumsum(rng.standard_normal(2000)) * 50.0
    t = np.linspace(0.0, 5.0, 3001)
    sine = 800.0 * np.sin(2 * np.pi * 3 * t) + 100.0 * t + 40.0 * rng.standard_normal(t.size)
    return {"walk": walk, "quantised": 5.0 * np.round(walk / 5.0), "sine": sine}


@pytest.mark.parametrize("name", ["walk", "quantised", "sine"])
def test_rainflow_agrees_with_the_rainflow_package(name):
    """Cycle counts per range against the rainflow package (ASTM E1049-85 too, written
    independently); it counts the residue's halves with other means, so the counts are compared
    per range, and count_cycles above thresholds."""
    rainflow = pytest.importorskip("rainflow")
    x = _signals()[name]
    ours = {}
    for r, _, n in study.rainflow(x):
        key = round(float(r), 6)
        ours[key] = ours.get(key, 0.0) + n
    theirs = {}
    for r, n in rainflow.count_cycles(x):
        key = round(float(r), 6)
        theirs[key] = theirs.get(key, 0.0) + n
    assert ours == pytest.approx(theirs)
    assert sum(ours.values()) > 100
    for threshold in np.quantile(list(theirs), [0.0, 0.5, 0.9]):
        expected = sum(n for r, n in rainflow.count_cycles(x) if r > threshold)
        assert study.count_cycles(x, threshold) == pytest.approx(expected)
