"""The diagnosis on a model built from a composite (the Actuator assembly added, its parts
named act.valve, act.cyl, ...): effects are placed and named at the parts by their full
names, and a low fit band (a slow fatigue profile on 4 s: 6.8 Hz) fits the truth."""
import pytest

import hydromech
from demo_rig import GAINS, PARAMETERS, actuator_options
from hydromech import System
from hydromech.components import hydraulic as hy
from hydromech.components import structure as st
from hydromech.components.assemblies import Actuator
from rig_recordings import record

CHANNELS = ["x_piston", "F_loadcell", "p_A", "p_B"]


def _rig(C_leak=0.0):
    """The demonstration rig (updated, rigid) with its friction linearised to the viscous
    part (no chatter), the Actuator added under the name 'act'."""
    p = PARAMETERS["updated"]
    s = System("composite_rig")
    ref = s.add_input("reference", unit="V")
    supply = s.add(hy.PressureSource("supply", p=p["P_s"]))
    tank = s.add(hy.Tank("tank"))
    opts = actuator_options(p, GAINS[("updated", "position")], m_rod=p["m_act"],
                            friction="viscous")
    opts["cylinder_params"]["C_leak"] = C_leak
    act = s.add(Actuator("act", **opts))
    beam = s.add(st.EulerBernoulliBeam(
        "beam", L=p["L"], E_b=p["E_b"], I=p["I"], rho_b=p["rho_b"], A_b=p["A_b"],
        n_el=int(p["n_el"]), n_modes=int(p["n_modes"]), zeta=p["zeta_b"], m_tip=p["m_tip"],
        m_basis=p["m_act"]))
    s.connect(supply.port, act.port_P)
    s.connect(tank.port, act.port_T)
    s.connect(act.flange, beam.tip)
    s.connect(ref, act.reference)
    cyl, valve = s["act.cyl"], s["act.valve"]
    s.add_output("u_valve", act.command.v, unit="V")
    s.add_output("x_spool", valve.x_v, unit="")
    s.add_output("x_piston", cyl.x, unit="m")
    s.add_output("F_loadcell", act.force.v, unit="N", nominal=1e3)
    s.add_output("p_A", cyl.p_A, unit="Pa", nominal=1e7)
    s.add_output("p_B", cyl.p_B, unit="Pa", nominal=1e7)
    s.add_output("p_supply", valve.port_P.p, unit="Pa", nominal=1e7)
    return s


@pytest.mark.slow
def test_a_leakage_inside_the_assembly_is_named_there_and_fitted(tmp_path):
    """Truth: cross-piston leakage 3e-12 m3/(s Pa) in act.cyl.  The fit band ends at 6.8 Hz,
    where the low-pass remembers 0.9 s: fitted on runs cut at the training window's end
    (the fault this test guards against) the leakage came out at 4.97e-12, 'improved' with
    x_piston 2.2x above its irreducible error."""
    rec = record(_rig(3e-12), tmp_path / "leak.csv", kind="fatigue", T=4.0)
    d = hydromech.diagnose(_rig(), rec, inputs=["reference"], outputs=CHANNELS,
                           candidates=["leakage", "valve_underlap", "gain", "parameter"],
                           max_effects=1, workdir=tmp_path / "w", progress=False)
    print(d.summary())
    assert [(e.effect, e.component) for e in d.missing] == [("leakage", "act.cyl")]
    assert d.missing[0].parameters["coefficient"] == pytest.approx(3e-12, rel=0.05)
    assert d.verdict == "explained"
