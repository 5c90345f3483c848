"""Option: the build-time options of a component (start values, switches, data tables),
declared beside the parameters."""
import copy
import importlib
import inspect
import os
import pickle
import sys

import numpy as np
import pytest

import hydromech.components as lib
from hydromech.components import hydraulic as hy
from hydromech.components import line as ln
from hydromech.components import power_unit as pu
from hydromech.components import signal as sg
from hydromech.components import structure as st
from hydromech.components import translational as tr
from hydromech.core import REQUIRED, Component, ModelError, Option, Param, System


class Base(Component):
    """A test component: one parameter, three options."""
    k = Param(1.0, "N/m", "stiffness", min=0.0)
    x0 = Option(0.0, "m", "start position", min=-1.0, max=1.0)
    law = Option("linear", description="the law", choices=("linear", "cubic"))
    table = Option(None, "", "optional data", validate=lambda v: np.asarray(v, dtype=float))
    positional_args = ("x0",)

    def setup(self):
        self.x = self.variable("x", "m", start=self.x0)


class Child(Base):
    x0 = Option(0.5, "m", "start position, moved", min=0.0, max=1.0)     # override
    law = None                                                             # removed
    exact = Option(False, description="a new switch")


def test_defaults_are_plain_attributes_and_start_values():
    b = Base("b")
    assert (b.x0, b.law, b.table) == (0.0, "linear", None)
    assert b.vars["x"].start == 0.0
    assert b.option_values() == {"x0": 0.0, "law": "linear", "table": None}
    m = tr.Mass("m")
    assert (m.s0, m.v0) == (0.0, 0.0)
    line = ln.Line("l")
    assert (line.n, line.ends, line.friction, line.p0, line.q0) == (4, "a_v_b", "blasius", 0, 0)
    assert pu.Accumulator("acc").V_f0 is None


def test_keywords_and_positional_arguments_set_options():
    b = Base("b", 0.25, law="cubic", table=[1, 2], k=3.0)
    assert b.x0 == 0.25 and b.law == "cubic" and b.params["k"].value == 3.0
    assert b.table.dtype == float and list(b.table) == [1.0, 2.0]
    assert b.vars["x"].start == 0.25
    m = tr.Mass("m", 0.1, -0.2, m=2.0)                  # Mass(name, s0, v0), as before
    assert (m.s0, m.v0) == (0.1, -0.2) and m.vars["s"].start == 0.1
    tp = sg.TablePlayback("tp", [0.0, 1.0], [2.0, 3.0], "hold")
    assert tp.kind == "hold" and np.array_equal(tp.values, [2.0, 3.0])
    assert isinstance(ln.Line("l", n=np.int64(3)).n, int)
    assert ln.Line("l", n=3.0).n == 3
    with pytest.raises(ModelError, match=r"Base 'b': takes 1 positional argument\(s\) after "
                                         r"the name \(x0\), got 2"):
        Base("b", 0.1, "cubic")
    with pytest.raises(ModelError, match=r"Mass 'm': s0 given both positionally and as a "
                                         "keyword"):
        tr.Mass("m", 0.1, s0=0.2)


def test_inheritance_override_and_removal():
    assert list(Base.options()) == ["x0", "law", "table"]
    assert list(Child.options()) == ["x0", "table", "exact"]
    c = Child("c")
    assert c.x0 == 0.5 and c.exact is False
    with pytest.raises(ModelError, match=r"Child 'c': option x0 = -0.5 m must be >= 0"):
        Child("c", x0=-0.5)
    with pytest.raises(ModelError, match=r"Child 'c': unknown parameter\(s\)/option\(s\) law"):
        Child("c", law="cubic")
    # the library: controllers inherit error_input, the beam overrides n_modes and derives M, K
    assert sg.PID.options()["error_input"] is sg.ThesisController.options()["error_input"]
    assert st.ModalStructure.options()["n_modes"].required
    assert st.EulerBernoulliBeam.options()["n_modes"].default == 4
    assert "M" not in st.EulerBernoulliBeam.options()
    assert st.EulerBernoulliBeam("beam", n_el=4, n_modes=2).M.shape == (8, 8)


def test_unknown_keyword_names_the_class_its_parameters_and_options():
    with pytest.raises(ModelError, match=r"Mass 'm': unknown parameter\(s\)/option\(s\) s00; "
                                         r"its parameters are m; its options are s0, v0"):
        tr.Mass("m", s00=1.0)
    with pytest.raises(ModelError, match=r"Spring 'k': unknown .* its options are none"):
        tr.Spring("k", exact=True)


@pytest.mark.parametrize("build, match", [
    (lambda: ln.Line("l", n=0), r"Line 'l': option n = 0 must be >= 1"),
    (lambda: ln.Line("l", n=2.5), r"Line 'l': option n = 2.5 must be a whole number >= 1"),
    (lambda: sg.TransportDelay("d", order=11), r"TransportDelay 'd': option order = 11 must "
                                               r"be <= 10"),
    (lambda: Base("b", x0=2.0), r"Base 'b': option x0 = 2 m must be <= 1"),
    (lambda: Base("b", x0=float("nan")), r"Base 'b': option x0 = nan must be finite"),
    (lambda: Base("b", x0="0"), r"Base 'b': option x0 = '0' must be a number >= -1 and <= 1"),
    (lambda: pu.Pump("p", drive="belt"), r"Pump 'p': option drive = 'belt' must be one of "
                                         r"'signal', 'flange'"),
    (lambda: ln.Line("l", friction="turbulent"), r"Line 'l': option friction = 'turbulent' "
                                                 r"must be one of 'blasius', 'laminar'"),
    (lambda: tr.PositionSource("ps", exact="yes"), r"PositionSource 'ps': option exact = "
                                                   r"'yes' must be true or false"),
    (lambda: sg.TablePlayback("tp"), r"TablePlayback 'tp': option times \(sample times .*\) "
                                     r"must be given"),
    (lambda: sg.FatigueProfile("fp", []), r"FatigueProfile 'fp': option loads = \[\]: give "
                                          r"at least one condition load"),
    (lambda: Base("b", table=["a"]), r"Base 'b': option table = \['a'\]: could not convert"),
    (lambda: pu.Accumulator("acc", V_f0=1e-3, p0=1e7), r"accumulator 'acc': give V_f0 or p0"),
])
def test_bad_values_name_component_option_and_the_allowed_values(build, match):
    with pytest.raises(ModelError, match=match):
        build()


def _rig():
    s = System("opts")
    s.add(ln.Line("line", n=3, ends="a_vb", p0=50e5, L=1.5))
    s.add(sg.TablePlayback("tp", [0.0, 0.5, 1.0], [0.0, 1.0, 0.0], kind="hold"))
    s.add(tr.PositionSource("ps", exact=True))
    s.add(tr.Play("play", damping_pulls=False))
    s.add(st.EulerBernoulliBeam("beam", n_el=4, n_modes=2, m_basis=1.0, per_mode_zeta=True,
                                zeta_2=0.03))
    s.add(hy.DoubleActingCylinder("cyl", p_A0=1e6, p_B0=2e6))
    return s


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], np.ndarray):
            assert np.array_equal(a[k], b[k]), k
        else:
            assert a[k] == b[k], k


@pytest.mark.parametrize("how", ["copy", "deepcopy", "pickle"])
def test_copy_and_pickle_keep_the_options(how):
    s = _rig()
    t = {"copy": lambda: s.copy("other"), "deepcopy": lambda: copy.deepcopy(s),
         "pickle": lambda: pickle.loads(pickle.dumps(s))}[how]()
    for name, comp in s.components.items():
        other = t[name]
        assert other is not comp and type(other) is type(comp)
        _same(comp.option_values(), other.option_values())
        assert {k: v.start for k, v in comp.vars.items()} == \
            {k: v.start for k, v in other.vars.items()}
    assert t["beam"].params["zeta_2"].value == 0.03
    assert np.array_equal(t["beam"].M, s["beam"].M)


def test_option_values_rebuild_the_component():
    for comp in _rig().components.values():
        values = {k: p.value for k, p in comp.params.items()}
        again = type(comp)(comp.name, **comp.option_values(), **values)
        _same(comp.option_values(), again.option_values())
        assert [str(e) for e in again.equations()] == [str(e) for e in comp.equations()]


def test_required_default_pickles_as_the_same_object():
    assert pickle.loads(pickle.dumps(REQUIRED)) is REQUIRED
    assert copy.deepcopy(sg.TablePlayback.options()["times"]).required


def test_options_table_lists_units_defaults_and_descriptions():
    opts = tr.Mass.options()
    assert list(opts) == ["s0", "v0"]
    assert (opts["s0"].unit, opts["s0"].default, opts["v0"].unit) == ("m", 0.0, "m/s")
    assert "initial position" in opts["s0"].description
    table = ln.Line.options_table().splitlines()
    assert table[0].split() == ["name", "default", "unit", "allowed", "description"]
    row = next(r for r in table if r.startswith("ends "))
    assert "'a_v_b'" in row and "one of 'a_v_b', 'av_vb', 'a_vb', 'av_b'" in row
    row = next(r for r in table if r.startswith("p0 "))
    assert " Pa " in row and "start pressure of every volume" in row
    assert sg.TablePlayback.options()["times"].allowed() == "see the description"
    assert "REQUIRED" in sg.TablePlayback.options_table()


def test_signature_shows_the_options():
    sig = inspect.signature(tr.Mass)
    assert list(sig.parameters) == ["name", "s0", "v0", "parameters"]
    assert sig.parameters["s0"].default == 0.0
    sig = inspect.signature(sg.TablePlayback)
    assert sig.parameters["times"].default is inspect.Parameter.empty
    assert list(inspect.signature(Child).parameters) == ["name", "x0", "table", "exact",
                                                         "parameters"]


def test_bad_declarations_are_refused_when_the_class_is_made():
    with pytest.raises(ModelError, match=r"Pos: positional_args names 'z', which is neither "
                                         "a parameter nor an option"):
        type("Pos", (Component,), {"positional_args": ("z",)})
    with pytest.raises(ModelError, match=r"Option kind"):
        Option(0, kind=list)


def test_param_and_option_of_one_name_are_refused():
    with pytest.raises(ModelError, match=r"declared both as Param and as Option"):
        type("Both", (Base,), {"k": Option(1.0, description="k")})


def _library_classes():
    out = []
    for short in lib.__all__:
        mod = importlib.import_module(f"hydromech.components.{short}")
        out += [pytest.param(c, id=f"{short}.{n}") for n, c in vars(mod).items()
                if inspect.isclass(c) and issubclass(c, Component) and
                c.__module__ == mod.__name__]
    return out


@pytest.mark.parametrize("cls", _library_classes())
def test_every_library_option_is_documented(cls):
    for name, opt in cls.options().items():
        assert opt.name == name
        assert opt.description.strip(), f"{cls.__name__}.{name} has no description"
        assert isinstance(opt.unit, str) and opt.allowed()
        if not opt.required and opt.validate is None and opt.default is not None:
            # a declared default is itself a valid value
            assert opt.convert(opt.default, f"{cls.__name__}.{name}") == opt.default


def test_the_component_reference_has_an_options_table():
    pytest.importorskip("sphinx")
    ext = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "_ext")
    sys.path.insert(0, ext)
    try:
        hm = importlib.import_module("hm_components")
    finally:
        sys.path.remove(ext)
    text = hm.page("line", ln.Line)
    assert "Constructor: ``Line(name: str, n=4, ends='a_v_b'" in text
    options = text[text.index(".. rubric:: Options"):text.index(".. rubric:: Variables")]
    assert "``ends``" in options and "one of 'a_v_b'" in options and "Pa" in options
    text = hm.page("translational", tr.Spring)
    assert ".. rubric:: Options\n\n(none)" in text
