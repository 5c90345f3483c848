"""The NLR demonstration rig of the thesis (RIG_SPEC.md): one 10 kN servo-hydraulic actuator
pushing the tip of a clamped steel beam, under closed-loop position or force control.

``build_rig(...)`` returns the System; running the file exports the FMU, drives it with a
fatigue load profile in closed loop through fmpy and saves a plot of reference vs response:

    python examples/demo_rig.py [--params nominal|updated] [--interface rigid|play] [--out DIR]

The FMU has the input ``reference`` [V] and the outputs of RIG_SPEC §5: u_valve [V],
x_spool [-], x_piston [m], F_loadcell [N], p_A, p_B, p_supply [Pa].
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import sympy as sp

from hydromech import REQUIRED, Component, Option, System
from hydromech.components import hydraulic as hy
from hydromech.components.assemblies import Actuator
from hydromech.components import structure as st
from hydromech.components import translational as tr

#: RIG_SPEC §2, nominal (thesis chapter 5) and updated (chapter 6, appendix G) values
PARAMETERS = {
    "nominal": dict(P_s=210e5, rho=855.6, E=1.295e9, C_d=0.611, A_port=3.3175e-6, f_v=75.0,
                    D_v=0.8891, K_v=1.0, A_p=5.497e-4, S=0.125, V_0=1.37e-4, m_act=10.0,
                    F_c=260.0, F_s=600.0, F_v=218.75, c_v=25.0, v_th=1e-4, L=3.0,
                    E_b=210e9, I=2.8658e-6, rho_b=7456.14, A_b=0.0019, zeta_b=0.01,
                    n_el=60, n_modes=4, m_tip=0.0, g=0.17e-3, K_is=100e6, D_is=10e4,
                    K_sx=80.0, K_sf=4e-4),
}
PARAMETERS["updated"] = dict(PARAMETERS["nominal"], K_v=1.25, V_0=1.0581e-4, m_act=11.086,
                             F_c=250.0, F_s=650.0, F_v=105.0, c_v=22.8571, L=3.1013,
                             zeta_b=0.0083, m_tip=10.15)

#: controller gains (K_p, K_i, K_d): the thesis' hand tuning on the nominal plant (§5.4.3),
#: and gains stable with margin on the updated plant (RIG_SPEC §3)
GAINS = {("nominal", "position"): (3.5, 2.1, 0.0), ("updated", "position"): (0.45, 0.01, 0.0),
         ("nominal", "force"): (5.0, 2.5, 0.3), ("updated", "force"): (0.5, 0.05, 0.0)}

CHANNELS = ("reference", "u_valve", "x_spool", "x_piston", "F_loadcell", "p_A", "p_B",
            "p_supply")


class RealExpression(Component):
    """Signal source y = expr, an expression of other model variables (Modelica's
    RealExpression).  examples/multi_actuator_rig.py forms its load-cell forces with it (the
    rod masses lumped into the structure).  Ports: y"""
    expr = Option(REQUIRED, description="the output, a sympy expression of model variables")
    unit = Option("", description="unit of the output y")
    positional_args = ("expr", "unit")

    def setup(self):
        self.y = self.output("y", self.unit)

    def equations(self):
        return [sp.Eq(self.y.v, self.expr)]


def build_rig(params: str | dict = "updated", *, interface: str = "rigid", friction: bool = True,
              control: str = "position", K_p: float | None = None, K_i: float | None = None,
              K_d: float | None = None, gap: float | None = None, name: str = "demo_rig",
              **overrides) -> System:
    """The demonstration rig as a System.

    params: 'nominal', 'updated' or a full parameter dict like PARAMETERS[...]; overrides:
    single RIG_SPEC §2 values (e.g. V_0=1.2e-4, n_modes=6); interface: 'rigid' (rod and beam tip
    move together; m_act + m_tip are lumped on the tip DOF before the modal analysis, RIG_SPEC
    §3) or 'play' (a hard-stop interface of total free travel ``gap`` [m], default g = 0.17 mm,
    between the rod mass and the beam tip with m_tip); friction: Stribeck friction on the rod
    (True: the regularised StribeckFriction of RIG_SPEC §3; 'stick': the same levels with a true
    stick state, the rod a MassWithStickFriction; 'viscous': F_v only; False: none);
    control: 'position' (feedback K_sx x_piston) or 'force' (feedback K_sf F_loadcell);
    K_p, K_i, K_d: controller gains (defaults: GAINS)."""
    base = params if isinstance(params, dict) else PARAMETERS[params]
    p = dict(base, **overrides)
    if gap is not None:
        p["g"] = gap
    if interface not in ("rigid", "play"):
        raise ValueError(f"interface must be 'rigid' or 'play', not {interface!r}")
    if control not in ("position", "force", "open"):
        raise ValueError(f"control must be 'position', 'force' or 'open', not {control!r}")
    if friction not in (True, False, "viscous", "stick"):
        raise ValueError(f"friction must be True, False, 'viscous' or 'stick', not "
                         f"{friction!r}")
    stick = friction == "stick"
    key = "updated" if not isinstance(params, dict) and params == "updated" else "nominal"
    gains = list(GAINS[(key, "force" if control == "force" else "position")])
    for i, g in enumerate((K_p, K_i, K_d)):
        if g is not None:
            gains[i] = g

    s = System(name, f"NLR demonstration rig, {interface} interface, {control} control, "
                     f"friction {'stick' if stick else 'on' if friction else 'off'}")
    ref = s.add_input("reference", unit="V", description="controller reference")

    # supply and tank (RIG_SPEC §3); the actuator (valve, cylinder, rod with its friction,
    # load cell, controller) is the library's assembly, extended so that its parts keep the
    # rig's names: valve, cyl, friction, rod, loadcell, ctrl, ...
    supply = s.add(hy.PressureSource("supply", p=p["P_s"]))
    tank = s.add(hy.Tank("tank", p=0.0))
    # RIG_SPEC lumps m_act on the tip before the modal analysis; the rod stays a body of its
    # own on the actuator side of the load cell, which then reads the force on the structure
    # alone (the beam's m_basis takes the rod's inertia out of the tip force)
    act = s.extend(Actuator("actuator", **actuator_options(
        p, gains, m_rod=p["m_act"], control=control, K_sf=p["K_sf"],
        friction="stick" if stick else "viscous" if friction == "viscous"
        else "stribeck" if friction else "none")))
    s.connect(supply.port, act.port_P)
    s.connect(tank.port, act.port_T)

    beam_args = dict(L=p["L"], E_b=p["E_b"], I=p["I"], rho_b=p["rho_b"], A_b=p["A_b"],
                     n_el=int(p["n_el"]), n_modes=int(p["n_modes"]), zeta=p["zeta_b"])
    if interface == "rigid":
        beam = s.add(st.EulerBernoulliBeam("beam", m_tip=p["m_tip"], m_basis=p["m_act"],
                                           **beam_args))
        s.connect(act.flange, beam.tip)
    else:
        play = s.add(tr.Play("play", g=p["g"], K=p["K_is"], D=p["D_is"]))
        beam = s.add(st.EulerBernoulliBeam("beam", m_tip=p["m_tip"], **beam_args))
        s.connect(act.flange, play.flange_a)
        s.connect(play.flange_b, beam.tip)
    # controller: e = reference - sensor gain * feedback, u_valve = H(s) e (RIG_SPEC §3);
    # open loop: the reference is the valve command itself
    s.connect(ref, act.reference)
    return _add_channels(s, ref if control == "open" else act.command, s["valve"], s["cyl"],
                         act.force)


def actuator_options(p: dict, gains, **options) -> dict:
    """The keywords of an ``assemblies.Actuator`` for the RIG_SPEC §2 values ``p`` (as in
    PARAMETERS: valve, cylinder at P_s/2 in both chambers, Stribeck friction levels, K_sx
    [V/m]) and the controller ``gains`` (K_p, K_i, K_d); ``options``: the Actuator's other
    options (friction, m_rod [kg], control, K_sf [V/N], ...), which win."""
    return dict(
        valve_params=dict(A_port=p["A_port"], C_d=p["C_d"], rho=p["rho"], f_v=p["f_v"],
                          D_v=p["D_v"], K_v=p["K_v"]),
        cylinder_params=dict(p_A0=p["P_s"] / 2, p_B0=p["P_s"] / 2, A_p=p["A_p"],
                             V_0=p["V_0"], E=p["E"], S=p["S"]),
        friction_params=dict(F_s=p["F_s"], F_c=p["F_c"], F_v=p["F_v"], c_v=p["c_v"],
                             v_th=p["v_th"]),
        controller_params=dict(K_p=gains[0], K_i=gains[1], K_d=gains[2]),
        K_sx=p["K_sx"], **options)


def _add_channels(s, command, valve, cyl, force_signal):
    """The recorded channels of RIG_SPEC §5 as FMU outputs."""
    s.add_output("u_valve", command.v, unit="V", description="valve driver input")
    s.add_output("x_spool", valve.x_v, unit="", description="normalised spool position")
    s.add_output("x_piston", cyl.x, unit="m", description="piston position")
    s.add_output("F_loadcell", force_signal.v, unit="N", nominal=1e3,
                 description="load-cell force, positive pushing the beam tip in +x")
    s.add_output("p_A", cyl.p_A, unit="Pa", nominal=1e7, description="pressure in chamber A")
    s.add_output("p_B", cyl.p_B, unit="Pa", nominal=1e7, description="pressure in chamber B")
    s.add_output("p_supply", valve.port_P.p, unit="Pa", nominal=1e7,
                 description="supply pressure at the valve")
    return s


def s_der(x):
    from hydromech import der
    return der(x)


def fatigue_reference(t_step=0.2, amplitude=0.4, n=40, seed=1):
    """A fatigue load profile for the reference [V]: n condition loads of random level in
    [-amplitude, amplitude], starting and ending at 0, joined by thesis eq. 2.2 every t_step s.
    Returns (times, loads) of the conditions."""
    rng = np.random.default_rng(seed)
    loads = np.r_[0.0, amplitude * rng.uniform(-1, 1, n - 2), 0.0]
    return t_step * np.arange(n), loads


def profile_signal(times, loads, t):
    """The eq. 2.2 interpolation of the condition loads at times t [s]."""
    from hydromech.core.functions import Table, evaluate_table, table
    k = int(table(times, loads, sp.Symbol("x"), "cosine").args[0])
    return evaluate_table(k, t)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="updated", choices=["nominal", "updated"])
    ap.add_argument("--interface", default="rigid", choices=["rigid", "play"])
    ap.add_argument("--out", default=".")
    args = ap.parse_args(argv)
    import hydromech
    os.makedirs(args.out, exist_ok=True)
    rig = build_rig(args.params, interface=args.interface)
    fmu = rig.export_fmu(os.path.join(args.out, "demo_rig.fmu"), overwrite=True)
    print(f"exported {fmu} ({rig.last_export_timings})")
    times, loads = fatigue_reference()
    t = np.arange(0, times[-1] + 0.5, 1e-3)
    ref = profile_signal(times, loads, t)
    inp = np.zeros(t.size, dtype=[("time", float), ("reference", float)])
    inp["time"], inp["reference"] = t, ref
    res = hydromech.simulate(fmu, stop_time=t[-1], input=inp, output=list(CHANNELS[1:]),
                             output_interval=1e-3)
    x_ref = np.interp(res["time"], t, ref) / PARAMETERS[args.params]["K_sx"]
    err = np.max(np.abs(res["x_piston"] - x_ref)) / np.max(np.abs(x_ref)) * 100
    print(f"fatigue profile, 0.2 s steps: max tracking error {err:.1f} % of amplitude")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    ax[0].plot(res["time"], x_ref * 1e3, label="reference / K_sx")
    ax[0].plot(res["time"], res["x_piston"] * 1e3, label="x_piston")
    ax[0].set_ylabel("position [mm]"), ax[0].legend()
    ax[1].plot(res["time"], res["F_loadcell"] / 1e3)
    ax[1].set_ylabel("F_loadcell [kN]"), ax[1].set_xlabel("time [s]")
    fig.suptitle(f"demo rig ({args.params}, {args.interface}): fatigue profile in closed loop")
    png = os.path.join(args.out, "demo_rig_fatigue.png")
    fig.savefig(png, dpi=110)
    print(f"saved {png}")


if __name__ == "__main__":
    sys.exit(main())
