"""The FMU the FMI fuzzer misuses: a small hydromech rig, its variable table in the plain form
the stdlib-only driver (fmi_ops.py) needs, and the extraction of its binary."""
from __future__ import annotations

import math
import zipfile
from pathlib import Path


def fuzz_system():
    """A small rig with everything the FMI interface has to deal with: an input, outputs,
    states of two domains, event indicators (hard stops) and fixed parameters.

    A damped mass on a spring, pushed by the input F [N], between hard stops at +-5 mm; beside it
    a volume filled from a supply through an orifice.  The damper d_fixed is never changed by
    the fuzzer, so every benign parameter set settles and huge steps end in few solver steps."""
    from hydromech import System
    from hydromech.components import hydraulic as hy
    from hydromech.components import translational as tr

    s = System("fuzz_rig")
    m = s.add(tr.Mass("m", m=2.0, s0=1e-3))
    k = s.add(tr.Spring("k", c=800.0))
    d = s.add(tr.Damper("d", d=4.0))
    d_fixed = s.add(tr.Damper("d_fixed", d=20.0))
    stop = s.add(tr.HardStop("stop", s_min=-5e-3, s_max=5e-3, K=1e7, D=1e3))
    f = s.add(tr.Force("f"))
    fx = s.add(tr.Fixed("fx"))
    s.connect(m.flange, k.flange_b, d.flange_b, d_fixed.flange_b, stop.flange, f.flange)
    s.connect(fx.flange, k.flange_a, d.flange_a, d_fixed.flange_a)
    F = s.add_input("F", unit="N")
    s.connect(F, f.f)
    sup = s.add(hy.PressureSource("sup", p=50e5))
    orf = s.add(hy.Orifice("orf", area=1e-6))
    vol = s.add(hy.Volume("vol", V=1e-4))
    s.connect(sup.port, orf.port_a)
    s.connect(orf.port_b, vol.port)
    s.add_output("x", m.s, unit="m")
    s.add_output("p", vol.p, unit="Pa")
    return s


# Parameters the fuzzer may change, and where their benign values lie (the defaults times 0.5..2).
FUZZ_PARAMS = ("m.m", "k.c", "d.d", "stop.K", "orf.area", "vol.V", "sup.p", "solver.rtol")


def _kind(v) -> str:
    """What fmi2SetReal may do with a variable (the runtime's HM_VAR_* classes)."""
    if v.causality == "parameter":
        return "tunable" if v.variability == "tunable" else "fixed"
    if v.causality == "input":
        return "input"
    if v.variability != "constant" and v.initial in ("exact", "approx"):
        return "start"
    return "calculated"


class Meta(dict):
    """A plain dict (it goes to the driver as JSON) that prints short in failure reports."""

    def __repr__(self):
        return f"<meta of the FMU with GUID {self.get('guid')}>"


def fmu_meta(fmu: Path) -> dict:
    """The facts about an FMU the fuzzer and its oracle use, as JSON-able data."""
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    n_reals = max(v.valueReference for v in md.modelVariables) + 1
    variables: list = [None] * n_reals          # by vr (a list: JSON keys would be strings)
    for v in md.modelVariables:
        if variables[v.valueReference] is not None:
            continue            # an alias: it shares the vr of the variable before it
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
        variables[v.valueReference] = {
            "name": v.name, "kind": _kind(v), "min": lo, "max": hi,
            "start": float(v.start) if v.start is not None else None}
    states = [d.variable.derivative.valueReference for d in md.derivatives]
    return Meta({
        "guid": md.guid,
        "identifier": md.coSimulation.modelIdentifier,
        "n_reals": n_reals,
        "n_states": md.numberOfContinuousStates,
        "n_events": md.numberOfEventIndicators,
        "vars": variables,
        "states": states,
        "derivatives": [d.variable.valueReference for d in md.derivatives],
        "outputs": [o.variable.valueReference for o in md.outputs],
        "inputs": [v.valueReference for v in md.modelVariables if v.causality == "input"],
        "fuzz_params": [v.valueReference for v in md.modelVariables if v.name in FUZZ_PARAMS],
    })


def extract_binary(fmu: Path, into: Path) -> Path:
    """Unzip the FMU into ``into`` and return the path of its linux64 shared library."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(into)
    (lib,) = (into / "binaries" / "linux64").glob("*.so")
    return lib
