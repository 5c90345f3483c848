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
            sig = inspect.signature(fn).parameters
            takes_any = any(p.kind is p.VAR_KEYWORD for p in sig.values())
            unknown = [k for k in kwargs if k not in sig and not takes_any]
            if unknown:
                raise HydromechError(f"{path}: {name}() has no argument(s) "
                                     f"{', '.join(unknown)}; it takes "
                                     f"{', '.join(sig) or 'none'}")
            return fn(**kwargs)
    raise HydromechError(f"{path} defines neither build_rig() nor build() returning a System")


def _settings(pairs) -> dict:
    """{name: value} from repeated ``--set NAME=VALUE`` (numbers, true/false, or text)."""
    out = {}
    for item in pairs or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise HydromechError(f"--set {item!r}: write NAME=VALUE, e.g. --set friction=false")
        low = text.strip().lower()
        if low in ("true", "false"):
            out[name] = low == "true"
            continue
        try:
            out[name] = int(text) if low.lstrip("+-").isdigit() else float(text)
        except ValueError:
            out[name] = text
    return out


def _split(s):
    return [x.strip() for x in s.split(",") if x.strip()] if s else []


def cmd_diagnose(args) -> int:
    import shutil

    from .diagnose import diagnose, write_report
    system = load_model(args.model, **_settings(args.set))
    diag = diagnose(system, args.recording, inputs=_split(args.inputs),
                    outputs=_split(args.outputs),
                    candidates=_split(args.candidates) or None, max_effects=args.max_effects,
                    workdir=os.path.join(args.report, "fmus"), processes=args.processes)
    print(diag.summary())
    if diag.improved_fmu:        # the improved model, with the model's own inputs
        fmu = os.path.join(args.report, os.path.basename(diag.improved_fmu))
        shutil.copyfile(diag.improved_fmu, fmu)
        diag.improved_fmu = fmu
    paths = write_report(diag, args.report)
    print(f"verdict: {diag.verdict}; report: {paths['json']}, {paths['html']}"
          + (f"; improved model: {diag.improved_fmu}" if diag.improved_fmu else
             "; nothing was added, so there is no improved model"))
    return 0


def cmd_export(args) -> int:
    system = load_model(args.model, **_settings(args.set))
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
    d.add_argument("--max-effects", type=int, default=3,
                   help="most effects added, one per search round (default 3)")
    d.add_argument("--processes", type=int, default=None,
                   help="worker processes for screening and fits (default: all cores)")
    d.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="argument passed to build()/build_rig() (repeatable), e.g. "
                        "--set friction=false --set params=updated")
    d.set_defaults(func=cmd_diagnose)
    e = sub.add_parser("export", help="export MODEL.py's system as an FMU")
    e.add_argument("model", help="MODEL.py with build_rig() or build() returning a System")
    e.add_argument("out", help="the FMU file to write")
    e.add_argument("--overwrite", action="store_true", help="replace an existing OUT")
    e.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="argument passed to build()/build_rig() (repeatable)")
    e.set_defaults(func=cmd_export)
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except (HydromechError, FileExistsError) as exc:
        print(f"hydromech: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
