"""What no model can explain: the recording's sensor noise, estimated from the recording alone,
and the statistical test that says whether a residual is within it.

The noise is estimated from the record's own fine-scale content, never from a model's
residual (a model that is wrong would raise its own noise floor and hide what it misses).
Each estimator below is an *upper* bound on the noise standard deviation (signal that leaks
into it only adds), so the smallest of them is the tightest honest estimate:

- the robust spread (median absolute deviation) of what local polynomial fits of several
  widths and orders (Savitzky-Golay) leave over, each divided by the exact white-noise power
  that fit leaves (``1 - h_centre``);
- the PSD floor in the top fifth of the band below Nyquist (white noise has a flat PSD
  ``2 sigma^2 / fs``);
- and, from below, the quantisation step of the converter: an encoder or ADC with step q has
  at least ``q / sqrt(12)`` of noise once the signal moves across steps.

The consistency test: under the hypothesis "the model is right", the residual of a channel is
noise plus the model's own irreducible error (its solver-tolerance chaos, a stated relative
tolerance), so ``sum((r / sigma)^2)`` over the effective number of independent samples is
chi-square distributed.  A channel is consistent when that statistic is below the
``1 - alpha`` quantile (Bonferroni over channels).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: significance level of the consistency test (a family of channels; Bonferroni inside)
ALPHA = 0.01

_FITS = ((5, 2), (9, 2), (9, 4), (17, 4), (33, 6))


def _mad_std(r: np.ndarray) -> float:
    return float(1.4826 * np.median(np.abs(r - np.median(r))))


def quantisation_step(x: np.ndarray) -> float:
    """The converter's step of a quantised channel [channel unit]: the smallest spacing of
    the distinct values when (nearly) every spacing is a whole multiple of it, else 0."""
    d = np.diff(np.unique(np.asarray(x, float)))
    if d.size < 20:
        return 0.0
    d_min = float(np.min(d))
    if d_min <= 1e-12 * max(np.max(np.abs(x)), 1e-300):
        return 0.0
    # a signal that never lands on neighbouring levels shows a multiple of the step as its
    # smallest spacing: try its whole fractions, the coarsest that explains every spacing
    for k in range(1, 9):
        q = d_min / k
        r = d / q
        if np.mean(np.abs(r - np.round(r)) < 0.02) > 0.95:
            return q
    return 0.0


def noise_std(x: np.ndarray, dt: float) -> float:
    """Standard deviation of the sensor noise of one recorded channel [its unit], estimated
    from the record's fine-scale content (see the module docstring); 0 for a constant one."""
    from scipy.signal import savgol_coeffs, savgol_filter, welch
    x = np.asarray(x, float)
    if x.size < 11 or not np.any(x != x[0]):
        return 0.0
    estimates = []
    for w, o in _FITS:
        if x.size < 4 * w:
            continue
        h = savgol_coeffs(w, o)
        leaves = 1.0 - h[w // 2]           # white-noise power that the fit does not follow
        r = x - savgol_filter(x, w, o, mode="interp")
        # the median absolute deviation, not the standard deviation: impacts and valve clicks
        # are sparse spikes a polynomial cannot follow, and they are signal, not noise
        estimates.append(_mad_std(r[w:-w]) / np.sqrt(leaves))
    if x.size >= 256:
        fs = 1.0 / dt
        f, P = welch(x - np.mean(x), fs=fs, nperseg=min(1024, x.size // 4))
        top = P[f >= 0.8 * f[-1]]
        if top.size:
            # the median of a chi-square(2 K) PSD estimate lies a little below its mean; at
            # the segment counts used here the difference is a few per cent: ignored
            estimates.append(float(np.sqrt(np.median(top) * fs / 2.0)))
    est = min(estimates) if estimates else 0.0
    q = quantisation_step(x)
    return float(max(est, q / np.sqrt(12.0)))


@dataclass(frozen=True)
class ChannelTest:
    """The consistency test of one channel's residual."""
    channel: str
    rms: float            # RMS of the residual [channel unit]
    sigma: float          # irreducible error under the hypothesis "model right" [unit]
    n_eff: float          # effective number of independent samples
    statistic: float      # sum (r / sigma)^2 scaled to n_eff samples
    threshold: float      # 1 - alpha quantile of chi-square(n_eff)

    @property
    def ratio(self) -> float:
        """RMS residual over the irreducible error (1 for a perfect model)."""
        return self.rms / self.sigma if self.sigma > 0 else float("inf")

    @property
    def excess(self) -> float:
        """The residual above the irreducible error, in units of it: sqrt(max(ratio^2 - 1,
        0)); 0 for a model whose residual is all noise, chaos and tolerance.  Unlike an
        NRMSE it is not floored by the chaos, so its drop shows an improvement on a chaotic
        channel."""
        return float(np.sqrt(max(self.ratio**2 - 1.0, 0.0)))

    @property
    def consistent(self) -> bool:
        return bool(self.statistic <= self.threshold)

    def to_dict(self) -> dict:
        return {"rms": self.rms, "sigma": self.sigma, "ratio": self.ratio,
                "excess": self.excess, "n_eff": self.n_eff, "consistent": self.consistent}


def satterthwaite(parts, dofs) -> float:
    """Effective degrees of freedom of a sum of variance components ``parts`` (variances),
    each estimated with ``dofs`` independent samples: 1 / sum (w_i^2 / n_i), w_i the share of
    each part (Satterthwaite).  A residual made of white noise (n samples) and of a chaotic
    component correlated over many samples (few independent ones) has few."""
    parts = np.asarray(parts, float)
    total = parts.sum()
    if total <= 0:
        return float(np.max(dofs))
    w = parts / total
    return float(1.0 / np.sum(w**2 / np.maximum(np.asarray(dofs, float), 1.0)))


def residual_tests(channels, resid: np.ndarray, sigma: np.ndarray, n_eff,
                   alpha: float = ALPHA) -> list[ChannelTest]:
    """Chi-square test of every channel's residual ``resid`` (n, n_channels) against its
    irreducible error ``sigma`` (n_channels,) with ``n_eff`` independent samples (a number,
    or one per channel); Bonferroni-corrected over the channels."""
    from scipy.stats import chi2
    n = resid.shape[0]
    n_effs = np.broadcast_to(np.asarray(n_eff, float), (len(channels),))
    a = alpha / max(len(channels), 1)
    out = []
    for j, ch in enumerate(channels):
        m = float(np.clip(n_effs[j], 2.0, n))
        thr = float(chi2.ppf(1.0 - a, m))
        r = resid[:, j]
        rms = float(np.sqrt(np.mean(r**2)))
        s = float(sigma[j])
        stat = float(np.mean((r / s) ** 2) * m) if s > 0 else float("inf")
        out.append(ChannelTest(ch, rms, s, m, stat, thr))
    return out
