"""The flat model: every variable, parameter and equation of a System in one namespace.

Each compiler pass takes a FlatModel and returns a new one, so the model can be printed after
any pass (``print(flat)``) to see what the pass changed.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import sympy as sp

from ..core.variables import ParamInfo, VarInfo, der, is_der, time


@dataclass(frozen=True)
class Equation:
    """``expr = 0``, with where it came from (component or connection set) for messages."""
    expr: sp.Expr
    origin: str
    level: int = 0                 # how many times index reduction differentiated it
    parent: int | None = None      # index of the equation it was differentiated from

    def __str__(self):
        return f"0 = {self.expr}    [{self.origin}{'' if not self.level else f', d/dt^{self.level}'}]"


@dataclass
class FlatModel:
    """A flat DAE  0 = F(der(x), x, y, u, p, t).

    vars: every time-varying variable except derivatives; params: parameters with values;
    equations: residuals; inputs/outputs: the top-level interface (symbols in ``vars``);
    aliases: variables removed by alias elimination, as expressions of the remaining ones.
    What a pass adds is a field of its own, kept by every later pass and by :meth:`copy`:
    alias_info (eliminate_aliases), indicators (extract_events), states and dummies
    (reduce_index), blocks (order_blocks)."""
    name: str
    vars: dict[sp.Symbol, VarInfo]
    params: dict[sp.Symbol, ParamInfo]
    equations: list[Equation]
    inputs: list[sp.Symbol] = field(default_factory=list)
    outputs: list[sp.Symbol] = field(default_factory=list)
    aliases: dict[sp.Symbol, sp.Expr] = field(default_factory=dict)
    description: str = ""
    #: seconds flatten spent checking the equations' units (compiler.dimensions)
    unit_check_time: float = 0.0
    #: eliminate_aliases: the metadata (unit, start, description) of the removed variables
    alias_info: dict = field(default_factory=dict)
    #: extract_events: the event indicators (zero crossings switch the frozen modes)
    indicators: list = field(default_factory=list)
    #: reduce_index: the states, in their order in the model, and the demoted derivatives
    states: list = field(default_factory=list)
    dummies: set = field(default_factory=set)
    #: order_blocks: the equations matched to their unknowns, in evaluation order (None
    #: before that pass)
    blocks: list | None = None

    def copy(self, **changes) -> "FlatModel":
        return replace(self, **changes)

    def differentiated(self) -> set[sp.Symbol]:
        """Variables whose time derivative appears in some equation."""
        out = set()
        for eq in self.equations:
            for s in eq.expr.free_symbols:
                if isinstance(s, sp.Symbol) and is_der(s):
                    out.add(s)
        return out

    def __str__(self):
        lines = [f"FlatModel {self.name}: {len(self.equations)} equations, {len(self.vars)} "
                 f"variables, {len(self.params)} parameters, {len(self.aliases)} aliases"]
        lines += [f"  {eq}" for eq in self.equations]
        lines += [f"  alias {a} = {e}" for a, e in self.aliases.items()]
        if self.indicators:
            lines += [f"  indicator {k}: {z}" for k, z in enumerate(self.indicators)]
        if self.states:
            lines.append(f"  states: {', '.join(map(str, self.states))}")
        if self.dummies:
            lines.append(f"  dummy derivatives: {', '.join(sorted(map(str, self.dummies)))}")
        if self.blocks is not None:
            lines += [f"  block {k}: {b}" for k, b in enumerate(self.blocks)]
        return "\n".join(lines)


def partials(expr: sp.Expr, symbols) -> dict:
    """{s: d expr / d s} for every symbol s of ``symbols`` that ``expr`` contains (the same
    expressions as ``sp.diff(expr, s)``).  A sum is differentiated term by term, each term only
    by the symbols it contains, so the cost grows with the size of ``expr`` rather than with
    its size times its number of symbols."""
    wanted = expr.free_symbols & set(symbols)
    # keys by name: callers number temporaries and sum terms in this order, and a set's order
    # changes with PYTHONHASHSEED
    if not isinstance(expr, sp.Add):
        return {s: _diff_term(expr, s) for s in sorted(wanted, key=str)}
    terms: dict = {}
    for a in expr.args:
        for s in a.free_symbols & wanted:
            terms.setdefault(s, []).append(a)
    return {s: sp.Add(*[_diff_term(a, s) for a in terms[s]]) for s in sorted(terms, key=str)}


def _diff_term(term, s):
    """sp.diff(term, s), short-cut for the commonest terms of a model: s itself and a product
    in which s is a plain factor (c * s), whose derivative is the product of the other factors
    (what sympy's product rule returns too, after far more work)."""
    if term == s:
        return sp.Integer(1)
    if isinstance(term, sp.Mul):
        factors = term.args
        with_s = [f for f in factors if f.has(s)]
        if len(with_s) == 1 and with_s[0] == s:
            return sp.Mul(*[f for f in factors if f is not with_s[0]])
    return sp.diff(term, s)


def time_derivative(expr: sp.Expr, varset) -> sp.Expr:
    """d/dt of ``expr`` where the symbols in ``varset`` (and derivative symbols) vary in time:
    sum over v of d expr/d v * der(v), plus the explicit time dependence."""
    varying = {s for s in expr.free_symbols
               if s in varset or (isinstance(s, sp.Symbol) and is_der(s))}
    if expr.has(time):
        varying.add(time)
    terms = [d if s is time else d * der(s) for s, d in partials(expr, varying).items()]
    return sp.Add(*terms)
