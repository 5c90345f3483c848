"""The shortcuts the compiler takes for large models keep the results of the plain sympy
operations they replace."""
from __future__ import annotations

import sympy as sp
import pytest
from sympy import Eq

from hydromech import Component, System
from hydromech.compiler import eliminate_aliases, flatten
from hydromech.compiler.flat import partials
from hydromech.components import hydraulic as hy
from hydromech.core import ModelError
from hydromech.core.variables import time

x, y, z = sp.symbols("x y z", real=True)


@pytest.mark.parametrize("expr", [
    3.5 * x + 2 * y * x - z + 7,
    x * y * z + sp.sin(x) * y,
    sp.Piecewise((x**2, y > 0), (-x, True)) + 0.25 * y,
    (x**2 + 1e6) ** sp.Rational(-1, 4) * (x - y),
    time * x + sp.cos(time) - 1.5 * x,
    x,
    sp.Integer(4),
])
def test_term_wise_partials_equal_sympy_diff(expr):
    got = partials(expr, [x, y, z, time])
    want = {s: sp.diff(expr, s) for s in (x, y, z, time) if expr.has(s)}
    assert {s: sp.simplify(got[s] - want[s]) for s in want} == {s: 0 for s in want}
    assert set(got) == set(want)


class Claim(Component):
    """One equation given at construction."""

    def __init__(self, name, make):
        self._make = make
        super().__init__(name)

    def setup(self):
        self.v = self.variable("v", "")

    def equations(self):
        return [self._make(self.v)]


@pytest.mark.parametrize("make, word", [(lambda v: Eq(v, v), "True"),
                                        (lambda v: Eq(sp.Integer(1), sp.Integer(2)), "False")])
def test_equations_that_sympy_decides_are_still_refused(make, word):
    s = System("s")
    s.add(Claim("c", make))
    with pytest.raises(ModelError, match=f"evaluated to {word}"):
        flatten(s)


def test_a_supply_shared_by_many_valves_leaves_one_pressure():
    """Connection sets of many members are eliminated (in one round of alias elimination):
    every valve's port P pressure becomes an alias of the supply's."""
    s = System("shared")
    supply = s.add(hy.PressureSource("supply", p=1e7))
    tank = s.add(hy.Tank("tank"))
    for k in range(6):
        v = s.add(hy.Orifice(f"o{k}"))
        s.connect(supply.port, v.port_a)
        s.connect(tank.port, v.port_b)
    flat = eliminate_aliases(flatten(s))
    members = ["supply.port.p"] + [f"o{k}.port_a.p" for k in range(6)]
    kept = [m for m in members if m in {str(v) for v in flat.vars}]
    assert len(kept) == 1
    aliases = {str(a): str(e) for a, e in flat.aliases.items()}
    assert all(aliases[m] == kept[0] for m in members if m != kept[0])
