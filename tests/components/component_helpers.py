"""Numerical evaluation of components' own equations, without compiling: the laws a test
checks are the ones the compiler receives."""
import numpy as np
import sympy as sp

from hydromech.core.functions import Table, evaluate_table
from hydromech.core.variables import der


def sym(name):
    """The symbol of a variable, parameter or derivative, by its full name."""
    return sp.Symbol(name, real=True)


def _tables(expr):
    return expr.replace(lambda e: isinstance(e, Table) and e.args[1].is_number,
                        lambda e: sp.Float(float(evaluate_table(int(e.args[0]), float(e.args[1])))))


def evaluate(components, given=None, params=None):
    """Values of every unknown of the components' equations that follows, one equation at a
    time, from ``given`` ({symbol or name: value}) and the parameter values (overridden by
    ``params``: {name: value}).  Returns {symbol: float}."""
    if not isinstance(components, (list, tuple)):
        components = [components]
    known = {}
    for c in components:
        for info in c.params.values():
            known[info.symbol] = float(info.value)
    for name, value in (params or {}).items():
        known[sym(name)] = float(value)
    for k, value in (given or {}).items():
        known[sym(k) if isinstance(k, str) else k] = float(value)
    known[sym("time")] = known.get(sym("time"), 0.0)
    pending = []
    for c in components:
        for eq in c.equations():
            pending.append(eq.lhs - eq.rhs if isinstance(eq, sp.Equality) else sp.sympify(eq))
    progress = True
    while pending and progress:
        progress, rest = False, []
        for r in pending:
            r = _tables(r.xreplace(known))
            free = r.free_symbols
            if len(free) == 1:
                v = free.pop()
                c = sp.diff(r, v)
                if v not in c.free_symbols and c != 0:
                    known[v] = float(-r.xreplace({v: 0}) / c)
                    progress = True
                    continue
                sol = sp.nsolve(r, v, 0.0)
                known[v] = float(sol)
                progress = True
                continue
            if free:
                rest.append(r)
        pending = rest
    return known


def value(known, name):
    return known[sym(name) if isinstance(name, str) else name]


def state_space(component, states, inputs, output, params=None):
    """(A, B, C, D) of a linear signal block from its own equations: states and inputs are
    symbols, output the output symbol; parameters take their values (or ``params``)."""
    res = [eq.lhs - eq.rhs if isinstance(eq, sp.Equality) else eq for eq in component.equations()]
    subs = {info.symbol: info.value for info in component.params.values()}
    for name, val in (params or {}).items():
        subs[sym(name)] = val
    res = [r.xreplace(subs) for r in res]
    knowns = set(states) | set(inputs)
    unknowns = sorted({s for r in res for s in r.free_symbols} - knowns, key=str)
    sol = sp.solve(res, unknowns, dict=True)
    assert len(sol) == 1, sol
    sol = sol[0]
    f = [sol[der(x)] for x in states]
    y = sol[output]
    A = np.array([[float(sp.diff(fi, x)) for x in states] for fi in f]).reshape(len(states), len(states))
    B = np.array([[float(sp.diff(fi, u)) for u in inputs] for fi in f]).reshape(len(states), len(inputs))
    C = np.array([[float(sp.diff(y, x)) for x in states]]).reshape(1, len(states))
    D = np.array([[float(sp.diff(y, u)) for u in inputs]])
    return A, B, C, D


def frequency_response(A, B, C, D, w):
    """H(jw) of a SISO state-space model at the angular frequencies w."""
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(1j * wk * np.eye(n) - A, B) + D)[0, 0] if n else D[0, 0]
                     for wk in np.atleast_1d(w)])


def frequency(t, x):
    """Mean frequency [Hz] of an oscillating signal from its upward mean crossings, linearly
    interpolated between samples."""
    x = np.asarray(x) - np.mean(x)
    i = np.where((x[:-1] < 0) & (x[1:] >= 0))[0]
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return (len(tc) - 1) / (tc[-1] - tc[0])
