"""The ``hydromech`` command line.

    hydromech diagnose MODEL.py RECORDING.csv --inputs reference \
        --outputs x_piston,F_loadcell,p_A,p_B --report DIR
    hydromech export MODEL.py OUT.fmu
"""
from __future__ import annotations

import argparse
import importlib.util
import inspect
import os
import sys

from .core.errors import HydromechError


def load_model(path: str, **kwargs):
    """The System built by MODEL.py's ``build_rig()`` or ``build()`` (keyword arguments
    passed on)."""
    if not os.path.isfile(path):
        raise HydromechError(f"model file {path} does not exist")
    spec = importlib.util.spec_from_file_location("_hydromech_model", os.path.abspath(path))
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, os.path.dirname(os.path.abspath(path)))
    try:
        spec.loader.exec_module(mod)
    finally:
        sys.path.pop(0)
    for name in ("build_rig", "build"):
        fn = getattr(mod, name, None)
        if callable(fn):
            accepted = inspect.signature(fn).parameters
            return fn(**{k: v for k, v in kwargs.items() if k in accepted})
    raise HydromechError(f"{path} defines neither build_rig() nor build() returning a System")


def _split(s):
    return [x.strip() for x in s.split(",") if x.strip()] if s else []


def cmd_diagnose(args) -> int:
    from .diagnose import diagnose, write_report
    system = load_model(args.model)
    diag = diagnose(system, args.recording, inputs=_split(args.inputs),
                    outputs=_split(args.outputs),
                    candidates=_split(args.candidates) or None, max_effects=args.max_effects,
                    workdir=os.path.join(args.report, "fmus"), processes=args.processes)
    print(diag.summary())
    paths = write_report(diag, args.report)
    fmu = os.path.join(args.report, f"{diag.improved_system.name}_improved.fmu")
    diag.improved_system.export_fmu(fmu, overwrite=True)
    print(f"report: {paths['json']}, {paths['html']}; improved model: {fmu}")
    return 0


def cmd_export(args) -> int:
    system = load_model(args.model)
    path = system.export_fmu(args.out, overwrite=args.overwrite)
    print(f"wrote {path}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="hydromech", description="virtual servo-hydraulic test rigs")
    sub = ap.add_subparsers(dest="command", required=True)
    d = sub.add_parser("diagnose", help="locate and explain the mismatch between a model and a "
                                        "recording")
    d.add_argument("model", help="MODEL.py with build_rig() or build() returning a System")
    d.add_argument("recording", help="recording (.csv with a time column, .mat or .npz)")
    d.add_argument("--inputs", default="", help="recorded channels driving model inputs")
    d.add_argument("--outputs", required=True, help="recorded channels compared with outputs")
    d.add_argument("--report", default="diagnosis", help="directory for report.json/.html")
    d.add_argument("--candidates", default="", help="effects to consider (default: all)")
    d.add_argument("--max-effects", type=int, default=3)
    d.add_argument("--processes", type=int, default=None)
    d.set_defaults(func=cmd_diagnose)
    e = sub.add_parser("export", help="export MODEL.py's system as an FMU")
    e.add_argument("model")
    e.add_argument("out")
    e.add_argument("--overwrite", action="store_true")
    e.set_defaults(func=cmd_export)
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except (HydromechError, FileExistsError) as exc:
        print(f"hydromech: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
