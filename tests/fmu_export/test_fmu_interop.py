"""What an importer reads from a System's FMU besides the equations: nominals of outputs,
display units, aliases sharing a value reference, tunable parameters (FMI 2.0, section 2.2).

Each FMU is built from a small System through ``System.export_fmu`` and checked by reading
modelDescription.xml (with fmpy, which also validates it) or by running it."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from hydromech import System
from hydromech.components import hydraulic as hy
from hydromech.components import translational as tr

P_S = 100e5            # supply [Pa]
R = 2e11               # laminar resistance [Pa s/m3]
V = 1e-4               # volume [m3]
E = 1e9                # bulk modulus [Pa]
TAU = R * V / E        # time constant of the filling [s]: 0.02


def filling(name="filling"):
    """A volume filled from a pressure source through a laminar resistance,
    p(t) = p_s (1 - exp(-t / tau)), tau = R V / E, and a mass on a spring beside it."""
    s = System(name, "a volume filled through a laminar resistance; a mass on a spring")
    src = s.add(hy.PressureSource("src", p=P_S))
    res = s.add(hy.LaminarResistance("res", R=R))
    vol = s.add(hy.Volume("vol", V=V, E=E, p0=0.0))
    s.connect(src.port, res.port_a)
    s.connect(res.port_b, vol.port)
    m = s.add(tr.Mass("m", m=1.0, s0=0.01))
    k = s.add(tr.Spring("k", c=100.0))
    fx = s.add(tr.Fixed("fx"))
    s.connect(fx.flange, k.flange_a)
    s.connect(k.flange_b, m.flange)
    s.add_output("p", vol.p, unit="Pa", nominal=1e7)
    s.add_output("q", res.q, unit="m3/s", nominal=1e-4)
    s.add_output("x", m.s, unit="m")          # no nominal declared: FMI's default 1
    return s


@pytest.fixture
def filling_fmu(export):
    return export(filling())


def _variables(path):
    return {v.name: v for v in read_model_description(str(path), validate=True).modelVariables}


def test_declared_output_nominals_are_in_the_model_description(filling_fmu):
    var = _variables(filling_fmu)
    assert var["p"].causality == "output" and float(var["p"].nominal) == 1e7
    assert float(var["q"].nominal) == 1e-4
    assert var["x"].nominal is None        # FMI 2.0 default (1.0) left implicit
    # component variables keep theirs too: the pressure state, the resistance's flow
    assert float(var["vol.p"].nominal) == 1e7
    assert float(var["res.q"].nominal) == 1e-4


def test_pressures_positions_and_flows_display_in_bar_mm_and_litres_per_minute(filling_fmu):
    md = read_model_description(str(filling_fmu), validate=True)
    units = {u.name: {d.name: (d.factor, d.offset) for d in u.displayUnits}
             for u in md.unitDefinitions}
    # value_display = factor * value_unit (FMI 2.0, 2.2.2), by the units' definitions:
    # 1 bar = 1e5 Pa, 1 mm = 1e-3 m, 1 l = 1e-3 m3 and 1 min = 60 s
    assert units["Pa"] == {"bar": (pytest.approx(1e-5, rel=1e-15), 0.0)}
    assert units["m"] == {"mm": (pytest.approx(1e3, rel=1e-15), 0.0)}
    assert units["m3/s"] == {"l/min": (pytest.approx(60e3, rel=1e-15), 0.0)}
    assert units["N"] == {}                         # no display unit of that dimension
    var = {v.name: v for v in md.modelVariables}
    assert (var["p"].displayUnit, var["vol.p"].displayUnit, var["res.dp"].displayUnit) \
        == ("bar", "bar", "bar")
    assert (var["x"].displayUnit, var["m.s"].displayUnit) == ("mm", "mm")
    assert var["q"].displayUnit == "l/min"
    assert var["m.v"].displayUnit is None           # m/s: none offered
    # a simulated pressure, position and flow shown in their display units
    res = simulate_fmu(str(filling_fmu), stop_time=0.05, output=["p", "q", "x"],
                       output_interval=0.01)
    p, q, x = res["p"][-1], res["q"][-1], res["x"][-1]
    assert p * units["Pa"]["bar"][0] == pytest.approx(p / 1e5, rel=1e-12)
    assert x * units["m"]["mm"][0] == pytest.approx(x / 1e-3, rel=1e-12)
    assert q * units["m3/s"]["l/min"][0] == pytest.approx(q / (1e-3 / 60), rel=1e-12)


def test_positive_aliases_share_a_value_reference_and_negated_ones_do_not(filling_fmu):
    """FMI 2.0, 2.2.7: variables with the same value reference are aliases, equal at all
    times.  The filling's connections make a = b aliases (the resistance's flow is the
    volume's inflow, the spring's end is at the mass) and a = -b ones (the flow out of the
    source); every name stays readable, and the values say which is which."""
    md = read_model_description(str(filling_fmu), validate=True)
    var = {v.name: v for v in md.modelVariables}
    vr = {name: v.valueReference for name, v in var.items()}
    assert vr["vol.port.p"] == vr["res.port_b.p"] == vr["vol.p"]          # the state itself
    assert vr["m.flange.s"] == vr["k.flange_b.s"] == vr["m.s"]
    assert vr["res.q"] == vr["res.port_a.q"] == vr["vol.port.q"]
    assert vr["src.port.q"] != vr["vol.port.q"]                            # src.port.q = -q
    assert vr["m.flange.f"] != vr["k.flange_b.f"]                          # m.flange.f = -f
    # outputs keep their own variable (ModelStructure lists each once) though x = m.s
    assert vr["x"] != vr["m.s"] and vr["p"] != vr["vol.p"]
    assert len(set(vr.values())) < len(vr)
    # within a set of aliases: one variability, at most one variable that may be set
    # (a parameter, an input or one with a start value), derivative= only once
    groups: dict[int, list] = {}
    for v in md.modelVariables:
        groups.setdefault(v.valueReference, []).append(v)
    for members in groups.values():
        assert len({v.variability for v in members}) == 1, [v.name for v in members]
        settable = [v for v in members if v.causality in ("parameter", "input")
                    or v.start is not None]
        assert len(settable) <= 1, [v.name for v in settable]
        assert sum(v.derivative is not None for v in members) <= 1
    # every name is reachable through fmpy, in both interfaces, with the values of the
    # equations a = b and a = -b
    names = ["vol.p", "vol.port.p", "res.port_b.p", "res.q", "vol.port.q", "src.port.q",
             "m.s", "m.flange.s", "k.flange_b.s", "k.flange_b.f", "m.flange.f", "x"]
    for fmi_type in ("CoSimulation", "ModelExchange"):
        res = simulate_fmu(str(filling_fmu), fmi_type=fmi_type, stop_time=0.05,
                           output_interval=0.005, output=names)
        for a, b in (("vol.port.p", "vol.p"), ("res.port_b.p", "vol.p"), ("res.q", "vol.port.q"),
                     ("m.flange.s", "m.s"), ("k.flange_b.s", "m.s"), ("x", "m.s")):
            assert np.array_equal(res[a], res[b]), (fmi_type, a, b)
        assert np.array_equal(res["src.port.q"], -res["vol.port.q"])
        assert np.array_equal(res["m.flange.f"], -res["k.flange_b.f"])
        # and they are the physics: the inflow fills the volume, the spring pulls the mass
        t = res["time"]
        assert np.allclose(res["vol.p"], P_S * (1 - np.exp(-t / TAU)), rtol=1e-3, atol=1e3)
        assert np.allclose(res["m.s"], 0.01 * np.cos(10.0 * t), rtol=0, atol=2e-6)
        assert np.allclose(np.abs(res["k.flange_b.f"]), 100.0 * np.abs(res["m.s"]), atol=1e-9)
