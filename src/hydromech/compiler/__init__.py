"""The compiler: System -> flat index-1 model, as a pipeline of named passes.

flatten (with the unit check of compiler.dimensions) -> eliminate_aliases -> extract_events
-> reduce_index -> order_blocks.  Each pass takes a FlatModel and returns a new one with what
it adds in a declared field (alias_info, indicators, states and dummies, blocks), so it can be
called on its own and its result printed.
"""
from __future__ import annotations

import time as _time

from ..core.variables import is_der
from .alias import eliminate_aliases
from .blt import Block, order_blocks, sort_blocks
from .connections import connection_equations, flatten
from .events import extract_events
from .flat import FlatModel
from .model import CompiledModel, derivative_info
from .index_reduction import check_balance, reduce_index

__all__ = ["compile_system", "CompiledModel", "FlatModel", "Block", "flatten",
           "eliminate_aliases", "extract_events", "reduce_index", "sort_blocks", "order_blocks",
           "check_balance", "connection_equations"]


#: the passes of compile_system, as a progress bar names them
PASSES = (("flatten", "flatten", flatten), ("aliases", "aliases", eliminate_aliases),
          ("events", "events", extract_events),
          ("index_reduction", "index reduction (sympy)", reduce_index),
          ("blt", "BLT sort", order_blocks))


def compile_system(system, progress=False) -> CompiledModel:
    """Run every pass on ``system`` and return the CompiledModel (timings [s] in ``.timings``).

    progress: a progress bar over the passes (True, False, None: on a terminal or in a
    notebook; needs tqdm), or a hydromech.core.progress.Progress to advance by one per pass
    (export_fmu's bar over all its stages)."""
    from ..core.progress import Progress, as_progress

    bar = as_progress(progress, len(PASSES), desc=f"compile {system.name}", unit="pass")
    own = not isinstance(progress, Progress)
    timings = {}
    try:
        flat = system
        for key, label, run in PASSES:
            bar.stage(label)
            t1 = _time.perf_counter()
            flat = run(flat)
            timings[key] = _time.perf_counter() - t1
            if key == "flatten":        # the unit check runs inside flatten (and is in its time)
                timings["units"] = flat.unit_check_time
            bar.update()
    finally:
        if own:
            bar.close()

    blocks = flat.blocks
    var_info = dict(flat.alias_info)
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
