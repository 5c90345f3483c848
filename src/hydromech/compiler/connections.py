"""Flattening: component equations plus connection equations from a graph of connectors.

Connectors are the nodes of a networkx graph, connections its edges; each connected component
is a connection set.  Physical sets: across variables equal, through variables sum to zero (an
unconnected connector therefore gets zero through variable).  Signal sets: exactly one driving
output, every input equal to it.
"""
from __future__ import annotations

import time as _time
from contextlib import contextmanager

import networkx as nx
import sympy as sp
from sympy.core import relational

from ..core.connectors import Connector, RealInput
from ..core.errors import ModelError
from .dimensions import (DimensionWalker, check_equation, dimensions_of, equation_sides,
                         unit_dimension)
from .flat import Equation, FlatModel


#: a right-hand side with more terms than this is not negated to form the residual
LONG_SUM = 8


def _as_residual(eq, origin):
    if isinstance(eq, sp.Equality):
        lhs, rhs = eq.lhs, eq.rhs
        # 0 = rhs - lhs for ``x = <long sum>``: sympy rebuilds every term of a negated sum,
        # here and again when the BLT pass solves the equation for x
        if (isinstance(rhs, sp.Add) and len(rhs.args) > LONG_SUM
                and len(sp.Add.make_args(lhs)) < len(rhs.args)):
            return rhs - lhs
        return lhs - rhs
    if isinstance(eq, (bool, sp.logic.boolalg.BooleanAtom)):
        raise ModelError(f"{origin}: an equation evaluated to {eq}; write Eq(lhs, rhs)")
    try:
        return sp.sympify(eq)
    except (sp.SympifyError, TypeError):
        raise ModelError(f"{origin}: {eq!r} is not an equation") from None


@contextmanager
def structural_equalities():
    """While active, ``Eq(lhs, rhs)`` decides only what needs no algebra: True when both sides
    are the same expression, True/False when both are numbers; any other equation stays an
    equation.

    sympy's full test (``is_eq``) forms lhs - rhs, brings it over a common denominator and
    queries the assumptions of every subexpression, which for the long sums of a large model (a
    modal structure's force balance, a valve's regularised orifices) costs more than the rest of
    flattening together, and only ever answers 'undecided' for a physical equation."""
    original = relational.is_eq

    def is_eq(lhs, rhs, assumptions=None):
        if lhs == rhs:
            return True
        if lhs.is_number and rhs.is_number:
            return original(lhs, rhs, assumptions)
        return None

    relational.is_eq = is_eq
    try:
        yield
    finally:
        relational.is_eq = original


def flatten(system, check_units: bool = True) -> FlatModel:
    """Collect variables, parameters and equations of ``system`` into one FlatModel.

    check_units: check every component equation, system output and signal connection for
    dimensional consistency from the declared units (compiler.dimensions), while the
    equations still carry their component's name; a ModelError names the component, the
    equation and both sides' units.  The check's time [s] is the FlatModel's
    ``unit_check_time``."""
    variables, params, equations = {}, {}, []
    for comp in system.components.values():
        for info in comp.all_vars():
            variables[info.symbol] = info
        for info in comp.params.values():
            params[info.symbol] = info
        for info in comp.bindings.values():     # bound to a composite's: its value, checked
            info.check_bound()                  # against the sub-component's declaration
    for port in system.inputs.values():
        info = port.vars["v"]
        variables[info.symbol] = info
    known = set(variables) | set(params)
    unit_time = 0.0
    if check_units:
        t0 = _time.perf_counter()
        walker = DimensionWalker(dimensions_of(variables, params))
        unit_time += _time.perf_counter() - t0

    for comp in system.components.values():
        origin = f"component '{comp.name}' ({type(comp).__name__})"
        try:
            with structural_equalities():
                eqs = comp.equations()
        except ModelError:
            raise
        except Exception as exc:  # a bug in a user component: say whose
            raise ModelError(f"{origin}: equations() failed: {exc}") from exc
        for i, eq in enumerate(eqs):
            res = _as_residual(eq, origin)
            _check_symbols(res, known, f"{origin}, equation {i + 1}")
            if check_units:
                t0 = _time.perf_counter()
                check_equation(walker, *equation_sides(eq, res), f"{origin}, equation {i + 1}")
                unit_time += _time.perf_counter() - t0
            equations.append(Equation(res, f"{comp.name} eq {i + 1}"))

    connections = connection_equations(system)
    if check_units:
        t0 = _time.perf_counter()
        for eq in connections:          # physical sets agree by their domain; signals may not
            if eq.origin.startswith("connection") and len(eq.expr.args) == 2:
                check_equation(walker, *eq.expr.args, eq.origin, negated=True)
        unit_time += _time.perf_counter() - t0
    equations += connections

    outputs = []
    for name, (info, expr) in system.outputs.items():
        _check_symbols(expr, known, f"system output '{name}'")
        variables[info.symbol] = info
        if check_units:
            t0 = _time.perf_counter()
            walker.dims[info.symbol] = unit_dimension(info.unit, name)
            check_equation(walker, info.symbol, expr, f"system output '{name}'")
            unit_time += _time.perf_counter() - t0
        equations.append(Equation(info.symbol - expr, f"output {name}"))
        outputs.append(info.symbol)
    inputs = [p.v for p in system.inputs.values()]
    return FlatModel(system.name, variables, params, equations, inputs, outputs,
                     description=system.description, unit_check_time=unit_time)


def _check_symbols(expr, known, where):
    from ..core.variables import der_order, time
    for s in sorted(expr.free_symbols, key=str):    # by name: the same symbol reported each run
        base, _ = der_order(s)
        if s is time or base in known:
            continue
        raise ModelError(f"{where}: unknown symbol '{s}' (not a variable or parameter of any "
                         "component in the system)")


def connection_graph(system) -> nx.Graph:
    """Graph with every connector of the system as a node and every connection as an edge."""
    g = nx.Graph()
    for comp in system.components.values():
        g.add_nodes_from(comp.ports.values())
    g.add_nodes_from(system.inputs.values())
    g.add_edges_from(system.connections)
    return g


def connection_equations(system) -> list[Equation]:
    """Equations of every connection set of ``system``."""
    eqs = []
    for cset in nx.connected_components(connection_graph(system)):
        members: list[Connector] = sorted(cset, key=lambda c: c.full_name)
        label = "connection " + " + ".join(c.full_name for c in members) if len(members) > 1 \
            else f"unconnected {members[0].full_name}"
        if members[0].domain == "signal":
            eqs += _signal_set(members, label)
            continue
        first = members[0]
        for other in members[1:]:
            for a, b in zip(first.across_symbols(), other.across_symbols()):
                eqs.append(Equation(a - b, label))
        for k in range(len(first.through)):
            eqs.append(Equation(sp.Add(*[c.through_symbols()[k] for c in members]), label))
    return eqs


def _signal_set(members, label):
    drivers = [c for c in members if c.direction == "output"]
    if len(drivers) > 1:
        raise ModelError(f"signal outputs {', '.join(c.full_name for c in drivers)} are "
                         "connected together; a signal can have only one source")
    if not drivers:
        raise ModelError(f"signal input{'s' if len(members) > 1 else ''} "
                         f"{', '.join(c.full_name for c in members)} "
                         f"{'are' if len(members) > 1 else 'is'} not connected to any output")
    src = drivers[0]
    return [Equation(c.v - src.v, label) for c in members if c is not src
            and isinstance(c, RealInput)]
