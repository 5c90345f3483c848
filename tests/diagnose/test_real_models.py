"""The models of the real recordings (examples/real) before any diagnosis: each builds,
simulates its recording excerpt, misses what its SOURCE.md says it misses, and an independent
least-squares computation (numpy/scipy, not hydromech.diagnose) with the documented effect
added lands on the published or reference value."""
import os

import numpy as np
import pytest

from conftest import SHARED

REAL = os.path.join(SHARED, "data", "real")

pytestmark = [pytest.mark.slow,     # each model simulated on its real recording
              pytest.mark.skipif(not os.path.isdir(REAL),
                                 reason="shared real data not beside the repository")]

import _playback as pb  # noqa: E402  (examples/real, on pytest's pythonpath)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("real"))


def test_pneumatic_model_leaves_exactly_the_seal_friction(workdir):
    import pneumatic_seal as ps
    from hydromech.components import translational as tr
    rec = ps.recording(bar=3, t0=0.0, t1=20.0)
    sim = pb.simulate_recording(ps.build(bar=3, x0=rec["x_rod"][0]), rec, ps.INPUTS,
                                ps.OUTPUTS, workdir)
    # the frictionless model is p A (+ m a, laser noise through the filter, < 0.2 N): its
    # error is F - p A, the friction (3-11 N)
    assert np.max(np.abs(sim["F_sensor"] - rec["p_chamber"] * ps.AREA)) < 0.2
    assert pb.nrmse(sim, rec, ps.OUTPUTS)["F_sensor"] > 0.7
    pos, neg = ps.coulomb_fit(rec)
    # with the fitted Coulomb seal added, the model follows the record
    s = ps.build(bar=3, x0=rec["x_rod"][0])
    seal = s.add(tr.CoulombFriction("seal", F_c_pos=pos, F_c_neg=neg, F_v=0.0, v_th=1e-3))
    housing = s.add(tr.Fixed("housing"))
    s.connect(housing.flange, seal.flange_a)
    s.connect(s["rod"].flange, seal.flange_b)
    sim = pb.simulate_recording(s, rec, ps.INPUTS, ps.OUTPUTS, workdir)
    assert pb.nrmse(sim, rec, ps.OUTPUTS)["F_sensor"] < 0.25


@pytest.mark.parametrize("bar", [1, 3, 5, 7])
def test_pneumatic_coulomb_levels_match_the_authors_method(bar):
    import pneumatic_seal as ps
    rec = ps.recording(bar=bar)
    up, down = ps.REFERENCE[bar]
    assert ps.friction_levels(rec) == pytest.approx((up, down), abs=0.02)
    pos, neg = ps.coulomb_fit(rec)
    assert pos == pytest.approx(up, rel=0.25)
    assert neg == pytest.approx(-down, rel=0.25)


def test_pendulum_frictionless_error_is_source_table_and_friction_fit_lands_on_it(workdir):
    import servo_pendulum as sp
    from hydromech.components import rotational as ro
    recs = {kp: sp.recording(kp=kp) for kp in (100, 200, 400, 800)}
    rec = recs[800]
    sim = pb.simulate_recording(sp.build(phi0=rec["phi"][0]), rec, [], sp.OUTPUTS, workdir)
    rms = np.sqrt(np.mean((sim["phi"] - rec["phi"]) ** 2))
    assert rms == pytest.approx(0.520, rel=0.05)          # SOURCE.md: 520 mrad at kp 800
    # the numpy swing without friction is the same model
    assert np.sqrt(np.mean((sp.swing(rec.time, rec["phi"][0]) - sim["phi"]) ** 2)) < 5e-3
    fit = sp.fit_friction(list(recs.values()), free=True)
    assert fit["friction_base"] == pytest.approx(sp.FREE_FIT["friction_base"], rel=0.25)
    assert fit["friction_viscous"] == pytest.approx(sp.FREE_FIT["friction_viscous"], rel=0.25)
    assert fit["friction_base"] == pytest.approx(sp.M1["friction_base"], rel=0.3)
    assert fit["friction_viscous"] == pytest.approx(sp.M1["friction_viscous"], rel=0.25)
    # hydromech's own rotational friction at the fitted values reproduces the small error
    s = sp.build(phi0=rec["phi"][0], armature=fit["armature"], q_offset=fit["q_offset"])
    gear = s.add(ro.CoulombFriction("gearbox", tau_c_pos=fit["friction_base"],
                                    tau_c_neg=fit["friction_base"],
                                    d_v=fit["friction_viscous"], w_th=1e-2))
    housing = s.add(ro.Fixed("housing"))
    s.connect(housing.flange, gear.flange_a)
    s.connect(s["pendulum"].flange, gear.flange_b)
    sim = pb.simulate_recording(s, rec, [], sp.OUTPUTS, workdir)
    assert np.sqrt(np.mean((sim["phi"] - rec["phi"]) ** 2)) < 0.04


def test_pendulum_friction_with_m1_inertia_and_offset_is_near_m1():
    import servo_pendulum as sp
    fit = sp.fit_friction([sp.recording(kp=kp) for kp in (100, 200, 400, 800)])
    assert fit["friction_base"] == pytest.approx(sp.M1["friction_base"], rel=0.25)
    assert fit["friction_viscous"] == pytest.approx(sp.M1["friction_viscous"], rel=0.25)


def test_hydraulic_actuator_first_order_model_misses_the_arm_mode(workdir):
    import hydraulic_actuator as ha
    rec = ha.recording()
    sim = pb.simulate_recording(ha.build(), rec, ha.INPUTS, ha.OUTPUTS, workdir)
    assert 0.5 < pb.nrmse(sim, rec, ha.OUTPUTS)["p"] < 0.8
    (f, zeta), = ha.arx_modes(rec["u"], rec["p"])
    assert f == pytest.approx(ha.REFERENCE["f"], rel=0.05)
    assert zeta == pytest.approx(ha.REFERENCE["zeta"], rel=0.25)
    oe = ha.lag_and_mode_fit(rec)
    # the output-error fit of lag x mode puts the mode at ~0.045 cycles/sample, the ringing
    # of the first transient (period ~25 samples): the ARX value of SOURCE.md is lower
    assert 0.035 <= oe["f"] <= 0.05
    assert oe["nrmse"] < pb.nrmse(sim, rec, ha.OUTPUTS)["p"]


def test_robot_arm_rigid_model_misses_two_light_modes(workdir):
    import robot_arm as ra
    rec = ra.recording()
    sim = pb.simulate_recording(ra.build(), rec, ra.INPUTS, ra.OUTPUTS, workdir)
    assert pb.nrmse(sim, rec, ra.OUTPUTS)["y"] > 0.95
    modes = ra.arx_modes(rec["u"], rec["y"])
    assert modes[0][0] == pytest.approx(ra.REFERENCE["f1"], rel=0.05)
    assert modes[1][0] == pytest.approx(ra.REFERENCE["f2"], rel=0.05)
    assert modes[0][1] < 0.01 and modes[1][1] < 0.01
    oe = ra.two_mode_fit(rec)
    assert oe["f1"] == pytest.approx(ra.REFERENCE["f1"], rel=0.05)
    assert oe["f2"] == pytest.approx(ra.REFERENCE["f2"], rel=0.05)
    assert oe["rel_err"] < 0.3


def test_emps_loader_and_idim_ls_reproduce_the_published_coulomb(workdir):
    import emps
    rec = emps.recording()
    est = emps.idim_ls(rec)
    assert est["Fc"] == pytest.approx(emps.REFERENCE["Fc"], rel=0.05)
    assert est["M"] == pytest.approx(emps.REFERENCE["M"], rel=0.02)
    part = emps.recording(t0=0.0, t1=5.0)
    sim = pb.simulate_recording(emps.build(), part, emps.INPUTS, emps.OUTPUTS, workdir)
    err = pb.nrmse(sim, part, emps.OUTPUTS)
    assert err["qm"] < 0.01 and err["vir"] > 0.1       # the loop hides it in vir, not in qm
