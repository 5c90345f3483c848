"""H1 FRF estimation from time signals of a known second-order system."""
import numpy as np
import pytest
from scipy import signal

from hydromech.analysis import estimate_frf

FS, DURATION = 1000.0, 120.0          # Hz, s
FN, ZETA = 20.0, 0.1                  # Hz, -: half-power bandwidth 2 zeta fn = 4 Hz
NPERSEG = 4096                        # resolution 0.24 Hz: leakage bias at the peak ~1 %
F_MAX = 50.0                          # lsim's linear input interpolation costs (wT)^2/12 < 1 %


def h_exact(f):
    wn = 2 * np.pi * FN
    s = 2j * np.pi * f
    return wn**2 / (s**2 + 2 * ZETA * wn * s + wn**2)


@pytest.fixture(scope="module")
def record():
    """White-noise input (unit variance) through wn^2/(s^2 + 2 zeta wn s + wn^2)."""
    t = np.arange(int(DURATION * FS)) / FS
    u = np.random.default_rng(1).standard_normal(t.size)
    wn = 2 * np.pi * FN
    _, y, _ = signal.lsim(signal.lti([wn**2], [1, 2 * ZETA * wn, wn**2]), u, t)
    return t, u, y


def test_noise_free_estimate_matches_the_second_order_response(record):
    t, u, y = record
    frf = estimate_frf(t, u, y, nperseg=NPERSEG, f_max=F_MAX)
    assert frf.f[0] > 0 and frf.f[-1] <= F_MAX
    assert frf.f[1] - frf.f[0] == pytest.approx(FS / NPERSEG)
    band = frf.coherent_band(0.9)
    assert band.all()                                  # nothing but the system in y
    assert frf.coherence.min() > 0.99                  # ~1 (leakage at the peak: 0.994)
    ratio = frf.H[band] / h_exact(frf.f[band])
    assert np.max(np.abs(np.abs(ratio) - 1)) < 0.03
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 2.0
    # the resonance is where |H| = 1/(2 zeta) = 5
    assert np.max(np.abs(frf.H)) == pytest.approx(1 / (2 * ZETA * np.sqrt(1 - ZETA**2)), rel=0.03)


def test_output_noise_lowers_coherence_as_theory_says_but_leaves_h1_unbiased(record):
    t, u, y = record
    sigma_n = 0.3 * np.std(y)
    y_noisy = y + sigma_n * np.random.default_rng(7).standard_normal(t.size)
    frf = estimate_frf(t, u, y_noisy, nperseg=NPERSEG, f_max=F_MAX)
    # white u and white n of variances 1 and sigma_n^2: gamma^2 = |H|^2 / (|H|^2 + sigma_n^2)
    H = h_exact(frf.f)
    gamma2 = np.abs(H) ** 2 / (np.abs(H) ** 2 + sigma_n**2)
    assert np.median(np.abs(frf.coherence - gamma2)) < 0.02
    assert np.mean(frf.coherence[frf.f > 40]) < 0.8      # noise-free: > 0.99
    # H1: the random error of |H| has std sqrt(1 - g2) / (|g| sqrt(2 n_d)) (Bendat & Piersol)
    # and no bias from output noise
    band = frf.coherent_band(0.9)
    assert band.sum() > 50
    err = np.abs(frf.H[band] / H[band]) - 1
    g2 = frf.coherence[band]
    sigma = np.sqrt(1 - g2) / np.sqrt(g2 * 2 * frf.n_averages)
    assert np.all(np.abs(err) < 4 * sigma + 0.01)
    assert abs(np.mean(err)) < 0.01


def test_uneven_time_vector_is_resampled_with_a_warning():
    t = np.sort(np.random.default_rng(3).uniform(0.0, 20.0, 20000))
    u = np.sin(2 * np.pi * 5 * t) + np.sin(2 * np.pi * 11 * t)
    with pytest.warns(UserWarning, match="resampling"):
        frf = estimate_frf(t, u, 2.0 * u, nperseg=1024)
    i = np.argmin(np.abs(frf.f - 5.0))
    assert abs(frf.H[i]) == pytest.approx(2.0, rel=1e-3)    # a pure gain survives resampling


def test_nan_in_a_signal_is_reported_by_name_and_index():
    t = np.arange(1000) * 1e-3
    y = np.ones(1000)
    y[417] = np.nan
    with pytest.raises(ValueError, match=r"x_piston \(output\).*index 417"):
        estimate_frf(t, np.random.default_rng(0).standard_normal(1000), y,
                     names=("reference", "x_piston"))


def test_too_short_record_is_an_error():
    t = np.arange(100) * 1e-3
    with pytest.raises(ValueError, match="too short"):
        estimate_frf(t, np.sin(t), np.cos(t), nperseg=80)   # 1 segment only
    with pytest.raises(ValueError, match="at least 32"):
        estimate_frf(t[:20], np.sin(t[:20]), np.cos(t[:20]))


def test_constant_input_is_an_error():
    t = np.arange(1000) * 1e-3
    with pytest.raises(ValueError, match="constant"):
        estimate_frf(t, np.ones(1000), np.sin(t))
