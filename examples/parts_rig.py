"""A position-controlled actuator built from library parts, as in Simscape: a servo valve,
two chamber Volumes, a Piston, a rod Mass, a load cell and a spring-damper load, closed by a
PID on the position (RIG_SPEC §2 values for the valve, the chambers at the centre volume V_0
and the position gains).  No cylinder class: the diagnosis places its hydraulic effects on
the parts (leakage across the piston, entrained air in the chambers); see
tests/diagnose/test_diagnose_parts.py.

    python examples/parts_rig.py        # 2 s of the fatigue profile, the channels' ranges
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_rig import GAINS, PARAMETERS
from hydromech import System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from hydromech.components import valves as va


def parts_rig(C_leak=0.0, air=0.0, P_s=None, valve="servo", G_leak=0.0):
    """The actuator of this module as a System with the RIG_SPEC §5 channels as outputs;
    ``C_leak`` [m3/(s Pa)] > 0 adds a cross-piston leak (a LaminarResistance ``true_leak`` of
    R = 1/C_leak), ``air`` [-] > 0 makes the chambers EntrainedAirVolumes with that air
    fraction (both for recordings with a concealed effect); ``P_s`` [Pa] the supply pressure
    (default RIG_SPEC's), the chambers starting at half of it.  ``valve``: 'servo' (a
    ServoValve4Way, RIG_SPEC's) or 'directional' (a DirectionalValve43 with the same full land
    area and a static spool, its command the controller's output times K_v), whose lands
    leak G_leak [m3/(s Pa)]."""
    p = dict(PARAMETERS["updated"])
    p["P_s"] = p["P_s"] if P_s is None else P_s
    s = System("parts_rig")
    ref = s.add_input("reference", unit="V")
    supply = s.add(hy.PressureSource("supply", p=p["P_s"]))
    tank = s.add(hy.Tank("tank"))
    if valve == "servo":
        valve = s.add(hy.ServoValve4Way("valve", A_port=p["A_port"], C_d=p["C_d"],
                                        rho=p["rho"], f_v=p["f_v"], D_v=p["D_v"], K_v=p["K_v"]))
        command = valve.u
    elif valve == "directional":
        x_max = 1e-3
        valve = s.add(va.DirectionalValve43("valve", w=p["A_port"] / x_max, x_max=x_max,
                                            C_d=p["C_d"], rho=p["rho"], G_leak=G_leak))
        driver = s.add(sg.Gain("driver", k=p["K_v"]))
        s.connect(driver.y, valve.u)
        command = driver.u
    else:
        raise ValueError(f"parts_rig: valve = {valve!r}; use 'servo' or 'directional'")
    chamber = hy.EntrainedAirVolume if air else hy.Volume
    kw = dict(air_fraction=air) if air else {}
    a = s.add(chamber("chamber_A", V=p["V_0"], E=p["E"], p0=p["P_s"] / 2, **kw))
    b = s.add(chamber("chamber_B", V=p["V_0"], E=p["E"], p0=p["P_s"] / 2, **kw))
    piston = s.add(hy.Piston("piston", A=p["A_p"]))
    rod = s.add(tr.Mass("rod", m=p["m_act"]))
    cell = s.add(tr.ForceSensor("loadcell"))
    load = s.add(tr.SpringDamper("load", c=5e5, d=2e3))
    ground = s.add(tr.Fixed("ground"))
    pos = s.add(tr.PositionSensor("pos"))
    k_sx = s.add(sg.Gain("K_sx", k=p["K_sx"]))
    g = GAINS[("updated", "position")]
    ctrl = s.add(sg.PID("ctrl", error_input=False, K_p=g[0], K_i=g[1]))
    s.connect(supply.port, valve.port_P)
    s.connect(tank.port, valve.port_T)
    s.connect(valve.port_A, a.port, piston.port_A)
    s.connect(valve.port_B, b.port, piston.port_B)
    s.connect(piston.flange, rod.flange, cell.flange_a, pos.flange)
    s.connect(cell.flange_b, load.flange_a)
    s.connect(load.flange_b, ground.flange)
    s.connect(pos.y, k_sx.u)
    s.connect(ref, ctrl.u_s)
    s.connect(k_sx.y, ctrl.u_m)
    s.connect(ctrl.y, command)
    if C_leak:
        leak = s.add(hy.LaminarResistance("true_leak", R=1.0 / C_leak))
        s.connect(leak.port_a, piston.port_A)
        s.connect(leak.port_b, piston.port_B)
    s.add_output("u_valve", ctrl.y.v, unit="V")
    s.add_output("x_spool", valve.x_v if hasattr(valve, "x_v") else valve.x / valve.x_max,
                 unit="")
    s.add_output("x_piston", pos.y.v, unit="m")
    s.add_output("F_loadcell", cell.y.v, unit="N", nominal=1e3)
    s.add_output("p_A", a.p, unit="Pa", nominal=1e7)
    s.add_output("p_B", b.p, unit="Pa", nominal=1e7)
    s.add_output("p_supply", valve.port_P.p, unit="Pa", nominal=1e7)
    return s


if __name__ == "__main__":
    import numpy as np

    import hydromech
    from rig_recordings import excitation
    from hydromech.components import signal as sg
    s = parts_rig()
    t, ref = excitation("fatigue", 2.0, 1000.0)
    s.drive_input("reference", s.add(sg.TablePlayback("reference_signal", t, ref)).y)
    res = hydromech.simulate(s.export_fmu("parts_rig.fmu", overwrite=True), stop_time=2.0,
                             output=["x_piston", "F_loadcell", "p_A", "p_B"],
                             output_interval=1e-3)
    for ch in ("x_piston", "F_loadcell", "p_A", "p_B"):
        print(f"{ch:>10}: {np.min(res[ch]):.4g} .. {np.max(res[ch]):.4g}")
