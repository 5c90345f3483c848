"""End to end: System -> C -> FMU -> fmpy, checked against closed-form solutions."""
import numpy as np
import pytest

import hydromech
from pipeline_models import (cylinder_oscillator, friction_mass, mass_spring_damper, orifice_between_sources,
                    rigid_masses)


def msd_exact(t, m, c, d, x0):
    w0 = np.sqrt(c / m)
    z = d / (2 * np.sqrt(c * m))
    wd = w0 * np.sqrt(1 - z**2)
    return np.exp(-z * w0 * t) * (x0 * np.cos(wd * t) + z * w0 * x0 / wd * np.sin(wd * t))


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_mass_spring_damper_matches_closed_form(export, fmi_type):
    fmu = export(mass_spring_damper())
    res = hydromech.simulate(fmu, stop_time=2.0, start_values={"m.m": 3.0}, output=["x"],
                             fmi_type=fmi_type, output_interval=1e-3, tolerance=1e-10)
    exact = msd_exact(res["time"], 3.0, 800.0, 4.0, 0.01)
    err = np.max(np.abs(res["x"] - exact)) / np.max(np.abs(exact))
    assert err < 1e-6, err


def test_changing_a_parameter_changes_the_result_without_recompiling(export):
    fmu = export(mass_spring_damper())
    stamp = fmu.stat().st_mtime_ns
    a = hydromech.simulate(fmu, stop_time=0.5, output=["x"], output_interval=1e-3, tolerance=1e-9)
    b = hydromech.simulate(fmu, stop_time=0.5, output=["x"], output_interval=1e-3, tolerance=1e-9,
                           start_values={"k.c": 3200.0})
    assert fmu.stat().st_mtime_ns == stamp
    # four times the stiffness: twice the frequency
    np.testing.assert_allclose(b["x"], msd_exact(b["time"], 2.0, 3200.0, 4.0, 0.01), atol=1e-8)
    assert np.max(np.abs(a["x"] - b["x"])) > 1e-3


def test_two_rigid_masses_behave_as_their_sum(export):
    res = hydromech.simulate(export(rigid_masses()), stop_time=1.0, output=["x"],
                             output_interval=1e-3, tolerance=1e-10)
    exact = 0.02 * np.cos(np.sqrt(400.0 / 4.0) * res["time"])
    assert np.max(np.abs(res["x"] - exact)) < 1e-6 * 0.02


def test_lever_needs_index_reduction_and_gives_the_reflected_mass(export):
    # s2 = n s1 is a constraint between two inertias, not an alias: index 3 -> index 1
    n = 2.0
    res = hydromech.simulate(export(rigid_masses(lever=n)), stop_time=1.0, output=["x"],
                             output_interval=1e-3, tolerance=1e-10)
    exact = 0.02 * np.cos(np.sqrt(400.0 / (1.0 + n**2 * 3.0)) * res["time"])
    assert np.max(np.abs(res["x"] - exact)) < 1e-6 * 0.02


def _frequency(t, x):
    """Frequency [Hz] from the upward zero crossings, linearly interpolated."""
    x = x - np.mean(x)
    i = np.where((x[:-1] < 0) & (x[1:] >= 0))[0]
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return (len(tc) - 1) / (tc[-1] - tc[0])


def test_cylinder_between_volumes_oscillates_at_oil_column_frequency(export):
    A, V, E, m = 5.497e-4, 1.37e-4, 1.295e9, 10.0
    res = hydromech.simulate(export(cylinder_oscillator(A, V, E, m)), stop_time=0.1,
                             output=["x"], output_interval=1e-5, tolerance=1e-8)
    f_exact = np.sqrt(2 * A**2 * E / (V * m)) / (2 * np.pi)
    assert f_exact == pytest.approx(120.3, abs=0.1)            # thesis §5.2.1: 120 Hz
    assert _frequency(res["time"], res["x"]) == pytest.approx(f_exact, rel=5e-3)


def test_turbulent_orifice_between_two_sources(export):
    area, pa, pb, Cd, rho = 2e-6, 100e5, 20e5, 0.611, 855.6
    res = hydromech.simulate(export(orifice_between_sources(area, pa, pb)), stop_time=0.01,
                             output=["q"])
    q_exact = Cd * area * np.sqrt(2 * (pa - pb) / rho)
    # the regularisation changes q by (1 + (dp_lam/dp)^2)^(-1/4) - 1 ~ 4e-8 here
    np.testing.assert_allclose(res["q"], q_exact, rtol=1e-6)


def test_coulomb_friction_mass_sticks_and_slips_at_the_right_force(export):
    m, F_c, F0, f = 5.0, 100.0, 300.0, 2.0
    w = 2 * np.pi * f
    res = hydromech.simulate(export(friction_mass(m, F_c, F0, f)), stop_time=0.5,
                             output=["v", "F"], output_interval=1e-4, tolerance=1e-8)
    t, v = res["time"], res["v"]
    t_break = np.arcsin(F_c / F0) / w                   # applied force reaches F_c
    stuck = t < t_break - 1e-3
    assert np.max(np.abs(v[stuck])) < 1e-4               # sticking: inside the linear region
    # slipping forward: m v' = F0 sin(w t) - F_c, closed form until v returns to zero
    v_exact = (F0 / w * (np.cos(w * t_break) - np.cos(w * t)) - F_c * (t - t_break)) / m
    after = t > t_break
    t_stop = t[after][np.argmax(v_exact[after][10:] < 0) + 10]
    slip = (t > t_break + 2e-3) & (t < t_stop - 2e-3)
    np.testing.assert_allclose(v[slip], v_exact[slip], atol=2e-4 * np.max(v_exact[slip]) + 1e-4)
    # the forward slip ends with the force already below -F_c: it slips backwards at once
    assert F0 * np.sin(w * t_stop) < -F_c
    assert np.all(v[(t > t_stop + 3e-3) & (t < t_stop + 0.02)] < -1e-4)


def test_nested_discontinuities_saturate_a_sine(export):
    # Max(-1, Min(1, 3 u)): the inner Min stays frozen inside the outer indicator
    from sympy import Eq, Max, Min
    from hydromech import Component, System
    from hydromech.components import signal as sg

    class Clip(Component):
        def setup(self):
            self.u = self.input("u")
            self.y = self.output("y")

        def equations(self):
            return [Eq(self.y.v, Max(-1, Min(1, 3 * self.u.v)))]
    s = System("clip")
    src = s.add(sg.Sine("src", f=2.0))
    c = s.add(Clip("c"))
    s.connect(src.y, c.u)
    s.add_output("y", c.y.v)
    res = hydromech.simulate(export(s), stop_time=1.0, output=["y"], output_interval=1e-3)
    expected = np.clip(3 * np.sin(2 * np.pi * 2.0 * res["time"]), -1, 1)
    np.testing.assert_allclose(res["y"], expected, atol=1e-9)


def test_prescribed_cosine_profile_pushes_a_mass_with_m_times_its_curvature(export):
    # index reduction differentiates the table twice: the force is m F''(t), not 0
    from hydromech import System
    from hydromech.components import signal as sg
    from hydromech.components import translational as tr
    s = System("prescribed")
    prof = s.add(sg.FatigueProfile("prof", loads=[0.0, 1e-3, -1e-3, 0.0], t_step=0.25))
    src = s.add(tr.PositionSource("src", exact=True))
    lc = s.add(tr.ForceSensor("lc"))
    m = s.add(tr.Mass("m", m=4.0))
    s.connect(prof.y, src.s_ref)
    s.connect(src.flange, lc.flange_a)
    s.connect(lc.flange_b, m.flange)
    s.add_output("F", lc.y.v, unit="N")
    res = hydromech.simulate(export(s), stop_time=0.7, output=["F"], output_interval=1e-3)
    t = res["time"]
    i = np.minimum((t / 0.25).astype(int), 2)
    y0, y1 = np.array([0.0, 1e-3, -1e-3, 0.0])[i], np.array([0.0, 1e-3, -1e-3, 0.0])[i + 1]
    curvature = (y1 - y0) / 2 * (np.pi / 0.25) ** 2 * np.cos(np.pi * (t / 0.25 - i))
    np.testing.assert_allclose(res["F"], 4.0 * curvature, atol=1e-6)


def test_a_linear_table_cannot_be_differentiated_twice():
    import pytest
    from hydromech import ModelError, System
    from hydromech.components import signal as sg
    from hydromech.components import translational as tr
    s = System("prescribed")
    tab = s.add(sg.TablePlayback("tab", times=[0, 1, 2], values=[0, 1e-3, 0]))
    src = s.add(tr.PositionSource("src", exact=True))
    m = s.add(tr.Mass("m"))
    s.connect(tab.y, src.s_ref)
    s.connect(src.flange, m.flange)
    with pytest.raises(ModelError, match="differentiated twice"):
        s.compile()
