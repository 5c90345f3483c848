"""The ``hydromech`` command line (also ``python -m hydromech``).

    hydromech simulate MODEL.py|MODEL.fmu --stop 2 --input drive.csv --out result.csv \
        --plot result.png
    hydromech linearise MODEL.py|MODEL.fmu --inputs u_valve --outputs x_piston --bode bode.png
    hydromech diagnose MODEL.py RECORDING.csv --inputs reference \
        --outputs x_piston,F_loadcell,p_A,p_B --report DIR
    hydromech export MODEL.py OUT.fmu

Exit codes: 0 done; 1 the run failed (one line on stderr naming the file, channel or
component; ``-v`` adds the traceback); 2 the command line is wrong (argparse's usage message).
``-v`` shows the library's messages (the ``hydromech`` logger) from INFO on, ``-vv`` from DEBUG
on; ``-q`` shows errors only (warnings are silenced too).
"""
from __future__ import annotations

import argparse
import contextlib
import importlib.util
import inspect
import logging
import os
import sys
import tempfile
import warnings

from . import __version__
from .core.errors import HydromechError

log = logging.getLogger("hydromech")


class CliError(HydromechError):
    """A failure the command line reports in one line (exit code 1)."""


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


def _value(text: str):
    """A number, true/false, or the text itself."""
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return int(text) if low.lstrip("+-").isdigit() else float(text)
    except ValueError:
        return text


def _settings(pairs, option: str = "--set") -> dict:
    """{name: value} from repeated ``--set NAME=VALUE`` (numbers, true/false, or text)."""
    out = {}
    for item in pairs or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise HydromechError(f"--set {item!r}: write NAME=VALUE, e.g. --set friction=false"
                                 if option == "--set" else
                                 f"{option} {item!r}: write NAME=VALUE")
        out[name] = _value(text)
    return out


def _start_values(pairs) -> dict:
    """{variable: number} from repeated ``--start NAME=VALUE`` (dotted names allowed)."""
    out = {}
    for item in pairs or ():
        name, sep, text = item.partition("=")
        name = name.strip()
        try:
            if not sep or not name:
                raise ValueError
            out[name] = float(text)
        except ValueError:
            raise HydromechError(f"--start {item!r}: write VARIABLE=NUMBER, e.g. "
                                 "--start m.m=2.5") from None
    return out


def _units(pairs) -> dict:
    """{channel: unit} from ``--units CH=UNIT[,CH=UNIT...]`` (repeatable)."""
    out = {}
    for group in pairs or ():
        for item in _split(group):
            name, sep, unit = item.partition("=")
            if not sep or not name.strip():
                raise HydromechError(f"--units {item!r}: write CHANNEL=UNIT, e.g. "
                                     "--units p_A=bar")
            out[name.strip()] = unit.strip()
    return out


def _split(s):
    return [x.strip() for x in s.split(",") if x.strip()] if s else []


def _refuse_existing(path: str, overwrite: bool) -> None:
    if os.path.exists(path) and not overwrite:
        raise CliError(f"{path} exists; pass --overwrite to replace it")


@contextlib.contextmanager
def _fmu_of(args):
    """(path of the FMU, its System or None): MODEL.fmu as it is, or MODEL.py's system
    exported into a temporary directory removed afterwards."""
    if args.model.lower().endswith(".fmu"):
        if args.set:
            raise CliError(f"{args.model}: --set passes arguments to MODEL.py's build(); an "
                           "FMU takes --start VARIABLE=VALUE instead")
        if not os.path.isfile(args.model):
            raise CliError(f"FMU file {args.model} does not exist")
        yield args.model, None
        return
    system = load_model(args.model, **_settings(args.set))
    with tempfile.TemporaryDirectory(prefix="hydromech_cli_") as tmp:
        log.info("exporting %s to an FMU", args.model)
        yield os.fspath(system.export_fmu(os.path.join(tmp, f"{system.name}.fmu"))), system


def _variables(fmu: str) -> dict:
    """{name: (causality, unit)} of an FMU's variables (units from its modelDescription)."""
    from fmpy import read_model_description
    md = read_model_description(fmu)
    out = {}
    for v in md.modelVariables:
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        out[v.name] = (v.causality, unit or "")
    return out


# ---- simulate -----------------------------------------------------------------------------------
def cmd_simulate(args) -> int:
    """Simulate MODEL.py or an FMU from 0 to --stop [s]; write time and outputs as CSV."""
    import numpy as np

    from .diagnose.recording import load_inputs
    from .simulation import simulate
    _refuse_existing(args.out, args.overwrite)
    if args.plot:
        _refuse_existing(args.plot, args.overwrite)
    with _fmu_of(args) as (fmu, _system):
        variables = _variables(fmu)
        inputs = {n for n, (c, _) in variables.items() if c == "input"}
        table = None
        if args.input:
            drive = load_inputs(args.input, units=_units(args.units),
                                model={n: u for n, (c, u) in variables.items() if c == "input"})
            unknown = [ch for ch in drive.channels if ch not in inputs]
            if unknown:
                raise CliError(f"{args.input}: channel '{unknown[0]}' is not an input of "
                               f"{args.model}; its inputs are {', '.join(sorted(inputs)) or 'none'}")
            if drive.time[-1] < args.stop:
                log.warning("%s ends at %g s, before --stop %g s: its last values are held",
                            args.input, drive.time[-1], args.stop)
            table = drive.as_fmpy_input()
        elif args.units:
            raise CliError("--units applies to the channels of --input; give --input CSV")
        outputs = _split(args.outputs) or None
        for name in outputs or ():
            if name not in variables:
                raise CliError(f"{args.model} has no variable '{name}'; its outputs are "
                               + ", ".join(n for n, (c, _) in variables.items()
                                           if c == "output"))
        res = simulate(fmu, stop_time=args.stop, start_values=_start_values(args.start),
                       output=outputs, input=table, output_interval=args.interval,
                       tolerance=args.tolerance)
    names = [n for n in res.dtype.names if n != "time"]
    data = np.column_stack([res["time"]] + [res[n] for n in names])
    _write_atomic(args.out, lambda fh: (fh.write(",".join(["time"] + names) + "\n"),
                                        np.savetxt(fh, data, delimiter=",", fmt="%.10g")))
    print(f"wrote {args.out} ({data.shape[0]} samples of {', '.join(names)})")
    if args.plot:
        _plot_result(res, names, variables, args.plot, args.model)
        print(f"wrote {args.plot}")
    return 0


def _write_atomic(path: str, write) -> None:
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", newline="") as fh:
            write(fh)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _plot_result(res, names, variables, path, title) -> None:
    """One axis per output over time [s], saved to path (no pyplot state, no backend set)."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(8, 1.8 * len(names) + 0.8))
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, n in zip(axes, names):
        ax.plot(res["time"], res[n])
        unit = variables.get(n, ("", ""))[1]
        ax.set_ylabel(f"{n} [{unit}]" if unit else n)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(os.path.basename(title))
    fig.tight_layout()
    fig.savefig(path)


# ---- linearise ----------------------------------------------------------------------------------
def cmd_linearise(args) -> int:
    """Linearise at the start (or --time) operating point; print, per input -> output channel,
    the static gain and the gain and phase margins of that channel taken as an open loop."""
    import numpy as np

    from .analysis import linearise, log_grid, loop_margins, plot_bode
    from .analysis.frequency import _default_grid
    if args.bode:
        _refuse_existing(args.bode, args.overwrite)
    inputs, outputs = _split(args.inputs), _split(args.outputs)
    with _fmu_of(args) as (fmu, _system):
        variables = _variables(fmu)
        for name, kind in [(n, "input") for n in inputs] + [(n, "output") for n in outputs]:
            if name not in variables:
                have = [n for n, (c, _) in variables.items() if c == kind]
                raise CliError(f"{args.model} has no {kind} '{name}'; its {kind}s are "
                               f"{', '.join(have) or 'none'}")
        lin = linearise(fmu, inputs or None, outputs or None,
                        start_values=_start_values(args.start), t=args.time)
    print(f"{args.model}: {len(lin.state_names)} states, linearised at t = {lin.t0:g} s")
    if (args.fmin is None) != (args.fmax is None):
        raise CliError("give both --fmin and --fmax [Hz], or neither")
    if args.fmin is not None and not 0 < args.fmin < args.fmax:
        raise CliError(f"--fmin {args.fmin:g} --fmax {args.fmax:g}: need 0 < fmin < fmax [Hz]")
    f = log_grid(args.fmin, args.fmax, 200) if args.fmin is not None else _default_grid(lin.A)
    curves = {}
    for u in lin.input_names:
        for y in lin.output_names:
            unit_u, unit_y = variables[u][1], variables[y][1]
            gain_unit = f" {unit_y or '1'}/{unit_u or '1'}" if unit_u or unit_y else ""
            m = loop_margins(lin, f, input=u, output=y)
            gm = (f"gain margin {m.gain_margin_db:.4g} dB at {m.phase_crossover_hz:.4g} Hz"
                  if np.isfinite(m.gain_margin_db) else "gain margin inf (no phase crossover)")
            pm = (f"phase margin {m.phase_margin_deg:.4g} deg at {m.gain_crossover_hz:.4g} Hz"
                  if np.isfinite(m.phase_margin_deg) else "phase margin inf (no gain crossover)")
            print(f"{u} -> {y}: static gain {lin.dcgain(u, y):.6g}{gain_unit}; {gm}; {pm}")
            curves[f"{u} -> {y}"] = lin.freqresp(f, u, y)
    if args.bode:
        from matplotlib.figure import Figure
        fig = plot_bode(f, curves, fig=Figure(figsize=(8, 6)),
                        title=os.path.basename(args.model))
        fig.savefig(args.bode)
        print(f"wrote {args.bode}")
    return 0


# ---- diagnose and export ------------------------------------------------------------------------
def cmd_diagnose(args) -> int:
    """Diagnose MODEL.py against a recording; write report.json/.html into --report."""
    import shutil

    from .diagnose import diagnose, write_report
    from .diagnose.recording import check_units, load_recording
    system = load_model(args.model, **_settings(args.set))
    recording = args.recording
    if args.units:
        recording = load_recording(args.recording, units=_units(args.units))
        check_units(recording, {**{n: p.vars["v"].unit for n, p in system.inputs.items()},
                                **{n: o[0].unit for n, o in system.outputs.items()}},
                    f"model '{system.name}'")
    diag = diagnose(system, recording, inputs=_split(args.inputs),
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
    """Export MODEL.py's system as an FMU file."""
    _refuse_existing(args.out, args.overwrite)
    system = load_model(args.model, **_settings(args.set))
    path = system.export_fmu(args.out, overwrite=args.overwrite)
    print(f"wrote {path}")
    return 0


# ---- the parser ---------------------------------------------------------------------------------
MODEL_HELP = "MODEL.py with build_rig() or build() returning a System"
MODEL_OR_FMU_HELP = ("MODEL.py with build_rig() or build() returning a System (exported to a "
                     "temporary FMU), or an FMU file")
SET_HELP = ("argument passed to MODEL.py's build()/build_rig() (repeatable), e.g. "
            "--set friction=false --set params=updated")
START_HELP = "start value of an FMU variable, in its unit (repeatable), e.g. --start m.m=2.5"


def parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hydromech`` command."""
    verbosity = argparse.ArgumentParser(add_help=False)
    verbosity.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                           help="show the library's messages (-v: info, -vv: debug, and the "
                                "traceback of an error)")
    verbosity.add_argument("-q", "--quiet", action="count", default=argparse.SUPPRESS,
                           help="show errors only (no warnings)")
    ap = argparse.ArgumentParser(
        prog="hydromech", parents=[verbosity],
        description="Virtual servo-hydraulic test rigs: simulate, linearise, diagnose and export "
                    "hydromech models.",
        epilog="exit codes: 0 done, 1 the run failed (the message names the file, channel or "
               "component), 2 wrong command line")
    ap.add_argument("--version", action="version", version=f"hydromech {__version__}",
                    help="print the version and exit")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser("simulate", parents=[verbosity],
                       help="simulate a model or FMU and write its outputs as CSV",
                       description="Simulate MODEL.py's system or an FMU from 0 to --stop and "
                                   "write time [s] and the outputs (SI units) as CSV.")
    s.add_argument("model", metavar="MODEL", help=MODEL_OR_FMU_HELP)
    s.add_argument("--stop", type=float, required=True, metavar="T",
                   help="stop time of the simulation [s]")
    s.add_argument("--input", metavar="CSV",
                   help="CSV with a time column [s] and one column per model input driven "
                        "(linear between samples; inputs not in the file keep their start "
                        "value)")
    s.add_argument("--units", action="append", metavar="CH=UNIT[,...]",
                   help="units the --input channels are recorded in (converted to SI and "
                        "checked against the model input's unit), e.g. --units time=ms,u=mV")
    s.add_argument("--out", required=True, metavar="CSV", help="the CSV file to write")
    s.add_argument("--plot", metavar="PNG", help="also plot the outputs over time into PNG")
    s.add_argument("--outputs", default="", metavar="NAMES",
                   help="comma-separated variables to record (default: the model's outputs)")
    s.add_argument("--interval", type=float, default=None, metavar="DT",
                   help="output interval [s] (default: the FMU's, or stop/500)")
    s.add_argument("--tolerance", type=float, default=None, metavar="RTOL",
                   help="relative tolerance of the FMU's solver (default: the FMU's own)")
    s.add_argument("--start", action="append", metavar="NAME=VALUE", help=START_HELP)
    s.add_argument("--set", action="append", metavar="NAME=VALUE", help=SET_HELP)
    s.add_argument("--overwrite", action="store_true",
                   help="replace existing --out / --plot files")
    s.set_defaults(func=cmd_simulate)

    lz = sub.add_parser("linearise", aliases=["linearize"], parents=[verbosity],
                        help="linearise a model or FMU and print the gain and phase margins",
                        description="Linearise MODEL.py's system or an FMU at its start "
                                    "operating point and print, for every input -> output "
                                    "channel, the static gain and the gain and phase margins "
                                    "of the channel taken as an open loop (negative feedback).")
    lz.add_argument("model", metavar="MODEL", help=MODEL_OR_FMU_HELP)
    lz.add_argument("--inputs", default="", metavar="NAMES",
                    help="comma-separated model inputs (default: all inputs)")
    lz.add_argument("--outputs", default="", metavar="NAMES",
                    help="comma-separated variables (default: all outputs)")
    lz.add_argument("--bode", metavar="PNG", help="also draw the Bode plot of every channel")
    lz.add_argument("--time", type=float, default=0.0, metavar="T",
                    help="time of the operating point [s] (default 0)")
    lz.add_argument("--fmin", type=float, default=None, metavar="HZ",
                    help="lowest frequency searched and plotted [Hz] (default: from the "
                         "eigenvalues)")
    lz.add_argument("--fmax", type=float, default=None, metavar="HZ",
                    help="highest frequency searched and plotted [Hz]")
    lz.add_argument("--start", action="append", metavar="NAME=VALUE", help=START_HELP)
    lz.add_argument("--set", action="append", metavar="NAME=VALUE", help=SET_HELP)
    lz.add_argument("--overwrite", action="store_true", help="replace an existing --bode file")
    lz.set_defaults(func=cmd_linearise)

    d = sub.add_parser("diagnose", parents=[verbosity],
                       help="locate and explain the mismatch between a model and a recording",
                       description="Locate where MODEL.py's system and a recording differ, name "
                                   "the missing physics, add it, refit and report.")
    d.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    d.add_argument("recording", metavar="RECORDING",
                   help="recording (.csv with a time column, .mat, .npz, or with the optional "
                        "readers .tdms, .mf4/.mdf)")
    d.add_argument("--inputs", default="", metavar="NAMES",
                   help="comma-separated recorded channels driving model inputs")
    d.add_argument("--outputs", required=True, metavar="NAMES",
                   help="comma-separated recorded channels compared with model outputs")
    d.add_argument("--units", action="append", metavar="CH=UNIT[,...]",
                   help="units channels are recorded in (converted to SI and checked against "
                        "the model variable's unit), e.g. --units p_A=bar,x_piston=mm")
    d.add_argument("--report", default="diagnosis", metavar="DIR",
                   help="directory for report.json/.html (default: diagnosis)")
    d.add_argument("--candidates", default="", metavar="NAMES",
                   help="comma-separated effects to consider (default: all)")
    d.add_argument("--max-effects", type=int, default=3, metavar="N",
                   help="most effects added, one per search round (default 3)")
    d.add_argument("--processes", type=int, default=None, metavar="N",
                   help="worker processes for screening and fits (default: all cores)")
    d.add_argument("--set", action="append", metavar="NAME=VALUE", help=SET_HELP)
    d.set_defaults(func=cmd_diagnose)

    e = sub.add_parser("export", parents=[verbosity], help="export MODEL.py's system as an FMU",
                       description="Export MODEL.py's system as an FMI 2.0 FMU.")
    e.add_argument("model", metavar="MODEL", help=MODEL_HELP)
    e.add_argument("out", metavar="OUT", help="the FMU file to write")
    e.add_argument("--overwrite", action="store_true", help="replace an existing OUT")
    e.add_argument("--set", action="append", metavar="NAME=VALUE", help=SET_HELP)
    e.set_defaults(func=cmd_export)
    ap.commands = {"simulate": s, "linearise": lz, "linearize": lz, "diagnose": d, "export": e}
    return ap


def _check_usage(ap, args) -> None:
    """Argument values argparse cannot check: a usage error (exit 2)."""
    sub = ap.commands[args.command]
    if args.command == "diagnose":
        from .diagnose.candidates import EFFECTS
        bad = [c for c in _split(args.candidates) if c not in EFFECTS]
        if bad:
            sub.error(f"--candidates: unknown effect(s) {', '.join(bad)}; known: "
                      f"{', '.join(EFFECTS)}")
        if args.max_effects < 1:
            sub.error("--max-effects must be at least 1")
        if args.processes is not None and args.processes < 1:
            sub.error("--processes must be at least 1")
    if args.command == "simulate":
        if not args.stop > 0:
            sub.error(f"--stop {args.stop:g}: the stop time must be positive [s]")
        if args.interval is not None and not args.interval > 0:
            sub.error(f"--interval {args.interval:g}: the output interval must be positive [s]")


def _configure_logging(level: int):
    """A stderr handler on the ``hydromech`` logger for this run; returns it (to remove)."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("hydromech: %(message)s"))
    handler.setLevel(level)
    log.addHandler(handler)
    old = log.level
    log.setLevel(level)
    return handler, old


def main(argv=None) -> int:
    """Run the command line on argv (default: sys.argv[1:]); returns the exit code."""
    ap = parser()
    args = ap.parse_args(argv)
    _check_usage(ap, args)
    verbosity = getattr(args, "verbose", 0) - getattr(args, "quiet", 0)
    level = (logging.DEBUG if verbosity >= 2 else logging.INFO if verbosity == 1
             else logging.WARNING if verbosity == 0 else logging.ERROR)
    handler, old_level = _configure_logging(level)
    try:
        with warnings.catch_warnings():
            if verbosity < 0:
                warnings.simplefilter("ignore")
            return args.func(args)
    except KeyboardInterrupt:
        print("hydromech: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:            # noqa: BLE001 - one line, not a traceback
        if verbosity >= 1:
            log.error("traceback of the error below", exc_info=True)
        print(f"hydromech: error: {_one_line(exc, full=verbosity >= 1)}", file=sys.stderr)
        return 1
    finally:
        log.removeHandler(handler)
        log.setLevel(old_level)


def _one_line(exc: BaseException, full: bool = False) -> str:
    """The error's message on one line; errors not raised by hydromech are named by type."""
    if isinstance(exc, FileExistsError) and "overwrite=True" in str(exc):
        text = str(exc).replace("pass overwrite=True", "pass --overwrite")
    elif isinstance(exc, OSError) and exc.filename and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    else:
        text = str(exc) or type(exc).__name__
        if not isinstance(exc, (HydromechError, ValueError, OSError)):
            text = f"{type(exc).__name__}: {text}"
    lines = [line.strip() for line in text.splitlines() if line.strip()] or [text]
    if full:
        return "\n".join(lines)
    return lines[0] + (f" (and {len(lines) - 1} more line(s); -v for details)"
                       if len(lines) > 1 else "")


if __name__ == "__main__":
    sys.exit(main())
