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
from hydromech.components.hydraulic import (LaminarResistance, Piston, PressureSource,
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
def _cylinder_on_a_mass(hierarchical: bool) -> System:
    """The supply feeds the cylinder through a laminar resistance; a mass on the rod.  The
    flat version names its parts cyl_chamber, ...: the same order as cyl.chamber, ..."""
    s = System("sac")
    src = s.add(PressureSource("supply", p=1e6))
    feed = s.add(LaminarResistance("feed", R=1e10))
    m = s.add(tr.Mass("m", m=M))
    s.connect(src.port, feed.port_a)
    if hierarchical:
        cyl = s.add(SingleActingCylinder("cyl", A=A, V=V, E=E))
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
    V_total = Param(1e-4, "m3", "a parameter of the composite")

    def setup(self):
        self.add(Volume("v", V=self.V_total))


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
    (lambda: _Symbolic("sy"), r"Volume 'sy.v': parameter V = sy.V_total: a parameter takes "
                              r"a number.*Options of the composite"),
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
