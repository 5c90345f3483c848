"""Tables of parameter sets ("points") for a study, and the stable key of a point.

A point is a dict {name: value}: names of FMU variables (``"play.g"``, ``"ctrl.K_p"``) are set as
start values, other names are study variables that an experiment function turns into inputs or
stop times (``"f_load"``, ``"t_step"``).  Values are numbers or strings.

    grid({"play.g": [0, 1e-4, 2e-4], "f_load": [1, 2, 5]})          # 9 points, last name fastest
    sample({"m.m": (1.0, 3.0), "k.c": norm(800, 20)}, 20, seed=1)   # Latin hypercube
    product(grid({"f_load": [1, 5]}), sample({...}, 10))            # every pair of the two
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import numbers

import numpy as np

__all__ = ["grid", "sample", "latin_hypercube", "monte_carlo", "product", "point_key",
           "canonical"]


def grid(axes: dict) -> list[dict]:
    """Full factorial table: every combination of the values of ``axes`` {name: values}, the
    last name varying fastest.  A scalar value is a constant column."""
    names = list(axes)
    values = [_values(axes[n]) for n in names]
    for n, v in zip(names, values):
        if not v:
            raise ValueError(f"grid: axis {n!r} has no values")
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def product(*tables: list[dict]) -> list[dict]:
    """Every combination of one point of each table, merged (the last table varying fastest).
    The tables must not share names."""
    seen = set()
    for t in tables:
        names = set().union(*(p.keys() for p in t)) if t else set()
        if names & seen:
            raise ValueError(f"product: the tables share the names {sorted(names & seen)}")
        seen |= names
    return [dict(itertools.chain.from_iterable(p.items() for p in combo))
            for combo in itertools.product(*tables)]


def sample(space: dict, n: int, *, method: str = "lhs", seed=None) -> list[dict]:
    """n points drawn from ``space`` {name: spec}.

    spec: (low, high) for a uniform range; a frozen scipy.stats distribution (anything with a
    ``ppf``, e.g. ``norm(800, 20)`` for a tolerance) sampled through its inverse CDF; or a plain
    number or string, a constant column.  method: 'lhs' (Latin hypercube, scipy.stats.qmc),
    'sobol', 'halton' (quasi-random, scipy.stats.qmc) or 'random' (independent uniform draws,
    plain Monte Carlo).  seed: int or numpy Generator; the same seed gives the same table."""
    from scipy.stats import qmc

    if n < 1:
        raise ValueError(f"sample: n must be >= 1, got {n}")
    names = list(space)
    varying = [k for k in names if not _is_constant(space[k])]
    d = len(varying)
    rng = np.random.default_rng(seed)
    if d == 0:
        u = np.zeros((n, 0))
    elif method in ("lhs", "sobol", "halton"):
        engine = {"lhs": qmc.LatinHypercube, "sobol": qmc.Sobol, "halton": qmc.Halton}[method]
        try:
            u = engine(d=d, rng=rng).random(n)          # scipy >= 1.15
        except TypeError:
            u = engine(d=d, seed=rng).random(n)
    elif method == "random":
        u = rng.random((n, d))
    else:
        raise ValueError(f"sample: method must be 'lhs', 'sobol', 'halton' or 'random', "
                         f"not {method!r}")
    cols = {}
    for j, k in enumerate(varying):
        spec = space[k]
        if hasattr(spec, "ppf"):
            cols[k] = np.asarray(spec.ppf(u[:, j]), dtype=float)
        else:
            try:
                lo, hi = (float(v) for v in spec)
            except (TypeError, ValueError):
                raise ValueError(f"sample: {k!r} must be (low, high), a scipy.stats "
                                 f"distribution or a constant, got {spec!r}") from None
            if not hi >= lo:
                raise ValueError(f"sample: {k!r} = ({lo}, {hi}) needs low <= high")
            cols[k] = lo + (hi - lo) * u[:, j]
    return [{k: (float(cols[k][i]) if k in cols else space[k]) for k in names}
            for i in range(n)]


def latin_hypercube(space: dict, n: int, *, seed=None) -> list[dict]:
    """``sample(space, n, method='lhs', seed=seed)``."""
    return sample(space, n, method="lhs", seed=seed)


def monte_carlo(space: dict, n: int, *, seed=None) -> list[dict]:
    """``sample(space, n, method='random', seed=seed)``: independent random draws."""
    return sample(space, n, method="random", seed=seed)


def _values(v):
    """A grid axis as a list of plain Python values (a scalar is one value)."""
    if isinstance(v, (str, numbers.Number)):
        return [v]
    return [x.item() if isinstance(x, np.generic) else x for x in v]


def _is_constant(spec):
    return isinstance(spec, (str, numbers.Number))


def canonical(value):
    """The value of a point as it is hashed and stored: numbers as float (so 1 and 1.0 are the
    same point), bools as bools, strings as strings."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, str):
        return value
    raise TypeError(f"a point's values must be numbers or strings, got {value!r} "
                    f"({type(value).__name__})")


def point_key(point: dict) -> str:
    """Stable identity of a parameter set: the first 16 hex digits of the SHA-256 of its
    canonical JSON (names sorted, numbers as floats written to full precision).  The same
    point gives the same key in every process, on every machine."""
    items = {}
    for k, v in point.items():
        c = canonical(v)
        if isinstance(c, float) and not math.isfinite(c):
            c = {"float": repr(c)}                  # JSON has no inf or nan
        items[str(k)] = c
    text = json.dumps(items, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
