"""Running one point of a study, and running a whole study: ``hydromech.study.run``.

A run sets the point's FMU parameters as start values, simulates the FMU (fmpy, Co-Simulation
by default), and hands the result to the metric functions.  Every exception inside a run is
caught and recorded with the run; a study never stops for a failed point.
"""
from __future__ import annotations

import atexit
import math
import numbers
import os
import shutil
import tempfile
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import HydromechError, SimulationError
from .points import canonical, point_key
from .table import RESULT_COLUMNS, StudyTable, csv_line, format_value, one_line, parse_float, \
    read_csv

__all__ = ["run", "Run", "StudyError"]

#: keyword arguments an experiment function may return (those of hydromech.simulate)
SIMULATE_KEYS = ("start_values", "input", "stop_time", "start_time", "output",
                 "output_interval", "step_size", "tolerance", "fmi_type", "solver")


class StudyError(HydromechError):
    """A study cannot start: bad points, metrics, FMU or result file."""


# ---- what a metric function sees ----------------------------------------------------------

@dataclass
class Run:
    """One simulated point, as the metric functions see it.

    point: the parameter set {name: value}; fmu: path of the FMU file on this worker (e.g. to
    linearise it); result: fmpy's structured array (field ``time`` [s] and the recorded
    variables), None when the experiment asked for no simulation; input: the input table the
    FMU was driven with (structured array with ``time``), or None; start_values: what was set.
    run["x"] is result["x"]; run.time is result["time"]."""
    point: dict
    fmu: str
    result: np.ndarray | None = None
    input: np.ndarray | None = None
    start_values: dict = field(default_factory=dict)

    def __getitem__(self, name):
        if self.result is None:
            raise KeyError(f"no simulation result in this run (asked for {name!r})")
        return self.result[name]

    @property
    def time(self) -> np.ndarray:
        return self["time"]

    def input_at(self, name: str, t=None) -> np.ndarray:
        """Input ``name`` interpolated (linearly, as fmpy applies it) at the times t, default:
        the result's time stamps."""
        if self.input is None:
            raise KeyError(f"this run had no input table (asked for input {name!r})")
        t = self.time if t is None else np.asarray(t, float)
        return np.interp(t, self.input["time"], self.input[name])


# ---- the FMU on a worker -------------------------------------------------------------------

class _Prepared:
    """An FMU file as a worker holds it: the path of the .fmu and its model description, read
    once per process, and one open FmuHost per interface that the points run on in turn
    (reset between them; a new one after a failed run; closed when the process ends)."""

    def __init__(self, path):
        from multiprocessing import util

        from fmpy import read_model_description
        self.path = path
        self.md = read_model_description(path, validate=False)
        self.guid = self.md.guid
        self._hosts: dict = {}
        # run at the exit of this process, a worker's too (multiprocessing calls its
        # finalizers there; atexit handlers are not run in a pool's workers)
        util.Finalize(self, self.close, exitpriority=10)

    def host(self, interface: str):
        """The open FmuHost of this FMU for ``interface`` ('CoSimulation' or
        'ModelExchange')."""
        from ..host import FmuHost
        h = self._hosts.get(interface)
        if h is not None and (h.failed or h.closed):
            h.close()
            h = None
        if h is None:
            h = FmuHost(self.path, interface, name="study", model_description=self.md).open()
            self._hosts[interface] = h
        return h

    def close(self):
        """Close the open hosts (their extraction folders are removed)."""
        for h in self._hosts.values():
            h.close()
        self._hosts.clear()


_PREPARED: dict = {}


def prepared_fmu(path: str, guid: str) -> _Prepared:
    """The FMU at ``path`` as this process holds it (cached by path and guid)."""
    key = (os.path.abspath(path), guid)
    if key not in _PREPARED:
        _PREPARED[key] = _Prepared(path)
    return _PREPARED[key]


def prepared_fmu_bytes(data: bytes, sha256: str, name: str) -> _Prepared:
    """The FMU shipped as bytes (to a Dask worker): written to a temporary file once per
    process, keyed by its SHA-256."""
    key = ("bytes", sha256)
    if key not in _PREPARED:
        d = tempfile.mkdtemp(prefix=f"hm_study_{sha256[:12]}_")
        atexit.register(shutil.rmtree, d, True)
        path = os.path.join(d, name)
        with open(path, "wb") as fh:
            fh.write(data)
        _PREPARED[key] = _Prepared(path)
    return _PREPARED[key]


# ---- one run ---------------------------------------------------------------------------------

@dataclass
class Spec:
    """Everything a worker needs besides the FMU and the point (pickled once per worker)."""
    metrics: list                 # [(names tuple, function, label)]
    experiment: object            # point -> dict of simulate keywords, or None
    defaults: dict                # simulate keywords
    fmu_variables: frozenset      # names settable as start values
    timeout: float | None

    @property
    def metric_names(self):
        return [n for names, _, _ in self.metrics for n in names]


class _Timeout(Exception):
    pass


def execute(fmu: _Prepared, spec: Spec, key: str, point: dict) -> dict:
    """Run one point; never raises.  Returns {key, metrics..., status, error, elapsed_s}."""
    t0 = time.perf_counter()
    values = {n: math.nan for n in spec.metric_names}
    errors, status = [], "ok"
    try:
        run_ = simulate_point(fmu, spec, point, t0)
    except _Timeout as exc:
        status, run_ = "timeout", None
        errors.append(str(exc))
    except Exception as exc:                          # noqa: BLE001 - recorded with the run
        status, run_ = "failed", None
        errors.append(f"{type(exc).__name__}: {exc}")
    if run_ is not None:
        for names, fn, label in spec.metrics:
            try:
                values.update(metric_values(names, fn(run_), label))
            except Exception as exc:                  # noqa: BLE001
                status = "failed"
                errors.append(f"metric {label}: {type(exc).__name__}: {exc}")
    return {"key": key, **values, "status": status, "error": one_line("; ".join(errors)),
            "elapsed_s": time.perf_counter() - t0}


def simulate_point(fmu: _Prepared, spec: Spec, point: dict, t0: float) -> Run:
    """Set the point's start values, run its experiment through hydromech.simulate."""
    from ..simulation import simulate

    kw = dict(spec.defaults)
    sv = dict(kw.pop("start_values", None) or {})
    sv.update({k: v for k, v in point.items() if k in spec.fmu_variables})
    if spec.experiment is not None:
        exp = spec.experiment(dict(point))
        if exp is None:                                   # no time simulation for this point
            return Run(dict(point), fmu.path, None, None, sv)
        unknown = set(exp) - set(SIMULATE_KEYS)
        if unknown:
            raise TypeError(f"the experiment function returned {sorted(unknown)}; it may "
                            f"return only {', '.join(SIMULATE_KEYS)}")
        exp = dict(exp)
        sv.update(exp.pop("start_values", None) or {})
        kw.update(exp)
    inp = kw.pop("input", None)
    if isinstance(inp, dict):
        from ..simulation import _input_table
        inp = _input_table(inp)
    stopped = {}
    deadline = None if spec.timeout is None else t0 + spec.timeout

    def step_finished(t, recorder):
        """fmpy calls this after every communication step; False stops the simulation."""
        if deadline is not None and time.perf_counter() > deadline:
            stopped["t"] = t
            return False
        return True
    try:
        res = simulate(fmu.path, stop_time=kw.get("stop_time"),
                       start_time=kw.get("start_time"), start_values=sv, output=kw.get("output"),
                       input=inp, fmi_type=kw.get("fmi_type") or "CoSimulation",
                       output_interval=kw.get("output_interval"), step_size=kw.get("step_size"),
                       tolerance=kw.get("tolerance"), solver=kw.get("solver") or "CVode",
                       validate=False, step_finished=step_finished,
                       host=fmu.host(kw.get("fmi_type") or "CoSimulation"))
    except SimulationError:
        if not stopped:
            raise
    if stopped:
        raise _Timeout(f"timed out: {spec.timeout:g} s of wall time reached at t = "
                       f"{stopped['t']:.6g} s of the simulation")
    return Run(dict(point), fmu.path, res, inp, sv)


def metric_values(names: tuple, out, label: str) -> dict:
    """A metric function's return value as {column: float}."""
    if len(names) == 1 and not isinstance(out, dict):
        return {names[0]: _as_float(out, label)}
    if isinstance(out, dict):
        missing = [n for n in names if n not in out]
        if missing:
            raise ValueError(f"returned no value for {missing} (it returned {sorted(out)})")
        return {n: _as_float(out[n], f"{label}[{n!r}]") for n in names}
    seq = list(out)
    if len(seq) != len(names):
        raise ValueError(f"returned {len(seq)} values for the {len(names)} columns {names}")
    return {n: _as_float(v, f"{label}[{n!r}]") for n, v in zip(names, seq)}


def _as_float(v, label):
    if isinstance(v, (numbers.Real, np.bool_)) or (isinstance(v, np.ndarray) and v.size == 1):
        return float(v)
    raise TypeError(f"metric {label} returned {v!r} ({type(v).__name__}), not a number")


# ---- the study -------------------------------------------------------------------------------

def run(fmu, points, metrics=None, *, experiment=None, stop_time=None, start_time=None,
        start_values=None, input=None, output=None, output_interval=None, step_size=None,
        tolerance=None, fmi_type: str = "CoSimulation", out=None, overwrite: bool = False,
        retry_failed: bool = False, backend="local", workers: int | None = None,
        timeout: float | None = None, progress: bool | None = None) -> StudyTable:
    """Run an exported FMU over a table of parameter sets and compute metrics of every run.

    fmu: path of the .fmu.  points: a list of dicts {name: value} (see grid, sample): names of
    FMU variables are set as start values (parameters need no recompilation); other names are
    study variables, which only the experiment function and the metrics see.
    metrics: {column: function(run) -> number}, or {(col1, col2, ...): function(run) -> dict or
    sequence of numbers} for several columns from one function; ``run`` is a Run (point, result,
    input, fmu path).  experiment: function(point) -> dict of simulate keywords for that point
    (input, stop_time, start_values, output, ...), or None to skip the time simulation (the
    metrics then see run.result = None, e.g. to linearise run.fmu).
    stop_time, start_time [s], start_values, input, output, output_interval, step_size [s],
    tolerance, fmi_type: as hydromech.simulate, the same for every point (the experiment's
    keywords override them; its start values are set after the point's).

    out: CSV file the rows are appended to as runs finish (flushed per row).  Running the same
    study again with the same file skips the points already in it (by point_key) that were run
    on the same FMU (its guid), so an interrupted study resumes where it stopped; failed points
    are not rerun unless retry_failed.  overwrite: start the file afresh.
    backend: 'local' (a pool of worker processes on this machine, ``workers`` of them, default
    all cores), 'serial' (in this process, for debugging), a dask.distributed Client, or the
    address of a Dask scheduler ('tcp://host:8786'); the FMU is sent to each Dask worker once.
    timeout [s]: wall time allowed per run (the simulation is stopped and the run recorded as
    'timeout'; on the local pool a run that does not stop is killed).  progress: show a progress
    bar (default: when stderr is a terminal).

    Returns a StudyTable with one row per point, in the order of ``points``."""
    from fmpy import read_model_description

    from .backends import make_backend
    from ..core.progress import Progress

    path = os.fspath(fmu)
    if not os.path.isfile(path):
        raise StudyError(f"study: FMU file {path} does not exist")
    md = read_model_description(path)
    fmu_vars = frozenset(v.name for v in md.modelVariables)
    metric_spec = _metric_spec(metrics)
    metric_names = [n for names, _, _ in metric_spec for n in names]
    pts, params = _check_points(points, fmu_vars, experiment, metric_names)
    defaults = dict(stop_time=stop_time, start_time=start_time, start_values=start_values,
                    input=input, output=output, output_interval=output_interval,
                    step_size=step_size, tolerance=tolerance, fmi_type=fmi_type)
    if start_values:
        bad = [k for k in start_values if k not in fmu_vars]
        if bad:
            raise StudyError(f"study: start_values {bad} are not variables of "
                             f"{os.path.basename(path)}")
    spec = Spec(metric_spec, experiment, defaults, fmu_vars,
                None if timeout is None else float(timeout))
    columns = ["key", *params, *metric_names, *RESULT_COLUMNS]
    keys = [point_key(p) for p in pts]
    by_key = dict(zip(keys, pts))

    done, fh = {}, None
    if out is not None:
        out = os.fspath(out)
        done = _resume(out, columns, md.guid, retry_failed, overwrite, metric_names, by_key)
        d = os.path.dirname(os.path.abspath(out))
        os.makedirs(d, exist_ok=True)
        fresh = not os.path.exists(out) or os.path.getsize(out) == 0
        fh = open(out, "a", newline="", encoding="utf-8")
        if fresh:
            fh.write(csv_line(columns))
            fh.flush()
    todo = [(k, by_key[k]) for k in dict.fromkeys(keys) if k not in done]

    results = dict(done)
    be = make_backend(backend, workers) if todo else None
    bar = Progress(len(set(keys)), initial=len(done), enabled=progress, desc="study",
                   unit="run")
    try:
        if todo:
            for res in be.run(path, md.guid, spec, todo):
                key = res["key"]
                row = {"key": key, **_plain(by_key[key]),
                       **{n: res.get(n, math.nan) for n in metric_names},
                       "status": res["status"], "error": res["error"],
                       "elapsed_s": float(res["elapsed_s"]), "fmu_guid": md.guid}
                results[key] = row
                if fh is not None:
                    fh.write(csv_line([format_value(row.get(c)) for c in columns]))
                    fh.flush()
                    os.fsync(fh.fileno())
                bar.update(failed=row["status"] != "ok")
    finally:
        bar.close()
        if be is not None:
            be.close()
        if fh is not None:
            fh.close()
    return StudyTable([results[k] for k in keys], params, metric_names)


def _plain(point):
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in point.items()}


def _metric_spec(metrics):
    if metrics is None:
        return []
    if callable(metrics):
        raise StudyError("study: give metrics as {column: function}, or {(col1, col2): "
                         "function} for a function that returns several values")
    spec = []
    for names, fn in dict(metrics).items():
        names = (names,) if isinstance(names, str) else tuple(names)
        if not names or not all(isinstance(n, str) and n for n in names):
            raise StudyError(f"study: metric column names must be non-empty strings, got "
                             f"{names!r}")
        if not callable(fn):
            raise StudyError(f"study: metric {names} is {fn!r}, not a function of the run")
        label = names[0] if len(names) == 1 else "(" + ", ".join(names) + ")"
        spec.append((names, fn, label))
    flat = [n for names, _, _ in spec for n in names]
    dup = sorted({n for n in flat if flat.count(n) > 1})
    if dup:
        raise StudyError(f"study: metric columns {dup} are given twice")
    return spec


def _check_points(points, fmu_vars, experiment, metric_names):
    if isinstance(points, dict):
        raise StudyError("study: points must be a list of dicts (use study.grid(...) to make "
                         "a table from {name: values})")
    pts = [dict(p) for p in points]
    if not pts:
        raise StudyError("study: no points to run")
    params = list(dict.fromkeys(k for p in pts for k in p))
    reserved = {"key", *RESULT_COLUMNS, *metric_names}
    clash = [k for k in params if k in reserved]
    if clash:
        raise StudyError(f"study: parameter names {clash} clash with the result columns "
                         f"(key, metrics, {', '.join(RESULT_COLUMNS)})")
    for i, p in enumerate(pts):
        for k, v in p.items():
            try:
                canonical(v)
            except TypeError as exc:
                raise StudyError(f"study: point {i}: {k!r}: {exc}") from None
    if experiment is None:
        unknown = [k for k in params if k not in fmu_vars]
        if unknown:
            hint = {k: [n for n in fmu_vars if n.split(".")[-1] == k.split(".")[-1]][:5]
                    for k in unknown}
            hint = "; ".join(f"{k}: did you mean {', '.join(v)}?" for k, v in hint.items() if v)
            raise StudyError(f"study: {unknown} are not variables of the FMU, and there is no "
                             f"experiment function to use them as study variables"
                             + (f" ({hint})" if hint else ""))
    return pts, params


def _resume(out, columns, guid, retry_failed, overwrite, metric_names, by_key):
    """Finished rows of ``out`` to reuse: {key: row}.  Truncates a partial last record."""
    if not os.path.exists(out):
        return {}
    if overwrite:
        os.remove(out)
        return {}
    header, rows, end = read_csv(out)
    if header is None:
        with open(out, "r+b") as fh:
            fh.truncate(0)
        return {}
    if header != columns:
        raise StudyError(f"study: {out} holds a table with the columns {header}, but this "
                         f"study writes {columns}; give another file or overwrite=True")
    if end < os.path.getsize(out):                    # a record cut off by an interruption
        with open(out, "r+b") as fh:
            fh.truncate(end)
    done, other = {}, 0
    for r in rows:
        if r["fmu_guid"] != guid:
            other += 1
            continue
        if r["key"] not in by_key:
            continue
        if r["status"] != "ok" and retry_failed:
            done.pop(r["key"], None)
            continue
        done[r["key"]] = {"key": r["key"], **_plain(by_key[r["key"]]),
                          **{n: parse_float(r[n]) for n in metric_names},
                          "status": r["status"], "error": r["error"],
                          "elapsed_s": parse_float(r["elapsed_s"]), "fmu_guid": guid}
    if other:
        warnings.warn(f"study: {other} rows of {out} were run on another FMU (not guid "
                      f"{guid}); they stay in the file but are not reused", stacklevel=3)
    return done
