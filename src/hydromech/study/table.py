"""The result table of a study and its CSV file.

One row per point: its key, the parameter values, the metrics, then ``status`` ('ok', 'failed',
'timeout' or 'crashed'), ``error`` (empty when ok), ``elapsed_s`` [s] (wall time of the run) and
``fmu_guid`` (the FMU it was run on).  The CSV file is written one row per finished run, flushed
as it goes, so it is a valid table at every moment; one record is one line (error messages are
kept on one line).  Floats are written with repr(), so they read back bit for bit.
"""
from __future__ import annotations

import csv
import io
import math
import os
import re

import numpy as np

__all__ = ["StudyTable", "load", "RESULT_COLUMNS"]

#: the columns after the parameters and metrics
RESULT_COLUMNS = ("status", "error", "elapsed_s", "fmu_guid")

_INT = re.compile(r"^[+-]?\d+$")


class StudyTable:
    """Rows of a study (dicts with the same columns), pandas-free.

    table["K_p"] -> numpy array of that column (float for numbers, object otherwise);
    table[i] -> the i-th row as a dict; iterating gives the rows; len(table) the number of rows.
    parameters, metrics: the column names of each kind."""

    def __init__(self, rows, parameters, metrics):
        self.rows = list(rows)
        self.parameters = list(parameters)
        self.metrics = list(metrics)

    @property
    def columns(self) -> list[str]:
        return ["key", *self.parameters, *self.metrics, *RESULT_COLUMNS]

    def __len__(self):
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, which):
        if isinstance(which, str):
            if which not in self.columns:
                raise KeyError(f"StudyTable has no column {which!r}; its columns are "
                               f"{', '.join(self.columns)}")
            vals = [r.get(which) for r in self.rows]
            if all(isinstance(v, (int, float)) and not isinstance(v, bool) or v is None
                   for v in vals):
                return np.array([np.nan if v is None else v for v in vals], dtype=float)
            return np.array(vals, dtype=object)
        return self.rows[which]

    @property
    def ok(self) -> "StudyTable":
        """The rows whose run succeeded."""
        return self.where(lambda r: r["status"] == "ok")

    @property
    def failed(self) -> "StudyTable":
        """The rows whose run failed, timed out or crashed its worker."""
        return self.where(lambda r: r["status"] != "ok")

    def where(self, condition=None, **equal) -> "StudyTable":
        """The rows for which condition(row) is true and every column in ``equal`` has the
        given value (numbers compared as floats)."""
        def keep(r):
            if condition is not None and not condition(r):
                return False
            return all(_same(r.get(k), v) for k, v in equal.items())
        return StudyTable([r for r in self.rows if keep(r)], self.parameters, self.metrics)

    def best(self, metric: str, *, minimise: bool = True) -> dict:
        """The successful row with the smallest (or largest) finite ``metric``."""
        rows = [r for r in self.rows if r["status"] == "ok"
                and isinstance(r.get(metric), float) and math.isfinite(r[metric])]
        if not rows:
            raise ValueError(f"StudyTable.best: no successful row has a finite {metric!r}")
        return (min if minimise else max)(rows, key=lambda r: r[metric])

    def to_array(self) -> np.ndarray:
        """The table as a numpy structured array (floats for numeric columns, unicode strings
        for the others)."""
        fields = []
        for c in self.columns:
            col = self[c]
            if col.dtype == object:
                width = max([len(str(v)) for v in col] + [1])
                fields.append((c, f"U{width}"))
            else:
                fields.append((c, float))
        out = np.zeros(len(self.rows), dtype=fields)
        for c in self.columns:
            col = self[c]
            out[c] = [("" if v is None else str(v)) for v in col] if col.dtype == object else col
        return out

    def to_csv(self, path) -> str:
        """Write the table to a CSV file; returns the path."""
        path = os.fspath(path)
        with open(path, "w", newline="") as fh:
            fh.write(csv_line(self.columns))
            for r in self.rows:
                fh.write(csv_line([format_value(r.get(c)) for c in self.columns]))
        return path

    def __repr__(self):
        return (f"StudyTable({len(self.rows)} rows, parameters {self.parameters}, metrics "
                f"{self.metrics}, {len(self.failed)} not ok)")

    def __str__(self):
        cols = ["key", *self.parameters, *self.metrics, "status"]
        cells = [[format_short(r.get(c)) for c in cols] for r in self.rows]
        widths = [max([len(c)] + [len(row[i]) for row in cells]) for i, c in enumerate(cols)]
        lines = ["  ".join(c.rjust(w) for c, w in zip(cols, widths))]
        lines += ["  ".join(v.rjust(w) for v, w in zip(row, widths)) for row in cells]
        return "\n".join(lines)


def _same(a, b):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        return float(a) == float(b)
    return a == b


# ---- CSV ------------------------------------------------------------------------------------

def csv_line(fields) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(fields)
    return buf.getvalue()


def format_value(v) -> str:
    """A cell as written: floats with repr (exact), None as empty, strings on one line."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, int):
        return str(v)
    return one_line(str(v))


def format_short(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def one_line(text: str, limit: int = 2000) -> str:
    """Text on one line (newlines become ' | '), at most ``limit`` characters."""
    text = " | ".join(part.strip() for part in str(text).splitlines() if part.strip())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def parse_value(text: str):
    """A parameter cell back to int, float, bool or str."""
    if text == "":
        return None
    if _INT.match(text):
        return int(text)
    if text in ("True", "False"):
        return text == "True"
    try:
        return float(text)
    except ValueError:
        return text


def parse_float(text: str) -> float:
    if text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        return math.nan


def read_csv(path) -> tuple[list[str] | None, list[dict], int]:
    """(header, rows as {column: text}, length in bytes of the complete records) of a study
    CSV.  A last line without its newline (a run interrupted while writing) and lines with the
    wrong number of fields are left out."""
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.rfind(b"\n") + 1            # complete records end at the last newline
    text = data[:end].decode("utf-8", "replace")
    lines = text.splitlines()
    if not lines:
        return None, [], end
    header = next(csv.reader([lines[0]]))
    rows = []
    for line in lines[1:]:
        if not line.strip():
            continue
        fields = next(csv.reader([line]))
        if len(fields) == len(header):
            rows.append(dict(zip(header, fields)))
    return header, rows, end


def load(path, metrics=None) -> StudyTable:
    """Read a study's CSV file back into a StudyTable, rows in file order.

    metrics: the names of the metric columns (read as floats); the other columns between
    ``key`` and ``status`` are parameters, parsed to int, float, bool or str by their text.
    Without ``metrics`` every such column is a parameter."""
    header, rows, _ = read_csv(path)
    if header is None:
        raise ValueError(f"{path} is empty: no study table")
    n_res = len(RESULT_COLUMNS)
    if header[:1] != ["key"] or tuple(header[-n_res:]) != RESULT_COLUMNS:
        raise ValueError(f"{path} is not a hydromech study table: its header is {header}")
    inner = header[1:-n_res]
    metrics = [m for m in (metrics or []) if m in inner]
    params = [c for c in inner if c not in metrics]
    table_rows = []
    for r in rows:
        row = {"key": r["key"]}
        row.update({c: parse_value(r[c]) for c in params})
        row.update({c: parse_float(r[c]) for c in metrics})
        row.update(status=r["status"], error=r["error"], elapsed_s=parse_float(r["elapsed_s"]),
                   fmu_guid=r["fmu_guid"])
        table_rows.append(row)
    return StudyTable(table_rows, params, metrics)
