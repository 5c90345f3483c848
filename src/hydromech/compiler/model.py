"""The compiler's result: a flat index-1 model as an ordered sequence of blocks.

Given states x, inputs u, parameters p and time t, evaluating the blocks in order yields every
algebraic variable and every state derivative: an ODE  x' = f(x, u, p, t)  with the algebraic
loops solved (symbolically where possible, otherwise by Newton in the generated code).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..core.variables import ParamInfo, VarInfo, der, der_order
from .blt import Block


@dataclass
class CompiledModel:
    """Inspectable flat model.  ``print(model)`` shows states, blocks and event indicators."""
    name: str
    description: str
    params: dict[sp.Symbol, ParamInfo]
    var_info: dict[sp.Symbol, VarInfo]       # every variable, aliases and derivatives included
    states: list[sp.Symbol]
    inputs: list[sp.Symbol]
    outputs: list[sp.Symbol]
    blocks: list[Block]
    aliases: dict[sp.Symbol, sp.Expr]
    indicators: list[sp.Expr]
    dummies: set = field(default_factory=set)
    timings: dict[str, float] = field(default_factory=dict)
    #: parameters of the equations index reduction differentiated (constraints between
    #: positions, such as a lever's ratio or a fixed point's position): their derivatives were
    #: taken as zero, and a jump would need an impulsive change of the states
    constraint_params: set = field(default_factory=set)

    @property
    def derivatives(self) -> list[sp.Symbol]:
        return [der(x) for x in self.states]

    @property
    def algebraics(self) -> list[sp.Symbol]:
        ders = set(self.derivatives)
        return [v for b in self.blocks for v in b.unknowns if v not in ders]

    @property
    def equations(self) -> list[sp.Expr]:
        return [r for b in self.blocks for r in b.residuals]

    def __str__(self):
        lines = [f"CompiledModel {self.name}: {len(self.states)} states, "
                 f"{len(self.algebraics)} algebraics, {len(self.params)} parameters, "
                 f"{len(self.inputs)} inputs, {len(self.outputs)} outputs, "
                 f"{len(self.indicators)} event indicators, {len(self.aliases)} aliases",
                 "  states: " + ", ".join(map(str, self.states)),
                 "  inputs: " + ", ".join(map(str, self.inputs)),
                 "  outputs: " + ", ".join(map(str, self.outputs)),
                 "  blocks:"]
        lines += [f"    {b}" for b in self.blocks]
        lines += [f"  alias {a} = {e}" for a, e in self.aliases.items()]
        lines += [f"  event z{k}: {z}" for k, z in enumerate(self.indicators)]
        return "\n".join(lines)


def derivative_info(sym: sp.Symbol, var_info) -> VarInfo:
    """Metadata for a derivative symbol, derived from its base variable."""
    base, n = der_order(sym)
    info = var_info.get(base)
    unit = info.unit if info else ""
    if unit:
        unit = f"{unit}/s" if n == 1 else f"{unit}/s{n}"
    else:
        unit = "1/s" if n == 1 else f"1/s{n}"
    return VarInfo(sym, unit=_simplify_unit(unit), description=f"derivative of {base}",
                   nominal=(info.nominal if info else 1.0), owner=info.owner if info else "")


def _simplify_unit(u: str) -> str:
    return {"m/s/s": "m/s2", "m/s/s2": "m/s3", "Pa/s": "Pa/s"}.get(u, u)
