"""Friction, play and stops: the force laws against RIG_SPEC section 3, evaluated from the
components' own equations."""
import numpy as np
import pytest

from hydromech import ModelError, System
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from component_helpers import evaluate, value


def rig_spec_friction(v, F_s, F_c, F_v, c_v, v_th):
    """RIG_SPEC section 3, written out independently."""
    def outside(v):
        return F_v * v + np.sign(v) * (F_c + (F_s - F_c) * np.exp(-c_v * abs(v)))
    return outside(v) if abs(v) >= v_th else v / v_th * outside(v_th)


def friction_force(fr, v, **params):
    known = evaluate(fr, {f"der({fr.name}.s_rel)": v}, params={f"{fr.name}.{k}": x
                                                               for k, x in params.items()})
    return value(known, f"{fr.name}.f")


NOMINAL = dict(F_s=600.0, F_c=260.0, F_v=218.75, c_v=25.0, v_th=1e-4)
UPDATED = dict(F_s=650.0, F_c=250.0, F_v=105.0, c_v=22.8571, v_th=1e-4)


@pytest.mark.parametrize("p", [NOMINAL, UPDATED], ids=["nominal", "updated"])
@pytest.mark.parametrize("v", [-0.4, -0.05, -1e-4, -3e-5, 0.0, 2e-5, 1e-4, 1.5e-4, 0.01, 0.15, 0.4])
def test_stribeck_friction_follows_the_rig_spec_curve(p, v):
    fr = tr.StribeckFriction("fr", **p)
    assert friction_force(fr, v) == pytest.approx(rig_spec_friction(v, **p), rel=1e-12, abs=1e-12)


def test_friction_is_breakaway_at_the_threshold_and_coulomb_plus_viscous_when_fast():
    fr = tr.StribeckFriction("fr", **NOMINAL)
    # just outside the linear region the force is almost F_s, far out F_c + F_v v
    assert friction_force(fr, 1e-4) == pytest.approx(600.0, abs=1.0)
    assert friction_force(fr, 1.0) == pytest.approx(260.0 + 218.75 + 340.0 * np.exp(-25.0),
                                                   rel=1e-12)


def test_updated_friction_slope_is_negative_down_to_about_minus_9e3():
    # RIG_SPEC: with the updated values the slope reaches about -9e3 N s/m at low speed
    fr = tr.StribeckFriction("fr", **UPDATED)
    v = np.linspace(1.2e-4, 0.3, 3000)
    F = np.array([friction_force(fr, x) for x in v[::30]])
    slope = np.diff(F) / np.diff(v[::30])
    assert -9.5e3 < slope.min() < -8.5e3
    assert slope[0] < 0


def test_friction_opposes_the_motion_of_flange_b_relative_to_the_housing():
    fr = tr.StribeckFriction("fr", **NOMINAL)
    known = evaluate(fr, {"fr.flange_a.s": 0.0, "fr.flange_b.s": 0.01, "der(fr.s_rel)": 0.1})
    # force into flange_b: the connected body feels -flange_b.f, i.e. against +v
    assert value(known, "fr.flange_b.f") > 0
    assert value(known, "fr.flange_a.f") == -value(known, "fr.flange_b.f")


def test_asymmetric_friction_has_its_own_level_in_each_direction():
    p = dict(F_s_pos=600.0, F_c_pos=260.0, F_s_neg=500.0, F_c_neg=200.0, F_v=100.0, c_v=25.0,
             v_th=1e-4)
    fr = tr.AsymmetricStribeckFriction("fr", **p)
    for v in (2e-4, 0.05, 0.5):
        assert friction_force(fr, v) == pytest.approx(
            rig_spec_friction(v, 600.0, 260.0, 100.0, 25.0, 1e-4), rel=1e-12)
        assert friction_force(fr, -v) == pytest.approx(
            rig_spec_friction(-v, 500.0, 200.0, 100.0, 25.0, 1e-4), rel=1e-12)
    # continuous through the linear region, zero at rest
    assert friction_force(fr, 0.0) == 0.0
    assert friction_force(fr, -5e-5) == pytest.approx(
        0.5 * rig_spec_friction(-1e-4, 500.0, 200.0, 100.0, 25.0, 1e-4), rel=1e-12)


def test_asymmetric_friction_with_equal_levels_is_the_symmetric_one():
    sym = tr.StribeckFriction("fr", **NOMINAL)
    asym = tr.AsymmetricStribeckFriction("fr", F_s_pos=600, F_s_neg=600, F_c_pos=260,
                                         F_c_neg=260, F_v=218.75, c_v=25.0, v_th=1e-4)
    for v in (-0.2, -5e-5, 3e-5, 0.2):
        assert friction_force(asym, v) == pytest.approx(friction_force(sym, v), rel=1e-14)


def play_force(play, d, v=0.0):
    known = evaluate(play, {"pl.flange_a.s": 0.0, "pl.flange_b.s": d, "der(pl.s_rel)": v})
    return value(known, "pl.f")


@pytest.mark.parametrize("d", [-0.084e-3, -0.05e-3, 0.0, 0.05e-3, 0.084e-3])
def test_play_transmits_no_force_inside_the_gap(d):
    play = tr.Play("pl", g=0.17e-3, K=100e6, D=10e4)
    assert play_force(play, d, v=0.3) == 0.0


@pytest.mark.parametrize("d", [0.09e-3, 0.2e-3, 1e-3])
def test_play_contact_is_K_times_the_penetration_plus_damping(d):
    g, K, D = 0.17e-3, 100e6, 10e4
    play = tr.Play("pl", g=g, K=K, D=D)
    assert play_force(play, d) == pytest.approx(K * (d - g / 2), rel=1e-12)
    assert play_force(play, -d) == pytest.approx(-K * (d - g / 2), rel=1e-12)
    assert play_force(play, d, v=0.01) == pytest.approx(K * (d - g / 2) + D * 0.01, rel=1e-12)


def test_play_damping_pulls_while_separating_unless_told_not_to():
    g, K, D = 0.17e-3, 100e6, 10e4
    d, v = 0.09e-3, -0.1              # 5 um into contact, separating at 0.1 m/s
    thesis = tr.Play("pl", g=g, K=K, D=D)
    assert play_force(thesis, d, v) == pytest.approx(K * (d - g / 2) + D * v)    # < 0: pulls
    assert play_force(thesis, d, v) < 0
    gap = tr.Play("pl", damping_pulls=False, g=g, K=K, D=D)
    assert play_force(gap, d, v) == 0.0
    assert play_force(gap, d, 0.001) == pytest.approx(K * (d - g / 2) + D * 0.001)


def test_hard_stop_pushes_back_only_beyond_its_stops():
    hs = tr.HardStop("hs", s_min=-0.1, s_max=0.2, K=1e6, D=1e3)
    def force(s, v=0.0):
        return value(evaluate(hs, {"hs.flange.s": s, "der(hs.flange.s)": v}), "hs.F")
    assert force(0.0, 1.0) == 0.0 and force(0.19, -1.0) == 0.0
    assert force(0.21) == pytest.approx(-1e6 * 0.01)
    assert force(-0.12, -0.5) == pytest.approx(1e6 * 0.02 + 1e3 * 0.5)


def test_hard_stop_needs_ordered_stops():
    with pytest.raises(ModelError, match=r"hard stop 'hs': s_min = 0.2 m must be below s_max = 0.1"):
        tr.HardStop("hs", s_min=0.2, s_max=0.1)


def test_negative_play_or_threshold_is_rejected():
    with pytest.raises(ModelError, match=r"'pl'.*parameter g = -0.001 m must be >= 0"):
        tr.Play("pl", g=-1e-3)
    with pytest.raises(ModelError, match=r"'fr'.*parameter v_th = 0 m/s must be > 0"):
        tr.StribeckFriction("fr", v_th=0.0)


def test_friction_and_play_compile_to_events_at_their_corners():
    s = System("fp")
    m1 = s.add(tr.Mass("m1", m=10.0))
    m2 = s.add(tr.Mass("m2", m=5.0))
    fr = s.add(tr.StribeckFriction("fr"))
    pl = s.add(tr.Play("pl"))
    fx = s.add(tr.Fixed("fx"))
    f = s.add(tr.Force("f"))
    src = s.add(sg.Sine("src", amplitude=1e3))
    s.connect(src.y, f.f)
    s.connect(f.flange, m1.flange, fr.flange_b, pl.flange_a)
    s.connect(fx.flange, fr.flange_a)
    s.connect(pl.flange_b, m2.flange)
    model = s.compile()
    z = {str(e) for e in model.indicators}
    assert z == {"fr.v_rel - fr.v_th", "fr.v_rel + fr.v_th", "-pl.g/2 + pl.s_rel",
                 "pl.g/2 + pl.s_rel"}
