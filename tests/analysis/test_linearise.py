"""linearise: A, B, C, D of exported FMUs against the closed forms of the models."""
import numpy as np
import pytest

from hydromech import System
from hydromech.analysis import linearise
from hydromech.components import hydraulic as hy
from hydromech.components import translational as tr

M, C, D = 2.0, 800.0, 4.0


def forced_msd():
    """Mass on a spring and a damper to ground, pushed by the input force F [N]."""
    s = System("msd")
    m = s.add(tr.Mass("m", m=M))
    k = s.add(tr.Spring("k", c=C))
    d = s.add(tr.Damper("d", d=D))
    fx = s.add(tr.Fixed("fx"))
    f = s.add(tr.Force("f"))
    u = s.add_input("F", unit="N")
    s.connect(u, f.f)
    s.connect(m.flange, k.flange_b, d.flange_b, f.flange)
    s.connect(fx.flange, k.flange_a, d.flange_a)
    s.add_output("x", m.s, unit="m")
    return s


def oil_column(A=5.497e-4, V=1.37e-4, E=1.295e9, m=10.0):
    """Mass on a piston between two closed oil volumes (RIG_SPEC nominal values)."""
    s = System("column")
    mass = s.add(tr.Mass("m", m=m))
    p = s.add(hy.Piston("p", A=A))
    va = s.add(hy.Volume("va", V=V, E=E, p0=105e5))
    vb = s.add(hy.Volume("vb", V=V, E=E, p0=105e5))
    s.connect(p.port_A, va.port)
    s.connect(p.port_B, vb.port)
    s.connect(p.flange, mass.flange)
    s.add_output("x", mass.s, unit="m")
    return s


def filled_volume(p_s=100e5, area=2e-6, V=1e-4, E=1.295e9):
    """A volume filled from a pressure source through a turbulent orifice."""
    s = System("fill")
    ps = s.add(hy.PressureSource("ps", p=p_s))
    o = s.add(hy.Orifice("o", area=area))
    v = s.add(hy.Volume("v", V=V, E=E, p0=0.0))
    s.connect(ps.port, o.port_a)
    s.connect(o.port_b, v.port)
    s.add_output("p", v.p, unit="Pa")
    return s


def mass_on_friction(m=10.0):
    """Mass sliding on Stribeck friction (RIG_SPEC nominal values) under the input force F."""
    s = System("slider")
    mass = s.add(tr.Mass("m", m=m))
    fr = s.add(tr.StribeckFriction("fr"))
    fx = s.add(tr.Fixed("fx"))
    f = s.add(tr.Force("f"))
    u = s.add_input("F", unit="N")
    s.connect(u, f.f)
    s.connect(fx.flange, fr.flange_a)
    s.connect(fr.flange_b, mass.flange, f.flange)
    s.add_output("v", mass.v, unit="m/s")
    return s


@pytest.fixture(scope="module")
def msd_fmu(tmp_path_factory):
    return forced_msd().export_fmu(tmp_path_factory.mktemp("msd") / "msd.fmu")


@pytest.fixture(scope="module")
def column_fmu(tmp_path_factory):
    return oil_column().export_fmu(tmp_path_factory.mktemp("column") / "column.fmu")


@pytest.fixture(scope="module")
def fill_fmu(tmp_path_factory):
    return filled_volume().export_fmu(tmp_path_factory.mktemp("fill") / "fill.fmu")


@pytest.fixture(scope="module")
def slider_fmu(tmp_path_factory):
    return mass_on_friction().export_fmu(tmp_path_factory.mktemp("slider") / "slider.fmu")


def test_mass_spring_damper_modes_match_closed_form(msd_fmu):
    lin = linearise(msd_fmu)
    assert lin.input_names == ["F"] and lin.output_names == ["x"]
    f, zeta = lin.eig()
    w0 = np.sqrt(C / M)
    assert f == pytest.approx([w0 / (2 * np.pi)], rel=1e-12)
    assert zeta == pytest.approx([D / (2 * np.sqrt(C * M))], rel=1e-12)
    lam = np.sort_complex(np.linalg.eigvals(lin.A))
    z = D / (2 * np.sqrt(C * M))
    exact = np.sort_complex(np.array([-z * w0 - 1j * w0 * np.sqrt(1 - z**2),
                                      -z * w0 + 1j * w0 * np.sqrt(1 - z**2)]))
    np.testing.assert_allclose(lam, exact, rtol=1e-12)


def test_force_to_position_response_is_one_over_m_s2_plus_d_s_plus_c(msd_fmu):
    lin = linearise(msd_fmu, inputs=["F"], outputs=["x"])
    f = np.logspace(-1, 2, 200)
    s = 2j * np.pi * f
    np.testing.assert_allclose(lin.freqresp(f, "F", "x"), 1 / (M * s**2 + D * s + C), rtol=1e-10)
    assert lin.methods["x"] == "jacobian"


def test_a_parameter_start_value_moves_the_eigenfrequency(msd_fmu):
    # four times the mass: half the frequency, half the damping ratio
    f, zeta = linearise(msd_fmu, start_values={"m.m": 4 * M}).eig()
    assert f == pytest.approx([np.sqrt(C / (4 * M)) / (2 * np.pi)], rel=1e-12)
    assert zeta == pytest.approx([D / (2 * np.sqrt(C * 4 * M))], rel=1e-12)


def test_local_variables_as_outputs_give_their_physical_rows(msd_fmu):
    # spring force k.f = c s; acceleration m.a = (F - c s - d v) / m
    lin = linearise(msd_fmu, outputs=["k.f", "m.a", "m.s"])
    i_s, i_v = lin.state_names.index("m.s"), lin.state_names.index("m.v")
    row = lambda name: lin.C[lin.output_names.index(name)]            # noqa: E731
    assert row("k.f")[i_s] == pytest.approx(C, rel=1e-6) and abs(row("k.f")[i_v]) < 1e-6 * C
    assert row("m.a")[i_s] == pytest.approx(-C / M, rel=1e-6)
    assert row("m.a")[i_v] == pytest.approx(-D / M, rel=1e-6)
    assert lin.D[lin.output_names.index("m.a"), 0] == pytest.approx(1 / M, rel=1e-6)
    assert lin.methods["m.s"] == "state" and lin.methods["k.f"] in ("jacobian", "fd")


def test_finite_differences_confirm_the_analytic_jacobian(msd_fmu):
    exact = linearise(msd_fmu)
    fd = linearise(msd_fmu, method="fd")
    for a, b in ((exact.A, fd.A), (exact.B, fd.B), (exact.C, fd.C), (exact.D, fd.D)):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9 * np.max(np.abs(a)))


@pytest.mark.slow
def test_a_system_is_exported_and_linearised_directly():
    lin = linearise(forced_msd())
    assert lin.eig()[0] == pytest.approx([np.sqrt(C / M) / (2 * np.pi)], rel=1e-12)


@pytest.mark.parametrize("V,m,f_expected", [(1.37e-4, 10.0, 120.3), (1.0581e-4, 11.086, 130.0)])
def test_oil_column_eigenfrequency_matches_rig_spec(column_fmu, V, m, f_expected):
    # two volumes V behind a piston of area A carrying mass m: w^2 = 2 E A^2 / (V m)
    # (RIG_SPEC section 4: 120 Hz nominal, 130 Hz updated)
    lin = linearise(column_fmu, start_values={"va.V": V, "vb.V": V, "m.m": m})
    f, zeta = lin.eig(oscillatory_only=True)
    w = np.sqrt(2 * 1.295e9 * 5.497e-4**2 / (V * m))
    assert f == pytest.approx([w / (2 * np.pi)], rel=1e-10)
    assert f[0] == pytest.approx(f_expected, abs=0.1)
    assert zeta == pytest.approx([0.0], abs=1e-12)


@pytest.mark.parametrize("p", [20e5, 60e5, 99e5])
def test_orifice_filling_is_linearised_at_the_given_pressure(fill_fmu, p):
    # p' = E/V q(p_s - p), q(dp) = Cd A sqrt(2/rho) dp (dp^2 + l^2)^(-1/4), so
    # dq/ddp = Cd A sqrt(2/rho) (dp^2/2 + l^2) (dp^2 + l^2)^(-5/4) and d p'/dp = -E/V dq/ddp
    p_s, area, V, E, Cd, rho, l = 100e5, 2e-6, 1e-4, 1.295e9, 0.611, 855.6, 1e3
    lin = linearise(fill_fmu, outputs=["p", "o.q"], states={"v.p": p})
    dp = p_s - p
    dq = Cd * area * np.sqrt(2 / rho) * (dp**2 / 2 + l**2) * (dp**2 + l**2) ** -1.25
    assert lin.x0 == pytest.approx([p])
    assert lin.y0[0] == pytest.approx(p)
    assert lin.A[0, 0] == pytest.approx(-E / V * dq, rel=1e-9)
    assert lin.C[1, 0] == pytest.approx(-dq, rel=1e-5)          # o.q is a local variable


@pytest.mark.parametrize("v", [0.5, 0.01, -0.01, 5e-5])
def test_friction_slope_at_the_operating_speed_sets_the_velocity_pole(slider_fmu, v):
    # m v' = F - F_fric(v): d v'/dv = -F_fric'(v)/m, with F_fric' = F_v - c_v (F_s - F_c)
    # exp(-c_v |v|) while sliding (negative below ~0.15 m/s: an unstable pole) and
    # F_fric(v_th)/v_th inside the linear region.  The FMU starts at rest (linear region), so
    # the sliding slopes are only right if the event modes follow the state that was set.
    m, F_s, F_c, F_v, c_v, v_th = 10.0, 600.0, 260.0, 218.75, 25.0, 1e-4
    lin = linearise(slider_fmu, states={"m.v": v})
    iv = lin.state_names.index("m.v")
    if abs(v) >= v_th:
        slope = F_v - c_v * (F_s - F_c) * np.exp(-c_v * abs(v))
    else:
        slope = (F_v * v_th + F_c + (F_s - F_c) * np.exp(-c_v * v_th)) / v_th
    assert lin.A[iv, iv] == pytest.approx(-slope / m, rel=1e-9)
    # modes: the free position (0 Hz) and a real velocity pole, unstable where the slope is < 0
    f, zeta = lin.eig()
    assert f[0] == 0 and f[1] == pytest.approx(abs(slope / m) / (2 * np.pi), rel=1e-9)
    assert zeta[1] == np.sign(slope)


def test_unknown_variable_is_named_in_the_error(msd_fmu):
    with pytest.raises(ValueError, match="no variable 'x_piston'"):
        linearise(msd_fmu, outputs=["x_piston"])
    with pytest.raises(ValueError, match="not a real input"):
        linearise(msd_fmu, inputs=["x"])


def test_an_invalid_start_value_is_reported_with_the_fmus_own_message(msd_fmu):
    from hydromech import SimulationError
    with pytest.raises(SimulationError, match=r"initialisation.*m\.m = -1 is outside"):
        linearise(msd_fmu, start_values={"m.m": -1.0})
