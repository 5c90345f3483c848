"""The band-power comparison (hydromech.diagnose.spectra) against Parseval and against
realisations of one random process (fixed seeds)."""
import numpy as np
import pytest

from hydromech.diagnose.spectra import band_edges, block_powers, make_spectra, residual

FS = 1000.0


def test_band_edges_are_thirds_of_an_octave():
    e = band_edges(50.0, 400.0)
    assert e[0] == pytest.approx(50.0) and e[-1] == pytest.approx(400.0)
    assert np.allclose(np.diff(np.log2(e)), 1 / 3)


def test_band_power_of_a_sine_and_of_white_noise_follow_parseval():
    rng = np.random.default_rng(0)
    n = 6000
    t = np.arange(n) / FS
    blocks = np.minimum((np.arange(n) * 6) // n, 5)
    edges = band_edges(50.0, 400.0)
    A, f0 = 2.0, 120.0
    P = block_powers((A * np.sin(2 * np.pi * f0 * t))[:, None], blocks, 6, FS, 256, edges)
    k = np.searchsorted(edges, f0) - 1
    assert np.nanmean(P[:, 0, k]) == pytest.approx(A**2 / 2, rel=0.05)
    sigma = 0.3
    P = block_powers(rng.normal(0, sigma, (n, 1)), blocks, 6, FS, 256, edges)
    # the bins of a 256-sample Welch estimate that fall in each band
    f = np.fft.rfftfreq(256, 1 / FS)
    width = np.array([np.count_nonzero((f >= a) & (f < b)) for a, b in zip(edges, edges[1:])])
    expected = 2 * sigma**2 / FS * width * (FS / 256)
    assert np.allclose(np.nanmean(P[:, 0, :], axis=0), expected, rtol=0.25)


def _process(rng, n, gain=1.0):
    """Coloured noise with a resonance near 150 Hz: a stand-in for chatter whose phase is
    random but whose spectrum is fixed."""
    from scipy.signal import lfilter
    w = 2 * np.pi * 150 / FS
    r = 0.97
    return gain * lfilter([1.0], [1, -2 * r * np.cos(w), r * r], rng.normal(0, 1, n))


def test_a_right_model_of_a_chaotic_signal_passes_and_a_wrong_one_does_not():
    rng = np.random.default_rng(4)
    n = 12000
    blocks = np.minimum((np.arange(n) * 6) // n, 5)
    data = _process(rng, n)[:, None]
    model, retuned = _process(rng, n)[:, None], _process(rng, n)[:, None]
    spec = make_spectra(data, model, retuned, [0], blocks, FS, 40.0, 400.0, np.array([0.0]),
                        0.005)
    every = np.ones(n, bool)
    right = residual(spec, model, every)
    # a different realisation of the same process: residuals of order one
    assert np.mean(right**2) < 2.0
    wrong = residual(spec, _process(rng, n, gain=1.5)[:, None], every)     # 2.25x the power
    assert np.mean(wrong**2) > 5 * np.mean(right**2)
