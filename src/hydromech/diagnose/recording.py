"""Recordings: time series of named channels from a test rig, loaded and checked.

CSV (header row of channel names, first column ``time`` in s, SI units), MATLAB .mat and numpy
.npz files are read into a :class:`Recording`.  Everything that would make a comparison with a
simulation silently wrong is an error naming the file and the channel: non-monotonic or
duplicated time stamps, NaN or inf samples, too few samples, a gap in the time stamps, a field
that is not a number, a channel of another length (another sample rate) without its own time
stamps, complex or matrix-shaped channels, unreadable files.

Repairs, each with a warning: uneven sampling is resampled onto the mean rate; a channel of
an .npz/.mat file stored with its own time stamps (``time_<name>`` or ``t_<name>``, another
sample rate) is interpolated onto the main time base; a CSV whose last line has no line end
(a file cut while being written) loses that possibly cut-short line; a delimiter ending every
CSV line (an empty last column) is ignored.  A byte-order mark before the header is not part
of the first name.  Scalars and vectors shorter than MIN_SAMPLES in .npz/.mat files (gains,
the sample time) are metadata, not channels.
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
#: a time step longer than this many median steps is a gap: the recording is not continuous
GAP_FACTOR = 5.0
#: units the time channel may be given in
TIME_UNITS = ("s", "ms", "us")
UNIT_FACTORS.setdefault("us", 1e-6)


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
        try:
            with open(tmp, "w", newline="") as fh:
                fh.write(",".join(["time"] + names) + "\n")
                np.savetxt(fh, data, delimiter=",", fmt="%.10g")
            os.replace(tmp, path)
        finally:
            # a failed write (a full disk, Ctrl-C) leaves neither half a file nor the temporary
            if os.path.exists(tmp):
                os.unlink(tmp)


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
    # interpolating across a gap would draw a straight line where nothing was measured
    k = int(np.argmax(d))
    if d[k] > GAP_FACTOR * np.median(d):
        raise RecordingError(f"{rec.source}: a gap of {d[k]:.6g} s after t = {rec.time[k]:.6g} s "
                             f"(the median time step is {np.median(d):.3g} s); the recording is "
                             "not continuous: load its parts separately")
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
        what = "is not a file" if os.path.exists(path) else "does not exist"
        raise RecordingError(f"recording {path} {what}")
    ext = os.path.splitext(path)[1].lower()
    if ext == ".csv":
        time, channels = _read_csv(path, time_channel)
    elif ext == ".mat":
        time, channels = _read_arrays(_loadmat(path), path, time_channel)
    elif ext == ".npz":
        time, channels = _read_arrays(_loadnpz(path), path, time_channel)
    else:
        raise RecordingError(f"recording {path}: unknown file type '{ext}' (use .csv, .mat, .npz)")
    units = dict(units or {})
    if time_channel in units:
        unit = units.pop(time_channel)
        if unit not in TIME_UNITS:
            raise RecordingError(f"{path}: unit '{unit}' given for the time channel "
                                 f"'{time_channel}' is not one of {', '.join(TIME_UNITS)}")
        time = time * UNIT_FACTORS[unit]
    for name, unit in units.items():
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
    """Warn when a pressure channel (p_...) looks as if it was recorded in bar rather than Pa,
    or a position channel (x_...) in mm rather than m (a rig stroke is well below 2 m)."""
    for name, v in rec.channels.items():
        peak = float(np.max(np.abs(v))) if v.size else 0.0
        if name.startswith("p_") and 0.5 < peak < 5e3:
            warnings.warn(f"{rec.source}: channel '{name}' peaks at {peak:.3g}: "
                          "if it is in bar, load it with units={'" + name + "': 'bar'}",
                          stacklevel=3)
        elif name.startswith("x_") and 2.0 < peak < 5e3:
            warnings.warn(f"{rec.source}: channel '{name}' peaks at {peak:.3g}: "
                          "if it is in mm, load it with units={'" + name + "': 'mm'}",
                          stacklevel=3)


def _read_csv(path, time_channel):
    try:
        # utf-8-sig: a byte-order mark (spreadsheet exports) is not part of the first name
        with open(path, newline="", encoding="utf-8-sig") as fh:
            text = fh.read()
    except UnicodeDecodeError as exc:
        raise RecordingError(f"{path}: not a UTF-8 text file (byte {exc.object[exc.start]:#04x} "
                             f"at offset {exc.start}); a CSV recording is text") from None
    rows = [r for r in csv.reader(text.splitlines())]
    header = rows[0] if rows else None
    if not header:
        raise RecordingError(f"{path}: empty file")
    header = [h.strip() for h in header]
    body = [(lineno, r) for lineno, r in enumerate(rows[1:], start=2)
            if r and any(c.strip() for c in r)]
    if header[-1] == "" and len(header) > 1 and all(len(r) == len(header) and not r[-1].strip()
                                                    for _, r in body):
        warnings.warn(f"{path}: every line ends with a delimiter; the empty last column was "
                      "ignored", stacklevel=3)
        header = header[:-1]
        body = [(lineno, r[:-1]) for lineno, r in body]
    if body and not text.endswith(("\n", "\r")) and len(body[-1][1]) == len(header) \
            and all(_is_number(c) for c in body[-1][1]):
        # A file cut while being written: its last line may hold a cut number ("1e7" -> "1")
        # that still parses.  (A cut line that does not parse is refused below.)
        lineno, _ = body.pop()
        warnings.warn(f"{path}: the last line ({lineno}) has no line end, so it may be cut "
                      "short (a truncated file); it was dropped", stacklevel=3)
    if time_channel not in header:
        raise RecordingError(f"{path}: no '{time_channel}' column in the header "
                             f"({', '.join(header[:12])})")
    if "" in header:
        raise RecordingError(f"{path}: column {header.index('') + 1} of the header has no name")
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise RecordingError(f"{path}: duplicated column name(s) {', '.join(dup)}")
    data = np.empty((len(body), len(header)))
    for i, (lineno, row) in enumerate(body):
        if len(row) != len(header):
            raise RecordingError(f"{path}: line {lineno} has {len(row)} fields, the header "
                                 f"{len(header)}; the file may be truncated or corrupt")
        for k, cell in enumerate(row):
            try:
                data[i, k] = float(cell)
            except ValueError:
                why = ("is empty (a channel sampled at a lower rate than time? resample it onto "
                       "the time column first)" if not cell.strip()
                       else f"holds {cell.strip()[:20]!r}, which is not a number")
                raise RecordingError(f"{path}: line {lineno}, column '{header[k]}' {why}") from None
    cols = {h: data[:, i] for i, h in enumerate(header)}
    return cols.pop(time_channel), cols


def _is_number(cell: str) -> bool:
    try:
        float(cell)
        return True
    except ValueError:
        return False


def _loadnpz(path):
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception as exc:      # a zip error, a pickled object array, a cut file
        raise RecordingError(f"{path}: not a readable .npz file ({exc})") from None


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
    # time stamps of channels recorded at another rate: time_<name> or t_<name>
    own_time = {}
    for k in arrays:
        for prefix in ("time_", "t_"):
            if k.startswith(prefix) and k[len(prefix):] in arrays:
                own_time[k[len(prefix):]] = k
    channels = {}
    for k, v in arrays.items():
        if k == tkey or k in own_time.values():
            continue
        v = np.asarray(v)
        if not np.issubdtype(v.dtype, np.number):
            continue                      # text, cells, structs: not channels
        if np.iscomplexobj(v):
            raise RecordingError(f"{path}: channel '{k}' is complex; a recording holds reals")
        if v.size == time.size and max(v.shape, default=1) == v.size:
            channels[k] = v.astype(float).ravel()
        elif v.size < MIN_SAMPLES:
            continue                      # scalars and short vectors: gains, a sample time
        elif max(v.shape) != v.size:
            raise RecordingError(f"{path}: channel '{k}' has shape {v.shape}; store each column "
                                 "as a channel of its own")
        elif k in own_time:
            channels[k] = _onto(time, np.asarray(arrays[own_time[k]], dtype=float).ravel(),
                                v.astype(float).ravel(), path, k, own_time[k])
        else:
            raise RecordingError(f"{path}: channel '{k}' has {v.size} samples, time has "
                                 f"{time.size}; if it was sampled at another rate, store its "
                                 f"time stamps as 'time_{k}'")
    return time, channels


def _onto(time, t_k, v, path, name, tname):
    """Channel ``name`` sampled at its own times t_k [s], interpolated onto ``time`` [s]."""
    if t_k.size != v.size or not np.all(np.isfinite(t_k)) or np.any(np.diff(t_k) <= 0):
        raise RecordingError(f"{path}: '{tname}', the time stamps of channel '{name}', must be "
                             f"{v.size} finite, strictly increasing values")
    tol = 1e-9 * max(1.0, float(np.max(np.abs(time))))
    if t_k[0] > time[0] + tol or t_k[-1] < time[-1] - tol:
        raise RecordingError(f"{path}: channel '{name}' covers {t_k[0]:g}..{t_k[-1]:g} s, time "
                             f"{time[0]:g}..{time[-1]:g} s; it cannot be extrapolated")
    warnings.warn(f"{path}: channel '{name}' ({v.size} samples at its own time stamps "
                  f"'{tname}') was interpolated linearly onto '{len(time)}' samples of time",
                  stacklevel=4)
    return np.interp(time, t_k, v)
