"""Functions usable in equations beyond sympy's built-ins.

``table(xs, ys, x, kind)`` interpolates a tabulated function (a recorded signal played back, a
fatigue load profile).  It is a sympy Function of ``x`` whose data live in a registry; the code
generator emits the data as C arrays and a binary-search lookup, and differentiates it for the
Jacobian.  Outside the table the end values are held.

A table is identified by a hash of its content (x and y values, kind and name), not by the
order tables were made in: the same model built twice in one process, whatever tables were
made in between, holds the same ``Table(id, x)`` and so compiles to the same C and GUID.  The
code generator numbers the tables a model uses itself (see codegen/tables.py).

``Latch(set, hold)`` is a discrete mode with memory (+1 latched, -1 released): the compiler
turns it into one event indicator that reads its own mode (compiler/events.py), the way a
component states hysteresis or a sticking state (translational.MassWithStickFriction).
"""
from __future__ import annotations

import hashlib

import numpy as np
import sympy as sp

from .errors import ModelError

#: {table id: (xs, ys, kind)} and {table id: name}; the id is the content hash (table_id)
_TABLES: dict[int, tuple[np.ndarray, np.ndarray, str]] = {}
_NAMES: dict[int, str] = {}
KINDS = ("linear", "cosine", "hold")


def table(xs, ys, x, kind: str = "linear", name: str = "table") -> sp.Expr:
    """Interpolated value of the table (xs, ys) at ``x``.

    kind: 'linear' (straight lines), 'cosine' (points joined by half cosines [@thesis eq. 2.2]:
    y = (y1 + y0)/2 - (y1 - y0)/2 cos(pi (x - x0)/(x1 - x0)), smooth at every point), or
    'hold' (zero-order hold, the value of the last point at or before x).
    ``xs`` must be strictly increasing and finite; ``name`` is used in error messages."""
    xs = np.asarray(xs, dtype=float).ravel()
    ys = np.asarray(ys, dtype=float).ravel()
    if kind not in KINDS:
        raise ModelError(f"{name}: interpolation kind {kind!r} is not one of {KINDS}")
    if xs.size < 1 or xs.size != ys.size:
        raise ModelError(f"{name}: table needs as many x as y values, at least one "
                         f"(got {xs.size} and {ys.size})")
    if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys))):
        raise ModelError(f"{name}: table contains NaN or inf values")
    if np.any(np.diff(xs) <= 0):
        i = int(np.argmax(np.diff(xs) <= 0))
        raise ModelError(f"{name}: table x values must be strictly increasing "
                         f"(x[{i}] = {xs[i]:g}, x[{i + 1}] = {xs[i + 1]:g})")
    k = table_id(xs, ys, kind, name)
    if k not in _TABLES:
        xs, ys = xs.copy(), ys.copy()      # the caller's arrays may change afterwards
        xs.flags.writeable = ys.flags.writeable = False
        _TABLES[k] = (xs, ys, kind)
        _NAMES[k] = name
    return Table(sp.Integer(k), x)


def table_id(xs, ys, kind: str, name: str) -> int:
    """The id of a table: 63 bits of a SHA-256 of its values (as little-endian doubles), kind
    and name, the same in every process and on every platform."""
    h = hashlib.sha256()
    for part in (np.ascontiguousarray(xs, dtype="<f8").tobytes(),
                 np.ascontiguousarray(ys, dtype="<f8").tobytes(),
                 kind.encode(), name.encode()):
        h.update(len(part).to_bytes(8, "little"))
        h.update(part)
    return int.from_bytes(h.digest()[:8], "little") >> 1


def tables_snapshot() -> dict:
    """{id: (xs, ys, kind, name)} of every table this process knows: what another process
    needs (:func:`register_tables`) to compile a System that was pickled to it, since a
    pickled Table carries its id only."""
    return {k: (*v, _NAMES[k]) for k, v in _TABLES.items()}


def register_tables(snapshot: dict) -> None:
    """Make the tables of a :func:`tables_snapshot` known in this process (ids checked)."""
    for k, (xs, ys, kind, name) in snapshot.items():
        if k not in _TABLES:
            if table_id(xs, ys, kind, name) != k:
                raise ModelError(f"{name}: table data do not match its id {k}")
            table(xs, ys, sp.Symbol("x"), kind, name)


def table_data(k: int):
    """(xs, ys, kind) of the table with id k."""
    return _TABLES[int(k)]


def table_name(k: int) -> str:
    """The name (for messages) of the table with id k."""
    return _NAMES[int(k)]


def evaluate_table(k: int, x, derivative: int = 0):
    """Numerical value (derivative=0) or derivative of order ``derivative`` of table id k at x,
    the same law the generated C uses."""
    xs, ys, kind = _TABLES[int(k)]
    x = np.asarray(x, dtype=float)
    if xs.size == 1:
        return np.zeros_like(x) if derivative else np.full_like(x, ys[0])
    i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, xs.size - 2)
    x0, x1, y0, y1 = xs[i], xs[i + 1], ys[i], ys[i + 1]
    s = np.clip((x - x0) / (x1 - x0), 0.0, 1.0)
    inside = (x >= xs[0]) & (x <= xs[-1])
    if kind == "linear":
        return np.where(inside, (y1 - y0) / (x1 - x0), 0.0) if derivative else y0 + (y1 - y0) * s
    if kind == "cosine":
        if derivative:
            n = int(derivative)
            return np.where(inside, -(y1 - y0) / 2 * (np.pi / (x1 - x0)) ** n
                            * np.cos(np.pi * s + n * np.pi / 2), 0.0)
        return (y1 + y0) / 2 - (y1 - y0) / 2 * np.cos(np.pi * s)
    if derivative:
        return np.zeros_like(x)
    return np.where(x >= xs[-1], ys[-1], y0)


class Table(sp.Function):
    """Table(k, x): interpolated value of the registered table with id k at x (see
    :func:`table`)."""
    nargs = 2
    is_real = True

    def fdiff(self, argindex=2):
        if argindex != 2:
            return sp.Integer(0)
        return TableDerivative(self.args[0], sp.Integer(1), self.args[1])


class TableDerivative(sp.Function):
    """TableDerivative(k, n, x): the n-th derivative of Table(k, x) in x.  Within a segment the
    'cosine' table is a half cosine, so every order exists; a 'linear' or 'hold' table has a
    first derivative only (its second is a train of impulses), so asking for more, as index
    reduction does when a table prescribes a position with inertia attached, is an error
    rather than a silent zero."""
    nargs = 3
    is_real = True

    def fdiff(self, argindex=3):
        if argindex != 3:
            return sp.Integer(0)
        k, n = int(self.args[0]), int(self.args[1])
        kind = table_data(k)[2]
        if kind != "cosine":
            raise ModelError(f"{_NAMES[k]}: a '{kind}' table cannot be differentiated "
                             f"{'twice' if n == 1 else f'{n + 1} times'}, as index reduction "
                             "needs here (e.g. for the acceleration of a position it prescribes "
                             "with inertia attached); its second derivative is a train of "
                             "impulses. Use kind='cosine' or drive the position through a "
                             "filter (PositionSource with exact=False)")
        return TableDerivative(self.args[0], sp.Integer(n + 1), self.args[2])


class Latch(sp.Function):
    """Latch(set, hold): a discrete mode with memory, +1 (latched) or -1 (released).

    A released latch latches when ``set`` >= 0; a latched one stays latched while ``hold``
    >= 0 and is released when it falls below.  Between events the value is frozen; the
    compiler (compiler/events.py) gives it one event indicator that depends on its own mode,

        z = hold   while latched,   z = set   while released,

    so the runtime switches it where the solver locates a zero crossing of z, and at an event
    iterates all modes to a fixed point (a latch that is set and at once released again is
    reported as chattering).  ``set`` and ``hold`` are expressions of any dimension (each is
    compared with zero), and may use variables whose equations are other latches: a
    component with several coupled discrete states (stuck / sliding forward / backward) gives
    each its own variable.  Like every mode, a latch starts latched (+1) before the first
    evaluation at initialisation, so its ``hold`` decides the start: a latch whose hold is
    negative there starts released."""
    nargs = 2
    is_real = True

    def fdiff(self, argindex=1):
        return sp.Integer(0)
