"""Where a simulation and a recording differ: per channel in time, in frequency and against the
operating state of the rig.

Everything here works on plain arrays sampled on one time base, so it serves any system: the
operating states are derived from the channels by their units (a channel in m gives velocity
reversals, one in N force zero crossings, one in Pa pressure levels).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal


def nrmse(sim: np.ndarray, rec: np.ndarray) -> float:
    """Root-mean-square error normalised by the recording's standard deviation [-]."""
    scale = np.std(rec)
    if scale == 0:
        scale = max(np.max(np.abs(rec)), 1e-300)
    return float(np.sqrt(np.mean((sim - rec) ** 2)) / scale)


@dataclass
class Located:
    """Where the mismatch of one channel sits."""
    channel: str
    where: list[list[float]] = field(default_factory=list)    # time segments [[t0, t1], ...] s
    band: list[float] | None = None                            # [f0, f1] Hz
    #: where the residual concentrates, e.g. "velocity reversal, 0-40 ms after each"
    condition: str = ""
    concentration: float = 1.0          # residual power ratio near the condition

    def to_dict(self):
        return {"channel": self.channel, "where": self.where, "band": self.band,
                "condition": self.condition, "concentration": round(self.concentration, 3)}


def moving_rms(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving RMS over n samples."""
    n = max(int(n), 1)
    k = np.ones(n) / n
    return np.sqrt(np.convolve(x * x, k, mode="same"))


def time_segments(t, resid, window=0.05, factor=2.0, max_segments=12) -> list[list[float]]:
    """Segments [s] where the moving RMS of the residual exceeds ``factor`` times its median:
    the parts of the record that hold the mismatch."""
    dt = t[1] - t[0]
    r = moving_rms(resid, window / dt)
    level = factor * max(np.median(r), 1e-300)
    hot = r > level
    if not hot.any():
        return []
    edges = np.flatnonzero(np.diff(np.r_[0, hot.astype(int), 0]))
    segs = [[float(t[a]), float(t[min(b, len(t)) - 1])] for a, b in zip(edges[::2], edges[1::2])]
    # merge segments closer than one window, keep the strongest
    merged = []
    for s in segs:
        if merged and s[0] - merged[-1][1] < window:
            merged[-1][1] = s[1]
        else:
            merged.append(s)
    if len(merged) > max_segments:
        power = [np.sum(resid[(t >= a) & (t <= b)] ** 2) for a, b in merged]
        keep = sorted(np.argsort(power)[-max_segments:])
        merged = [merged[i] for i in keep]
    return [[round(a, 4), round(b, 4)] for a, b in merged]


def residual_band(t, resid, rec, fraction=0.8) -> list[float] | None:
    """[f0, f1] Hz holding ``fraction`` of the residual's power where the residual is large
    against the recorded signal's own spectrum."""
    fs = 1.0 / (t[1] - t[0])
    n = min(len(t), max(256, int(2 ** np.floor(np.log2(len(t) / 8)))))
    f, pr = signal.welch(resid, fs=fs, nperseg=n)
    if np.sum(pr[1:]) <= 0:
        return None
    c = np.cumsum(pr[1:]) / np.sum(pr[1:])
    lo = (1 - fraction) / 2
    f0 = f[1:][np.searchsorted(c, lo)]
    f1 = f[1:][min(np.searchsorted(c, 1 - lo), len(c) - 1)]
    return [round(float(f0), 3), round(float(f1), 3)]


def operating_events(t, channels: dict, units: dict) -> dict[str, np.ndarray]:
    """Times [s] of operating-state events derived from the channels by their unit:
    'velocity reversal' (position channels, m), 'force zero crossing' (N),
    'pressure peak' (Pa, the top decile), 'acceleration peak' (m)."""
    out = {}
    fs = 1.0 / (t[1] - t[0])
    for name, x in channels.items():
        unit = units.get(name, "")
        if unit == "m":
            v = _smooth_derivative(x, fs)
            out.setdefault("velocity reversal", []).extend(_crossings(t, v, np.std(v) * 0.05))
            a = _smooth_derivative(v, fs)
            out.setdefault("acceleration peak", []).extend(_peaks(t, np.abs(a)))
        elif unit == "N":
            out.setdefault("force zero crossing", []).extend(_crossings(t, x, np.std(x) * 0.05))
        elif unit == "Pa":
            out.setdefault("pressure peak", []).extend(_peaks(t, x))
    return {k: np.unique(np.round(v, 6)) for k, v in out.items() if len(v)}


def _smooth_derivative(x, fs):
    # a Savitzky-Golay derivative over ~5 ms suppresses quantisation noise of real sensors
    n = max(5, int(0.005 * fs) | 1)
    if n >= len(x):
        return np.gradient(x) * fs
    return signal.savgol_filter(x, n, 2, deriv=1) * fs


def _crossings(t, x, hyst):
    """Sign changes of x with hysteresis ``hyst`` (so noise near zero is not a reversal)."""
    state, times = 0, []
    for i in np.flatnonzero(np.abs(x) > hyst):
        s = 1 if x[i] > 0 else -1
        if state and s != state:
            times.append(t[i])
        state = s
    return times


def _peaks(t, x):
    hi = np.quantile(x, 0.9)
    idx, _ = signal.find_peaks(x, height=hi, distance=max(1, len(x) // 200))
    return list(t[idx])


def concentration(t, resid, events, windows=(0.01, 0.02, 0.04, 0.08)):
    """(best ratio, window): mean residual power within [e, e + window] after the events,
    divided by the mean power over the whole record.  Ratios well above 1 mean the mismatch
    lives right after those events."""
    total = np.mean(resid ** 2)
    if total == 0 or len(events) == 0:
        return 1.0, 0.0
    best = (1.0, 0.0)
    for w in windows:
        mask = np.zeros(t.size, bool)
        for e in events:
            mask |= (t >= e) & (t <= e + w)
        frac = mask.mean()
        if frac == 0 or frac > 0.6:
            continue
        ratio = float(np.mean(resid[mask] ** 2) / total)
        if ratio > best[0] * 1.15:     # a longer window must pay to be preferred
            best = (ratio, w)
    return best


def locate(t, sim: dict, rec: dict, units: dict, state_channels: dict | None = None) -> list[Located]:
    """Locate the mismatch of every channel of ``rec`` against ``sim`` (same time base)."""
    events = operating_events(t, state_channels if state_channels is not None else rec, units)
    out = []
    for name in rec:
        resid = sim[name] - rec[name]
        loc = Located(name, time_segments(t, resid), residual_band(t, resid, rec[name]))
        best = (1.0, 0.0, "")
        for cond, ev in events.items():
            ratio, w = concentration(t, resid, ev)
            if ratio > best[0]:
                best = (ratio, w, cond)
        if best[2] and best[0] > 1.5:
            loc.condition = f"{best[2]}, 0-{best[1] * 1e3:.0f} ms after each"
            loc.concentration = best[0]
        out.append(loc)
    return out
