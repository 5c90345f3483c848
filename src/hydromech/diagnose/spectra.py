"""Comparison in band powers, where the model is chaotic and a sample-by-sample comparison
measures the phase of the chaos instead of the missing physics.

Stick-slip chatter (the demonstration rig with its Stribeck friction [@RIG_SPEC §3])
makes the response above some frequency hypersensitive to the parameters and to the solver's
tolerance: two runs whose tolerances differ tenfold lose their coherence there.  No parameter
can make such a model follow the recording's waveform in that band, but its *statistics* are
reproducible: how much power each band holds.  Above the time-domain fit band and up to where
the recording carries signal, each compared channel's power is measured per band (thirds of
an octave) and per block of the record (the same interleaved fit / judge blocks as the time
comparison), and the residual is the difference of the logarithms of model and recording
band power, divided by its irreducible spread:

    r_k = (ln(P_model,k + P_noise,k) - ln P_rec,k) / s_k,
    s_k^2 = 2 / (K B_k) + c_k^2 + tol^2

where 2 / (K B_k) is the variance of the two Welch estimates (K segments, B_k bins in the
band), c_k the RMS change of the model's own band power between its realisations (runs at
solver tolerances 10x and 30x tighter: its chaos in statistics; at least the median over the
channel's bands) and tol the model tolerance in power.  The sensor noise's PSD is added to the
model's, since the recording's band power holds it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: bands per octave of the band-power comparison
BANDS_PER_OCTAVE = 3


@dataclass(frozen=True)
class Spectra:
    """The band-power part of a comparison (see the module docstring)."""
    edges: np.ndarray           # band edges [Hz], n_bands + 1
    channels: tuple             # indices of the compared channels
    nperseg: int                # Welch segment length [samples]
    fs: float                   # grid rate [Hz]
    blocks: np.ndarray          # block index of every grid sample
    data: np.ndarray            # (n_blocks, n_sel, n_bands) recording's band power per block
    noise: np.ndarray           # (n_sel,) one-sided sensor-noise PSD [unit^2/Hz]
    sigma: np.ndarray           # (n_sel, n_bands) spread of a log band-power difference

    @property
    def n_bands(self) -> int:
        return self.edges.size - 1


def band_edges(f_lo: float, f_hi: float) -> np.ndarray:
    """Band edges [Hz] from f_lo to f_hi, BANDS_PER_OCTAVE per octave (at least one band)."""
    n = max(1, int(np.floor(BANDS_PER_OCTAVE * np.log2(f_hi / f_lo))))
    return f_lo * (f_hi / f_lo) ** (np.arange(n + 1) / n)


def block_powers(x: np.ndarray, blocks: np.ndarray, n_blocks: int, fs: float, nperseg: int,
                 edges: np.ndarray) -> np.ndarray:
    """(n_blocks, n_channels, n_bands) power [unit^2] per band of every block of ``x`` (n,
    n_channels); NaN for a block shorter than two segments or missing from ``x``."""
    from scipy.signal import welch
    n = x.shape[0]
    out = np.full((n_blocks, x.shape[1], edges.size - 1), np.nan)
    for b in range(n_blocks):
        idx = np.flatnonzero(blocks[:n] == b)
        if idx.size < 2 * nperseg or idx.size < np.count_nonzero(blocks == b):
            continue            # too short, or cut by the end of the simulation
        f, P = welch(x[idx], fs=fs, nperseg=nperseg, axis=0)
        df = f[1] - f[0]
        for k in range(edges.size - 1):
            sel = (f >= edges[k]) & (f < edges[k + 1])
            out[b, :, k] = P[sel].sum(axis=0) * df
    return out


def segments_in(block_len: int, nperseg: int) -> int:
    """Welch segments (half-overlapping) in a block of ``block_len`` samples."""
    return max(1, (block_len - nperseg) // (nperseg // 2) + 1)


def make_spectra(data, raw, retuned, channels, blocks, fs, f_lo, f_hi, noise_std,
                 tolerance) -> Spectra | None:
    """The band-power comparison of ``channels`` between f_lo and f_hi [Hz] (None when that
    band is empty); data: the recording on the grid, raw: the model's run, retuned: its
    other realisations (one array or a list: runs at other solver tolerances), noise_std:
    sensor noise per channel [unit], tolerance: relative model tolerance in amplitude.

    The chaos c_k of a band is the RMS log difference over every pair of realisations (the
    model against the recording is one more such pair when the model is right).  A handful
    of realisations estimates it poorly in any one band (a single difference lands below a
    third of its spread one time in four), so each band's c_k is at least the median over
    the channel's bands: the chatter drifts every band's power alike."""
    n_blocks = int(blocks.max()) + 1
    block_len = int(np.min(np.bincount(blocks)))
    if f_hi <= 1.2 * f_lo or not channels:
        return None
    # bins well inside the lowest band: a resolution of a fifth of the lowest frequency
    nperseg = int(2 ** np.ceil(np.log2(5 * fs / f_lo)))
    nperseg = min(nperseg, 2 ** int(np.log2(max(block_len // 2, 16))))
    df = fs / nperseg
    edges = band_edges(max(f_lo, 3 * df), f_hi)
    if edges.size < 2 or edges[-1] <= edges[0]:
        return None
    sel = list(channels)
    D = block_powers(data[:, sel], blocks, n_blocks, fs, nperseg, edges)
    f = np.arange(nperseg // 2 + 1) * df
    bins = np.maximum([np.count_nonzero((f >= a) & (f < b)) for a, b in zip(edges, edges[1:])],
                      1.0)
    K = segments_in(block_len, nperseg) * (n_blocks // 2)
    est = 2.0 / (K * bins)                                  # (n_bands,)
    noise = 2.0 * np.asarray(noise_std)[sel] ** 2 / fs      # one-sided white PSD
    others = ([] if retuned is None else [retuned] if isinstance(retuned, np.ndarray)
              else [r for r in retuned if r is not None])
    chaos = np.zeros((len(sel), edges.size - 1))
    if others:
        logs = []
        for run in [raw] + others:
            pw = block_powers(run[:, sel], blocks, n_blocks, fs, nperseg, edges)
            logs.append(np.log(np.nanmean(pw, axis=0) + noise[:, None] * np.diff(edges)))
        d2 = [(logs[a] - logs[b]) ** 2 for a in range(len(logs))
              for b in range(a + 1, len(logs))]
        chaos2 = np.mean(d2, axis=0)
        chaos = np.sqrt(np.maximum(chaos2, np.median(chaos2, axis=1, keepdims=True)))
    sigma = np.sqrt(est[None, :] + chaos**2 + (2 * tolerance) ** 2)
    return Spectra(edges, tuple(sel), nperseg, fs, blocks, D, noise, sigma)


def residual(spec: Spectra, raw: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Band-power residual (flattened) of the simulation ``raw`` (n, n_channels) over the
    blocks that ``mask`` selects; a block the simulation does not reach is left out."""
    n_blocks = spec.data.shape[0]
    chosen = np.unique(spec.blocks[: raw.shape[0]][mask[: raw.shape[0]]])
    if chosen.size == 0:
        return np.zeros(0)
    sim = block_powers(raw[:, list(spec.channels)], spec.blocks, n_blocks, spec.fs,
                       spec.nperseg, spec.edges)
    width = np.diff(spec.edges)
    ok = [b for b in chosen if np.all(np.isfinite(sim[b])) and np.all(np.isfinite(spec.data[b]))]
    if not ok:
        return np.zeros(0)
    p_sim = np.mean(sim[ok], axis=0) + spec.noise[:, None] * width
    p_rec = np.mean(spec.data[ok], axis=0)
    return ((np.log(np.maximum(p_sim, 1e-300)) - np.log(np.maximum(p_rec, 1e-300)))
            / spec.sigma).ravel()
