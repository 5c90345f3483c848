"""modelDescription.xml: structure, units, and the FMI 2.0 rules the exporter enforces."""
from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import hm_fmu_models as models
from hydromech.fmu_export import model_description_xml, model_identifier, parse_unit


def test_unit_parser_gives_si_base_exponents():
    cases = {
        "Pa": ({"kg": 1, "m": -1, "s": -2}, 1.0),
        "m3/s": ({"m": 3, "s": -1}, 1.0),
        "N s/m": ({"kg": 1, "s": -1}, 1.0),
        "kg/m3": ({"kg": 1, "m": -3}, 1.0),
        "m2": ({"m": 2}, 1.0),
        "1/s": ({"s": -1}, 1.0),
        "rad/s": ({"rad": 1, "s": -1}, 1.0),
        "V": ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0),
        "V/m": ({"kg": 1, "m": 1, "s": -3, "A": -1}, 1.0),
        "V/N": ({"m": 1, "s": -1, "A": -1}, 1.0),
        "Hz": ({"s": -1}, 1.0),
        "m3/(s Pa)": ({"kg": -1, "m": 4, "s": 1}, 1.0),
        "bar": ({"kg": 1, "m": -1, "s": -2}, 1e5),
        "mm": ({"m": 1}, 1e-3),
        "L/min": ({"m": 3, "s": -1}, 1e-3 / 60),
        "kN.m": ({"kg": 1, "m": 2, "s": -2}, 1e3),
        "m^2/s^-1": ({"m": 2, "s": 1}, 1.0),
    }
    for unit, (exps, factor) in cases.items():
        base = parse_unit(unit)
        assert base.as_dict() == exps, unit
        assert base.factor == pytest.approx(factor, rel=1e-15), unit


@pytest.mark.parametrize("unit", ["furlong", "m3/(s Pa", "Pa0.5", "m//s", "m)"])
def test_unknown_or_malformed_unit_names_unit_and_variable(unit):
    with pytest.raises(ValueError, match=rf"unit '{unit.replace('(', '[(]').replace(')', '[)]')}"
                                        r"' of variable 'valve\.Kv'"):
        parse_unit(unit, "valve.Kv")


def test_model_identifier_is_a_c_identifier():
    assert model_identifier("rig.servo valve-2") == "rig_servo_valve_2"
    assert model_identifier("2dof") == "_2dof"
    with pytest.raises(ValueError):
        model_identifier("...")


def _parse(info):
    return ET.fromstring(model_description_xml(info))


def test_variables_are_in_vr_order_and_derivatives_point_to_their_states():
    info = models.msd_info()
    info.variables.reverse()   # the exporter sorts by value reference
    root = _parse(info)
    svs = root.findall("ModelVariables/ScalarVariable")
    assert [int(sv.get("valueReference")) for sv in svs] == list(range(10))
    index = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
    by_name = {sv.get("name"): sv for sv in svs}
    assert by_name["der(s)"].find("Real").get("derivative") == str(index["s"])
    assert by_name["der(v)"].find("Real").get("derivative") == str(index["v"])
    ders = root.findall("ModelStructure/Derivatives/Unknown")
    assert [d.get("index") for d in ders] == [str(index["der(s)"]), str(index["der(v)"])]
    der_v = ders[1]
    assert sorted(der_v.get("dependencies").split()) == sorted(str(index[n]) for n in "svF")
    outputs = [u.get("index") for u in root.findall("ModelStructure/Outputs/Unknown")]
    assert outputs == [str(index["s"]), str(index["spring.f"])]
    initial = [u.get("index") for u in root.findall("ModelStructure/InitialUnknowns/Unknown")]
    assert initial == [str(index[n]) for n in ("der(s)", "der(v)", "spring.f")]


def test_both_interfaces_share_one_binary_and_declare_capabilities():
    root = _parse(models.zone_ball_info())
    me, cs = root.find("ModelExchange"), root.find("CoSimulation")
    assert me.get("modelIdentifier") == cs.get("modelIdentifier") == "ZoneBall"
    for element in (me, cs):
        assert element.get("providesDirectionalDerivative") == "true"
        assert element.get("canGetAndSetFMUstate") == "true"
        assert element.get("canSerializeFMUstate") == "true"
    assert cs.get("canHandleVariableCommunicationStepSize") == "true"
    assert root.get("numberOfEventIndicators") == "1"
    assert root.get("generationTool") == "hydromech"


def test_start_values_only_where_fmi_allows_them():
    root = _parse(models.msd_info())
    real = {sv.get("name"): sv.find("Real") for sv in root.findall("ModelVariables/ScalarVariable")}
    assert real["F"].get("start") == "0.0"               # inputs need one
    assert real["m"].get("start") == "1.0"               # parameters too
    assert real["spring.f"].get("start") is None         # calculated must not have one
    assert real["der(v)"].get("start") is None


def test_units_are_defined_once_each():
    root = _parse(models.msd_info())
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.findall("UnitDefinitions/Unit")}
    assert units["N s/m"] == {"kg": "1", "s": "-1"}
    assert units["m/s2"] == {"m": "1", "s": "-2"}
    assert len(units) == 7


def _with(info, target, changes):
    info.variables = [dataclasses.replace(v, **changes) if v.name == target else v
                      for v in info.variables]
    return info


@pytest.mark.parametrize("name, changes, message", [
    ("spring.f", {"start": 1.0}, "a start value is not allowed with initial='calculated'"),
    ("m", {"start": None}, "'m' .* a start value is required"),
    ("F", {"start": None}, "'F' .* a start value is required"),
    ("m", {"variability": "continuous"}, "causality 'parameter' with variability 'continuous'"),
    ("s", {"initial": "calculated", "start": None}, "state 's' .* needs a start value"),
    ("c", {"start": -1.0}, "'c' .* start = -1.0 N/m is outside"),
    ("d", {"unit": "N s/furlong"}, "unit 'N s/furlong' of variable 'd'"),
    ("der(v)", {"derivative": 4}, "derivative of vr 4, but ModelInfo pairs it with state 'v'"),
    ("v", {"name": "s"}, "name used twice"),
])
def test_model_info_breaking_fmi_rules_is_refused_naming_the_variable(name, changes, message):
    with pytest.raises(ValueError, match=message):
        model_description_xml(_with(models.msd_info(), name, changes))


def test_outputs_list_must_match_output_causality():
    info = models.msd_info()
    info.outputs = [4]
    with pytest.raises(ValueError, match="ModelInfo.outputs"):
        model_description_xml(info)


def test_dependencies_must_be_on_states_and_inputs():
    info = models.msd_info()
    info.dependencies[7] = [0]    # der(v) on parameter m: not a ModelStructure dependency
    with pytest.raises(ValueError, match="neither a state nor an input"):
        model_description_xml(info)


@pytest.mark.parametrize("fixture", ["msd_fmu", "zone_ball_fmu", "robertson_fmu"])
def test_fmpy_finds_no_problems(fixture, request):
    fmu = request.getfixturevalue(fixture)
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu), validate=True)
    assert md.numberOfContinuousStates == len(md.derivatives) > 0


def test_default_tolerance_is_the_embedded_solvers():
    """Without an explicit one, DefaultExperiment/tolerance is the solver.rtol start value, so
    fmpy's Model Exchange CVode and the Co-Simulation Rodas4 work to the same accuracy."""
    root = _parse(models.msd_info())
    assert root.find("DefaultExperiment").attrib == {
        "startTime": "0.0", "stopTime": "2.0", "tolerance": "1e-06", "stepSize": "0.001"}
    info = models.msd_info()
    info.default_experiment["tolerance"] = 1e-8
    assert _parse(info).find("DefaultExperiment").get("tolerance") == "1e-08"
