"""The candidate library: candidates come from the model's structure and the data's scales
(no fitting here; a few candidates are built and compiled to show the transformed model is
valid)."""
import inspect

import pytest

from hydromech import System
from hydromech.components import rotational as ro
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from hydromech.diagnose import candidates as cd
from hydromech.diagnose.candidates import EFFECTS, Context, FitParam, candidates_for


def ctx_for(system, scale, duration=8.0, dt=1e-3, inputs=()):
    outs = list(scale)
    return Context(outs, list(inputs), dict(scale),
                   {o: system.outputs[o][0].unit for o in outs}, duration, dt)


def by_key(cands):
    return {c.key: c for c in cands}


def specimen_rig():
    """Force source -> mass -> load cell -> spring-damper specimen -> ground."""
    s = System("specimen")
    f_in = s.add_input("F_cmd", unit="N")
    act = s.add(tr.Force("actuator"))
    m = s.add(tr.Mass("ram", m=20.0))
    lc = s.add(tr.ForceSensor("loadcell"))
    spec = s.add(tr.SpringDamper("specimen", c=1e6, d=500.0))
    ground = s.add(tr.Fixed("ground"))
    pos = s.add(tr.PositionSensor("lvdt"))
    s.connect(f_in, act.f)
    s.connect(act.flange, m.flange, lc.flange_a, pos.flange)
    s.connect(lc.flange_b, spec.flange_a)
    s.connect(spec.flange_b, ground.flange)
    s.add_output("F", lc.y.v, unit="N")
    s.add_output("x", pos.y.v, unit="m")
    return s


def test_friction_is_offered_on_the_specimen_side_of_a_force_sensor():
    s = specimen_rig()
    cands = candidates_for(s, ctx_for(s, {"F": 1e3, "x": 1e-3}, inputs=["F_cmd"]))
    fr = {c.component: c for c in cands if c.effect == "friction"}
    assert {"ram", "loadcell.flange_b"} <= set(fr)
    built = fr["loadcell.flange_b"].build(s)
    added = built[fr["loadcell.flange_b"].adds]
    # between the sensor's far side and ground: flange_b on the specimen side, flange_a fixed
    assert built["loadcell"].flange_b in cd._connection_set(built, added.flange_b)
    assert any(isinstance(c.owner, tr.Fixed) for c in cd._connection_set(built, added.flange_a))
    built.compile()
    # play on either side of the load cell, each a valid model
    plays = [c for c in cands if c.effect == "play"]
    assert {c.component for c in plays} == {"loadcell.flange_a", "loadcell.flange_b"}
    for c in plays:
        c.build(s).compile()


def test_friction_at_a_body_whose_position_is_prescribed():
    s = System("prescribed")
    ref = s.add_input("s_ref", unit="m")
    src = s.add(tr.PositionSource("drive"))
    lc = s.add(tr.ForceSensor("loadcell"))
    m = s.add(tr.Mass("sled", m=2.0))
    s.connect(ref, src.s_ref)
    s.connect(src.flange, lc.flange_a)
    s.connect(lc.flange_b, m.flange)
    s.add_output("F", lc.y.v, unit="N")
    cands = by_key(candidates_for(s, ctx_for(s, {"F": 50.0}, inputs=["s_ref"])))
    assert "friction:drive" in cands and "friction:sled" in cands
    cands["friction:drive"].build(s).compile()
    # the reference path into the position source gets a dead time and a gain
    assert "dead_time:s_ref -> drive.s_ref" in cands and "gain:s_ref -> drive.s_ref" in cands


def signal_model(duration_tau=1.0):
    s = System("lag")
    u = s.add_input("u")
    tf = s.add(sg.TransferFunction("tf", num=[2.0], den=[duration_tau, 1.0]))
    s.connect(u, tf.u)
    s.add_output("y", tf.y.v)
    return s


def test_dead_time_and_gain_on_a_pure_signal_model():
    s = signal_model()
    cands = by_key(candidates_for(s, ctx_for(s, {"y": 1.0}, inputs=["u"])))
    for key in ("dead_time:u -> tf.u", "gain:u -> tf.u", "sensor_offset:y", "sensor_gain:y",
                "parameter:tf"):
        assert key in cands, key
    for key in ("dead_time:u -> tf.u", "gain:u -> tf.u", "parameter:tf", "sensor_gain:y"):
        cands[key].build(s).compile()


def test_transfer_function_and_pid_coefficients_are_parameter_candidates():
    s = System("loop")
    u = s.add_input("u", unit="V")
    pid = s.add(sg.PID("pid", K_p=2.0, K_i=5.0, K_d=0.0, T_f=1e-2))
    tf = s.add(sg.TransferFunction("plant", num=[3.0, 1.0], den=[1.0, 4.0, 2.0]))
    s.connect(u, pid.u)
    s.connect(pid.y, tf.u)
    s.add_output("y", tf.y.v)
    cands = by_key(candidates_for(s, ctx_for(s, {"y": 1.0}, inputs=["u"])))
    for name in ("pid.K_p", "pid.K_i", "pid.T_f"):
        assert f"parameter:{name}" in cands
    assert "parameter:pid.K_d" not in cands          # zero: a choice of structure, skipped
    tfc = cands["parameter:plant"]
    assert {p.name for p in tfc.params} == {"plant.a_1", "plant.a_2", "plant.b_1", "plant.b_2"}
    twin = tfc.build(s)
    assert isinstance(twin["plant"], cd.FittableTransferFunction)
    assert twin["plant"].params["a_1"].value == pytest.approx(4.0)
    twin.compile()
    # once fittable, each coefficient is an ordinary uncertain parameter
    again = by_key(candidates_for(twin, ctx_for(twin, {"y": 1.0}, inputs=["u"])))
    assert "parameter:plant.a_2" in again and "parameter:plant" not in again
    # a PID feeding a plant TF: the delay goes into the dynamic blocks' inputs
    assert "dead_time:u -> pid.u" in cands and "dead_time:pid.y -> plant.u" in cands


def test_dead_time_bound_grows_with_the_record():
    s = signal_model(duration_tau=1.0)
    upper = []
    for duration in (1.0, 10.0):
        c = by_key(candidates_for(s, ctx_for(s, {"y": 1.0}, duration, inputs=["u"])))
        p = c["dead_time:u -> tf.u"].params[0]
        assert p.limit == (0.0, duration / 2)
        assert p.lower < p.initial < p.upper
        upper.append(p.upper)
    assert upper[1] > 5 * upper[0]
    # and it follows the fit grid's interval from below
    c = by_key(candidates_for(s, ctx_for(s, {"y": 1.0}, 10.0, dt=1e-4, inputs=["u"])))
    assert c["dead_time:u -> tf.u"].params[0].lower == pytest.approx(1e-5)


def test_friction_range_follows_the_recorded_force_scale():
    s = specimen_rig()
    ranges = []
    for F in (1e2, 1e4):
        c = by_key(candidates_for(s, ctx_for(s, {"F": F, "x": 1e-3}, inputs=["F_cmd"])))
        p = c["friction:ram"].params[0]
        assert p.limit[0] == 0.0 and p.limit[1] == float("inf")
        ranges.append((p.lower, p.upper, p.initial))
    for a, b in zip(*ranges):
        assert b == pytest.approx(100 * a)


def test_force_scale_from_the_model_when_no_force_is_recorded():
    """The EMPS has no force channel: the controller output times the drive gain."""
    import emps_model
    s = emps_model.build()
    ctx = ctx_for(s, {"qm": 0.1, "vir": 2.0}, 24.0, inputs=["qg"])
    assert cd.force_scale(s, ctx) == pytest.approx(2.0 * emps_model.GTAU)


def test_no_candidate_for_a_rigidly_fixed_connection_set():
    s = System("fixed")
    f_in = s.add_input("F_cmd", unit="N")
    act = s.add(tr.Force("actuator"))
    m = s.add(tr.Mass("mass", m=1.0))
    k = s.add(tr.Spring("spring", c=1e4))
    lc = s.add(tr.ForceSensor("loadcell"))       # mounted on the ground through its flange_b
    ground = s.add(tr.Fixed("ground"))
    s.connect(f_in, act.f)
    s.connect(act.flange, m.flange, k.flange_a)
    s.connect(k.flange_b, lc.flange_a)
    s.connect(lc.flange_b, ground.flange)
    s.add_output("F", lc.y.v, unit="N")
    cands = candidates_for(s, ctx_for(s, {"F": 10.0}, inputs=["F_cmd"]))
    places = {c.component for c in cands if c.effect.startswith("friction")}
    assert places == {"mass"}
    assert [p.name for p in cd.mechanical_places(s)] == ["mass"]


def test_no_example_specific_names_in_the_library():
    src = inspect.getsource(cd)
    for name in ("F_loadcell", "lumped_mass", "RealExpression", "x_piston", "demo_rig",
                 "loadcell", "beam"):
        assert name not in src, name


def test_a_user_effect_is_one_decorated_function():
    @cd.effect("my_effect")
    def my_effect(system, ctx):
        return [cd.Candidate("my_effect", "here", "a test effect", [], None, lambda v: {})]
    try:
        assert "my_effect" in EFFECTS and EFFECTS[-1] == "my_effect"
        s = signal_model()
        assert "my_effect:here" in by_key(candidates_for(s, ctx_for(s, {"y": 1.0})))
    finally:
        cd._MAKERS[:] = [m for m in cd._MAKERS if m[1] is not my_effect]
        cd._NAMES.remove("my_effect")
    assert EFFECTS[0] == "none" and tuple(EFFECTS[:4]) == ("none", "play", "friction",
                                                          "friction_asymmetric")


def test_fit_param_limit_and_coordinates():
    p = FitParam("a.b", 1e-3, 10.0, 0.5, limit=(0.0, float("inf")))
    assert p.from_unit(p.to_unit(0.7)) == pytest.approx(0.7)
    q = FitParam("a.c", -2.0, 2.0, 0.0, log=False)
    assert q.limit is None and q.from_unit(q.to_unit(1.5)) == pytest.approx(1.5)


def test_parameter_ranges_are_clipped_to_declared_limits():
    s = System("clip")
    u = s.add_input("u")
    d = s.add(sg.TransportDelay("delay", T=1e-3))
    s.connect(u, d.u)
    s.add_output("y", d.y.v)
    c = by_key(candidates_for(s, ctx_for(s, {"y": 1.0}, inputs=["u"])))["parameter:delay.T"]
    p = c.params[0]
    assert (p.lower, p.upper) == pytest.approx((2e-4, 5e-3)) and p.limit == (0.0, float("inf"))


def test_legacy_call_still_works():
    s = signal_model()
    assert {c.key for c in candidates_for(s, ["y"], {"y": 1.0})} >= {"sensor_offset:y",
                                                                    "parameter:tf"}


@pytest.mark.parametrize("model", ["demo_rig", "emps"])
def test_every_built_candidate_compiles(model):
    if model == "demo_rig":
        from demo_rig import build_rig
        s = build_rig("updated", friction=False)
        scale = {"x_piston": 5e-3, "F_loadcell": 3e3, "p_A": 2e6, "p_B": 2e6}
        inputs = ["reference"]
    else:
        import emps_model
        s = emps_model.build()
        scale, inputs = {"qm": 0.1, "vir": 2.0}, ["qg"]
    cands = candidates_for(s, ctx_for(s, scale, inputs=inputs))
    effects = {c.effect for c in cands}
    assert {"friction", "dead_time", "gain", "sensor_offset", "parameter"} <= effects
    assert all(c.effect in EFFECTS for c in cands)
    assert len({c.key for c in cands}) == len(cands)
    for c in cands:
        for p in c.params:
            assert p.lower < p.upper and p.lower <= p.initial <= p.upper, (c.key, p)
        if c.build is not None:
            c.build(s).compile()


# ---- rotational domain, modes ------------------------------------------------------------------
def pendulum_model(offset=0.0):
    """A free-swinging pendulum: Inertia + gravity (Pendulum) + encoder, no friction."""
    s = System("swing")
    body = s.add(ro.Inertia("body", J=6.5e-3, phi0=-0.9))
    grav = s.add(ro.Pendulum("gravity", m=0.49, l=0.1, phi_offset=offset))
    enc = s.add(ro.AngleSensor("encoder"))
    s.connect(body.flange, grav.flange, enc.flange)
    s.add_output("phi", enc.y, unit="rad")
    return s


def test_rotational_place_gets_friction_parameters_and_a_mode():
    s = pendulum_model()
    ctx = ctx_for(s, {"phi": 0.4}, duration=2.5, dt=3.5e-3)
    cands = by_key(candidates_for(s, ctx))
    fr = cands["friction:body"]
    assert [p.name for p in fr.params] == ["friction_body.tau_c_pos", "friction_body.d_v"]
    built = fr.build(s)
    added = built[fr.adds]
    assert isinstance(added, ro.CoulombFriction)
    assert built["body"].flange in cd._connection_set(built, added.flange_b)
    assert any(isinstance(c.owner, ro.Fixed) for c in cd._connection_set(built, added.flange_a))
    # torque scale from the model's restoring torque m g l (no torque channel, no drive)
    T = 0.49 * 9.80665 * 0.1
    assert cd.torque_scale(s, ctx) == pytest.approx(T)
    assert fr.params[0].lower == pytest.approx(1e-4 * T) and fr.params[0].upper == \
        pytest.approx(10 * T)
    # viscous friction on the torque over the swing's speed: the angle scale at the model's
    # own natural frequency sqrt(m g l / J), not at the record's middle frequency
    w_typ = cd.angular_speed_scale(s, ctx)[1]
    assert w_typ == pytest.approx(0.4 * (T / 6.5e-3) ** 0.5)
    assert fr.params[1].initial == pytest.approx(0.1 * T / w_typ)
    assert fr.rough
    asym = cands["friction_asymmetric:body"]
    assert asym.equal_when_simpler == ("friction_body.tau_c_pos", "friction_body.tau_c_neg")
    # the (armature-including) inertia is uncertain by a factor, the encoder zero absolutely
    J = cands["parameter:body.J"].params[0]
    assert (J.lower, J.upper) == pytest.approx((0.3 * 6.5e-3, 3 * 6.5e-3)) and J.log
    off = cands["parameter:gravity.phi_offset"].params[0]
    assert not off.log and (off.lower, off.initial, off.upper) == pytest.approx((-0.4, 0, 0.4))
    assert "parameter:gravity.m" not in cands and "parameter:gravity.l" not in cands
    # a torsional mode: modal inertia relative to the body's, frequency from the record
    mode = cands["structural_mode:body"]
    f = mode.params[0]
    assert (f.lower, f.upper) == pytest.approx((4 / 2.5, 0.4 / 3.5e-3))
    assert mode.params[2].name == "mode_body.J"
    assert mode.params[2].initial == pytest.approx(0.2 * 6.5e-3)
    assert isinstance(mode.build(s)[mode.adds], ro.Resonator)
    # reported: the resonance the body shows (coupled), and the resonator's own tuning
    got = mode.translate({"mode_body.f": 10.0, "mode_body.zeta": 0.01, "mode_body.J": 6.5e-3})
    assert got["frequency"] == pytest.approx(10.0 * 2 ** 0.5) and got["f_tuned"] == 10.0
    for c in cands.values():
        for p in c.params:
            assert p.lower < p.upper and p.lower <= p.initial <= p.upper, (c.key, p)
        if c.build is not None:
            c.build(s).compile()


def test_offset_parameter_range_is_absolute_and_follows_the_channel():
    s = pendulum_model(offset=0.02)
    for spread in (0.1, 1.0):
        off = by_key(candidates_for(s, ctx_for(s, {"phi": spread})))[
            "parameter:gravity.phi_offset"].params[0]
        assert (off.lower, off.initial, off.upper) == pytest.approx(
            (0.02 - spread, 0.02, 0.02 + spread))
        assert off.limit[0] >= -3.2 and off.limit[1] <= 3.2


def test_torque_scale_from_the_recorded_command_of_a_torque_source():
    s = System("arm")
    u = s.add_input("u", unit="N m")
    k = s.add(sg.Gain("amp", k=-2.0))
    motor = s.add(ro.Torque("motor"))
    arm = s.add(ro.Inertia("arm", J=4.0))
    s.connect(u, k.u)
    s.connect(k.y, motor.tau)
    s.connect(motor.flange, arm.flange)
    s.add_output("a", arm.a, unit="rad/s2")
    ctx = ctx_for(s, {"a": 0.5}, duration=1000.0, dt=1.0, inputs=["u"])
    ctx.scale["u"] = 3.0
    assert cd.torque_scale(s, ctx) == pytest.approx(6.0)
    cands = by_key(candidates_for(s, ctx))
    assert {"friction:arm", "structural_mode:arm", "parameter:arm.J"} <= set(cands)
    mode = cands["structural_mode:arm"]
    once = mode.build(s)
    once.compile()
    # a second mode in a later round: a new name and a new component key
    again = by_key(candidates_for(once, ctx))
    assert "structural_mode:arm" not in again
    second = again["structural_mode:arm #2"]
    assert second.adds == "mode_arm_2" and second.params[2].initial == pytest.approx(0.8)
    assert "parameter:mode_arm.f" in again
    second.build(once).compile()
    # the recorded acceleration seen through a mode (the sensor beyond a compliance)
    out_mode = cands["structural_mode:a"]
    seen = out_mode.build(s)
    assert isinstance(seen[out_mode.adds], cd.OutputMode)
    assert seen.outputs["a"][1] == seen[out_mode.adds].y.v
    seen.compile()


def test_translational_places_get_a_mode_too():
    s = specimen_rig()
    cands = by_key(candidates_for(s, ctx_for(s, {"F": 1e3, "x": 1e-3}, inputs=["F_cmd"])))
    mode = cands["structural_mode:ram"]
    assert mode.params[2].name == "mode_ram.m" and mode.params[2].initial == pytest.approx(4.0)
    built = mode.build(s)
    assert isinstance(built[mode.adds], tr.Resonator)
    built.compile()


def test_pure_signal_model_gets_a_signal_mode_in_series():
    s = signal_model()
    ctx = ctx_for(s, {"y": 1.0}, duration=100.0, dt=0.1, inputs=["u"])
    cands = by_key(candidates_for(s, ctx))
    mode = cands["structural_mode:tf.y"]
    assert [p.name for p in mode.params] == ["mode_y.f", "mode_y.zeta"]
    assert (mode.params[0].lower, mode.params[0].upper) == pytest.approx((0.04, 4.0))
    built = mode.build(s)
    assert isinstance(built["mode_y"], sg.SecondOrder)
    assert built.outputs["y"][1] == built["mode_y"].y.v
    built.compile()
    # the mode's f and zeta are then parameters; a second mode follows the first
    again = by_key(candidates_for(built, ctx))
    assert {"parameter:mode_y.f", "parameter:mode_y.zeta"} <= set(again)
    second = again["structural_mode:mode_y.y #2"]
    assert second.adds == "mode_y_2"
    twice = second.build(built)
    assert twice.outputs["y"][1] == twice["mode_y_2"].y.v
    twice.compile()
    # an added sensor offset does not hide the block that drives the output
    off = cands["sensor_offset:y"].build(s)
    assert "structural_mode:tf.y" in by_key(candidates_for(off, ctx))


def test_signal_mode_matches_the_second_order_response():
    """sg.SecondOrder is w^2 / (s^2 + 2 zeta w s + w^2): its equations, state-space."""
    import numpy as np
    import sympy as sp
    m = sg.SecondOrder("m", f=2.0, zeta=0.1)
    w = 2 * np.pi * 2.0
    eqs = m.equations()
    x1, x2 = m.x
    vals = {m.params["f"].symbol: 2.0, m.params["zeta"].symbol: 0.1}
    A = np.array([[float(sp.diff(e.rhs, v).subs(vals)) for v in (x1, x2)] for e in eqs[:2]])
    poles = np.sort_complex(np.linalg.eigvals(A))
    ref = np.sort_complex(np.roots([1, 2 * 0.1 * w, w * w]))
    assert poles == pytest.approx(ref)


def test_every_candidate_model_starts_where_the_model_starts(tmp_path):
    """A candidate that attaches a body (a resonator, friction to ground) must not move the
    model's initial state: the free-swinging pendulum released at -0.5 rad with 0.3 rad/s
    starts there in every candidate model (a structural mode on the pendulum used to start it
    at 0 rad, its resonator's angle having taken the pendulum's place as the state)."""
    import hydromech
    import servo_pendulum
    model = servo_pendulum.build(phi0=-0.5, w0=0.3)
    ctx = Context(outputs=["phi"], inputs=[], scale={"phi": 0.5}, units={"phi": "rad"},
                  duration=5.0, dt=1e-2)
    built = [c for c in candidates_for(model, ctx) if c.build]
    assert {c.effect for c in built} >= {"friction", "structural_mode"}
    for k, c in enumerate(built):
        fmu = c.build(model).export_fmu(tmp_path / f"c{k}.fmu")
        r = hydromech.simulate(fmu, stop_time=0.01, output=["pendulum.phi", "pendulum.w"],
                               output_interval=0.01,
                               start_values={p.name: p.initial for p in c.params})
        assert r["pendulum.phi"][0] == pytest.approx(-0.5), c.key
        assert r["pendulum.w"][0] == pytest.approx(0.3), c.key


def test_a_dead_time_is_offered_in_the_feedback_of_a_closed_loop():
    """The position feedback sensor -> gain -> controller is a path a measurement latency
    sits on: one dead time there (before the gain: one after it is the same), no gain (a
    scale error of the measurement is sensor_gain's); a sensor that only feeds a recorded
    output has none."""
    from demo_rig import build_rig
    s = build_rig("updated", friction=False)
    ctx = ctx_for(s, {"x_piston": 1e-3, "F_loadcell": 1e3}, inputs=["reference"])
    assert [(a.full_name, b.full_name) for a, b in cd.feedback_paths(s, ctx)] == [
        ("pos_sensor.y", "K_sx.u"), ("K_sx.y", "ctrl.u_m")]
    cands = by_key(candidates_for(s, ctx))
    assert "dead_time:pos_sensor.y -> K_sx.u" in cands
    assert "dead_time:K_sx.y -> ctrl.u_m" not in cands
    assert not [k for k in cands if k.startswith("gain:") and ("K_sx" in k or "pos_s" in k)]
    built = cands["dead_time:pos_sensor.y -> K_sx.u"].build(s)
    delay = built["dead_time_K_sx_u"]
    links = {frozenset((a.full_name, b.full_name)) for a, b in built.connections}
    assert frozenset(("pos_sensor.y", delay.u.full_name)) in links
    assert frozenset((delay.y.full_name, "K_sx.u")) in links
    built.compile()
    # an open loop (the specimen rig: a force command, sensors recorded only) has no feedback
    o = specimen_rig()
    assert cd.feedback_paths(o, ctx_for(o, {"F": 1e3, "x": 1e-3}, inputs=["F_cmd"])) == []


# ---- hydraulic models built from parts (Volumes, a Piston) ------------------------------------
def chambers_on_a_held_piston(p_A0=100e5, p_B0=0.0, V_A=1e-4, V_B=2e-4):
    """Two chamber Volumes on a Piston whose rod is held (Fixed): no flow but a leak."""
    from hydromech.components import hydraulic as hy
    s = System("held")
    a = s.add(hy.Volume("chamber_A", V=V_A, p0=p_A0))
    b = s.add(hy.Volume("chamber_B", V=V_B, p0=p_B0))
    piston = s.add(hy.Piston("piston"))
    ground = s.add(tr.Fixed("ground"))
    s.connect(a.port, piston.port_A)
    s.connect(b.port, piston.port_B)
    s.connect(piston.flange, ground.flange)
    s.add_output("p_A", a.p, unit="Pa")
    s.add_output("p_B", b.p, unit="Pa")
    return s


def test_a_leak_across_a_piston_joins_its_two_chambers(tmp_path):
    """A model built from Volumes and a Piston (no cylinder class) gets a cross-piston
    leakage and entrained air in each chamber.  The leak is a resistance R between the two
    chamber nodes: with the rod held, p_A - p_B decays as exp(-t / tau), tau = R / (E (1/V_A
    + 1/V_B)) (two compliances discharging into each other), and its coefficient is 1/R."""
    import numpy as np

    import hydromech
    s = chambers_on_a_held_piston()
    ctx = ctx_for(s, {"p_A": 2e6, "p_B": 2e6})
    cands = by_key(candidates_for(s, ctx))
    assert {"leakage:piston", "entrained_air:chamber_A", "entrained_air:chamber_B",
            "entrained_air:chamber_A, chamber_B"} <= set(cands)
    # the air of the whole oil: one fraction, the second chamber's tied to the first's
    assert cands["entrained_air:chamber_A, chamber_B"].tie == {
        "chamber_B.air_fraction": "chamber_A.air_fraction"}
    leak = cands["leakage:piston"]
    (fp,) = leak.params
    assert fp.lower < fp.initial < fp.upper
    R, E, V_A, V_B = 2e12, 1.295e9, 1e-4, 2e-4
    assert leak.translate({fp.name: R}) == {"coefficient": pytest.approx(1 / R)}
    fmu = leak.build(s).export_fmu(tmp_path / "leak.fmu")
    r = hydromech.simulate(fmu, stop_time=1.0, output=["p_A", "p_B"], output_interval=0.01,
                           start_values={fp.name: R}, tolerance=1e-10)
    tau = R / (E * (1 / V_A + 1 / V_B))
    dp = r["p_A"] - r["p_B"]
    assert dp == pytest.approx(100e5 * np.exp(-r["time"] / tau), rel=1e-6, abs=1.0)
    # volume is conserved: what leaves A enters B (equal-modulus oil)
    assert V_A * r["p_A"] + V_B * r["p_B"] == pytest.approx(V_A * 100e5, rel=1e-8)
    # the air candidate starts where the model starts, and its chamber softens with air
    air = cands["entrained_air:chamber_A"]
    built = air.build(s)
    assert built["chamber_A"].vars["p"].start == 100e5
    built.compile()


def test_a_volume_bound_to_a_composite_parameter_gets_no_air_candidate():
    """A Volume whose V is bound to its composite's parameter (a Modelica modifier) could not
    keep the binding through a replacement, so it is not offered one; the SingleActingCylinder
    (values passed down as numbers) gets air in its chamber and a leak to its vent."""
    from hydromech import Component, Param
    from hydromech.components import hydraulic as hy

    class BoundChamber(Component):
        V_c = Param(1e-4, "m3", "chamber volume")

        def setup(self):
            vol = self.add(hy.Volume("vol", V=self.V_c, p0=1e6))
            self.expose("port", vol.port)

    s = System("bound")
    src = s.add(hy.PressureSource("src", p=2e6))
    line = s.add(hy.LaminarResistance("line"))
    bc = s.add(BoundChamber("bc"))
    cyl = s.add(hy.SingleActingCylinder("cyl", p0=1e6))
    m = s.add(tr.Mass("m"))
    s.connect(src.port, line.port_a)
    s.connect(line.port_b, bc.port, cyl.port)
    s.connect(cyl.flange, m.flange)
    s.add_output("p", s["bc.vol"].p, unit="Pa")
    keys = set(by_key(candidates_for(s, ctx_for(s, {"p": 1e6}))))
    assert "entrained_air:bc.vol" not in keys
    assert {"entrained_air:cyl.chamber", "leakage:cyl.piston"} <= keys


def test_a_hydraulic_motor_gets_its_internal_leakage_and_its_oil_volume_air():
    """A rotary rig (a supply through a line into a motor driving an inertia): the motor's
    own C_leak is a leakage candidate (zero in the model, so the parameter maker skips it),
    ranged on the displaced flow at the recorded angular speed, and the line's Volume gets
    entrained air."""
    from hydromech.components import hydraulic as hy
    s = System("motor_rig")
    src = s.add(hy.PressureSource("src", p=100e5))
    line = s.add(hy.LaminarResistance("line", R=1e11))
    vol = s.add(hy.Volume("hose", V=2e-4, p0=0.0))
    motor = s.add(ro.RotaryHydraulicMotor("motor", D=1e-6, d_v=0.01))
    tank = s.add(hy.Tank("tank"))
    body = s.add(ro.Inertia("body", J=0.05))
    s.connect(src.port, line.port_a)
    s.connect(line.port_b, vol.port, motor.port_A)
    s.connect(motor.port_B, tank.port)
    s.connect(motor.flange, body.flange)
    s.add_output("p", vol.p, unit="Pa")
    s.add_output("w", body.w, unit="rad/s")
    cands = by_key(candidates_for(s, ctx_for(s, {"p": 1e6, "w": 50.0})))
    leak = cands["leakage:motor"]
    (fp,) = leak.params
    C = 1e-6 * 50.0 / 100e5           # the displaced flow at the recorded speed over p_s
    assert fp.name == "motor.C_leak"
    assert (fp.lower, fp.upper, fp.initial) == pytest.approx((1e-4 * C, C, 1e-2 * C))
    assert leak.units == ("Pa", "rad") and leak.build is None
    assert "entrained_air:hose" in cands
    cands["entrained_air:hose"].build(s).compile()


def test_a_directional_valve_gets_a_land_leakage_and_a_supply_sag():
    """The circuit from parts with a DirectionalValve43 (its lap a build-time value): the
    lands' clearance leakage G_leak is the null-leakage candidate, ranged on the land's rated
    conductance (C_d w x_max sqrt(2 p_s / rho) / p_s); the supply sag sits between the
    source and the valve, and the piston's leak is ranged on the same rated flow."""
    import math

    from parts_rig import parts_rig
    s = parts_rig(valve="directional")
    ctx = ctx_for(s, {"x_piston": 2e-3, "F_loadcell": 1e3, "p_A": 1e6, "p_B": 1e6},
                  inputs=["reference"])
    cands = by_key(candidates_for(s, ctx))
    v = s["valve"]
    p_s = s["supply"].params["p"].value
    w, x_max, C_d, rho = (v.params[k].value for k in ("w", "x_max", "C_d", "rho"))
    Q = C_d * w * x_max * math.sqrt(2 * p_s / rho)
    (g,) = cands["valve_underlap:valve"].params
    assert g.name == "valve.G_leak"
    assert (g.lower, g.upper, g.initial) == pytest.approx((1e-4 * Q / p_s, 0.2 * Q / p_s,
                                                           0.01 * Q / p_s))
    (r,) = cands["leakage:piston"].params
    assert r.initial == pytest.approx(100 * p_s / Q)
    sag = cands["supply_sag:supply.port--valve.port_P"]
    built = sag.build(s)
    built.compile()
    # the supply line's volume is twice the circuit's oil volume, here its two Volumes
    V_oil = s["chamber_A"].params["V"].value + s["chamber_B"].params["V"].value
    assert built["supply_line_valve_volume"].params["V"].value == pytest.approx(2 * V_oil)


# ---- play in a rotational drive train -------------------------------------------------------
def _motor_rig():
    import os
    import sys
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "examples"))
    from motor_rig import motor_rig
    return motor_rig()


def test_a_gearbox_and_a_torque_cell_get_backlash_candidates():
    """A rotary drive (examples/motor_rig.py: rotor, IdealGear, torque cell, shaft, load):
    backlash in the gear's mesh (the gear becomes a GearWithBacklash of its ratio) and at
    both sides of the torque cell (a ro.Backlash), the gap ranged on the recorded angle's
    spread; each flank contact rings at the record's Nyquist frequency on the inertias the
    gap separates (the load side's against the rotor's reflected through the gear)."""
    import math
    s = _motor_rig()
    dt = 1e-3
    ctx = ctx_for(s, {"phi_motor": 0.2, "phi_load": 0.02, "tau_shaft": 40.0}, dt=dt,
                  inputs=["reference"])
    cands = by_key(candidates_for(s, ctx))
    gear = cands["play:gearbox"]
    (b,) = gear.params
    assert b.name == "gearbox.b"
    assert (b.lower, b.upper, b.initial) == pytest.approx((1e-4 * 0.2, 0.5 * 0.2, 0.02 * 0.2))
    assert gear.units == ("N m", "rad") and gear.complexity == 1
    built = gear.build(s)
    g = built["gearbox"]
    assert isinstance(g, ro.GearWithBacklash) and g.params["ratio"].value == 10.0
    # the output side (torque cell, massless shaft end) had no inertia: it gets
    # PLAY_SIDE_MASS times the rotor's, reflected to the output by ratio^2
    J_a = 10.0**2 * s["rotor"].params["J"].value
    (added,) = [c for c in built.components.values()
                if isinstance(c, ro.Inertia) and c.name not in s.components]
    J_b = added.params["J"].value
    assert J_b == pytest.approx(cd.PLAY_SIDE_MASS * J_a, rel=1e-12)
    # the contact rings at the Nyquist frequency on the real inertias it separates: the
    # rotor (reflected) against the load, the nearest inertia beyond the massless shaft end
    J_load = s["load"].params["J"].value
    J = J_a * J_load / (J_a + J_load)
    w_n = math.pi / dt                       # the Nyquist frequency of the record [rad/s]
    assert g.params["c"].value == pytest.approx(J * w_n**2, rel=1e-12)
    assert g.params["d"].value == pytest.approx(2 * cd.CONTACT_ZETA * J * w_n, rel=1e-12)
    built.compile()
    for side in ("flange_a", "flange_b"):
        c = cands[f"play:torque_cell.{side}"]
        assert c.params[0].name == f"play_torque_cell_{side}.b"
        sb = c.build(s)
        elem = sb[f"play_torque_cell_{side}"]
        assert isinstance(elem, ro.Backlash)
        # both sides of the cut are massless: each gets 5 % of the nearer of the rotor
        # (through the gear) and the load (through the shaft), and the contact is stiff on
        # the real pair, the same as the gear's
        added = [x for x in sb.components.values()
                 if isinstance(x, ro.Inertia) and x.name not in s.components]
        assert [a.params["J"].value for a in added] == pytest.approx(
            [cd.PLAY_SIDE_MASS * min(J_a, J_load)] * 2, rel=1e-12)
        assert elem.params["c"].value == pytest.approx(J * w_n**2, rel=1e-12)
        sb.compile()


def test_an_existing_gear_backlash_is_refitted():
    s = _motor_rig()
    s.replace("gearbox", ro.GearWithBacklash("gearbox", ratio=10.0, b=3e-3))
    ctx = ctx_for(s, {"phi_motor": 0.2, "phi_load": 0.02, "tau_shaft": 40.0})
    c = by_key(candidates_for(s, ctx))["play:gearbox"]
    assert c.build is None and c.complexity == 0
    (b,) = c.params
    assert b.initial == 3e-3 and b.lower <= 1.5e-3 and b.upper >= 6e-3
