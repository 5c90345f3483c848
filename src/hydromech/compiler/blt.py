"""Matching and BLT ordering: turn the index-1 system into a sequence of solvable blocks.

Every equation is matched to the unknown it determines (bipartite matching); the strongly
connected components of the resulting dependency graph, in topological order, are the blocks
of the block-lower-triangular form.  A scalar block linear in its unknown is solved
symbolically; any other block stays implicit and is solved by Newton's method in the generated
code (one iteration when it is linear).
"""
from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import sympy as sp

from ..core.errors import ModelError
from .flat import partials
from .index_reduction import unknowns_of


@dataclass
class Block:
    """One step of the evaluation sequence.

    explicit: ``unknowns[0] = solution``; implicit: ``0 = residuals`` solved for ``unknowns``
    (``linear`` when the residuals are linear in them)."""
    unknowns: list[sp.Symbol]
    residuals: list[sp.Expr]
    origins: list[str]
    solution: sp.Expr | None = None
    linear: bool = False

    @property
    def explicit(self) -> bool:
        return self.solution is not None

    def __str__(self):
        if self.explicit:
            return f"{self.unknowns[0]} := {self.solution}"
        kind = "linear" if self.linear else "nonlinear"
        return (f"solve ({kind}) for {', '.join(map(str, self.unknowns))}: "
                + "; ".join(f"0 = {r}" for r in self.residuals))


def order_blocks(flat):
    """The compiler's last pass: the model with its ``blocks`` (:func:`sort_blocks`) set."""
    return flat.copy(blocks=sort_blocks(flat))


def sort_blocks(model) -> list[Block]:
    """Match equations to unknowns and return the blocks in evaluation order."""
    params, inputs = set(model.params), set(model.inputs)
    states = set(model.states)
    # each equation's unknowns by name: the matching and the block order depend on the order
    # of nodes and edges, and a set's order changes with PYTHONHASHSEED
    incidence = [sorted(unknowns_of(eq.expr, params, inputs) - states, key=str)
                 for eq in model.equations]
    unknowns = sorted(set().union(*incidence), key=str) if incidence else []
    n = len(model.equations)
    # integer nodes (equations 0..n-1, then the unknowns): hopcroft_karp_matching iterates a
    # set of the nodes, ordered by PYTHONHASHSEED for tuples of strings or symbols
    node = {v: n + k for k, v in enumerate(unknowns)}
    g = nx.Graph()
    top = list(range(n))
    g.add_nodes_from(top)
    g.add_nodes_from(node.values())
    for i, inc in enumerate(incidence):
        g.add_edges_from((i, node[v]) for v in inc)
    match = nx.bipartite.hopcroft_karp_matching(g, top_nodes=top)
    unmatched = [i for i in range(n) if i not in match]
    free_vars = [v for v in unknowns if node[v] not in match]
    if unmatched or free_vars or len(unknowns) != n:
        eqs = "; ".join(f"{model.equations[i].expr} = 0 [{model.equations[i].origin}]"
                        for i in unmatched[:6])
        raise ModelError(f"system '{model.name}' is structurally singular after index reduction"
                         + (f": equations with nothing to determine: {eqs}" if eqs else "")
                         + (f"; undetermined: {', '.join(sorted(map(str, free_vars)))}"
                            if free_vars else ""))
    var_of = {i: unknowns[match[i] - n] for i in range(n)}
    eq_of = {v: i for i, v in var_of.items()}
    dep = nx.DiGraph()
    dep.add_nodes_from(range(n))
    for i, inc in enumerate(incidence):
        for v in inc:
            j = eq_of[v]
            if j != i:
                dep.add_edge(j, i)        # eq j must be solved before eq i
    cond = nx.condensation(dep)
    blocks = []
    for c in nx.topological_sort(cond):
        members = sorted(cond.nodes[c]["members"])
        blocks.append(_make_block([var_of[i] for i in members],
                                  [model.equations[i] for i in members]))
    return blocks


def _make_block(unknowns, eqs) -> Block:
    residuals = [e.expr for e in eqs]
    origins = [e.origin for e in eqs]
    if len(unknowns) == 1:
        v, r = unknowns[0], residuals[0]
        c = partials(r, [v]).get(v, sp.Integer(0))
        if c != 0 and v not in c.free_symbols:
            r0 = r.xreplace({v: sp.Integer(0)})
            # -r0 / c, without negating a long sum twice when c = +-1
            sol = r0 if c == -1 else -r0 if c == 1 else -r0 / c
            return Block(unknowns, residuals, origins, solution=sol, linear=True)
        return Block(unknowns, residuals, origins, linear=False)
    uset = set(unknowns)
    linear = all(not (uset & sp.diff(r, v).free_symbols) for r in residuals for v in unknowns
                 if v in r.free_symbols)
    return Block(unknowns, residuals, origins, linear=linear)
