"""Discontinuities become event indicators with frozen modes.

sign, Abs, Min, Max, Heaviside and Piecewise conditions are replaced by expressions of mode
symbols ``mode[k]`` (+1 or -1), where mode k is the sign of event indicator z_k at the last
event.  Between events the equations are then smooth (the solver never sees a kink inside a
step), and the runtime switches modes only where it has located a zero crossing of z_k.

A Latch(set, hold) (core.functions) becomes a mode whose indicator depends on the mode itself,
z_k = Piecewise((hold, mode[k] > 0), (set, True)): the runtime evaluates the indicators with
the current modes and iterates them to a fixed point at an event, so this hysteresis needs no
more than the indicator.
"""
from __future__ import annotations

import sympy as sp

from ..core.errors import ModelError
from ..core.functions import Latch
from .flat import Equation, FlatModel


def mode_symbol(k: int) -> sp.Symbol:
    """The symbol of mode k (printed as ``modes[k]`` in C)."""
    return sp.Symbol(f"__mode_{k}", real=True)


def is_mode(s) -> bool:
    return isinstance(s, sp.Symbol) and s.name.startswith("__mode_")


def mode_index(s) -> int:
    return int(s.name[len("__mode_"):])


class _Indicators:
    def __init__(self):
        self.exprs: list[sp.Expr] = []
        self.index: dict[sp.Expr, int] = {}
        self.latches: dict[tuple, int] = {}

    def mode(self, g: sp.Expr) -> sp.Expr:
        """+-mode symbol for indicator g (sharing one indicator between g and -g)."""
        g = sp.expand(g) if g.is_Add else g
        if g in self.index:
            return mode_symbol(self.index[g])
        if -g in self.index:
            return -mode_symbol(self.index[-g])
        self.index[g] = len(self.exprs)
        self.exprs.append(g)
        return mode_symbol(self.index[g])

    def latch(self, set_expr: sp.Expr, hold: sp.Expr) -> sp.Expr:
        """The mode symbol of a latch, its indicator an expression of that mode (one mode per
        distinct (set, hold) pair)."""
        key = (set_expr, hold)
        if key not in self.latches:
            k = len(self.exprs)
            m = mode_symbol(k)
            self.latches[key] = k
            self.exprs.append(sp.Piecewise((hold, sp.StrictGreaterThan(m, 0)), (set_expr, True)))
        return mode_symbol(self.latches[key])


def _condition(cond, ind: _Indicators, origin):
    """A boolean of relations -> a boolean of mode tests."""
    if cond in (sp.true, sp.false):
        return cond
    if isinstance(cond, (sp.And, sp.Or, sp.Not)):
        return cond.func(*[_condition(a, ind, origin) for a in cond.args])
    if isinstance(cond, (sp.StrictLessThan, sp.LessThan)):
        return sp.StrictLessThan(ind.mode(cond.lhs - cond.rhs), 0)
    if isinstance(cond, (sp.StrictGreaterThan, sp.GreaterThan)):
        return sp.StrictGreaterThan(ind.mode(cond.lhs - cond.rhs), 0)
    raise ModelError(f"{origin}: condition {cond} is not a relation (<, <=, >, >=) of real "
                     "expressions; equality tests on reals cannot be events")


def _replace(expr, ind: _Indicators, origin):
    if expr.is_Atom:
        return expr
    args = [_replace(a, ind, origin) for a in expr.args] if not isinstance(expr, sp.Piecewise) \
        else None
    if isinstance(expr, sp.sign):
        return ind.mode(args[0])
    if isinstance(expr, Latch):
        return ind.latch(*args)
    if isinstance(expr, sp.Abs):
        return ind.mode(args[0]) * args[0]
    if isinstance(expr, sp.Heaviside):
        return (1 + ind.mode(args[0])) / 2
    if isinstance(expr, (sp.Max, sp.Min)):
        out = args[0]
        for other in args[1:]:
            m = ind.mode(out - other)
            pick_first = sp.StrictGreaterThan(m, 0) if isinstance(expr, sp.Max) \
                else sp.StrictLessThan(m, 0)
            out = sp.Piecewise((out, pick_first), (other, True))
        return out
    if isinstance(expr, sp.Piecewise):
        pieces = [(_replace(e, ind, origin), _condition(c, ind, origin)) for e, c in expr.args]
        return sp.Piecewise(*pieces)
    if args == list(expr.args):
        return expr
    return expr.func(*args)


def extract_events(flat: FlatModel) -> FlatModel:
    """Replace discontinuous functions by mode expressions; indicators in ``flat.indicators``."""
    ind = _Indicators()
    eqs = []
    for eq in flat.equations:
        new = _replace(eq.expr, ind, eq.origin) if _has_event(eq.expr) else eq.expr
        eqs.append(Equation(new, eq.origin, eq.level, eq.parent))
    aliases = {a: (_replace(e, ind, f"alias {a}") if _has_event(e) else e)
               for a, e in flat.aliases.items()}
    return flat.copy(equations=eqs, aliases=aliases, indicators=list(ind.exprs))


_EVENT_FUNCS = (sp.sign, sp.Abs, sp.Heaviside, sp.Max, sp.Min, sp.Piecewise, Latch)


def _has_event(expr) -> bool:
    return expr.has(*_EVENT_FUNCS)
