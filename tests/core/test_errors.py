"""Bad models give a ModelError at build time that names the component and variable at fault."""
import pytest
import sympy as sp
from sympy import Eq

from hydromech import Component, ModelError, System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import translational as tr


def test_negative_mass_is_rejected_naming_component_and_parameter():
    with pytest.raises(ModelError, match=r"'m'.*parameter m = -2 kg must be > 0"):
        tr.Mass("m", m=-2.0)


def test_negative_volume_is_rejected():
    with pytest.raises(ModelError, match=r"'va'.*parameter V = -0.0001 m3 must be > 0"):
        hy.Volume("va", V=-1e-4)


def test_unknown_parameter_is_rejected():
    with pytest.raises(ModelError, match=r"unknown parameter.*mass"):
        tr.Mass("m", mass=1.0)


def test_unknown_connection_target_names_the_port_and_alternatives():
    s = System("x")
    s.add(tr.Mass("m"))
    s.add(tr.Spring("k"))
    with pytest.raises(ModelError, match=r"unknown connection target 'k.flange_c'.*flange_a, flange_b"):
        s.connect("m.flange", "k.flange_c")
    with pytest.raises(ModelError, match=r"no component 'q'"):
        s.connect("q.flange", "k.flange_a")


def test_connector_of_a_component_not_added():
    s = System("x")
    m = s.add(tr.Mass("m"))
    k = tr.Spring("k")
    with pytest.raises(ModelError, match=r"component 'k', which was not added"):
        s.connect(m.flange, k.flange_a)


def test_incompatible_domains():
    s = System("x")
    m = s.add(tr.Mass("m"))
    v = s.add(hy.Volume("v"))
    with pytest.raises(ModelError, match=r"m.flange \(translational\) to v.port \(hydraulic\)"):
        s.connect(m.flange, v.port)


def test_unconnected_signal_input():
    s = System("x")
    s.add(sg.Gain("g"))
    with pytest.raises(ModelError, match=r"g.u is not connected to any output"):
        s.compile()


def test_two_outputs_on_one_signal():
    s = System("x")
    a = s.add(sg.Constant("a"))
    b = s.add(sg.Constant("b"))
    g = s.add(sg.Gain("g"))
    s.connect(g.u, a.y, b.y)
    with pytest.raises(ModelError, match=r"connected together"):
        s.compile()


class Free(Component):
    """A body with a position but no equation for its force: under-determined."""
    def setup(self):
        self.x = self.variable("x", "m")
        self.y = self.variable("y", "m/s")

    def equations(self):
        return [Eq(self.der(self.x), self.y)]


class Twice(Component):
    def setup(self):
        self.x = self.variable("x", "1")        # dimensionless: it equals numbers

    def equations(self):
        return [Eq(self.x, 1.0), Eq(2 * self.x, 3.0)]


def test_underdetermined_system_names_the_free_variable():
    s = System("u")
    s.add(Free("fr"))
    with pytest.raises(ModelError, match=r"under-determined: 1 equations for 2 unknowns.*fr\."):
        s.compile()


def test_overdetermined_system_names_the_excess_equation():
    s = System("o")
    s.add(Twice("tw"))
    with pytest.raises(ModelError, match=r"over-determined: equation 2\*tw.x - 3.0 = 0 \[tw eq 2\] contradicts"):
        s.compile()


def test_unknown_symbol_in_equation():
    class Bad(Component):
        def setup(self):
            self.x = self.variable("x")

        def equations(self):
            return [Eq(self.x, sp.Symbol("nowhere"))]
    s = System("b")
    s.add(Bad("bad"))
    with pytest.raises(ModelError, match=r"component 'bad'.*unknown symbol 'nowhere'"):
        s.compile()


def test_duplicate_component_name():
    s = System("d")
    s.add(tr.Mass("m"))
    with pytest.raises(ModelError, match="already exists"):
        s.add(tr.Mass("m"))
