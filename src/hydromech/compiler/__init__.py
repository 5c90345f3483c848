"""The compiler: System -> flat index-1 model, as a pipeline of named passes.

flatten -> eliminate_aliases -> extract_events -> reduce_index -> sort_blocks.  Each pass can
be called on its own and its result printed.
"""
from __future__ import annotations

import time as _time

from ..core.variables import is_der
from .alias import eliminate_aliases
from .blt import Block, sort_blocks
from .connections import connection_equations, flatten
from .events import extract_events
from .flat import FlatModel
from .model import CompiledModel, derivative_info
from .structure import check_balance, reduce_index

__all__ = ["compile_system", "CompiledModel", "FlatModel", "Block", "flatten",
           "eliminate_aliases", "extract_events", "reduce_index", "sort_blocks",
           "check_balance", "connection_equations"]


def compile_system(system) -> CompiledModel:
    """Run every pass on ``system`` and return the CompiledModel (timings in ``.timings``)."""
    timings = {}
    t0 = _time.perf_counter()
    flat = flatten(system)
    t1 = _time.perf_counter(); timings["flatten"] = t1 - t0
    flat = eliminate_aliases(flat)
    t2 = _time.perf_counter(); timings["aliases"] = t2 - t1
    flat = extract_events(flat)
    t3 = _time.perf_counter(); timings["events"] = t3 - t2
    flat = reduce_index(flat)
    t4 = _time.perf_counter(); timings["index_reduction"] = t4 - t3
    blocks = sort_blocks(flat)
    t5 = _time.perf_counter(); timings["blt"] = t5 - t4

    var_info = dict(getattr(flat, "alias_info", {}))
    var_info.update(flat.vars)
    for b in blocks:
        for v in b.unknowns:
            if v not in var_info and is_der(v):
                var_info[v] = derivative_info(v, var_info)
    for s in flat.states:
        if s not in var_info:
            var_info[s] = derivative_info(s, var_info)
    params = set(flat.params)
    constraint_params = {s for e in flat.equations if e.level > 0
                         for s in e.expr.free_symbols if s in params}
    return CompiledModel(flat.name, flat.description, flat.params, var_info, flat.states,
                         flat.inputs, flat.outputs, blocks, flat.aliases, flat.indicators,
                         flat.dummies, timings, constraint_params)
