"""System -> FMU file: compile, generate C, build (the one call users make)."""
from __future__ import annotations

import os
import time as _time
from pathlib import Path


def export_fmu(system, path=None, *, overwrite: bool = False, compiled=None, cflags=None,
               progress=False, fmi_version: int = 2, sparse_lu="auto"):
    """Compile ``system`` and write an FMU (Co-Simulation + Model Exchange in one file) at
    ``path`` [default ``<system name>.fmu``] and return its Path.  The seconds spent in each
    stage (symbolic, codegen, compile) are left in ``system.last_export_timings``.

    fmi_version: 2 (FMI 2.0, the default) or 3 (FMI 3.0); anything else is a ValueError
    before any work.
    progress: a progress bar over the stages (the compiler's passes, C code generation, the
    C compiler): True, False (default), or None (on a terminal or in a notebook); needs
    tqdm, without it there is none.
    sparse_lu: how the embedded integrator factors its iteration matrix: 'auto' (default: a
    generated sparse LU where codegen/sparse_lu.use_sparse finds it cheaper than the dense
    one), True (always) or False (the dense LU with partial pivoting)."""
    from ..codegen.c_model import generate
    from ..compiler import PASSES
    if sparse_lu not in ("auto", True, False):
        raise ValueError(f"sparse_lu must be 'auto', True or False, not {sparse_lu!r}")
    from ..core.progress import Progress
    from .build import build_fmu, check_fmi_version

    fmi_version = check_fmi_version(fmi_version)
    path = Path(path if path is not None else f"{system.name}.fmu")
    if path.exists() and not overwrite:
        # fail before any work: nothing the user has on disk is replaced unasked
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    n_passes = 0 if compiled is not None else len(PASSES)
    with Progress(n_passes + 2, enabled=progress, desc=f"export {system.name}",
                  unit="stage") as bar:
        t0 = _time.perf_counter()
        model = compiled if compiled is not None else system.compile(progress=bar)
        t1 = _time.perf_counter()
        bar.stage("C code generation")
        info = generate(model, sparse_lu=sparse_lu)
        bar.update()
        t2 = _time.perf_counter()
        bar.stage("C compiler")
        out = build_fmu(info, path, overwrite=overwrite, cflags=cflags, fmi_version=fmi_version)
        bar.update()
        t3 = _time.perf_counter()
        bar.stage("done")
    system.last_export_timings = {"symbolic": t1 - t0, "codegen": t2 - t1, "compile": t3 - t2}
    return Path(os.fspath(out))
