"""The Actuator assembly (components/assemblies.py): its physics against closed forms, its
hierarchical names, System.extend's flat names, and its errors."""
import math

import numpy as np
import pytest

import hydromech
from hydromech import ModelError, System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import structure as st
from hydromech.components import translational as tr
from hydromech.components.assemblies import Actuator

P_S = 210e5
VALVE = dict(A_port=3.3175e-6, C_d=0.611, rho=855.6, f_v=75.0, D_v=0.8891, K_v=1.0)
CYL = dict(A_p=5.497e-4, V_0=1.37e-4, E=1.295e9, S=0.125, p_A0=P_S / 2, p_B0=P_S / 2)


def _bench(control, extend=False, **kw):
    """An Actuator 'act' between a supply of P_S and a tank, its flange free, the reference
    an input; added (parts act.valve, ...) or extended (parts valve, ...).  The supply and
    tank are named a_supply, a_tank: before both 'act.*' and the parts' own names in
    sympy's order, so that a connection's alias keeps the same one of its two variables
    under either naming."""
    s = System("bench")
    ref = s.add_input("reference", unit="V")
    supply = s.add(hy.PressureSource("a_supply", p=P_S))
    tank = s.add(hy.Tank("a_tank"))
    act = (s.extend if extend else s.add)(Actuator("act", valve_params=VALVE,
                                                   cylinder_params=CYL, control=control, **kw))
    s.connect(supply.port, act.port_P)
    s.connect(tank.port, act.port_T)
    s.connect(ref, act.reference)
    cyl = s["cyl" if extend else "act.cyl"]
    s.add_output("x", cyl.x, unit="m")
    s.add_output("F", act.force.v, unit="N")
    return s


def _run(fmu, u, T, **kw):
    t = np.array([0.0, T])
    inp = np.array(list(zip(t, [u, u])), dtype=[("time", float), ("reference", float)])
    return hydromech.simulate(fmu, stop_time=T, input=inp, output=["x", "F"],
                              output_interval=1e-3, **kw)


def test_open_loop_rod_speed_is_the_land_flow_over_the_piston_area(tmp_path):
    """A free rod under a constant command: p_A = p_B = P_s/2 at constant speed (no load, no
    friction), so both lands pass C_d A_port K_v u sqrt(2 (P_s/2) / rho) and the rod moves at
    that flow over A_p.  The FMU parameter has the hierarchical name act.valve.K_v:
    doubling it doubles the speed."""
    s = _bench("open", friction="none", m_rod=10.0)
    u = 0.1
    v_closed = (VALVE["C_d"] * VALVE["A_port"] * VALVE["K_v"] * u
                * math.sqrt(P_S / VALVE["rho"]) / CYL["A_p"])
    fmu = s.export_fmu(tmp_path / "bench.fmu")
    for K_v in (1.0, 2.0):
        r = _run(fmu, u, 0.3, start_values={"act.valve.K_v": K_v})
        i, j = np.searchsorted(r["time"], [0.2, 0.3])
        v = (r["x"][j] - r["x"][i]) / (r["time"][j] - r["time"][i])
        assert v == pytest.approx(K_v * v_closed, rel=5e-3)
        assert np.max(np.abs(r["F"])) < 1e-6          # a free flange: the load cell reads 0


def test_position_loop_settles_on_reference_over_sensor_gain(tmp_path):
    """Position control against a spring (the structure's stiffness c): the controller's
    integral action takes the error to zero, so x = reference / K_sx, and the load cell
    reads the spring force c x, positive pushing the structure in +x."""
    c, K_sx, u = 6.7e4, 80.0, 0.4
    spring = tr.Spring("structure", c=c)
    s = _bench("position", friction="viscous", m_rod=10.0, K_sx=K_sx,
               controller_params=dict(K_p=0.45, K_i=0.01))
    s.add(spring)
    ground = s.add(tr.Fixed("ground"))
    s.connect(s["act"].flange, spring.flange_b)
    s.connect(spring.flange_a, ground.flange)
    r = _run(s.export_fmu(tmp_path / "bench.fmu"), u, 3.0)
    assert r["x"][-1] == pytest.approx(u / K_sx, rel=1e-3)
    assert r["F"][-1] == pytest.approx(c * u / K_sx, rel=1e-3)


def test_added_names_the_parts_under_the_assembly_and_extended_as_the_systems_own():
    """System.add: act.valve, act.valve.K_v; System.extend (Modelica's extends): valve,
    valve.K_v; otherwise the same model, equation for equation and in the same order."""
    added = _bench("position")
    assert {"act", "act.valve", "act.cyl", "act.loadcell", "act.ctrl",
            "act.friction"} <= set(added.components)
    extended = _bench("position", extend=True)
    assert {"act", "valve", "cyl", "loadcell", "ctrl", "friction"} <= set(extended.components)
    assert "act.valve" not in extended.components
    assert extended["valve"]._parent is extended["act"]
    flat, own = added.compile(), extended.compile()
    assert "act.valve.K_v" in {str(p) for p in flat.params}
    assert "valve.K_v" in {str(p) for p in own.params}

    def renamed(x):       # act.valve.x_v -> valve.x_v, der(act.cyl.x) -> der(cyl.x)
        return x.xreplace({v: v.func(v.name.replace("act.", ""), **v.assumptions0)
                           for v in x.free_symbols if "act." in v.name})

    assert [renamed(v) for v in flat.states] == own.states
    assert len(flat.blocks) == len(own.blocks)
    for a, b in zip(flat.blocks, own.blocks):
        assert [renamed(u) for u in a.unknowns] == b.unknowns
        assert [renamed(r) for r in a.residuals] == b.residuals
        assert (a.solution is None and b.solution is None) or renamed(a.solution) == b.solution
    assert {renamed(k): renamed(v) for k, v in flat.aliases.items()} == own.aliases


def test_the_demonstration_rig_is_the_hand_wired_rig_equation_for_equation():
    """examples/demo_rig.py:build_rig extends the Actuator; the rig as it was wired by hand
    (valve, cylinder, friction, rod, load cell, beam, controller) has the same equations
    (its states in another order: the beam's are added before the controller's)."""
    from demo_rig import PARAMETERS, build_rig
    p = PARAMETERS["updated"]
    s = System("demo_rig", "hand-wired")
    ref = s.add_input("reference", unit="V")
    supply = s.add(hy.PressureSource("supply", p=p["P_s"]))
    tank = s.add(hy.Tank("tank", p=0.0))
    valve = s.add(hy.ServoValve4Way("valve", **{k: p[k] for k in VALVE}))
    cyl = s.add(hy.DoubleActingCylinder("cyl", p_A0=p["P_s"] / 2, p_B0=p["P_s"] / 2,
                                        A_p=p["A_p"], V_0=p["V_0"], E=p["E"], S=p["S"]))
    housing = s.add(tr.Fixed("housing"))
    loadcell = s.add(tr.ForceSensor("loadcell"))
    fric = s.add(tr.StribeckFriction("friction", F_s=p["F_s"], F_c=p["F_c"], F_v=p["F_v"],
                                     c_v=p["c_v"], v_th=p["v_th"]))
    rod = s.add(tr.Mass("rod", m=p["m_act"]))
    beam = s.add(st.EulerBernoulliBeam("beam", L=p["L"], E_b=p["E_b"], I=p["I"],
                                       rho_b=p["rho_b"], A_b=p["A_b"], n_el=int(p["n_el"]),
                                       n_modes=int(p["n_modes"]), zeta=p["zeta_b"],
                                       m_tip=p["m_tip"], m_basis=p["m_act"]))
    ctrl = s.add(sg.ThesisController("ctrl", error_input=False, K_p=0.45, K_i=0.01, K_d=0.0))
    pos = s.add(tr.PositionSensor("pos_sensor"))
    k_fb = s.add(sg.Gain("K_sx", k=p["K_sx"]))
    for a, b in [(supply.port, valve.port_P), (tank.port, valve.port_T),
                 (valve.port_A, cyl.port_A), (valve.port_B, cyl.port_B),
                 (cyl.flange, loadcell.flange_a), (housing.flange, fric.flange_a),
                 (fric.flange_b, cyl.flange), (cyl.flange, rod.flange),
                 (loadcell.flange_b, beam.tip), (pos.flange, cyl.flange), (pos.y, k_fb.u),
                 (k_fb.y, ctrl.u_m), (ref, ctrl.u_s), (ctrl.y, valve.u)]:
        s.connect(a, b)
    s.add_output("u_valve", ctrl.y.v, unit="V")
    s.add_output("x_spool", valve.x_v, unit="")
    s.add_output("x_piston", cyl.x, unit="m")
    s.add_output("F_loadcell", loadcell.y.v, unit="N")
    s.add_output("p_A", cyl.p_A, unit="Pa")
    s.add_output("p_B", cyl.p_B, unit="Pa")
    s.add_output("p_supply", valve.port_P.p, unit="Pa")
    hand = str(s.compile()).splitlines()
    rig = str(build_rig("updated", friction=True).compile()).splitlines()
    assert hand[0] == rig[0]                      # the counts
    assert sorted(hand[2:]) == sorted(rig[2:])    # every equation and alias
    states = [sorted(lines[1].split(": ")[1].split(", ")) for lines in (hand, rig)]
    assert states[0] == states[1]


def test_bad_assembly_input_names_the_part():
    with pytest.raises(ModelError, match=r"Actuator 'a'.*m_rod must be > 0"):
        Actuator("a", friction="stick")
    with pytest.raises(ModelError, match=r"ServoValve4Way 'a.valve'.*K_vv"):
        Actuator("a", valve_params=dict(K_vv=1.0))
    with pytest.raises(ModelError, match=r"option valve_params"):
        Actuator("a", valve_params=[("K_v", 1.0)])
    s = System("s")
    with pytest.raises(ModelError, match="extend\\(\\) takes a composite"):
        s.extend(tr.Mass("m"))
    act = s.add(Actuator("a"))
    with pytest.raises(ModelError, match="already part of a system"):
        System("t").extend(act)


def test_replacing_the_rigs_actuator_is_building_the_rig_with_the_other_one():
    """System.replace of an extended composite: the demonstration rig with its Actuator
    swapped for one with viscous friction is the rig built with viscous friction (the same
    model, line for line: the parts come in at the old one's place); a replacement lacking
    a port that the outside is connected through is refused, and nothing changes."""
    from demo_rig import GAINS, PARAMETERS, actuator_options, build_rig
    p = PARAMETERS["updated"]
    rig = build_rig("updated", friction=True)
    before = str(rig.compile())
    with pytest.raises(ModelError, match=r"replacement has no port reference"):
        rig.replace("actuator", _NoReference("actuator"))
    assert str(rig.compile()) == before
    new = Actuator("actuator", **actuator_options(p, GAINS[("updated", "position")],
                                                   m_rod=p["m_act"], friction="viscous"))
    assert rig.replace("actuator", new) is new
    assert rig["friction"]._parent is new and "actuator.friction" not in rig.components
    assert str(rig.compile()) == str(build_rig("updated", friction="viscous").compile())


class _NoReference(Actuator):
    """An Actuator that exposes no reference (for the refusal above)."""
    def setup(self):
        super().setup()
        del self.exposed["reference"]
