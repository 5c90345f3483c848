"""modelDescription.xml (FMI 3.0) from a ModelInfo, and the FMI 3 layout the runtime shares.

The ModelInfo is checked by the same rules as for FMI 2.0 (model_description._check: the
causality/variability/initial table, start values, ModelStructure keys are the same in both
standards for real variables), then written the FMI 3 way: Float64 variables referenced by value
reference, aliases nested in their variable, a declared type per unit, and the ModelStructure
elements Output, ContinuousStateDerivative, InitialUnknown and EventIndicator.

FMI 3 needs two kinds of variables the FMI 2 description has not: the independent variable
(time) and the event indicators, each with a value reference.  They get the value references
after the model's own (see :func:`extra_vrs`); runtime/fmi3.c serves them from the instance.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

from .model_description import (_INITIAL, _check, add_log_categories_and_experiment,
                                add_unit_definitions, collect_units, effective_initial,
                                model_identifier, real_attributes)
from .model_info import ModelInfo
from .units import display_units, is_dimensionless_spelling, parse_unit

TIME_NAME = "time"
EVENT_INDICATOR_NAME = "_event_indicator_{}"   # 1-based, FMI style


def extra_vrs(info: ModelInfo) -> tuple[int, list[int]]:
    """(vr of time, vrs of the event indicators in hm_event_indicators order): the value
    references right after the largest one of the model's variables."""
    vr_time = max((v.vr for v in info.variables), default=-1) + 1
    return vr_time, [vr_time + 1 + i for i in range(info.n_event_indicators)]


def model_description3_xml(info: ModelInfo) -> str:
    """modelDescription.xml (fmiVersion 3.0) for the FMU of ``info``, as a string.

    Raises ValueError when the ModelInfo breaks an FMI rule or uses an unknown unit, or when a
    model variable is called like one the FMI 3 description adds ('time',
    '_event_indicator_<i>')."""
    by_vr = _check(info)
    ident = model_identifier(info.model_name)
    vr_time, vr_events = extra_vrs(info)
    names = {v.name for v in info.variables}
    added = [TIME_NAME] + [EVENT_INDICATOR_NAME.format(i + 1) for i in range(len(vr_events))]
    for name in added:
        if name in names:
            raise ValueError(f"model '{info.model_name}': a variable is called '{name}', the "
                             f"name FMI 3 export gives to "
                             f"{'time' if name == TIME_NAME else 'an event indicator'}")
    derivative_of = dict(zip(info.derivatives, info.states))

    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0",
        "modelName": info.model_name,
        "instantiationToken": info.guid,
        "description": info.description,
        "generationTool": "hydromech",
        "variableNamingConvention": "structured",
    })
    common = {
        "modelIdentifier": ident,
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "true",
    }
    # fmi3CompletedIntegratorStep counts the step, checks the declared ranges and finds an
    # event an integrator without root finding would miss
    ET.SubElement(root, "ModelExchange", {**common, "needsCompletedIntegratorStep": "true"})
    ET.SubElement(root, "CoSimulation", {
        **common,
        "canHandleVariableCommunicationStepSize": "true",
        "maxOutputDerivativeOrder": "0",
        # events are located and handled inside fmi3DoStep by the embedded solver
        "hasEventMode": "false",
    })

    units = collect_units(info.variables, {"s": parse_unit("s", TIME_NAME)})
    add_unit_definitions(root, units)
    # one declared type per unit, named like it: the variables of a unit share its display unit
    types = ET.SubElement(root, "TypeDefinitions")
    for name in sorted(units):
        attrs = {"name": name, "unit": name}
        shown = display_units(units[name])
        if shown:
            attrs["displayUnit"] = shown[0][0]
        ET.SubElement(types, "Float64Type", attrs)

    add_log_categories_and_experiment(root, info)

    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", {
        "name": TIME_NAME, "valueReference": str(vr_time), "description": "simulation time",
        "causality": "independent", "variability": "continuous", "declaredType": "s",
        "unit": "s"})
    aliases: dict[int, list] = {}
    for v in info.variables:
        if v.alias:
            aliases.setdefault(v.vr, []).append(v)
    for v in sorted((v for v in info.variables if not v.alias), key=lambda v: v.vr):
        attrs = {"name": v.name, "valueReference": str(v.vr)}
        if v.description:
            # the code generator's texts name the FMI 2 call (solver.fixed_step's)
            attrs["description"] = v.description.replace("fmi2DoStep", "fmi3DoStep")
        attrs["causality"] = v.causality
        attrs["variability"] = v.variability
        if v.initial is not None and _INITIAL[(v.causality, v.variability)]:
            attrs["initial"] = v.initial
        if not is_dimensionless_spelling(v.unit):
            # the unit is also given on the variable: importers that do not resolve declared
            # types (fmpy among them) still see it
            attrs["declaredType"] = v.unit
        attrs.update(real_attributes(v, units))
        if v.vr in derivative_of:
            attrs["derivative"] = str(derivative_of[v.vr])
        var = ET.SubElement(variables, "Float64", attrs)
        for a in sorted(aliases.get(v.vr, ()), key=lambda a: a.name):
            alias = {"name": a.name}
            if a.description:
                alias["description"] = a.description
            ET.SubElement(var, "Alias", alias)
    for i, vr in enumerate(vr_events):
        ET.SubElement(variables, "Float64", {
            "name": EVENT_INDICATOR_NAME.format(i + 1), "valueReference": str(vr),
            "description": f"event indicator {i + 1}: a discontinuity of the model switches "
                           f"where it changes sign",
            "causality": "local", "variability": "continuous"})

    structure = ET.SubElement(root, "ModelStructure")

    def unknown(tag: str, vr: int, with_deps: bool) -> None:
        attrs = {"valueReference": str(vr)}
        if with_deps and vr in info.dependencies:
            attrs["dependencies"] = " ".join(str(d) for d in sorted(set(info.dependencies[vr])))
        ET.SubElement(structure, tag, attrs)

    for vr in sorted(info.outputs):
        unknown("Output", vr, True)
    for vr in info.derivatives:   # this order is the order of the state vector
        unknown("ContinuousStateDerivative", vr, True)
    # the same set as FMI 2.0, 2.2.8 (see model_description.py), by value reference
    initial_unknowns = {vr for vr in info.outputs
                        if effective_initial(by_vr[vr]) in ("approx", "calculated")}
    initial_unknowns |= {v.vr for v in info.variables if v.causality == "calculatedParameter"}
    initial_unknowns |= {vr for vr in (*info.states, *info.derivatives)
                         if effective_initial(by_vr[vr]) in ("approx", "calculated")}
    for vr in sorted(initial_unknowns):
        unknown("InitialUnknown", vr, False)
    for vr in vr_events:
        unknown("EventIndicator", vr, False)

    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def build_description_xml(info: ModelInfo, source_files: Sequence[str]) -> str:
    """sources/buildDescription.xml (FMI 3.0, 2.4.8): the C files that rebuild the binary."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration",
                           {"modelIdentifier": model_identifier(info.model_name)})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in source_files:
        ET.SubElement(files, "SourceFile", {"name": name})
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def platform3(system: str, bits64: bool, machine: str) -> str:
    """FMI 3.0 platform tuple (binaries/<tuple>/) for sys.platform ``system``, e.g.
    'x86_64-linux'."""
    m = machine.lower()
    arch = ("aarch64" if m in ("arm64", "aarch64") else
            ("x86_64" if bits64 else "x86") if m in ("x86_64", "amd64", "i386", "i686", "x86")
            else m)
    if system.startswith("linux"):
        return f"{arch}-linux"
    if system == "darwin":
        return f"{arch}-darwin"
    if system == "win32":
        return f"{arch}-windows"
    raise ValueError(f"no FMI 3.0 platform tuple for platform '{system}'")
