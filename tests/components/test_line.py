"""The segmented Line against transmission-line closed forms: Hagen-Poiseuille and Blasius
friction, Joukowsky's surge rho c dv on a sudden valve closure, and the quarter- and half-wave
resonances from hydromech's linearisation (the FMU's analytic Jacobian)."""
import numpy as np
import pytest

import hydromech
from hydromech import ModelError, System
from hydromech.analysis import linearise
from hydromech.components import hydraulic as hy
from hydromech.components import line as ln
from hydromech.components import signal as sg

RHO, NU, E = 855.6, 21.36e-6, 1.295e9
C = np.sqrt(E / RHO)


@pytest.mark.parametrize("ends, volumes, paths, h", [("a_v_b", 5, 6, 1 / 5), ("av_vb", 6, 5, 1 / 5),
                                                     ("a_vb", 6, 6, 1 / 5.5),
                                                     ("av_b", 6, 6, 1 / 5.5)])
def test_layouts_hold_the_whole_volume_and_length_of_the_line(ends, volumes, paths, h):
    line = ln.Line("line", n=5, ends=ends, L=2.0)
    kinds = [k for k, _ in line.lumps]
    assert kinds.count("V") == volumes and kinds.count("F") == paths
    assert all(a != b for a, b in zip(kinds, kinds[1:]))         # volumes and paths alternate
    # an 'a' end starts on a half path, a 'v' end on a half volume
    assert line.lumps[0] == (("F" if ends.startswith("a_") else "V"), 0.5)
    assert line.lumps[-1] == (("F" if ends.endswith("_b") else "V"), 0.5)
    assert float(line.spacing()) == pytest.approx(h)
    assert sum(f for k, f in line.lumps if k == "V") * h == pytest.approx(1.0)
    assert sum(f for k, f in line.lumps if k == "F") * h == pytest.approx(1.0)


def friction_drop(line, q, length):
    import sympy as sp
    expr = line.friction_drop(sp.Float(q), length)
    return float(expr.xreplace({i.symbol: i.value for i in line.params.values()}))


def test_laminar_friction_is_hagen_poiseuille_and_turbulent_is_blasius():
    d, L = 0.012, 3.0
    line = ln.Line("line", d=d, L=L)
    A = np.pi * d**2 / 4
    for Re in (300.0, 1500.0):
        q = Re * NU * A / d
        assert friction_drop(line, q, L) == pytest.approx(128 * RHO * NU * L * q
                                                          / (np.pi * d**4), rel=1e-12)
    for Re in (5e3, 3e4, -8e4):
        v = Re * NU / d
        f = 0.3164 / abs(Re) ** 0.25
        assert friction_drop(line, v * A, L) == pytest.approx(
            np.sign(v) * f * L / d * RHO * v**2 / 2, rel=1e-12)


def test_friction_blend_is_continuous_with_continuous_slope_and_rises_monotonically():
    Re = np.linspace(1500, 4500, 3001)
    phi = np.array([float(ln.friction_ratio(r, 2000.0, 4000.0)) for r in Re])
    assert np.all(np.diff(phi) >= 0)
    for edge in (2000.0, 4000.0):
        below, at, above = (float(ln.friction_ratio(edge + e, 2000.0, 4000.0))
                            for e in (-1e-6, 0.0, 1e-6))
        assert below == pytest.approx(at, abs=1e-8) and above == pytest.approx(at, abs=1e-8)
        s_lo = (at - float(ln.friction_ratio(edge - 1e-3, 2000.0, 4000.0))) / 1e-3
        s_hi = (float(ln.friction_ratio(edge + 1e-3, 2000.0, 4000.0)) - at) / 1e-3
        assert s_lo == pytest.approx(s_hi, rel=1e-3, abs=1e-9)


@pytest.mark.parametrize("d, area, regime", [(0.01, 4e-6, "laminar"), (0.02, 4e-5, "turbulent")])
def test_steady_flow_through_the_exported_line_loses_the_poiseuille_or_blasius_drop(
        export, d, area, regime):
    L, p_in = 4.0, 50e5
    s = System("steady_line")
    src, tank = s.add(hy.PressureSource("src", p=p_in)), s.add(hy.Tank("tank"))
    line = s.add(ln.Line("line", n=3, d=d, L=L, ends="a_vb", p0=p_in))
    valve = s.add(hy.Orifice("valve", area=area))
    s.connect(src.port, line.port_a)
    s.connect(line.port_b, valve.port_a)
    s.connect(valve.port_b, tank.port)
    s.add_output("p_out", line.port_b.p, unit="Pa", nominal=1e7)
    s.add_output("q", valve.q, unit="m3/s", nominal=1e-4)
    res = hydromech.simulate(export(s), stop_time=1.0, output=["p_out", "q"],
                             output_interval=1e-3, tolerance=1e-9)
    q, dp = res["q"][-1], p_in - res["p_out"][-1]
    v = q / (np.pi * d**2 / 4)
    Re = v * d / NU
    if regime == "laminar":
        assert Re < 2000
        assert dp == pytest.approx(128 * RHO * NU * L * q / (np.pi * d**4), rel=1e-4)
    else:
        assert Re > 4000
        assert dp == pytest.approx(0.3164 / Re**0.25 * L / d * RHO * v**2 / 2, rel=1e-4)


def test_sudden_valve_closure_raises_the_joukowsky_surge_rho_c_dv(export):
    """A reservoir feeds a 5 m line of 50 mm at 0.5 m/s into a valve that shuts in 1 ms, an
    eighth of the wave's round trip 2 L / c: the pressure at the valve jumps by rho c v0 and
    stays there until the reflection returns."""
    L, d, p0, v0, n = 5.0, 0.05, 50e5, 0.5, 40
    q0 = v0 * np.pi * d**2 / 4
    A0 = q0 / (0.611 * np.sqrt(2 * p0 / RHO))
    t1, tc = 0.01, 1e-3
    s = System("hammer")
    src, tank = s.add(hy.PressureSource("src", p=p0)), s.add(hy.Tank("tank"))
    line = s.add(ln.Line("line", n=n, ends="a_vb", L=L, d=d, p0=p0, q0=q0))
    valve = s.add(hy.VariableOrifice("valve"))
    area = s.add(sg.TablePlayback("area", [0.0, t1, t1 + tc], [A0, A0, 0.0]))
    s.connect(src.port, line.port_a)
    s.connect(line.port_b, valve.port_a)
    s.connect(valve.port_b, tank.port)
    s.connect(area.y, valve.A)
    s.add_output("p_valve", line.port_b.p, unit="Pa", nominal=1e7)
    s.add_output("q_valve", valve.q, unit="m3/s", nominal=1e-4)
    res = hydromech.simulate(export(s), stop_time=t1 + 4 * L / C, output=["p_valve", "q_valve"],
                             output_interval=1e-5, tolerance=1e-8)
    t, p, q = res["time"], res["p_valve"], res["q_valve"]
    k = np.searchsorted(t, t1) - 1
    dv = q[k] / (np.pi * d**2 / 4)
    assert dv == pytest.approx(v0, rel=1e-2)
    joukowsky = RHO * C * dv
    before, plateau = p[k], (t > t1 + tc) & (t < t1 + 2 * L / C)
    assert p[plateau].max() - before == pytest.approx(joukowsky, rel=0.05)
    assert np.median(p[plateau]) - before == pytest.approx(joukowsky, rel=0.05)
    # the reflection from the reservoir relieves the valve after the round trip
    later = (t > t1 + 2 * L / C + 2 * tc) & (t < t1 + 4 * L / C - tc)
    assert np.median(p[later]) - before == pytest.approx(-joukowsky, rel=0.1)


def first_mode(system):
    f, zeta = linearise(system).eig(oscillatory_only=True)
    return f[0]


@pytest.mark.parametrize("n", [1, 4])
def test_closed_end_line_resonates_at_the_quarter_wave_c_over_4_L(n):
    L = 2.0
    s = System("closed_line")
    src = s.add(hy.PressureSource("src", p=50e5))
    line = s.add(ln.Line("line", n=n, ends="a_vb", L=L, d=0.01, p0=50e5))
    s.connect(src.port, line.port_a)          # port_b left unconnected: the closed end
    s.add_output("p_end", line.port_b.p, unit="Pa")
    f1 = first_mode(s)
    # the discrete wave equation on the staggered grid, h = L / (n + 1/2):
    # f_h = c / (pi h) sin(pi h / (4 L)), second order in h
    h = L / (n + 0.5)
    assert f1 == pytest.approx(C / (np.pi * h) * np.sin(np.pi * h / (4 * L)), rel=1e-6)
    if n >= 4:
        assert f1 == pytest.approx(C / (4 * L), rel=0.02)
    else:
        assert abs(f1 / (C / (4 * L)) - 1) > 0.02         # one segment is not enough


def test_line_closed_at_both_ends_resonates_at_the_half_wave_c_over_2_L():
    L, n = 3.0, 6
    s = System("closed_closed")
    line = s.add(ln.Line("line", n=n, ends="av_vb", L=L, d=0.016, p0=50e5,
                         friction="laminar"))
    s.add_output("p_a", line.port_a.p, unit="Pa")
    f1 = first_mode(s)
    h = L / n
    assert f1 == pytest.approx(C / (np.pi * h) * np.sin(np.pi * h / (2 * L)), rel=1e-6)
    assert f1 == pytest.approx(C / (2 * L), rel=0.02)


def test_line_rejects_bad_segment_counts_layouts_and_transition():
    with pytest.raises(ModelError, match="Line 'line': option n = 0 must be >= 1"):
        ln.Line("line", n=0)
    with pytest.raises(ModelError, match="Line 'line': option ends = 'ab' must be one of 'a_v_b'"):
        ln.Line("line", ends="ab")
    with pytest.raises(ModelError, match="Re_turb = 1000 must exceed Re_lam = 2000"):
        ln.Line("line", Re_turb=1000.0)
    with pytest.raises(ModelError, match="parameter d = 0 m must be > 0"):
        ln.Line("line", d=0.0)


def test_effective_bulk_modulus_of_a_steel_pipe_is_korteweg():
    # 12 mm bore, 1.5 mm steel wall: 1/E = 1/1.295e9 + 0.012 / (0.0015 * 210e9)
    E_eff = ln.effective_bulk_modulus(1.295e9, 0.012, 0.0015, 210e9)
    assert E_eff == pytest.approx(1 / (1 / 1.295e9 + 0.012 / (0.0015 * 210e9)), rel=1e-12)
    assert 1.2e9 < E_eff < 1.295e9


def test_supply_line_to_a_servo_valve_sags_by_the_line_drop_of_the_valve_flow(export):
    """PressureSource -> Line(ends='a_vb') -> servo valve port_P, the valve fully open with A
    joined to B: the valve's port P sees the supply minus the Hagen-Poiseuille drop of the
    flow it passes (the supply-sag set-up of a rig's pressure line)."""
    P_s, L, d = 210e5, 6.0, 0.01
    s = System("supply_line")
    src, tank = s.add(hy.PressureSource("src", p=P_s)), s.add(hy.Tank("tank"))
    line = s.add(ln.Line("line", n=4, ends="a_vb", L=L, d=d, p0=P_s))
    valve = s.add(hy.ServoValve4Way("valve", x_v0=1.0))
    u = s.add(sg.Constant("u", k=1.0))
    s.connect(src.port, line.port_a)
    s.connect(line.port_b, valve.port_P)
    s.connect(valve.port_A, valve.port_B)
    s.connect(valve.port_T, tank.port)
    s.connect(u.y, valve.u)
    s.add_output("p_P", valve.port_P.p, unit="Pa", nominal=1e7)
    s.add_output("q_P", valve.port_P.q, unit="m3/s", nominal=1e-4)
    # the oil column's waves die out with 2 rho L/A / R_lam = 0.28 s: steady after 4 s
    res = hydromech.simulate(export(s), stop_time=4.0, output=["p_P", "q_P"],
                             output_interval=1e-3, tolerance=1e-9)
    q, p_P = res["q_P"][-1], res["p_P"][-1]
    assert 4 * q / (np.pi * d * NU) < 2000                     # laminar in the line
    assert P_s - p_P == pytest.approx(128 * RHO * NU * L * q / (np.pi * d**4), rel=1e-4)
    assert P_s - p_P > 1e5                                    # a sag worth measuring
