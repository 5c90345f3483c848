"""System -> FMU file: compile, generate C, build (the one call users make)."""
from __future__ import annotations

import os
import time as _time
from pathlib import Path


def export_fmu(system, path=None, *, overwrite: bool = False, compiled=None, cflags=None):
    """Compile ``system`` and write an FMI 2.0 FMU (CS + ME) at ``path`` [default
    ``<system name>.fmu``] and return its Path.  The seconds spent in each stage (symbolic,
    codegen, compile) are left in ``system.last_export_timings``."""
    from ..codegen.c_model import generate
    from .build import build_fmu

    path = Path(path if path is not None else f"{system.name}.fmu")
    if path.exists() and not overwrite:
        # fail before any work: nothing the user has on disk is replaced unasked
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    t0 = _time.perf_counter()
    model = compiled if compiled is not None else system.compile()
    t1 = _time.perf_counter()
    info = generate(model)
    t2 = _time.perf_counter()
    out = build_fmu(info, path, overwrite=overwrite, cflags=cflags)
    t3 = _time.perf_counter()
    system.last_export_timings = {"symbolic": t1 - t0, "codegen": t2 - t1, "compile": t3 - t2}
    return Path(os.fspath(out))
