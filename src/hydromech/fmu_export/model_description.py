"""modelDescription.xml (FMI 2.0) from a ModelInfo.

The FMU offers Model Exchange and Co-Simulation from one binary; both interface elements name the
same modelIdentifier.  Before writing, the ModelInfo is checked against the rules of FMI 2.0
(sections 2.2.7 and 2.2.8: causality/variability/initial combinations, start values,
ModelStructure), so that an inconsistency is reported as a ValueError naming the variable rather
than as an FMU that importers reject.
"""
from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence

from .model_info import ModelInfo, ScalarVariable
from .units import display_units, is_dimensionless_spelling, parse_unit

# Log categories of the runtime (hm_runtime.h), in its order.
LOG_CATEGORIES = (
    ("logStatusError", "errors (always logged)"),
    ("logStatusDiscard", "failed steps and evaluations (always logged)"),
    ("logStatusWarning", "warnings (always logged)"),
    ("logEvents", "located state events and mode changes"),
    ("logSolver", "integrator statistics and failures"),
    ("logCalls", "FMI function calls"),
)

# FMI 2.0 table of section 2.2.7: allowed initial values per (causality, variability), the
# default first.  An empty tuple: the attribute initial is not allowed.
_INITIAL = {
    ("parameter", "fixed"): ("exact",), ("parameter", "tunable"): ("exact",),
    ("calculatedParameter", "fixed"): ("calculated", "approx"),
    ("calculatedParameter", "tunable"): ("calculated", "approx"),
    ("input", "discrete"): (), ("input", "continuous"): (),
    ("output", "constant"): ("exact",),
    ("output", "discrete"): ("calculated", "exact", "approx"),
    ("output", "continuous"): ("calculated", "exact", "approx"),
    ("local", "constant"): ("exact",),
    ("local", "fixed"): ("calculated", "approx"), ("local", "tunable"): ("calculated", "approx"),
    ("local", "discrete"): ("calculated", "exact", "approx"),
    ("local", "continuous"): ("calculated", "exact", "approx"),
    ("independent", "continuous"): (),
}
_EXPERIMENT_KEYS = ("startTime", "stopTime", "tolerance", "stepSize")
RTOL_NAME = "solver.rtol"   # the parameter behind hm_vr_rtol


def model_identifier(model_name: str) -> str:
    """The model name as a C identifier (FMI modelIdentifier and binary file name)."""
    ident = re.sub(r"[^A-Za-z0-9_]", "_", model_name.strip())
    if not ident or not re.search(r"[A-Za-z0-9]", ident):
        raise ValueError(f"model name '{model_name}' gives no usable modelIdentifier")
    return "_" + ident if ident[0].isdigit() else ident


def effective_initial(v: ScalarVariable) -> str | None:
    """The variable's initial, or the FMI 2.0 default for its causality and variability."""
    allowed = _INITIAL.get((v.causality, v.variability))
    if allowed is None:
        raise ValueError(f"variable '{v.name}' (vr {v.vr}): causality '{v.causality}' with "
                         f"variability '{v.variability}' is not allowed by FMI 2.0")
    if not allowed:
        return None
    return v.initial if v.initial is not None else allowed[0]


def _fmt(x: float) -> str:
    return repr(float(x))


def _check(info: ModelInfo) -> dict[int, ScalarVariable]:
    """Check the ModelInfo against FMI 2.0; returns the variables by vr."""
    by_vr: dict[int, ScalarVariable] = {}
    names: set[str] = set()
    aliases: list[ScalarVariable] = []
    for v in info.variables:
        who = f"variable '{v.name}' (vr {v.vr})"
        if not isinstance(v.vr, int) or v.vr < 0:
            raise ValueError(f"{who}: value reference must be an int >= 0")
        if v.name in names:
            raise ValueError(f"{who}: name used twice")
        if not v.name or v.name != v.name.strip():
            raise ValueError(f"{who}: name is empty or has leading/trailing blanks")
        names.add(v.name)
        if v.alias:
            # FMI 2.0, 2.2.7: variables of one value reference have the same value; of a set of
            # aliases at most one may be set, so an alias is a calculated local
            if (v.causality, v.variability) != ("local", "continuous") or v.start is not None \
                    or v.derivative is not None:
                raise ValueError(f"{who}: an alias must be a continuous calculated local "
                                 f"without start value or derivative attribute")
            aliases.append(v)
        elif v.vr in by_vr:
            raise ValueError(f"{who}: value reference already used by '{by_vr[v.vr].name}' "
                             f"(only an alias may share it)")
        else:
            by_vr[v.vr] = v
        allowed = _INITIAL.get((v.causality, v.variability))
        initial = effective_initial(v)
        if allowed and v.initial is not None and v.initial not in allowed:
            raise ValueError(f"{who}: initial='{v.initial}' is not allowed with causality="
                             f"'{v.causality}', variability='{v.variability}' (allowed: "
                             f"{', '.join(allowed)})")
        if not allowed and v.initial not in (None, "exact"):
            raise ValueError(f"{who}: initial='{v.initial}' is not allowed for causality "
                             f"'{v.causality}'")
        needs_start = initial in ("exact", "approx") or v.causality == "input"
        if needs_start and v.start is None:
            raise ValueError(f"{who}: a start value is required (causality '{v.causality}', "
                             f"initial '{initial}')")
        if not needs_start and v.start is not None:
            raise ValueError(f"{who}: a start value is not allowed with initial='{initial}' "
                             f"(causality '{v.causality}', variability '{v.variability}'); "
                             f"set initial='exact' or 'approx' if the start value is meant")
        for attr in ("start", "min", "max", "nominal"):
            x = getattr(v, attr)
            if x is not None and (not isinstance(x, (int, float)) or math.isnan(x)):
                raise ValueError(f"{who}: {attr} = {x!r} is not a number")
        if v.start is not None and not math.isfinite(v.start):
            raise ValueError(f"{who}: start = {v.start} is not finite")
        if v.min is not None and v.max is not None and v.min > v.max:
            raise ValueError(f"{who}: min = {v.min} > max = {v.max}")
        if v.start is not None and ((v.min is not None and v.start < v.min)
                                    or (v.max is not None and v.start > v.max)):
            raise ValueError(f"{who}: start = {v.start} {v.unit or ''} is outside [{v.min}, "
                             f"{v.max}]")
        if v.nominal is not None and not (v.nominal > 0 and math.isfinite(v.nominal)):
            raise ValueError(f"{who}: nominal = {v.nominal} must be finite and > 0")

    for v in aliases:
        target = by_vr.get(v.vr)
        if target is None:
            raise ValueError(f"alias '{v.name}' (vr {v.vr}): no variable of that value "
                             f"reference that is not an alias")
        if target.variability != v.variability:
            raise ValueError(f"alias '{v.name}' (vr {v.vr}) is {v.variability}, but "
                             f"'{target.name}' of the same value reference is "
                             f"{target.variability}")

    def known(vr: int, role: str) -> ScalarVariable:
        if vr not in by_vr:
            raise ValueError(f"{role} vr {vr} of model '{info.model_name}' is not among its "
                             f"variables")
        return by_vr[vr]

    if len(info.states) != len(info.derivatives):
        raise ValueError(f"model '{info.model_name}': {len(info.states)} states but "
                         f"{len(info.derivatives)} derivatives")
    for x_vr, dx_vr in zip(info.states, info.derivatives):
        x, dx = known(x_vr, "state"), known(dx_vr, "derivative")
        if x.variability != "continuous" or dx.variability != "continuous":
            raise ValueError(f"state '{x.name}' and its derivative '{dx.name}' must be "
                             f"continuous")
        if x.start is None:
            raise ValueError(f"state '{x.name}' (vr {x.vr}) needs a start value with initial="
                             f"'exact' or 'approx': the runtime does not solve initial equations")
        if dx.derivative is not None and dx.derivative != x_vr:
            raise ValueError(f"variable '{dx.name}' (vr {dx.vr}) says it is the derivative of vr "
                             f"{dx.derivative}, but ModelInfo pairs it with state '{x.name}' "
                             f"(vr {x_vr})")
    paired = set(info.derivatives)
    for v in info.variables:
        if v.derivative is not None and v.vr not in paired:
            raise ValueError(f"variable '{v.name}' (vr {v.vr}) has derivative={v.derivative} but "
                             f"is not in ModelInfo.derivatives")
    for role, listed, causality in (("input", info.inputs, "input"),
                                    ("output", info.outputs, "output")):
        for vr in listed:
            known(vr, role)
        declared = {v.vr for v in info.variables if v.causality == causality}
        if set(listed) != declared or len(listed) != len(set(listed)):
            raise ValueError(f"model '{info.model_name}': ModelInfo.{role}s {sorted(listed)} do "
                             f"not match the variables with causality '{causality}' "
                             f"{sorted(declared)}")
    unknowns = set(info.outputs) | set(info.derivatives)
    knowns = set(info.states) | set(info.inputs)
    for vr, deps in info.dependencies.items():
        v = known(vr, "dependency key")
        if vr not in unknowns:
            raise ValueError(f"dependencies given for '{v.name}' (vr {vr}), which is neither an "
                             f"output nor a state derivative")
        for d in deps:
            if d not in knowns:
                raise ValueError(f"'{v.name}' (vr {vr}) is said to depend on vr {d}, which is "
                                 f"neither a state nor an input")
    for key in info.default_experiment:
        if key not in _EXPERIMENT_KEYS:
            raise ValueError(f"default_experiment key '{key}' is not one of "
                             f"{', '.join(_EXPERIMENT_KEYS)}")
    if info.n_event_indicators < 0:
        raise ValueError(f"model '{info.model_name}': n_event_indicators < 0")
    return by_vr


def collect_units(variables, units=None) -> dict:
    """{unit spelling: parsed base unit} of the variables' units (dimensionless spellings
    left out), added to ``units`` when given; a unit that cannot be parsed names its
    variable."""
    units = {} if units is None else units
    for v in variables:
        if not is_dimensionless_spelling(v.unit) and v.unit not in units:
            units[v.unit] = parse_unit(v.unit, v.name)
    return units


def real_attributes(v: ScalarVariable, units: dict) -> dict:
    """The attributes of a real variable that FMI 2.0 (its <Real>) and FMI 3.0 (its
    <Float64>) write alike, in this order: unit and displayUnit (not for a dimensionless
    spelling), finite min and max, nominal, start."""
    out: dict[str, str] = {}
    if not is_dimensionless_spelling(v.unit):
        out["unit"] = v.unit
        shown = display_units(units[v.unit])
        if shown:
            out["displayUnit"] = shown[0][0]
    if v.min is not None and math.isfinite(v.min):
        out["min"] = _fmt(v.min)
    if v.max is not None and math.isfinite(v.max):
        out["max"] = _fmt(v.max)
    if v.nominal is not None:
        out["nominal"] = _fmt(v.nominal)
    if v.start is not None:
        out["start"] = _fmt(v.start)
    return out


def add_unit_definitions(root, units: dict) -> None:
    """The <UnitDefinitions> element of ``units`` (see collect_units), in name order: the
    base-unit exponents, a factor where it is not 1, and the display units (bar, mm, l/min)
    of the unit.  FMI 2.0 and 3.0 write it alike."""
    defs = ET.SubElement(root, "UnitDefinitions")
    for name in sorted(units):
        base = units[name]
        attrs = {k: str(e) for k, e in base.as_dict().items()}
        if base.factor != 1.0:
            attrs["factor"] = _fmt(base.factor)
        unit = ET.SubElement(defs, "Unit", {"name": name})
        ET.SubElement(unit, "BaseUnit", attrs)
        for display, factor in display_units(base):
            ET.SubElement(unit, "DisplayUnit", {"name": display, "factor": _fmt(factor)})


def add_log_categories_and_experiment(root, info: ModelInfo) -> None:
    """Append <LogCategories> and <DefaultExperiment> to ``root``; FMI 2.0 and 3.0 spell both
    alike.  The experiment's tolerance defaults to the embedded solver's relative tolerance
    parameter, so that importers integrating themselves (Model Exchange) use the accuracy the
    Co-Simulation solver uses instead of their own default."""
    cats = ET.SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES:
        ET.SubElement(cats, "Category", {"name": name, "description": text})
    experiment = dict(info.default_experiment)
    rtol = next((v for v in info.variables if v.name == RTOL_NAME and v.causality == "parameter"),
                None)
    if "tolerance" not in experiment and rtol is not None:
        experiment["tolerance"] = rtol.start
    if experiment:
        ET.SubElement(root, "DefaultExperiment",
                      {k: _fmt(experiment[k]) for k in _EXPERIMENT_KEYS if k in experiment})


def model_description_xml(info: ModelInfo, *, source_files: Sequence[str] = ()) -> str:
    """modelDescription.xml for the FMU of ``info``, as a string.

    source_files: the C files under sources/ (listed as SourceFiles so that an importer can
    rebuild the binary on another platform); empty when the FMU carries no sources.
    Raises ValueError when the ModelInfo breaks an FMI 2.0 rule or uses an unknown unit.
    """
    by_vr = _check(info)
    ident = model_identifier(info.model_name)
    # by value reference, each alias after the variable it shares it with
    ordered = sorted(info.variables, key=lambda v: (v.vr, v.alias))
    # FMI indices are 1-based; ModelStructure and derivative= name the variable, never an alias
    index = {v.vr: i + 1 for i, v in enumerate(ordered) if not v.alias}
    derivative_of = dict(zip(info.derivatives, info.states))

    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": info.model_name,
        "guid": info.guid,
        "description": info.description,
        "generationTool": "hydromech",
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": str(info.n_event_indicators),
    })
    common = {
        "modelIdentifier": ident,
        "canNotUseMemoryManagementFunctions": "true",   # the runtime uses calloc/free
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "true",
    }
    me = ET.SubElement(root, "ModelExchange", common)
    cs = ET.SubElement(root, "CoSimulation", {
        **common,
        "canHandleVariableCommunicationStepSize": "true",
        # inputs interpolated to first order with fmi2SetRealInputDerivatives (runtime/solver.c)
        "canInterpolateInputs": "true",
        "maxOutputDerivativeOrder": "0",
        "canRunAsynchronuously": "false",   # sic, the standard's spelling
    })
    if source_files:
        for element in (me, cs):
            files = ET.SubElement(element, "SourceFiles")
            for name in source_files:
                ET.SubElement(files, "File", {"name": name})

    units = collect_units(ordered)
    if units:
        add_unit_definitions(root, units)

    add_log_categories_and_experiment(root, info)

    variables = ET.SubElement(root, "ModelVariables")
    for v in ordered:
        attrs = {"name": v.name, "valueReference": str(v.vr)}
        if v.description:
            attrs["description"] = v.description
        attrs["causality"] = v.causality
        attrs["variability"] = v.variability
        if v.initial is not None and _INITIAL[(v.causality, v.variability)]:
            attrs["initial"] = v.initial
        sv = ET.SubElement(variables, "ScalarVariable", attrs)
        real = real_attributes(v, units)
        if v.vr in derivative_of and not v.alias:
            real["derivative"] = str(index[derivative_of[v.vr]])
        ET.SubElement(sv, "Real", real)

    structure = ET.SubElement(root, "ModelStructure")

    def unknown(parent: ET.Element, vr: int, with_deps: bool) -> None:
        attrs = {"index": str(index[vr])}
        if with_deps and vr in info.dependencies:
            attrs["dependencies"] = " ".join(str(i) for i in sorted(index[d] for d in
                                                                    set(info.dependencies[vr])))
        ET.SubElement(parent, "Unknown", attrs)

    if info.outputs:
        outputs = ET.SubElement(structure, "Outputs")
        for vr in sorted(info.outputs, key=index.get):
            unknown(outputs, vr, True)
    if info.derivatives:
        ders = ET.SubElement(structure, "Derivatives")
        for vr in info.derivatives:   # this order is the order of the state vector
            unknown(ders, vr, True)
    # FMI 2.0, 2.2.8: outputs and states/derivatives whose initial is approx or calculated, and
    # calculated parameters.  Their initial dependencies may include parameters, which
    # ModelInfo.dependencies does not describe, so none are claimed.
    initial_unknowns = {vr for vr in info.outputs
                        if effective_initial(by_vr[vr]) in ("approx", "calculated")}
    initial_unknowns |= {v.vr for v in info.variables if v.causality == "calculatedParameter"}
    initial_unknowns |= {vr for vr in (*info.states, *info.derivatives)
                         if effective_initial(by_vr[vr]) in ("approx", "calculated")}
    if initial_unknowns:
        init = ET.SubElement(structure, "InitialUnknowns")
        for vr in sorted(initial_unknowns, key=index.get):
            unknown(init, vr, False)

    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
