"""Frequency response functions estimated from recorded time signals (Welch-averaged H1).

    frf = estimate_frf(rec["time"], rec["reference"], rec["x_piston"], f_max=200.0)
    good = frf.coherent_band(0.9)

H1 = S_uy / S_uu is unbiased by noise on the output y (noise on the input u biases it low);
the coherence gamma^2 = |S_uy|^2 / (S_uu S_yy) says how much of y is linearly explained by u at
each frequency: 1 for a noise-free linear system, lower with noise, nonlinearity or leakage.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["FRF", "estimate_frf"]


@dataclass
class FRF:
    """An estimated frequency response function.

    f [Hz]; H: complex H1 estimate [unit of y per unit of u]; coherence gamma^2 [-] in [0, 1];
    Suu [u^2/Hz], Syy [y^2/Hz]: one-sided auto spectral densities; Suy [u y/Hz]: cross
    spectral density conj(U) Y; n_averages: number of Welch segments averaged."""
    f: np.ndarray
    H: np.ndarray
    coherence: np.ndarray
    Suu: np.ndarray
    Syy: np.ndarray
    Suy: np.ndarray = None
    n_averages: int = 0

    def coherent_band(self, threshold: float = 0.9) -> np.ndarray:
        """Boolean mask of the frequencies where the coherence exceeds ``threshold`` [-]."""
        return np.asarray(self.coherence) > threshold

    @property
    def magnitude_db(self) -> np.ndarray:
        """20 log10 |H| [dB]."""
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(np.abs(self.H))

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of H [deg], unwrapped over frequency."""
        return np.degrees(np.unwrap(np.angle(self.H)))


def _check_signal(x, name, n=None):
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"estimate_frf: signal {name} must be 1-D, got shape {x.shape}")
    if n is not None and x.size != n:
        raise ValueError(f"estimate_frf: signal {name} has {x.size} samples but the time "
                         f"vector has {n}")
    bad = ~np.isfinite(x)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"estimate_frf: signal {name} has {int(bad.sum())} non-finite "
                         f"sample(s) (NaN or inf), the first at index {i}; cut the record or "
                         "fill the gap first")
    return x


def estimate_frf(t, u, y, *, nperseg=None, window="hann", overlap: float = 0.5, f_max=None,
                 names=("u", "y")) -> FRF:
    """Estimate the frequency response y/u from sampled signals (H1, Welch averaging).

    t [s]: sample times, increasing; an uneven vector is resampled onto a uniform grid at its
    median step by linear interpolation (with a warning).  u, y: input and output samples, any
    units (H is in y-units per u-unit).  nperseg: samples per segment (default: the largest
    power of two giving at least 8 segments, at least 16); the frequency resolution is
    fs / nperseg [Hz].  window: a scipy.signal window name or array; overlap: fraction of a
    segment shared with the next, in [0, 1).  f_max [Hz]: drop higher frequencies (default:
    up to fs / 2).  The 0 Hz bin is dropped (each segment's mean is removed).  names: how u and
    y are called in error messages (e.g. recorded channel names).

    Raises ValueError for mismatched lengths, NaN/inf samples (naming the signal and the first
    bad index), a non-increasing time vector, a record too short for two segments, or an input
    without any power."""
    from scipy.signal import csd, welch

    u_name, y_name = names
    t = _check_signal(t, "t (time)")
    u = _check_signal(u, f"{u_name} (input)", t.size)
    y = _check_signal(y, f"{y_name} (output)", t.size)
    if t.size < 32:
        raise ValueError(f"estimate_frf: the record has {t.size} samples; at least 32 are "
                         "needed for an averaged estimate")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.argmax(dt <= 0))
        raise ValueError(f"estimate_frf: time vector t is not strictly increasing at index "
                         f"{i} (t = {t[i]!r} then {t[i + 1]!r} s)")
    h = float(np.median(dt))
    if np.max(np.abs(dt - h)) > 1e-6 * h:
        warnings.warn(f"estimate_frf: uneven time steps ({dt.min():.4g} to {dt.max():.4g} s); "
                      f"resampling {u_name} and {y_name} onto a uniform {h:.4g} s grid",
                      stacklevel=2)
        n = int(np.floor((t[-1] - t[0]) / h + 1e-9)) + 1
        tu = t[0] + h * np.arange(n)
        u, y = np.interp(tu, t, u), np.interp(tu, t, y)
    fs = 1.0 / h
    n = u.size
    if not (0.0 <= overlap < 1.0):
        raise ValueError(f"estimate_frf: overlap must be in [0, 1), got {overlap}")
    if nperseg is None:
        # largest power of two with at least 8 segments at this overlap
        target = n / (1.0 + 7.0 * (1.0 - overlap))
        nperseg = max(16, 2 ** int(np.floor(np.log2(max(target, 1.0)))))
    nperseg = int(nperseg)
    noverlap = int(round(overlap * nperseg))
    n_seg = 0 if n < nperseg else 1 + (n - nperseg) // (nperseg - noverlap)
    if n_seg < 2:
        raise ValueError(f"estimate_frf: the record ({n} samples, {n * h:.4g} s) is too short "
                         f"for two segments of nperseg = {nperseg} samples at overlap "
                         f"{overlap}; record at least {2 * nperseg - noverlap} samples or "
                         "lower nperseg")
    if np.ptp(u) == 0:
        raise ValueError(f"estimate_frf: input {u_name} is constant: no excitation, no FRF")

    kw = dict(fs=fs, window=window, nperseg=nperseg, noverlap=noverlap, detrend="constant")
    f, Suu = welch(u, **kw)
    _, Syy = welch(y, **kw)
    _, Suy = csd(u, y, **kw)          # scipy: conj(U) Y
    keep = f > 0
    if f_max is not None:
        keep &= f <= f_max
    f, Suu, Syy, Suy = f[keep], Suu[keep], Syy[keep], Suy[keep]
    with np.errstate(divide="ignore", invalid="ignore"):
        H = Suy / Suu
        coh = np.abs(Suy) ** 2 / (Suu * Syy)
    coh = np.clip(np.nan_to_num(coh, nan=0.0), 0.0, 1.0)
    return FRF(f, H, coh, Suu, Syy, Suy, n_seg)
