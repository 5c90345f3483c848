"""The sensor-noise estimate and the consistency test, against known noise (fixed seeds)."""
import numpy as np
import pytest

from hydromech.diagnose.noise import noise_std, quantisation_step, residual_tests


@pytest.mark.parametrize("signal", ["slow", "near_nyquist", "sweep"])
def test_noise_estimate_recovers_white_noise_under_any_signal(signal):
    rng = np.random.default_rng(11)
    n = 8192
    t = np.arange(n) * 1e-3
    x = {"slow": np.sin(2 * np.pi * 3 * t),
         # a resonance at 0.127 cycles/sample: local fits over 9 samples cannot follow it,
         # the estimator that can must win
         "near_nyquist": np.sin(2 * np.pi * 0.127 * np.arange(n)),
         "sweep": np.sin(2 * np.pi * (1 + 20 * t) * t)}[signal]
    for sigma in (1e-3, 1e-2):
        est = noise_std(x + rng.normal(0, sigma, n), 1e-3)
        assert est == pytest.approx(sigma, rel=0.15)


def test_noise_estimate_never_exceeds_the_residual_of_the_right_model():
    # the residual of the exact model IS the noise: the estimate must not be above it
    rng = np.random.default_rng(5)
    n = 4096
    y = np.sin(2 * np.pi * 0.058 * np.arange(n)) + 0.5 * np.sin(2 * np.pi * 0.127 * np.arange(n))
    e = rng.normal(0, 0.02, n)
    assert noise_std(y + e, 1.0) <= 1.05 * np.std(e)


def test_quantised_channel_has_at_least_its_converter_noise():
    t = np.arange(0, 8, 1e-3)
    q = 5e-8
    x = np.round(0.1 * np.sin(2 * np.pi * 0.2 * t) / q) * q
    assert quantisation_step(x) == pytest.approx(q, rel=1e-6)
    assert noise_std(x, 1e-3) >= q / np.sqrt(12) * 0.999


def test_chi_square_test_false_alarm_rate_and_power():
    rng = np.random.default_rng(2)
    n, trials = 2000, 400
    false = sum(not residual_tests(["c"], rng.normal(0, 1.0, (n, 1)), np.array([1.0]), n)[0]
                .consistent for _ in range(trials))
    # alpha = 1 %: 4 expected in 400; more than 12 would be a broken test (p < 1e-3)
    assert false <= 12
    # a residual 20 % above the noise is detected every time at n = 2000
    assert all(not residual_tests(["c"], rng.normal(0, 1.2, (n, 1)), np.array([1.0]), n)[0]
               .consistent for _ in range(50))


def test_a_slowly_varying_component_counts_with_its_own_few_independent_samples():
    """White noise plus a low-passed component of the same variance (a chaotic drift): with
    the white-noise sample count the test rejects a right model most of the time; with the
    Satterthwaite count it rejects it about as often as alpha says."""
    from scipy.signal import lfilter

    from hydromech.diagnose.fitting import effective_ratio
    from hydromech.diagnose.noise import satterthwaite
    rng = np.random.default_rng(8)
    n, trials, naive, fair = 4000, 200, 0, 0
    for _ in range(trials):
        slow = lfilter([0.02], [1, -0.98], rng.normal(0, 1, n))
        slow *= 1.0 / np.sqrt(np.mean(lfilter([0.02], [1, -0.98], rng.normal(0, 1, 20 * n)) ** 2))
        r = rng.normal(0, 1, n) + slow
        sigma = np.array([np.sqrt(2.0)])
        naive += not residual_tests(["c"], r[:, None], sigma, n)[0].consistent
        dof = satterthwaite([1.0, 1.0], [n, n * effective_ratio(slow)])
        fair += not residual_tests(["c"], r[:, None], sigma, dof)[0].consistent
    assert naive > 0.2 * trials
    assert fair <= 0.05 * trials


def test_excess_is_the_part_of_the_residual_above_the_irreducible_error():
    """A residual made of the irreducible error (std 1) plus an independent model error of
    std 2: the excess recovers the model error's 2 (variances add), where the ratio is
    sqrt(5); a residual of irreducible error alone has almost none (its ratio is 1 within
    3 / sqrt(2 n) = 0.005, so its excess is below sqrt(2 * 0.005) = 0.1)."""
    rng = np.random.default_rng(11)
    n = 200_000
    noise, error = rng.normal(0, 1.0, n), rng.normal(0, 2.0, n)
    t = residual_tests(["c"], (noise + error)[:, None], np.array([1.0]), n)[0]
    assert abs(t.ratio - np.sqrt(5.0)) < 0.01
    assert abs(t.excess - 2.0) < 0.02
    assert residual_tests(["c"], noise[:, None], np.array([1.0]), n)[0].excess < 0.1
