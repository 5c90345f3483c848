"""Hierarchical components: sub-components added in setup(), inner connections, exposed
ports, hierarchical names (in the System, the compiled model and the FMU), System.copy and
editing of flattened composites, the errors naming the component at fault, and the library's
SingleActingCylinder against the same model written flat and against the hydraulic spring's
closed form."""
from __future__ import annotations

import math
import pickle
import re
import zipfile

import numpy as np
import pytest

import hydromech
from hydromech import Component, ModelError, Option, Param, System
from hydromech.components import translational as tr
from hydromech.components.fluid import Fluid
from hydromech.components.hydraulic import (DoubleActingCylinder, EntrainedAirCylinder,
                                            LaminarResistance, Piston, PressureSource,
                                            SingleActingCylinder, Tank, Volume)

A, V, E, M = 5e-4, 1e-4, 1e9, 10.0            # m2, m3, Pa, kg
K_HYD = A**2 * E / V                          # hydraulic spring stiffness [N/m]
OMEGA = math.sqrt(K_HYD / M)                  # rad/s (= 50 rad/s here)


class Drive(Component):
    """Test composite, two levels deep: a SingleActingCylinder (itself a composite) with a
    mass on its rod; the cylinder's exposed port exposed again as this one's ``port``."""
    m_rod = Option(M, "kg", "rod mass (passed to rod.m)", min=0.0, min_inclusive=False)

    def setup(self):
        cyl = self.add(SingleActingCylinder("cyl", A=A, V=V, E=E))
        rod = self.add(tr.Mass("rod", m=self.m_rod))
        self.connect(cyl.flange, rod.flange)
        self.expose("port", cyl.port)


class Station(Component):
    """Three levels: a Drive ``drive`` fed through a laminar resistance from this
    composite's own port ``inlet``; it also has a variable and an equation of its own
    (the resistance's pressure drop) and a parameter of its own."""
    gain = Param(1.0, "", "scale of the reported pressure drop")

    def setup(self):
        drive = self.add(Drive("drive"))
        feed = self.add(LaminarResistance("feed", R=1e10))
        self.expose("inlet", feed.port_a)
        self.connect(feed.port_b, "drive.port")        # names relative to this composite
        self.dp = self.variable("dp", "Pa", "pressure drop over the feed", nominal=1e6)
        self._feed = feed

    def equations(self):
        return [self.dp - self.gain * (self._feed.port_a.p - self._feed.port_b.p)]


def station_system(p_s=1e6):
    s = System("station")
    st = s.add(Station("st"))
    src = s.add(PressureSource("supply", p=p_s))
    s.connect(src.port, "st.inlet")
    s.add_output("x", s["st.drive.rod"].s, "m")
    return s, st


# ---- names ---------------------------------------------------------------------------------
def test_full_names_at_every_level():
    s, st = station_system()
    assert list(s.components) == ["st", "st.drive", "st.drive.cyl", "st.drive.cyl.chamber",
                                  "st.drive.cyl.piston", "st.drive.cyl.vent",
                                  "st.drive.rod", "st.feed", "supply"]
    chamber = s["st.drive.cyl.chamber"]
    assert chamber.local_name == "chamber" and chamber.name == "st.drive.cyl.chamber"
    assert str(chamber.p) == "st.drive.cyl.chamber.p"
    assert str(chamber.V) == "st.drive.cyl.chamber.V"
    assert chamber.params["V"].value == V and chamber.params["E"].value == E
    assert str(st.dp) == "st.dp" and str(st.gain) == "st.gain"
    # the exposed ports are the inner connectors, reached by either name
    assert s._resolve("st.drive.port") is chamber.port
    assert s._resolve("st.drive.cyl.port") is chamber.port
    assert s._resolve("st.drive.cyl.chamber.port") is chamber.port
    assert st.children["drive"].port is chamber.port
    assert st.get_port("inlet") is s["st.feed"].port_a
    # every component name is an identifier at its own level
    assert all(part.isidentifier() for c in s.components for part in c.split("."))


def test_compiled_model_and_connections_carry_the_full_names():
    s, _ = station_system()
    model = s.compile()
    names = {str(v) for v in model.var_info} | {str(p) for p in model.params}
    for name in ("st.drive.cyl.chamber.p", "st.drive.rod.s", "st.drive.cyl.piston.A",
                 "st.drive.cyl.chamber.V", "st.feed.R", "st.dp", "st.gain"):
        assert name in names
    pairs = {(a.full_name, b.full_name) for a, b in s.connections}
    assert ("st.drive.cyl.chamber.port", "st.drive.cyl.piston.port_A") in pairs
    assert ("st.drive.cyl.piston.flange", "st.drive.rod.flange") in pairs
    assert ("st.feed.port_b", "st.drive.cyl.chamber.port") in pairs
    assert ("supply.port", "st.feed.port_a") in pairs
    assert set(s.connections_of("st.drive.port")) == {s["st.drive.cyl.piston"].port_A,
                                                      s["st.feed"].port_b}


# ---- the FMU: names, start values, the closed form -------------------------------------------
@pytest.fixture(scope="module")
def station_fmu(tmp_path_factory):
    s, _ = station_system()
    return s.export_fmu(tmp_path_factory.mktemp("hier") / "station.fmu")


def test_the_fmu_names_its_variables_hierarchically(station_fmu):
    with zipfile.ZipFile(station_fmu) as z:
        xml = z.read("modelDescription.xml").decode()
    for name in ("st.drive.cyl.chamber.p", "st.drive.cyl.chamber.V", "st.drive.rod.m",
                 "st.drive.cyl.piston.A", "st.dp"):
        assert f'name="{name}"' in xml


def test_start_values_by_hierarchical_name_and_the_hydraulic_spring(station_fmu):
    """Supply at 0 (its p set by name), the chamber started at p0 by its full name: the mass
    then oscillates on the oil column, x = p0 A / k (1 - cos w t) with k = A^2 E / V,
    w = sqrt(k / m); the feed's resistance, the rod's mass changed by name as well (R =
    1e15 Pa s/m3: what leaks through it in a period is 1e-3 of the displaced volume).
    p0 stays below 1 atm, as p swings to -p0 (the Volume's vacuum limit is -1 atm)."""
    p0, m = 5e4, 2.5 * M
    w = math.sqrt(K_HYD / m)
    r = hydromech.simulate(station_fmu, stop_time=1.0, output_interval=1e-4,
                           output=["x", "st.drive.cyl.chamber.p"],
                           start_values={"supply.p": 0.0, "st.drive.cyl.chamber.p": p0,
                                         "st.drive.rod.m": m, "st.feed.R": 1e15})
    t, x = r["time"], r["x"]
    assert r["st.drive.cyl.chamber.p"][0] == pytest.approx(p0)
    # the period from the upward crossings of the mean: within 1 % of 2 pi / w
    mid = x - 0.5 * (x.max() + x.min())
    up = t[1:][(mid[:-1] < 0) & (mid[1:] >= 0)]
    period = np.mean(np.diff(up))
    assert period == pytest.approx(2 * math.pi / w, rel=1e-2)
    # the stroke: 2 p0 A / k
    assert x.max() == pytest.approx(2 * p0 * A / K_HYD, rel=1e-2)
    assert x.min() == pytest.approx(0.0, abs=1e-2 * x.max())


# ---- the library composite against the same model written flat -----------------------------
def _cylinder_on_a_mass(hierarchical: bool, cylinder=None, R=1e10, name="sac") -> System:
    """The supply feeds the cylinder through a laminar resistance; a mass on the rod.  The
    flat version names its parts cyl_chamber, ...: the same order as cyl.chamber, ...
    cylinder: builds the composite (default a SingleActingCylinder)."""
    s = System(name)
    src = s.add(PressureSource("supply", p=1e6))
    feed = s.add(LaminarResistance("feed", R=R))
    m = s.add(tr.Mass("m", m=M))
    s.connect(src.port, feed.port_a)
    if hierarchical:
        cyl = s.add(cylinder() if cylinder else SingleActingCylinder("cyl", A=A, V=V, E=E))
        s.connect(feed.port_b, cyl.port)
        s.connect(cyl.flange, m.flange)
    else:
        chamber = s.add(Volume("cyl_chamber", V=V, E=E))
        piston = s.add(Piston("cyl_piston", A=A))
        vent = s.add(Tank("cyl_vent"))
        s.connect(chamber.port, piston.port_A)
        s.connect(piston.port_B, vent.port)
        s.connect(feed.port_b, chamber.port)
        s.connect(piston.flange, m.flange)
    s.add_output("x", m.s, "m")
    return s


def test_the_composite_compiles_to_the_flat_model():
    hier = str(_cylinder_on_a_mass(True).compile())
    flat = str(_cylinder_on_a_mass(False).compile())
    assert hier.replace("cyl.", "cyl_") == flat


def test_the_composite_simulates_as_the_flat_model(tmp_path):
    kw = dict(stop_time=0.5, output_interval=1e-3, output=["x"])
    paths = {}
    for h in (True, False):
        (tmp_path / str(h)).mkdir()
        paths[h] = _cylinder_on_a_mass(h).export_fmu(tmp_path / str(h) / "sac.fmu")
    with zipfile.ZipFile(paths[True]) as z1, zipfile.ZipFile(paths[False]) as z2:
        c1 = z1.read("sources/model.c").decode()
        c2 = z2.read("sources/model.c").decode()
    # the same C, only the names differ (and the GUID, a hash of the names among others)
    guid = re.compile(r"\{[0-9a-f-]{36}\}")
    assert guid.sub("", c1.replace("cyl.", "cyl_")) == guid.sub("", c2)
    r1, r2 = (hydromech.simulate(paths[h], **kw) for h in (True, False))
    assert np.array_equal(r1["x"], r2["x"])                 # bit-identical
    assert np.max(np.abs(r1["x"])) > 1e-3                   # and the rod moved


# ---- parameter binding: a sub-component's parameter bound to the composite's ----------------
class BoundCylinder(Component):
    """A SingleActingCylinder whose chamber volume is a parameter of the composite: the
    chamber's V bound to V_0 (Modelica: ``Volume chamber(V = V_0)``)."""
    V_0 = Param(V, "m3", "chamber volume (bound to chamber.V)", min=0.0,
                min_inclusive=False, fit=(0.3, 3.0))

    def setup(self):
        chamber = self.add(Volume("chamber", V=self.V_0, E=E))
        piston = self.add(Piston("piston", A=A))
        vent = self.add(Tank("vent"))
        self.connect(chamber.port, piston.port_A)
        self.connect(piston.port_B, vent.port)
        self.expose("port", chamber.port)
        self.expose("flange", piston.flange)


def _bound_cylinder_on_a_mass(hierarchical: bool, R=1e10) -> System:
    """As _cylinder_on_a_mass, the cylinder a BoundCylinder; the flat version's chamber
    volume is the Volume's own parameter cyl_chamber.V."""
    return _cylinder_on_a_mass(hierarchical, lambda: BoundCylinder("cyl"), R, "bound")


def test_a_bound_parameter_is_the_composites_in_the_equations():
    cyl = BoundCylinder("cyl")
    chamber = cyl.children["chamber"]
    assert chamber.V is cyl.V_0                       # the equations use the composite's
    assert "V" not in chamber.params and set(chamber.params) == {"E", "p_atm", "p_min"}
    b = chamber.bindings["V"]
    assert b.bound_to is cyl.params["V_0"] and b.unit == "m3" and b.min == 0.0
    model = _bound_cylinder_on_a_mass(True).compile()
    names = {str(p) for p in model.params}
    assert "cyl.V_0" in names and "cyl.chamber.V" not in names


def test_the_bound_composite_compiles_and_exports_as_the_flat_model(tmp_path):
    """The same C as the flat model with the Volume's own V, only the names differ; the
    FMU has the one parameter cyl.V_0, and the runs are bit-identical."""
    rename = lambda text: text.replace("cyl.V_0", "cyl_chamber.V").replace("cyl.", "cyl_")
    hier = str(_bound_cylinder_on_a_mass(True).compile())
    flat = str(_bound_cylinder_on_a_mass(False).compile())
    assert rename(hier) == flat
    paths = {}
    for h in (True, False):
        (tmp_path / str(h)).mkdir()
        paths[h] = _bound_cylinder_on_a_mass(h).export_fmu(tmp_path / str(h) / "bound.fmu")
    with zipfile.ZipFile(paths[True]) as z1, zipfile.ZipFile(paths[False]) as z2:
        c1, c2 = (z.read("sources/model.c").decode() for z in (z1, z2))
        xml = z1.read("modelDescription.xml").decode()
    guid = re.compile(r"\{[0-9a-f-]{36}\}")
    assert guid.sub("", rename(c1)) == guid.sub("", c2)
    assert 'name="cyl.V_0"' in xml and "cyl.chamber.V\"" not in xml
    kw = dict(stop_time=0.5, output_interval=1e-3, output=["x"])
    r1, r2 = (hydromech.simulate(paths[h], **kw) for h in (True, False))
    assert np.array_equal(r1["x"], r2["x"])
    assert np.max(np.abs(r1["x"])) > 1e-3


def test_the_composites_parameter_sets_the_oil_column_frequency(tmp_path):
    """cyl.V_0 changed at simulation time: the mass oscillates on the oil column with
    period 2 pi / sqrt(E A^2 / (V m)), so four times the volume doubles the period (the
    supply at 0, the chamber started at p0, the feed all but closed, as in the station)."""
    path = _bound_cylinder_on_a_mass(True, R=1e15).export_fmu(tmp_path / "bound.fmu")
    p0 = 5e4
    periods = {}
    for vol in (V, 4 * V):
        r = hydromech.simulate(path, stop_time=1.0, output_interval=1e-4, output=["x"],
                               start_values={"supply.p": 0.0, "cyl.chamber.p": p0,
                                             "cyl.V_0": vol})
        periods[vol] = _period(r)
        k = A**2 * E / vol
        assert periods[vol] == pytest.approx(2 * math.pi * math.sqrt(M / k), rel=1e-2)
        assert r["x"].max() == pytest.approx(2 * p0 * A / k, rel=1e-2)
    assert periods[4 * V] / periods[V] == pytest.approx(2.0, rel=1e-2)
    with pytest.raises(hydromech.SimulationError, match=r"could not be set: cyl.chamber.V"):
        hydromech.simulate(path, stop_time=0.01, start_values={"cyl.chamber.V": 2 * V})


class _Checked(Component):
    """A part whose check_parameters() reads two of its values when it is built."""
    lo = Param(0.0, "m", "lower")
    hi = Param(1.0, "m", "upper")

    def check_parameters(self):
        if self.params["lo"].value >= self.params["hi"].value:
            raise ModelError("lo must be below hi")


class _BindsChecked(Component):
    top = Param(2.0, "m", "upper of the part")

    def setup(self):
        self.add(_Checked("part", hi=self.top))


def test_a_part_checking_a_bound_value_when_built_says_so():
    with pytest.raises(ModelError, match=r"_Checked 'bc.part': parameter hi is bound to "
                                         r"bc.top, but its check_parameters\(\) reads its "
                                         r"value when it is built; pass hi a number"):
        _BindsChecked("bc")


def test_the_bound_value_is_checked_when_the_system_is_built():
    """The composite's V_0 changed after building (as a fit's bake does) to 0: the
    composite's own range says > 0, the chamber's too; a composite without a range of its
    own is checked against the chamber's declaration at compile, the error naming both."""
    class Loose(BoundCylinder):
        V_0 = Param(V, "m3", "chamber volume, no range of its own")

    s = System("loose")
    cyl = s.add(Loose("cyl"))
    s.compile()
    cyl.params["V_0"].value = 0.0
    with pytest.raises(ModelError, match=r"component 'cyl.chamber': parameter V, bound to "
                                         r"cyl.V_0 \(a parameter of 'cyl'\) = 0 m3 must be > 0"):
        s.compile()


def test_diagnosis_candidates_see_the_composites_parameter_only():
    from hydromech.diagnose.candidates import Context, candidates_for
    s = _bound_cylinder_on_a_mass(True)
    ctx = Context(outputs=["x"], inputs=[], scale={"x": 1e-3}, units={"x": "m"},
                  duration=1.0, dt=1e-3)
    keys = {c.key for c in candidates_for(s, ctx)}
    assert "parameter:cyl.V_0" in keys and "parameter:cyl.chamber.V" not in keys
    assert "parameter:cyl.chamber.E" in keys


def test_a_system_fluid_rebuilds_the_bound_composite_with_its_binding():
    s = System("fluid", fluid=Fluid.iso_vg46())
    cyl = s.add(BoundCylinder("cyl"))
    chamber = s["cyl.chamber"]
    assert chamber.bindings["V"].bound_to is cyl.params["V_0"] and chamber.V is cyl.V_0
    assert chamber.params["E"].value == E              # the explicit value still wins
    assert "cyl.V_0" in {str(p) for p in s.compile().params}


class _Outer(Component):
    """Three levels: the outer's V_0 bound in the middle one's setup, which binds its own
    parameter (itself bound to the outer's) again: the chain ends at the outer's."""
    V_0 = Param(2e-4, "m3", "volume of the innermost chamber", min=0.0, min_inclusive=False)

    def setup(self):
        self.add(_Middle("mid", V_m=self.V_0))


class _Middle(Component):
    V_m = Param(1e-4, "m3", "volume passed on", min=0.0, min_inclusive=False)

    def setup(self):
        self.add(Volume("chamber", V=self.V_m))


def test_a_binding_passes_through_the_levels_and_survives_copy_and_pickle():
    s = System("three")
    outer = s.add(_Outer("o"))
    mid, chamber = outer.children["mid"], outer.children["mid"].children["chamber"]
    assert mid.V_m is outer.V_0 and chamber.V is outer.V_0
    assert chamber.bindings["V"].bound_to is outer.params["V_0"]
    assert {str(p) for p in s.compile().params} == {"o.V_0", "o.mid.chamber.E",
                                                    "o.mid.chamber.p_atm", "o.mid.chamber.p_min"}
    for c in (s.copy("copied"), pickle.loads(pickle.dumps(s))):
        o, ch = c["o"], c["o.mid.chamber"]
        assert ch.bindings["V"].bound_to is o.params["V_0"]   # the copy's own target
        o.params["V_0"].value = 3e-4
    assert outer.params["V_0"].value == 2e-4


# ---- System.copy, editing, fluid ---------------------------------------------------------------
def test_copy_is_independent_and_keeps_the_tree():
    s, _ = station_system()
    c = s.copy("station2")
    assert list(c.components) == list(s.components)
    assert all(c[k] is not s[k] for k in s.components)
    drive = c["st.drive"]
    assert drive.children["cyl"] is c["st.drive.cyl"]
    assert c["st.drive.cyl"]._parent is drive
    assert drive.port is c["st.drive.cyl.chamber"].port
    own = {id(p) for comp in c.components.values() for p in comp.ports.values()}
    assert all(id(a) in own and id(b) in own for a, b in c.connections if a.owner.name)
    # an edit of the copy (a damper put into an inner connection) leaves the original alone
    d = tr.Damper("play_d", d=100.0)
    c.insert(d, "st.drive.cyl.piston.flange", "st.drive.rod.flange")
    assert "play_d" not in s.components
    assert str(s.compile()) != str(c.compile())
    assert str(s.compile()) == str(s.copy().compile())
    # pickled (a study's or a diagnosis' worker process): the same tree, the same model
    p = pickle.loads(pickle.dumps(s))
    assert p["st.drive"].children["cyl"] is p["st.drive.cyl"]
    assert p["st.drive"].port is p["st.drive.cyl.chamber"].port
    assert str(p.compile()) == str(s.compile())


def test_remove_takes_the_tree_and_replace_updates_the_composite():
    s = System("r")
    cyl = s.add(SingleActingCylinder("cyl"))
    m = s.add(tr.Mass("m"))
    s.connect(cyl.flange, m.flange)
    with pytest.raises(ModelError, match=r"'cyl' is still connected"):
        s.remove("cyl")
    with pytest.raises(ModelError, match=r"'cyl.chamber' is a sub-component of 'cyl'"):
        s.remove("cyl.chamber")
    before = s["cyl.chamber"]
    with pytest.raises(ModelError, match=r"'cyl.chamber' is a sub-component of 'cyl': its "
                                         r"replacement must have the same name"):
        s.replace("cyl.chamber", Volume("other"))
    assert s["cyl.chamber"] is before and "other" not in s.components   # nothing changed
    # a sub-component swapped for one of the same name: the composite's view follows
    new = Volume("cyl.chamber", V=2e-4)
    s.replace("cyl.chamber", new)
    assert cyl.children["chamber"] is new and cyl.port is new.port
    assert s._resolve("cyl.port") is new.port
    assert s.compile().params[new.V].value == 2e-4
    s.disconnect(cyl.flange, m.flange)
    s.remove("cyl")
    assert list(s.components) == ["m"] and s.connections == []
    s.add(cyl)                                   # removed, it may be added again
    assert "cyl.piston" in s.components


def test_a_composite_is_replaced_by_another_tree_of_the_same_name():
    """The chamber's volume of a replacement SingleActingCylinder reaches the model, at the
    old one's place in the order of components; the connection through the exposed flange
    and one made directly to a part's port ("cyl.chamber.port") reach the new tree;
    refusals change nothing."""
    s = System("swap")
    src = s.add(PressureSource("src", p=1e6))
    cyl = s.add(SingleActingCylinder("cyl", p0=1e6))
    m = s.add(tr.Mass("m", m=10.0))
    s.connect(src.port, "cyl.chamber.port")
    s.connect(cyl.flange, m.flange)
    s.add_output("p", s["cyl.chamber"].p, "Pa")
    before = str(s.compile())
    with pytest.raises(ModelError, match=r"same name"):
        s.replace("cyl", SingleActingCylinder("ram"))
    with pytest.raises(ModelError, match=r"output p reads cyl\.chamber\.p"):
        s.replace("cyl", _VentedOnly("cyl"))
    assert str(s.compile()) == before and s["cyl"] is cyl
    new = s.replace("cyl", SingleActingCylinder("cyl", V=2e-4, p0=1e6))
    assert list(s.components) == ["src", "cyl", "cyl.chamber", "cyl.piston", "cyl.vent", "m"]
    flat = s.compile()
    assert flat.params[s["cyl.chamber"].V].value == 2e-4
    assert s.connections_of(src.port) == [new.port] and s.connections_of(m.flange) == [new.flange]
    assert cyl._system is None and new._system == "swap"


class _VentedOnly(Component):
    """A piston vented on both sides: no chamber (for the refusal above)."""
    def setup(self):
        piston = self.add(Piston("piston"))
        vent = self.add(Tank("vent"))
        self.connect(piston.port_B, vent.port)
        self.expose("flange", piston.flange)
        self.expose("port", piston.port_A)


def test_a_system_fluid_reaches_the_sub_components():
    oil = Fluid.iso_vg46()
    s = System("f", fluid=oil)
    cyl = s.add(SingleActingCylinder("cyl"))
    assert s["cyl.chamber"].params["E"].value == oil.E
    assert cyl.port is s["cyl.chamber"].port         # rebuilt: the views are the new ones
    # an explicit value still wins
    s2 = System("f2", fluid=oil)
    s2.add(SingleActingCylinder("cyl", E=1e9))
    assert s2["cyl.chamber"].params["E"].value == 1e9
    m = s.add(tr.Mass("m"))
    s.connect(cyl.flange, m.flange)
    s.compile()


def test_a_replacement_takes_the_system_fluid_as_an_added_component_does():
    # a cylinder swapped for one with air must not fall back to the default oil
    oil = Fluid(E=1.0e9, rho=900.0)
    s = System("f", fluid=oil)
    s.add(DoubleActingCylinder("cyl"))
    s.add(tr.Mass("m"))
    s.connect("cyl.flange", "m.flange")
    new = s.replace("cyl", EntrainedAirCylinder("cyl"))
    assert new.params["E"].value == 1.0e9
    assert s.connections_of(new.flange) == [s["m"].flange]    # the rebuilt port is connected
    # an explicit value still wins, as in add()
    s.replace("cyl", EntrainedAirCylinder("cyl", E=1.2e9))
    assert s["cyl"].params["E"].value == 1.2e9


# ---- errors naming the component at fault ------------------------------------------------------
class _Twice(Component):
    def setup(self):
        self.add(tr.Mass("m"))
        self.add(tr.Mass("m"))


class _Foreign(Component):
    def setup(self):
        self.add(tr.Mass("m"))
        self.connect("m.flange", _OUTSIDE.flange)


class _ExposeTwice(Component):
    def setup(self):
        m = self.add(tr.Mass("m"))
        k = self.add(tr.Spring("k"))
        self.expose("flange", m.flange)
        self.expose("flange", k.flange_a)


class _Adopt(Component):
    def setup(self):
        self.add(_OUTSIDE)


class _Steal(Component):
    def setup(self):
        self.add(_DONOR.children["m"])


class _Symbolic(Component):
    """Binds an expression of its parameters: refused (only a parameter itself binds)."""
    A_p = Param(5e-4, "m2", "a parameter of the composite")
    S = Param(0.2, "m", "another")

    def setup(self):
        self.add(Volume("v", V=self.A_p * self.S))


class _Stranger(Component):
    """Passes a parameter of a component outside it: refused."""
    V_own = Param(1e-4, "m3", "a parameter of the composite")

    def setup(self):
        self.add(Volume("v", V=_OUTSIDE.m))


class _WrongUnit(Component):
    V_0 = Param(1e-4, "m3", "chamber volume")

    def setup(self):
        self.add(Volume("v", E=self.V_0))


class _NegativeVolume(Component):
    """A parameter of its own without a range, bound to the Volume's V (> 0)."""
    V_0 = Param(-1e-4, "m3", "chamber volume, no range of its own")

    def setup(self):
        self.add(Volume("v", V=self.V_0))


class _FixedStop(Component):
    """Binds a tunable=False parameter (a HardStop's position, checked when built)."""
    lo = Param(-0.1, "m", "lower stop")

    def setup(self):
        self.add(tr.HardStop("stop", s_min=self.lo))


class _Simple(Component):
    def setup(self):
        m = self.add(tr.Mass("m"))
        self.expose("flange", m.flange)


_OUTSIDE = tr.Mass("outside")
_DONOR = _Simple("donor")


@pytest.mark.parametrize("build,match", [
    (lambda: _Twice("tw"), r"_Twice 'tw': a sub-component named 'm' exists already"),
    (lambda: _Foreign("fo"), r"_Foreign 'fo': cannot connect outside.flange: it is not a port "
                             r"of 'fo' or of one of its sub-components \(m\)"),
    (lambda: _ExposeTwice("ex"), r"_ExposeTwice 'ex': port flange declared twice"),
    (lambda: _Adopt("ad"), r"_Adopt 'ad': 'outside' was built outside its setup\(\)"),
    (lambda: _Steal("st"), r"_Steal 'st': 'donor.m' is already a sub-component of 'donor'"),
    (lambda: _Symbolic("sy"), r"Volume 'sy.v': parameter V = sy.A_p\*sy.S: a parameter takes "
                              r"a number, or one parameter of an enclosing composite.*"
                              r"sy: A_p, S\).*an expression of parameters cannot be bound"),
    (lambda: _Stranger("sr"), r"Volume 'sr.v': parameter V = outside.m: outside.m is not a "
                              r"parameter of an enclosing composite; a parameter takes a "
                              r"number, or one parameter.*sr: V_own"),
    (lambda: Volume("v", V=_OUTSIDE.m), r"Volume 'v': parameter V = outside.m: .*a parameter "
                                        r"takes a number \(it is built outside any "
                                        r"composite's setup\(\)"),
    (lambda: _WrongUnit("wu"), r"Volume 'wu.v': parameter E = wu.V_0: E is in \[Pa\], wu.V_0 "
                               r"in \[m3\]; a bound parameter must have the unit"),
    (lambda: _NegativeVolume("nv"), r"component 'nv.v': parameter V, bound to nv.V_0 \(a "
                                    r"parameter of 'nv'\) = -0.0001 m3 must be > 0"),
    (lambda: _FixedStop("fs"), r"parameter s_min = fs.lo: s_min is declared tunable=False"),
])
def test_errors_name_the_composite(build, match):
    with pytest.raises(ModelError, match=match):
        build()


def test_a_composite_goes_into_one_system_only():
    c = _Simple("c")
    System("one").add(c)
    with pytest.raises(ModelError, match=r"system 'two': composite 'c' is already in "
                                         r"system 'one'"):
        System("two").add(c)
    with pytest.raises(ModelError, match=r"system 'three': 'donor.m' is a sub-component of "
                                         r"'donor'; add 'donor' instead"):
        System("three").add(_DONOR.children["m"])


def test_unknown_inner_and_system_targets_are_named():
    class _Typo(Component):
        def setup(self):
            self.add(tr.Mass("m"))
            self.connect("m.flang", "m.flange")

    with pytest.raises(ModelError, match=r"component 'ty.m' has no port flang; its ports are "
                                         r"flange"):
        _Typo("ty")
    s = System("s")
    s.add(_Simple("c"))
    with pytest.raises(ModelError, match=r"unknown connection target 'c.nope': component 'c' "
                                         r"has ports flange"):
        s.connect("c.nope", "c.flange")
    with pytest.raises(ModelError, match=r"'x.y' is a full name under 'x', which is not a "
                                         r"component"):
        s.add(tr.Mass("x.y"))


class _SpringsInSeries(Component):
    """Two springs of stiffness c in series: c / 2 between the exposed flange_a, flange_b."""
    c = Option(100.0, "N/m", "stiffness of each spring", min=0.0, min_inclusive=False)

    def setup(self):
        k1 = self.add(tr.Spring("k1", c=self.c))
        k2 = self.add(tr.Spring("k2", c=self.c))
        self.connect(k1.flange_b, k2.flange_a)
        self.expose("flange_a", k1.flange_a)
        self.expose("flange_b", k2.flange_b)


def test_a_composite_is_inserted_by_its_exposed_ports():
    s = System("ins")
    g, m = s.add(tr.Fixed("g")), s.add(tr.Mass("m", m=1.0, s0=0.1))
    s.connect(g.flange, m.flange)
    k = s.insert(_SpringsInSeries("k", c=200.0), g.flange, m.flange)
    assert s.connections_of("k.flange_b") == [m.flange]
    assert s.connections_of("k.flange_a") == [g.flange]
    assert k.flange_a is s["k.k1"].flange_a
    assert len(s.compile().states) == 2                 # the mass on the series springs


class _Pusher(Component):
    """A composite with a port of its own: the signal input F [N], passed inside to a Force
    on a Mass; the mass' flange exposed."""

    def setup(self):
        self.F = self.input("F", "N", "push force", nominal=1e3)
        force = self.add(tr.Force("force"))
        body = self.add(tr.Mass("body", m=2.0))
        self.connect(force.flange, body.flange)
        self.connect(self.F, "force.f")              # its own port, to a sub-component's
        self.expose("flange", body.flange)


def test_a_composite_port_of_its_own_carries_a_signal_inside():
    s = System("push")
    s.add(_Pusher("p"))
    F = s.add_input("F_in", "N")
    s.connect(F, "p.F")
    model = s.compile()
    assert str(model.inputs[0]) == "F_in"
    # the body accelerates with F / m: der(p.body.v) = F_in / 2 once the aliases are in
    names = {str(v) for v in model.var_info}
    assert {"p.F", "p.force.f", "p.body.v"} <= names


def test_diagnosis_candidates_name_and_build_on_the_sub_components():
    from hydromech.diagnose.candidates import Context, candidates_for
    s = _cylinder_on_a_mass(True)
    ctx = Context(outputs=["x"], inputs=[], scale={"x": 1e-3}, units={"x": "m"},
                  duration=1.0, dt=1e-3)
    found = {c.key: c for c in candidates_for(s, ctx)}
    assert {"parameter:cyl.chamber.V", "parameter:cyl.chamber.E",
            "friction:cyl.piston"} <= set(found)
    built = found["friction:cyl.piston"].build(s)      # a friction put on the piston's rod
    assert built is not s and "friction_cyl_piston" in built.components
    assert len(built.compile().states) == len(s.compile().states)


def _period(run):
    """The oscillation's period [s]: mean spacing of the upward crossings of the mean."""
    t, x = run["time"], run["x"]
    mid = x - 0.5 * (x.max() + x.min())
    return float(np.mean(np.diff(t[1:][(mid[:-1] < 0) & (mid[1:] >= 0)])))


def test_a_study_varies_a_sub_component_parameter_by_its_full_name(station_fmu):
    """The rod mass as a study variable by its full name: the period of the oil column's
    oscillation grows as sqrt(m) (2 pi sqrt(m / k))."""
    from hydromech import study
    table = study.run(station_fmu, study.grid({"st.drive.rod.m": [10.0, 40.0]}),
                      {"period": _period}, stop_time=1.0, output_interval=1e-4, output=["x"],
                      start_values={"supply.p": 0.0, "st.drive.cyl.chamber.p": 5e4,
                                    "st.feed.R": 1e15}, backend="serial")
    periods = list(table["period"])
    for m, T in zip((10.0, 40.0), periods):
        assert T == pytest.approx(2 * math.pi * math.sqrt(m / K_HYD), rel=1e-2)
