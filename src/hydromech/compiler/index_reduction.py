"""Index reduction: which variables are states, and which equations are differentiated.

``reduce_index`` runs Pantelides' algorithm (differentiate the minimal structurally singular
subsets of equations until every equation can be matched to a highest derivative or algebraic
variable) and then Mattsson-Soederlind dummy derivatives (for each differentiated equation one
derivative is demoted to an algebraic variable, so the index-1 system keeps all equations and
its states stay consistent with the constraints).  Two rigidly connected masses thus compile
without the user merging them.
"""
from __future__ import annotations

import networkx as nx
import sympy as sp

from ..core.errors import ModelError
from ..core.variables import der, der_order, integral_of, is_der, time
from .events import is_mode
from .flat import Equation, FlatModel, time_derivative

MAX_DIFFERENTIATIONS = 6
_STATE_COST = {"avoid": 0.1, "default": 1.0, "prefer": 10.0}


def unknowns_of(expr, params, inputs) -> set[sp.Symbol]:
    """The time-varying unknown symbols of an expression (variables and derivatives)."""
    return {s for s in expr.free_symbols
            if s not in params and s not in inputs and s is not time and not is_mode(s)}


def _describe(symbols) -> str:
    return ", ".join(sorted(str(s) for s in symbols))


def check_balance(flat: FlatModel) -> None:
    """Raise ModelError naming the equations or variables in excess when the system is not
    square (states counted as known, derivatives and algebraics as unknown)."""
    params, inputs = set(flat.params), set(flat.inputs)
    incidence = [unknowns_of(eq.expr, params, inputs) for eq in flat.equations]
    derivs = {s for inc in incidence for s in inc if is_der(s)}
    states = {integral_of(d) for d in derivs}
    unknowns = (set(flat.vars) - states - inputs) | derivs
    unused = {v for v in unknowns if not any(v in inc for inc in incidence)}
    n_eq, n_un = len(flat.equations), len(unknowns)
    if n_eq == n_un and not unused:
        return
    # A maximum matching where states may also be matched tells which side is in excess.
    # integer nodes, variables numbered by name: hopcroft_karp_matching iterates a set of the
    # nodes, ordered by PYTHONHASHSEED for tuples of strings and symbols
    cand = sorted(unknowns | states, key=str)
    node = {v: n_eq + k for k, v in enumerate(cand)}
    g = nx.Graph()
    eq_nodes = list(range(n_eq))
    g.add_nodes_from(eq_nodes)
    g.add_nodes_from(node.values())
    for i, inc in enumerate(incidence):
        g.add_edges_from((i, node[v]) for v in sorted(inc, key=str) if v in node)
    m = nx.bipartite.hopcroft_karp_matching(g, top_nodes=eq_nodes)
    free_eqs = [flat.equations[i] for i in eq_nodes if i not in m]
    free_vars = [v for v in cand if v in unknowns and node[v] not in m]
    head = (f"system '{flat.name}' is {'over' if n_eq > n_un else 'under'}-determined: "
            f"{n_eq} equations for {n_un} unknowns")
    if n_eq < n_un or (n_eq == n_un and unused):
        lst = free_vars or sorted(unused, key=str)
        raise ModelError(f"{head}; no equation determines: {_describe(lst)}"
                         + (f" (variables used in no equation: {_describe(unused)})" if unused else ""))
    detail = "; ".join(f"{e.expr} = 0 [{e.origin}]" for e in free_eqs[:8])
    raise ModelError(f"{head}; equations in excess (nothing left for them to determine): {detail}")


class _Pantelides:
    def __init__(self, flat: FlatModel):
        self.flat = flat
        self.params, self.inputs = set(flat.params), set(flat.inputs)
        self.eqs: list[Equation] = list(flat.equations)
        self.inc = [unknowns_of(e.expr, self.params, self.inputs) for e in self.eqs]
        # each equation's unknowns by name: _augment matches the first free one, and a set's
        # order changes with PYTHONHASHSEED
        self.inc_order = [sorted(inc, key=str) for inc in self.inc]
        self.B: list[int | None] = [None] * len(self.eqs)       # eq -> its derivative eq
        # a dict as an ordered set: the variables in model order, then the derivatives
        allvars = dict.fromkeys(v for v in flat.vars if v not in self.inputs)
        for inc in self.inc_order:
            allvars.update(dict.fromkeys(inc))
        self.A: dict[sp.Symbol, sp.Symbol | None] = {v: None for v in allvars}
        for v in list(allvars):
            if is_der(v):
                self.A[integral_of(v)] = v
        for v in list(self.A):                                   # fill whole chains
            base = v
            while is_der(base):
                base = integral_of(base)
                self.A.setdefault(base, None)
        for v in list(self.A):
            if is_der(v) and self.A.get(integral_of(v)) is None:
                self.A[integral_of(v)] = v
        self.assign: dict[sp.Symbol, int] = {}

    def _augment(self, i, ceq, cvar):
        ceq.add(i)
        cands = [v for v in self.inc_order[i] if self.A.get(v) is None]
        for v in cands:
            if v not in self.assign:
                self.assign[v] = i
                return True
        for v in cands:
            if v not in cvar:
                cvar.add(v)
                if self._augment(self.assign[v], ceq, cvar):
                    self.assign[v] = i
                    return True
        return False

    def _differentiate(self, i):
        eq = self.eqs[i]
        varset = set(self.A) | self.inputs
        d = time_derivative(eq.expr, varset)
        bad = {s for s in d.free_symbols if is_der(s) and der_order(s)[0] in self.inputs}
        if bad:
            raise ModelError(f"index reduction must differentiate '{eq.expr} = 0' "
                             f"[{eq.origin}], which needs the time derivative of input "
                             f"{_describe(der_order(s)[0] for s in bad)}; drive that quantity "
                             "through a dynamic element (e.g. a spring or a filter) instead")
        self.eqs.append(Equation(d, eq.origin, eq.level + 1, i))
        self.inc.append(unknowns_of(d, self.params, self.inputs))
        self.inc_order.append(sorted(self.inc[-1], key=str))
        self.B.append(None)
        self.B[i] = len(self.eqs) - 1
        return len(self.eqs) - 1

    def run(self):
        n0 = len(self.eqs)
        for k in range(n0):
            i = k
            while True:
                ceq, cvar = set(), set()
                if self._augment(i, ceq, cvar):
                    break
                if any(self.eqs[e].level >= MAX_DIFFERENTIATIONS for e in ceq):
                    raise ModelError(
                        f"system '{self.flat.name}' is structurally singular: the equations "
                        + "; ".join(f"{self.eqs[e].expr} = 0 [{self.eqs[e].origin}]"
                                    for e in sorted(ceq)[:8])
                        + f" cannot all be satisfied by the variables {_describe(cvar)}")
                # by name and by equation index: the order of the new equations and variables
                cvar = sorted(cvar, key=str)
                for v in cvar:
                    dv = der(v)
                    self.A[v] = dv
                    self.A.setdefault(dv, None)
                for e in sorted(ceq):
                    self._differentiate(e)
                for v in cvar:
                    self.assign[self.A[v]] = self.B[self.assign[v]]
                i = self.B[i]
        return self


def _dummy_derivatives(p: _Pantelides, var_info) -> set[sp.Symbol]:
    """Mattsson-Soederlind selection, one level of differentiation at a time."""
    def cost(v):
        base, order = der_order(v)
        info = var_info.get(base)
        # higher derivatives are demoted first, so s and v stay states rather than der(s)
        return _STATE_COST.get(info.state_select if info else "default", 1.0) - 1e-3 * order

    dummies: set[sp.Symbol] = set()
    E = [i for i, b in enumerate(p.B) if b is None and p.eqs[i].level > 0]
    cands = {v for i in E for v in p.inc[i] if is_der(v) and p.A.get(v) is None}
    while E:
        chosen = _min_cost_matching(E, p.inc_order, cands, cost)
        if len(chosen) < len(E):
            raise ModelError(f"system '{p.flat.name}': index reduction found no consistent "
                             "set of dummy derivatives for "
                             + "; ".join(f"{p.eqs[i].expr} = 0 [{p.eqs[i].origin}]" for i in E[:6]))
        dummies |= chosen
        E = [p.eqs[i].parent for i in E if p.eqs[i].parent is not None
             and p.eqs[p.eqs[i].parent].level > 0]
        cands = {integral_of(v) for v in chosen if is_der(integral_of(v))}
    return dummies


def _min_cost_matching(E, inc_order, cands, cost) -> set[sp.Symbol]:
    """The candidates matched to the equations E by a minimum-cost full matching (as networkx's
    minimum_weight_full_matching), or fewer when there is none.  Done here because networkx
    orders the matrix by a set of the nodes (PYTHONHASHSEED) and equal costs are broken by that
    order: rows go in the order of E, columns by name."""
    import numpy as np
    from scipy.optimize import linear_sum_assignment

    cols = sorted({v for i in E for v in inc_order[i] if v in cands}, key=str)
    if not cols:
        return set()
    col = {v: k for k, v in enumerate(cols)}
    weights = np.full((len(E), len(cols)), np.inf)
    for r, i in enumerate(E):
        for v in inc_order[i]:
            if v in col:
                weights[r, col[v]] = cost(v)
    try:
        _, picked = linear_sum_assignment(weights)
    except ValueError:              # no full matching
        return set()
    return {cols[k] for k in picked}


def reduce_index(flat: FlatModel) -> FlatModel:
    """Pantelides + dummy derivatives.  Returns the model with all (original and
    differentiated) equations; ``.states`` lists the states, ``.dummies`` the demoted
    derivatives."""
    check_balance(flat)
    p = _Pantelides(flat).run()
    dummies = _dummy_derivatives(p, flat.vars) if len(p.eqs) > len(flat.equations) else set()
    present = set()
    for inc in p.inc:
        present |= inc
    order = {v: k for k, v in enumerate(flat.vars)}
    states = sorted((v for v, dv in p.A.items() if dv is not None and dv in present
                     and dv not in dummies and v in present | set(flat.vars)),
                    key=lambda v: (order.get(der_order(v)[0], len(order)), der_order(v)[1],
                                   str(v)))
    return flat.copy(equations=p.eqs, states=states, dummies=dummies)
