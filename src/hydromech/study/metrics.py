"""Metrics of a fatigue-test run, as plain functions of sampled signals (numpy arrays on one
time grid).  Errors are in % of the load amplitude, the way a fatigue rig's fail-safe judges
them [@thesis §2.2.1]: 1 % or less on a condition, 3-5 % between conditions, shut-down above 5 %.

Use them inside a study's metric functions:

    def load_error(run):
        return tracking_error(run["F_loadcell"], run.input_at("reference") / K_sf)

    study.run(fmu, points, {"load_err_pct": load_error}, ...)
"""
from __future__ import annotations

import numpy as np

__all__ = ["tracking_error", "rms_error", "peak_overshoot", "near_crossings", "reversals",
           "rainflow", "count_cycles"]


def _amplitude(reference, amplitude):
    a = float(np.max(np.abs(reference))) if amplitude is None else float(amplitude)
    if not a > 0:
        raise ValueError(f"the load amplitude must be > 0 (got {a}); give amplitude=")
    return a


def tracking_error(measured, reference, *, amplitude=None, where=None) -> float:
    """Largest |measured - reference| in % of the amplitude (default: max |reference|).
    where: boolean mask of the samples to judge (default: all)."""
    measured, reference = np.asarray(measured, float), np.asarray(reference, float)
    a = _amplitude(reference, amplitude)
    e = np.abs(measured - reference)
    if where is not None:
        e = e[np.asarray(where, bool)]
        if e.size == 0:
            return np.nan
    return float(np.max(e) / a * 100.0)


def rms_error(measured, reference, *, amplitude=None, where=None) -> float:
    """Root-mean-square of measured - reference in % of the amplitude (default max |reference|)."""
    measured, reference = np.asarray(measured, float), np.asarray(reference, float)
    a = _amplitude(reference, amplitude)
    e = measured - reference
    if where is not None:
        e = e[np.asarray(where, bool)]
        if e.size == 0:
            return np.nan
    return float(np.sqrt(np.mean(e**2)) / a * 100.0)


def peak_overshoot(measured, reference) -> float:
    """How far the peak load exceeds the peak of the reference: (max |measured| /
    max |reference| - 1) in % (negative when it falls short)."""
    ref = _amplitude(np.asarray(reference, float), None)
    return float((np.max(np.abs(np.asarray(measured, float))) / ref - 1.0) * 100.0)


def near_crossings(t, signal, *, level: float = 0.0, half_width: float) -> np.ndarray:
    """Boolean mask of the samples within ``half_width`` [s] of a time where ``signal`` crosses
    ``level`` (e.g. the force reversals of a load profile, where a play gap is traversed)."""
    t, x = np.asarray(t, float), np.asarray(signal, float) - level
    s = np.sign(x)
    idx = np.nonzero(s[:-1] * s[1:] < 0)[0]
    tc = t[idx] - x[idx] * (t[idx + 1] - t[idx]) / (x[idx + 1] - x[idx])
    mask = np.zeros(t.size, bool)
    for c in tc:
        mask |= np.abs(t - c) <= half_width
    return mask


def reversals(x) -> np.ndarray:
    """The turning points (local extremes, and the two ends) of a signal."""
    x = np.asarray(x, float)
    if x.size < 3:
        return x.copy()
    keep = np.r_[True, x[1:] != x[:-1]]
    x = x[keep]
    if x.size < 3:
        return x
    d = np.diff(x)
    turn = np.nonzero(d[:-1] * d[1:] < 0)[0] + 1
    return x[np.r_[0, turn, x.size - 1]]


def rainflow(x) -> np.ndarray:
    """Rainflow cycle count (ASTM E1049-85, three-point method) of a load signal.  Returns an
    array of shape (k, 3): range, mean, count (1.0 for a full cycle, 0.5 for a half cycle)."""
    stack, out = [], []
    for p in reversals(x):
        stack.append(p)
        while len(stack) >= 3:
            X, Y = abs(stack[-1] - stack[-2]), abs(stack[-2] - stack[-3])
            if X < Y:
                break
            if len(stack) == 3:
                out.append((Y, 0.5 * (stack[0] + stack[1]), 0.5))
                stack.pop(0)
            else:
                out.append((Y, 0.5 * (stack[-2] + stack[-3]), 1.0))
                last = stack.pop()
                del stack[-2:]
                stack.append(last)
    for a, b in zip(stack[:-1], stack[1:]):
        out.append((abs(b - a), 0.5 * (a + b), 0.5))
    return np.array(out, dtype=float).reshape(-1, 3)


def count_cycles(x, min_range: float) -> float:
    """Number of load cycles (rainflow, half cycles count 0.5) whose range exceeds min_range
    (in the signal's unit, e.g. N)."""
    c = rainflow(x)
    return float(np.sum(c[c[:, 0] > min_range, 2]))
