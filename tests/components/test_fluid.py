"""The fluid record (components/fluid.py): one Fluid given to a System or a component sets the
rho / E / nu / air of every hydraulic component; explicit values win; entrained air on any
Volume through the one air-oil law; the deprecated Cd spelling."""
import math
import warnings

import numpy as np
import pytest
import sympy as sp

from hydromech import ModelError, System
from hydromech.components import hydraulic as hy
from hydromech.components import line as li
from hydromech.components import power_unit as pu
from hydromech.components import translational as tr
from hydromech.components import valves as va
from hydromech.components.fluid import HLP46, RIG_OIL, Fluid, entrained_air_bulk_modulus
from component_helpers import evaluate, value

OIL = Fluid(rho=880.0, E=1.5e9, nu=40e-6, name="test oil")


def test_defaults_are_the_rig_oil_so_nothing_moves():
    assert (RIG_OIL.rho, RIG_OIL.E, RIG_OIL.nu, RIG_OIL.air_fraction) == (855.6, 1.295e9,
                                                                          21.36e-6, 0.0)
    assert hy.Orifice("o").params["rho"].value == RIG_OIL.rho
    assert hy.Volume("v").params["E"].value == RIG_OIL.E
    assert li.Line("l").params["nu"].value == RIG_OIL.nu
    assert HLP46.nu == 46e-6


def test_a_fluid_given_once_to_the_system_reaches_every_hydraulic_component():
    s = System("circuit", fluid=OIL)
    comps = [s.add(c) for c in (
        hy.Orifice("o"), hy.VariableOrifice("vo"), hy.Volume("v"),
        hy.DoubleActingCylinder("cyl"), hy.EntrainedAirCylinder("eac"),
        hy.ServoValve4Way("valve"), va.DirectionalValve43("dv"),
        va.PressureReducingValve("prv"), pu.CheckValve("cv"), li.Line("line"),
        va.DatasheetServoValve("dsv", Q_N=10e-3 / 60, dp_N=70e5, f_90=80.0))]
    for c in comps:
        for key, field in type(c).fluid_fields.items():
            got = c.params[key].value if key in c.params else getattr(c, key)
            assert got == getattr(OIL, field), (c.name, key)
    # the datasheet valve derives its land area from the system's density
    assert s["dsv"].params["A_port"].value == pytest.approx(
        va.land_area(10e-3 / 60, 70e5, rho=OIL.rho), rel=1e-12)
    # a component of another domain is untouched, and still connects
    m = s.add(tr.Mass("m"))
    s.connect(s["cyl"].flange, m.flange)


def test_explicit_values_win_over_the_component_fluid_and_the_system_fluid():
    s = System("circuit", fluid=OIL)
    own = Fluid(rho=900.0, E=1.1e9, name="own")
    o = s.add(hy.Orifice("o", rho=850.0))                  # keyword beats the system
    v = s.add(hy.Volume("v", 2e5, E=1.2e9, V=2e-4))         # keyword beats the system
    c = s.add(hy.DoubleActingCylinder("c", fluid=own))     # own fluid beats the system
    c2 = s.add(hy.DoubleActingCylinder("c2", fluid=own, E=1.0e9))   # keyword beats own
    assert o.params["rho"].value == 850.0
    assert (v.params["E"].value, v.params["V"].value, v.vars["p"].start) == (1.2e9, 2e-4, 2e5)
    assert c.params["E"].value == 1.1e9
    assert c2.params["E"].value == 1.0e9
    assert hy.Orifice("o", fluid=own).params["rho"].value == 900.0


def test_bad_fluid_values_name_the_field():
    with pytest.raises(ModelError, match="rho = -1 must be > 0"):
        Fluid(rho=-1.0)
    with pytest.raises(ModelError, match="air_fraction = 1 must be >= 0 and < 1"):
        Fluid(air_fraction=1.0)
    with pytest.raises(ModelError, match="air_fraction"):
        Fluid(air_fraction=1.5)
    with pytest.raises(ModelError, match="'hot oil': E"):
        Fluid(E=0.0, name="hot oil")
    with pytest.raises(ModelError, match="nu"):
        Fluid(nu=float("nan"))
    with pytest.raises(ModelError, match="fluid"):
        hy.Orifice("o", fluid="oil")
    with pytest.raises(ModelError, match="fluid"):
        System("s", fluid=855.6)


def volume_stiffness(vol, p):
    """E_eff [Pa] of a Volume at pressure p from its own equation: dp/dt V / q."""
    n = vol.name
    k = evaluate(vol, {f"{n}.p": p, f"{n}.port.q": 1e-6})
    return value(k, f"der({n}.p)") * vol.params["V"].value / 1e-6


@pytest.mark.parametrize("p", [-0.9e5, 0.0, 5e5, 50e5, 200e5])
def test_volume_with_air_matches_the_closed_form_and_the_entrained_air_cylinder(p):
    alpha, n, E = 0.01, 1.2, 1.4e9
    v = hy.Volume("v", fluid=Fluid(E=E, air_fraction=alpha, n_poly=n))
    P = max(p + 101325.0, 1e3)
    a = alpha * (101325.0 / P) ** (1 / n)
    exact = E * (1 + a) / (1 + a * E / (n * P))
    assert volume_stiffness(v, p) == pytest.approx(exact, rel=1e-10)
    assert float(entrained_air_bulk_modulus(E, p, alpha, n, 101325.0, 1e3)) == \
        pytest.approx(exact, rel=1e-12)
    # the chamber of an EntrainedAirCylinder (its tunable parameters) at the same pressure
    eac = hy.EntrainedAirCylinder("eac", E=E, air_fraction=alpha, n_poly=n)
    subs = {info.symbol: info.value for info in eac.params.values()}
    assert float(eac.bulk_modulus(p).xreplace(subs)) == pytest.approx(exact, rel=1e-12)
    # and a DoubleActingCylinder given the fluid uses the same law
    cyl = hy.DoubleActingCylinder("cyl", fluid=Fluid(E=E, air_fraction=alpha, n_poly=n))
    subs = {info.symbol: info.value for info in cyl.params.values()}
    assert float(sp.sympify(cyl.bulk_modulus(p)).xreplace(subs)) == pytest.approx(exact,
                                                                                rel=1e-12)


def test_volume_without_air_keeps_the_equation_of_today():
    v = hy.Volume("v")
    assert v.bulk_modulus(v.p) is v.E
    assert volume_stiffness(v, 50e5) == pytest.approx(1.295e9, rel=1e-12)


def test_the_deprecated_spelling_Cd_warns_and_still_works():
    with pytest.warns(DeprecationWarning, match="Cd is deprecated; write C_d"):
        o = hy.Orifice("o", area=2e-6, Cd=0.6)
    assert o.params["C_d"].value == 0.6
    with pytest.warns(DeprecationWarning):
        vo = hy.VariableOrifice("vo", Cd=0.65)
    assert vo.params["C_d"].value == 0.65
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert hy.Orifice("o", C_d=0.7).params["C_d"].value == 0.7
    with pytest.raises(ModelError, match="give C_d only"), pytest.warns(DeprecationWarning):
        hy.Orifice("o", Cd=0.6, C_d=0.6)


def oil_column(E):
    """A mass on a cylinder whose ports are joined by a (nearly blocking) laminar resistance:
    the oil-column mode, w^2 = 2 E A_p^2 / (V_0 m) at the centre."""
    s = System("column", fluid=Fluid(E=E))
    cyl = s.add(hy.DoubleActingCylinder("cyl", p_A0=100e5, p_B0=100e5))
    r = s.add(hy.LaminarResistance("r", R=1e16))
    m = s.add(tr.Mass("m", m=20.0))
    s.connect(cyl.port_A, r.port_a)
    s.connect(cyl.port_B, r.port_b)
    s.connect(cyl.flange, m.flange)
    s.add_output("x", m.flange.s, unit="m")
    return s


def test_the_fluid_bulk_modulus_shifts_the_oil_column_frequency_as_sqrt_E():
    from hydromech.analysis import linearise
    f = {}
    for E in (1.0e9, 1.6e9):
        freqs, _ = linearise(oil_column(E)).eig(oscillatory_only=True)
        f[E] = max(freqs)
        A_p, V_0 = 5.497e-4, 1.37e-4
        assert f[E] == pytest.approx(math.sqrt(2 * E * A_p**2 / (V_0 * 20.0)) / (2 * math.pi),
                                     rel=1e-6)
    assert f[1.6e9] / f[1.0e9] == pytest.approx(np.sqrt(1.6), rel=1e-6)


def test_a_circuit_whose_fluid_carries_air_compiles_and_charges_as_the_parametric_volume(
        tmp_path):
    """Air given once with the Fluid (build-time) reaches the Volume's equation, passes the
    unit check (its pressures in Pa: before, p + 101325.0 mixed a pressure with a bare
    number and every such circuit failed to compile) and charges through a line exactly as
    an EntrainedAirVolume with the same values as parameters."""
    import hydromech

    def circuit(name, vol):
        s = System(name, fluid=Fluid(E=1.4e9, air_fraction=0.02, n_poly=1.2))
        src = s.add(hy.PressureSource("src", p=50e5))
        line = s.add(hy.LaminarResistance("line", R=1e11))
        v = s.add(vol)
        s.connect(src.port, line.port_a)
        s.connect(line.port_b, v.port)
        s.add_output("p", v.p, unit="Pa")
        return s.export_fmu(tmp_path / f"{name}.fmu")

    built = circuit("build_time", hy.Volume("vol", V=1e-4))
    param = circuit("parametric", hy.EntrainedAirVolume("vol", V=1e-4))
    opts = dict(stop_time=0.1, output=["p"], output_interval=1e-3, tolerance=1e-10)
    a, b = hydromech.simulate(built, **opts), hydromech.simulate(param, **opts)
    assert a["p"][50] > 1e5
    assert np.max(np.abs(a["p"] - b["p"])) < 1e-6 * 50e5
