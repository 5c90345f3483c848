"""Recordings: time series of named channels from a test rig, loaded and checked.

CSV (header row of channel names, first column ``time`` in s, SI units), MATLAB .mat and numpy
.npz files are read into a :class:`Recording`.  Everything that would make a comparison with a
simulation silently wrong is an error naming the file and the channel: non-monotonic or
duplicated time stamps, NaN or inf samples, too few samples.  Uneven sampling is repaired by
resampling onto the mean rate, with a warning.
"""
from __future__ import annotations

import csv
import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import HydromechError


class RecordingError(HydromechError, ValueError):
    """A recording cannot be used as it is; the message names the file and the channel."""


#: scale factors from the units a data acquisition system may record in to SI
UNIT_FACTORS = {"Pa": 1.0, "bar": 1e5, "kPa": 1e3, "MPa": 1e6, "psi": 6894.757,
                "m": 1.0, "mm": 1e-3, "N": 1.0, "kN": 1e3, "s": 1.0, "ms": 1e-3, "V": 1.0,
                "m/s": 1.0, "mm/s": 1e-3, "": 1.0, "-": 1.0}

MIN_SAMPLES = 16


@dataclass
class Recording:
    """Sampled channels on one time base.  time [s] strictly increasing; channels in SI."""
    time: np.ndarray
    channels: dict[str, np.ndarray]
    source: str = "<memory>"
    notes: list[str] = field(default_factory=list)

    def __post_init__(self):
        self.time = np.asarray(self.time, dtype=float).ravel()
        self.channels = {k: np.asarray(v, dtype=float).ravel() for k, v in self.channels.items()}
        validate(self)

    @property
    def dt(self) -> float:
        """Mean sample interval [s]."""
        return float(self.time[-1] - self.time[0]) / (self.time.size - 1)

    @property
    def fs(self) -> float:
        """Sample rate [Hz]."""
        return 1.0 / self.dt

    @property
    def duration(self) -> float:
        return float(self.time[-1] - self.time[0])

    def __getitem__(self, name) -> np.ndarray:
        if name == "time":
            return self.time
        try:
            return self.channels[name]
        except KeyError:
            raise RecordingError(f"{self.source}: no channel '{name}'; it has "
                                 f"{', '.join(self.channels)}") from None

    def __contains__(self, name):
        return name == "time" or name in self.channels

    def segment(self, t0: float, t1: float) -> "Recording":
        """The part with t0 <= time <= t1 [s]."""
        k = (self.time >= t0) & (self.time <= t1)
        return Recording(self.time[k], {n: v[k] for n, v in self.channels.items()},
                         f"{self.source}[{t0:g}:{t1:g}]")

    def to_csv(self, path) -> None:
        """Write as CSV with a header row (time first), atomically."""
        path = os.fspath(path)
        tmp = f"{path}.tmp{os.getpid()}"
        names = list(self.channels)
        data = np.column_stack([self.time] + [self.channels[n] for n in names])
        with open(tmp, "w", newline="") as fh:
            fh.write(",".join(["time"] + names) + "\n")
            np.savetxt(fh, data, delimiter=",", fmt="%.10g")
        os.replace(tmp, path)


def validate(rec: Recording) -> None:
    """Raise RecordingError on anything that makes the recording unusable."""
    t, src = rec.time, rec.source
    if t.size < MIN_SAMPLES:
        raise RecordingError(f"{src}: only {t.size} samples; at least {MIN_SAMPLES} needed")
    bad = ~np.isfinite(t)
    if bad.any():
        raise RecordingError(f"{src}: time has a non-finite value at row {int(np.argmax(bad))}")
    d = np.diff(t)
    if np.any(d == 0):
        i = int(np.argmax(d == 0))
        raise RecordingError(f"{src}: duplicated time stamp {t[i]:g} s at rows {i} and {i + 1}")
    if np.any(d < 0):
        i = int(np.argmax(d < 0))
        raise RecordingError(f"{src}: time decreases from {t[i]:g} s to {t[i + 1]:g} s at "
                             f"row {i + 1}; time must be strictly increasing")
    for name, v in rec.channels.items():
        if v.size != t.size:
            raise RecordingError(f"{src}: channel '{name}' has {v.size} samples, time has {t.size}")
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise RecordingError(f"{src}: channel '{name}' has {int(bad.sum())} NaN/inf "
                                 f"sample(s), the first at t = {t[i]:g} s (row {i})")


def resample_uniform(rec: Recording, dt: float | None = None) -> Recording:
    """Uniformly sampled copy (linear interpolation) if the sampling is uneven, with a warning;
    the recording itself when it already is uniform (jitter below 0.1 % of the interval, as
    time stamps rounded by the acquisition system have)."""
    d = np.diff(rec.time)
    if dt is None and np.ptp(d) <= 1e-3 * np.mean(d):
        return rec
    dt = dt or float(np.mean(d))
    t = np.arange(rec.time[0], rec.time[-1] + 0.5 * dt, dt)
    t = t[t <= rec.time[-1] + 1e-12]
    warnings.warn(f"{rec.source}: uneven sampling (intervals {d.min():.3g}..{d.max():.3g} s) "
                  f"resampled to {1 / dt:.6g} Hz by linear interpolation", stacklevel=2)
    out = Recording(t, {n: np.interp(t, rec.time, v) for n, v in rec.channels.items()},
                    rec.source, rec.notes + [f"resampled to {1 / dt:.6g} Hz"])
    return out


def load_recording(path, *, units: dict | None = None, time_channel: str = "time") -> Recording:
    """Read a recording from .csv, .mat or .npz and convert channels given in ``units``
    ({channel: unit name, e.g. 'bar'}) to SI.  Uneven sampling is resampled with a warning."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise RecordingError(f"recording {path} does not exist")
    ext = os.path.splitext(path)[1].lower()
    if ext == ".csv":
        time, channels = _read_csv(path, time_channel)
    elif ext == ".mat":
        time, channels = _read_arrays(_loadmat(path), path, time_channel)
    elif ext == ".npz":
        with np.load(path, allow_pickle=False) as z:
            time, channels = _read_arrays({k: z[k] for k in z.files}, path, time_channel)
    else:
        raise RecordingError(f"recording {path}: unknown file type '{ext}' (use .csv, .mat, .npz)")
    for name, unit in (units or {}).items():
        if name not in channels:
            raise RecordingError(f"{path}: units given for channel '{name}', which the file "
                                 f"does not have; it has {', '.join(channels)}")
        if unit not in UNIT_FACTORS:
            raise RecordingError(f"{path}: unknown unit '{unit}' for channel '{name}'; known: "
                                 f"{', '.join(u for u in UNIT_FACTORS if u)}")
        channels[name] = channels[name] * UNIT_FACTORS[unit]
    rec = Recording(time, channels, path)
    _unit_sanity(rec)
    return resample_uniform(rec)


def _unit_sanity(rec: Recording) -> None:
    """Warn when a pressure channel looks as if it was recorded in bar rather than Pa."""
    for name, v in rec.channels.items():
        if name.startswith("p_") and np.nanmax(np.abs(v)) < 5e3 and np.nanmax(np.abs(v)) > 0.5:
            warnings.warn(f"{rec.source}: channel '{name}' peaks at {np.max(np.abs(v)):.3g}: "
                          "if it is in bar, load it with units={'" + name + "': 'bar'}",
                          stacklevel=3)


def _read_csv(path, time_channel):
    with open(path, newline="") as fh:
        header = next(csv.reader(fh), None)
    if not header:
        raise RecordingError(f"{path}: empty file")
    header = [h.strip() for h in header]
    if time_channel not in header:
        raise RecordingError(f"{path}: no '{time_channel}' column in the header "
                             f"({', '.join(header[:12])})")
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise RecordingError(f"{path}: duplicated column name(s) {', '.join(dup)}")
    rows = []
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        next(reader)
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise RecordingError(f"{path}: line {lineno} has {len(row)} fields, the header "
                                     f"{len(header)}; the file may be truncated or corrupt")
            try:
                rows.append([float(c) for c in row])
            except ValueError:
                raise RecordingError(f"{path}: line {lineno} holds a value that is not a "
                                     f"number: {','.join(row)[:80]}") from None
    data = np.array(rows, dtype=float).reshape(-1, len(header))
    cols = {h: data[:, i] for i, h in enumerate(header)}
    return cols.pop(time_channel), cols


def _loadmat(path):
    from scipy.io import loadmat
    try:
        raw = loadmat(path)
    except Exception as exc:
        raise RecordingError(f"{path}: not a readable MAT file ({exc})") from None
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _read_arrays(arrays: dict, path, time_channel):
    names = [time_channel, "t"] if time_channel == "time" else [time_channel]
    tkey = next((n for n in names if n in arrays), None)
    if tkey is None:
        raise RecordingError(f"{path}: no '{time_channel}' variable; it has {', '.join(arrays)}")
    time = np.asarray(arrays[tkey], dtype=float).ravel()
    channels = {}
    for k, v in arrays.items():
        if k == tkey:
            continue
        v = np.asarray(v)
        if v.size == time.size and np.issubdtype(v.dtype, np.number):
            channels[k] = v.astype(float).ravel()
    return time, channels
