"""Recordings: time series of named channels from a test rig, loaded and checked.

CSV (header row of channel names, first column ``time`` in s, SI units), MATLAB .mat (v7.3,
HDF5, too, with h5py) and numpy .npz files are read into a :class:`Recording`; with the optional
readers (``pip install hydromech[daq]``) also NI TDMS (npTDMS) and ASAM MDF4 (asammdf), whose
channels carry their units.  Channels are converted to SI with hydromech's one unit table
(hydromech.fmu_export.units): units the file states, overridden by ``units=``; a channel whose
unit measures another quantity than the model variable it is compared with is refused with
both units named (``check_units``, or ``load_recording(..., model=...)``).  Everything that
would make a comparison with a simulation silently wrong is an error naming the file and the
channel: non-monotonic or duplicated time stamps, NaN or inf samples, too few samples, a gap in the time stamps, a field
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
from ..fmu_export.units import dimension_text, known_symbols, same_dimension, si_factor


class RecordingError(HydromechError, ValueError):
    """A recording cannot be used as it is; the message names the file and the channel."""


MIN_SAMPLES = 16
#: a time step longer than this many median steps is a gap: the recording is not continuous
GAP_FACTOR = 5.0
#: examples of the units the time channel may be given in (any unit of time is accepted)
TIME_UNITS = ("s", "ms", "us")
#: file types and the reader of each (the optional ones need ``hydromech[daq]``)
FILE_TYPES = (".csv", ".mat", ".npz", ".h5", ".hdf5", ".tdms", ".mf4", ".mdf")


@dataclass
class Recording:
    """Sampled channels on one time base.  time [s] strictly increasing; channels in SI.

    units: {channel: unit} the channels were recorded in, where known (given to
    load_recording or stated by the file), before their conversion to SI; check_units
    compares their dimensions with the model's variables."""
    time: np.ndarray
    channels: dict[str, np.ndarray]
    source: str = "<memory>"
    notes: list[str] = field(default_factory=list)
    units: dict[str, str] = field(default_factory=dict)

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
        """Time from the first to the last sample [s]."""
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
                         f"{self.source}[{t0:g}:{t1:g}]", units=dict(self.units))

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
        with np.errstate(over="ignore"):
            power = np.sum(np.square(v))
        if not np.isfinite(power):
            # every comparison sums squares: past this the arithmetic itself gives inf/NaN
            i = int(np.argmax(np.abs(v)))
            raise RecordingError(
                f"{src}: channel '{name}' reaches {v[i]:.3g} at t = {t[i]:g} s (row {i}): "
                "its sum of squares overflows double precision (a diverging machine or a "
                "unit error?)")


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
                    rec.source, rec.notes + [f"resampled to {1 / dt:.6g} Hz"], dict(rec.units))
    return out


def load_recording(path, *, units: dict | None = None, time_channel: str = "time",
                   model=None) -> Recording:
    """Read a recording from .csv, .mat (v7.3 too), .npz, .h5/.hdf5, .tdms or .mf4/.mdf.

    Channels are converted to SI from the units the file states (TDMS, MDF4) or that
    ``units`` gives ({channel: unit, e.g. 'bar', 'mm', 'kN'}; ``time_channel`` may be given a
    unit of time such as 'ms'), which take precedence.  model: a System, an FMU path, or
    {variable: unit}: then every channel of a known unit is checked against the model variable
    of the same name (check_units).  Uneven sampling is resampled with a warning.  Returns
    the Recording (time [s], channels in SI, ``units`` the units they were recorded in)."""
    path = os.fspath(path)
    time, channels, recorded = _read_in_si(path, units, time_channel)
    rec = Recording(time, channels, path, units=recorded)
    if model is not None:
        check_units(rec, model)
    _unit_sanity(rec)
    return resample_uniform(rec)


@dataclass
class InputTable:
    """Signals that drive a simulation's inputs: values at the breakpoints ``time`` [s],
    linear in between; a time stamp given twice is a step (the second value holds from
    then on).  channels in SI; units: {channel: unit} they were given in, where known."""
    time: np.ndarray
    channels: dict[str, np.ndarray]
    source: str = "<memory>"
    units: dict[str, str] = field(default_factory=dict)

    def as_fmpy_input(self) -> np.ndarray:
        """The table as fmpy's input: a structured array with fields time [s] and one per
        channel."""
        out = np.zeros(self.time.size, dtype=[("time", float)]
                       + [(n, float) for n in self.channels])
        out["time"] = self.time
        for n, v in self.channels.items():
            out[n] = v
        return out


def load_inputs(path, *, units: dict | None = None, time_channel: str = "time",
                model=None) -> InputTable:
    """Read the signals that drive a simulation from any file load_recording reads.

    Unlike a recording, two samples suffice, nothing is resampled, and a repeated time stamp
    is a step; time must not decrease and every value must be finite (refused with the file,
    channel and row named).  units and model as for load_recording: channels converted to SI
    and checked against the model input of the same name."""
    path = os.fspath(path)
    time, channels, recorded = _read_in_si(path, units, time_channel)
    time = np.asarray(time, dtype=float).ravel()
    if time.size < 2:
        raise RecordingError(f"{path}: only {time.size} sample(s); an input table needs at "
                             "least 2")
    bad = ~np.isfinite(time)
    if bad.any():
        raise RecordingError(f"{path}: time has a non-finite value at row {int(np.argmax(bad))}")
    d = np.diff(time)
    if np.any(d < 0):
        i = int(np.argmax(d < 0))
        raise RecordingError(f"{path}: time decreases from {time[i]:g} s to {time[i + 1]:g} s "
                             f"at row {i + 1}; give the breakpoints in time order")
    if np.any((d[1:] == 0) & (d[:-1] == 0)):
        i = int(np.argmax((d[1:] == 0) & (d[:-1] == 0)))
        raise RecordingError(f"{path}: time stamp {time[i]:g} s given more than twice (rows "
                             f"{i}..{i + 2}); a step needs it twice")
    for name, v in channels.items():
        v = np.asarray(v, dtype=float).ravel()
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.argmax(bad))
            raise RecordingError(f"{path}: channel '{name}' has {int(bad.sum())} NaN/inf "
                                 f"sample(s), the first at t = {time[i]:g} s (row {i})")
        channels[name] = v
    table = InputTable(time, channels, path, recorded)
    if model is not None:
        check_units(table, model)
    return table


def _read_in_si(path, units, time_channel):
    """(time [s], {channel: values in SI}, {channel: unit recorded in}) of a file."""
    if not os.path.isfile(path):
        what = "is not a file" if os.path.exists(path) else "does not exist"
        raise RecordingError(f"recording {path} {what}")
    ext = os.path.splitext(path)[1].lower()
    stated: dict[str, str] = {}
    if ext == ".csv":
        time, channels = _read_csv(path, time_channel)
    elif ext in (".mat", ".h5", ".hdf5"):
        arrays = _loadhdf5(path) if ext != ".mat" or _is_hdf5(path) else _loadmat(path)
        time, channels = _read_arrays(arrays, path, time_channel)
    elif ext == ".npz":
        time, channels = _read_arrays(_loadnpz(path), path, time_channel)
    elif ext == ".tdms":
        arrays, stated = _loadtdms(path, time_channel)
        time, channels = _read_arrays(arrays, path, time_channel)
    elif ext in (".mf4", ".mdf"):
        arrays, stated = _loadmdf(path, time_channel)
        time, channels = _read_arrays(arrays, path, time_channel)
    else:
        raise RecordingError(f"recording {path}: unknown file type '{ext}' (use "
                             f"{', '.join(FILE_TYPES)})")
    given = dict(units or {})
    for name in given:
        if name != time_channel and name not in channels:
            raise RecordingError(f"{path}: units given for channel '{name}', which the file "
                                 f"does not have; it has {', '.join(channels)}")
    recorded = {}
    for name, unit in {**stated, **given}.items():
        from_file = name not in given
        if name == time_channel:
            time = time * _time_factor(path, time_channel, unit, from_file)
            continue
        if name not in channels:
            continue
        try:
            base = si_factor(unit, name)
        except ValueError:
            if from_file:        # a unit the table does not know: the values stay as they are
                warnings.warn(f"{path}: channel '{name}' is in '{unit}', a unit hydromech does "
                              "not know; its values are used as they are (give units= to "
                              "convert it)", stacklevel=3)
                continue
            raise RecordingError(f"{path}: unknown unit '{unit}' for channel '{name}'; known: "
                                 f"{', '.join(known_symbols())} with SI prefixes, products "
                                 "and quotients (e.g. 'mm/s', 'kN')") from None
        channels[name] = channels[name] * base.factor
        recorded[name] = unit
    return time, channels, recorded


def _time_factor(path, time_channel, unit, from_file) -> float:
    """Seconds per unit of the time channel; refuses a unit that is not one of time."""
    try:
        base = si_factor(unit, time_channel)
    except ValueError:
        base = None
    if base is None or not same_dimension(base, si_factor("s")):
        if from_file and base is None:
            warnings.warn(f"{path}: the time channel '{time_channel}' is in '{unit}', a unit "
                          "hydromech does not know; it is taken as s", stacklevel=4)
            return 1.0
        raise RecordingError(f"{path}: unit '{unit}' given for the time channel "
                             f"'{time_channel}' is not a unit of time (such as "
                             f"{', '.join(TIME_UNITS)})")
    return base.factor


def _model_units(model) -> dict[str, str]:
    """{variable: unit} of a System (its inputs and outputs), an FMU file (its
    modelDescription) or a dict as it is."""
    if isinstance(model, dict):
        return {k: v for k, v in model.items() if v is not None}
    if hasattr(model, "outputs") and hasattr(model, "inputs"):          # a System
        out = {n: p.vars["v"].unit for n, p in model.inputs.items()}
        out.update({n: o[0].unit for n, o in model.outputs.items()})
        return out
    from fmpy import read_model_description
    md = read_model_description(os.fspath(model))
    out = {}
    for v in md.modelVariables:
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        if unit is not None:
            out[v.name] = unit
    return out


def check_units(rec, model, what: str | None = None) -> None:
    """Refuse a channel whose recorded unit (rec.units) measures another quantity than the
    model variable of the same name, naming both units (e.g. 'p_A' recorded in 'mm' against
    a model variable in 'Pa').  rec: a Recording or an InputTable.

    model: a System (inputs and outputs), an FMU file (every variable of its
    modelDescription) or {variable: unit}.  A variable declared without a unit ('') or in a
    unit the table does not know, and a channel of unknown unit, are not checked."""
    variables = _model_units(model)
    what = what or (f"model '{model.name}'" if hasattr(model, "name") and
                    not isinstance(model, (str, os.PathLike)) else
                    "the model" if isinstance(model, dict) else str(model))
    for name, unit in rec.units.items():
        declared = variables.get(name)
        if not declared:
            continue
        try:
            a, b = si_factor(unit, name), si_factor(declared, name)
        except ValueError:
            continue
        if not same_dimension(a, b):
            raise RecordingError(f"{rec.source}: channel '{name}' is recorded in '{unit}' "
                                 f"({dimension_text(a)}), but variable '{name}' of {what} is "
                                 f"in '{declared}' ({dimension_text(b)}): another quantity; "
                                 "give the channel's true unit or compare it with another "
                                 "variable")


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
    """(time, {name: column}) of a CSV recording.  A well-formed file is parsed by numpy in
    one call; any other goes through the row-by-row reader, whose errors and warnings name the
    line and the column."""
    try:
        # utf-8-sig: a byte-order mark (spreadsheet exports) is not part of the first name
        with open(path, newline="", encoding="utf-8-sig") as fh:
            text = fh.read()
    except UnicodeDecodeError as exc:
        raise RecordingError(f"{path}: not a UTF-8 text file (byte {exc.object[exc.start]:#04x} "
                             f"at offset {exc.start}); a CSV recording is text") from None
    lines = text.splitlines()
    fast = _read_csv_fast(path, text, lines, time_channel)
    if fast is not None:
        return fast
    return _read_csv_rows(path, text, lines, time_channel)


def _read_csv_fast(path, text, lines, time_channel):
    """The numpy reading of a CSV whose header is valid and whose every line holds as many
    numbers as the header names; None for anything else (the row-by-row reader then finds
    and names what is wrong, or reads what numpy does not: quoted numbers, '1_000')."""
    header = [h.strip() for h in next(csv.reader(lines[:1]), [])]
    if (not header or header[-1] == "" or "" in header or time_channel not in header
            or len(set(header)) != len(header) or len(lines) < 2):
        return None
    body = lines[1:]
    cut = None
    if not text.endswith(("\n", "\r")):
        last = next(csv.reader(body[-1:]), [])
        if not any(c.strip() for c in last):
            return None
        if len(last) == len(header) and all(_is_number(c) for c in last):
            cut = len(lines)            # the line number of the possibly cut-short last line
            body = body[:-1]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")      # numpy's "no data" warning: not this reader's
            data = np.loadtxt(body, delimiter=",", comments=None, dtype=float, ndmin=2)
    except (ValueError, UserWarning):
        return None
    if data.shape[1] != len(header) or data.shape[0] == 0:
        return None
    if cut is not None:
        warnings.warn(f"{path}: the last line ({cut}) has no line end, so it may be cut "
                      "short (a truncated file); it was dropped", stacklevel=5)
    cols = {h: data[:, i] for i, h in enumerate(header)}
    return cols.pop(time_channel), cols


def _read_csv_rows(path, text, lines, time_channel):
    rows = [r for r in csv.reader(lines)]
    header = rows[0] if rows else None
    if not header:
        raise RecordingError(f"{path}: empty file")
    header = [h.strip() for h in header]
    body = [(lineno, r) for lineno, r in enumerate(rows[1:], start=2)
            if r and any(c.strip() for c in r)]
    if header[-1] == "" and len(header) > 1 and all(len(r) == len(header) and not r[-1].strip()
                                                    for _, r in body):
        warnings.warn(f"{path}: every line ends with a delimiter; the empty last column was "
                      "ignored", stacklevel=5)
        header = header[:-1]
        body = [(lineno, r[:-1]) for lineno, r in body]
    if body and not text.endswith(("\n", "\r")) and len(body[-1][1]) == len(header) \
            and all(_is_number(c) for c in body[-1][1]):
        # A file cut while being written: its last line may hold a cut number ("1e7" -> "1")
        # that still parses.  (A cut line that does not parse is refused below.)
        lineno, _ = body.pop()
        warnings.warn(f"{path}: the last line ({lineno}) has no line end, so it may be cut "
                      "short (a truncated file); it was dropped", stacklevel=5)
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


def _is_hdf5(path) -> bool:
    """True for an HDF5 file (MATLAB v7.3 .mat files are): its signature at offset 0 or at
    a user block of 512, 1024, ... bytes."""
    sig = b"\x89HDF\r\n\x1a\n"
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            offset = 0
            while offset + 8 <= size:
                fh.seek(offset)
                if fh.read(8) == sig:
                    return True
                offset = 512 if offset == 0 else 2 * offset
    except OSError:
        return False
    return False


def _optional(module, extra_for):
    """Import an optional reader's library, or say how to install it."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise RecordingError(f"reading {extra_for} needs the Python package '{module}': "
                             "pip install 'hydromech[daq]'") from None


def _loadhdf5(path):
    """{name: array} of the numeric datasets at the top of an HDF5 file (a MATLAB v7.3 .mat
    file: MATLAB writes arrays transposed, so an n x 1 column arrives as 1 x n; both are read
    as vectors).  Groups (structs, cells, MATLAB's #refs#) and text are not channels."""
    h5py = _optional("h5py", f"{path} (MATLAB v7.3 / HDF5)")
    out = {}
    try:
        with h5py.File(path, "r") as f:
            for k, obj in f.items():
                if not isinstance(obj, h5py.Dataset) or k.startswith("#"):
                    continue
                cls = obj.attrs.get("MATLAB_class", b"")
                cls = cls.decode() if isinstance(cls, bytes) else str(cls)
                if cls in ("char", "cell", "struct", "function_handle", "logical"):
                    continue
                v = obj[()]
                if v.dtype.names and set(v.dtype.names) == {"real", "imag"}:
                    v = v["real"] + 1j * v["imag"]      # MATLAB's complex: refused below
                out[k] = np.asarray(v)
    except RecordingError:
        raise
    except Exception as exc:      # a cut file, a file of another kind
        raise RecordingError(f"{path}: not a readable HDF5 / MATLAB v7.3 file ({exc})") from None
    return out


def _loadtdms(path, time_channel):
    """({name: array}, {name: unit}) of an NI TDMS file: one channel per TDMS channel (named
    'group/channel' where two groups share a channel name); a channel named time_channel is
    the time base, else the waveform timing (wf_start_offset, wf_increment) of the first
    channel; channels with other timing get their own time stamps (interpolated)."""
    nptdms = _optional("nptdms", f"{path} (NI TDMS)")
    try:
        tdms = nptdms.TdmsFile.read(path)
        chans = [c for g in tdms.groups() for c in g.channels()]
    except Exception as exc:
        raise RecordingError(f"{path}: not a readable TDMS file ({exc})") from None
    if not chans:
        raise RecordingError(f"{path}: the TDMS file has no channels")
    count: dict[str, int] = {}
    for c in chans:
        count[c.name] = count.get(c.name, 0) + 1
    arrays, units, tracks = {}, {}, {}
    for c in chans:
        name = c.name if count[c.name] == 1 else f"{c.group_name}/{c.name}"
        data = np.asarray(c[:])
        if not np.issubdtype(data.dtype, np.number):
            continue                      # text or timestamps: not channels
        arrays[name] = data
        unit = c.properties.get("unit_string")
        if unit is not None and str(unit).strip() != "":
            units[name] = str(unit).strip()
        if "wf_increment" in c.properties:
            try:
                tracks[name] = np.asarray(c.time_track(), dtype=float)
            except Exception:              # noqa: BLE001 - waveform timing unusable
                pass
    _own_time_bases(arrays, tracks, time_channel, path, "a waveform timing (wf_increment)")
    return arrays, units


def _loadmdf(path, time_channel):
    """({name: array}, {name: unit}) of an ASAM MDF (v4, and v3) file read with asammdf: one
    channel per signal, the time base that of the first signal (its channel group's master);
    signals of other channel groups get their own time stamps (interpolated)."""
    asammdf = _optional("asammdf", f"{path} (ASAM MDF)")
    try:
        with asammdf.MDF(path) as mdf:
            signals = [sig for sig in mdf.iter_channels(skip_master=True)]
    except Exception as exc:
        raise RecordingError(f"{path}: not a readable MDF file ({exc})") from None
    arrays, units, tracks = {}, {}, {}
    for sig in signals:
        samples = np.asarray(sig.samples)
        if not np.issubdtype(samples.dtype, np.number) or samples.ndim != 1:
            continue                      # byte arrays, structures, text
        if sig.name in arrays:
            raise RecordingError(f"{path}: two signals are named '{sig.name}'")
        arrays[sig.name] = samples
        tracks[sig.name] = np.asarray(sig.timestamps, dtype=float)
        if sig.unit:
            units[sig.name] = str(sig.unit).strip()
    _own_time_bases(arrays, tracks, time_channel, path, "time stamps")
    return arrays, units


def _own_time_bases(arrays, tracks, time_channel, path, what) -> None:
    """Add the time base (time_channel) to arrays: the channel of that name, else the time
    stamps of the first channel that has them; a channel whose own time stamps differ gets
    them as 'time_<name>' (interpolated onto the time base by _read_arrays)."""
    if time_channel in arrays:
        return
    if not tracks:
        raise RecordingError(f"{path}: no '{time_channel}' channel and no channel with {what}; "
                             f"it has {', '.join(arrays) or 'no numeric channels'}")
    first = next(iter(tracks))
    base = tracks[first]
    arrays[time_channel] = base
    for name, t in tracks.items():
        if name != first and (t.shape != base.shape or not np.array_equal(t, base)):
            arrays[f"time_{name}"] = t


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
                  stacklevel=5)
    return np.interp(time, t_k, v)
