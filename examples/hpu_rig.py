"""The demonstration rig (examples/demo_rig.py) fed by a hydraulic power unit through hoses.

``build_hpu_rig(...)`` takes ``demo_rig.build_rig`` and replaces its ideal supply by a power
unit and hoses:

    tank -> Pump -> outlet volume -> CheckValve -> HPU node {Accumulator, ReliefValve -> tank}
         -> PressureDrop (pressure filter) -> supply hose (Line) -> servo valve P
    servo valve T -> return hose (Line) -> tank
    servo valve A, B -> hoses (Line) -> cylinder chambers A, B   (hoses=True)

With the A/B hoses the line volume V_l = 7.42e-5 m3 the updated V_0 lumps into each chamber
(RIG_SPEC §2) moves into the hoses (2.34 m of 6.35 mm bore hold it), so the total oil volume
is the rig's; what the hoses add is the oil's inertia, its friction and the wave travel.
Running the file prints the supply-pressure sag under the fatigue profile (two amplitudes)
and the coupled eigenfrequencies with and without hoses, and saves a plot:

    python examples/hpu_rig.py [--out DIR] [--segments N]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_rig import PARAMETERS, build_rig, fatigue_reference, profile_signal  # noqa: E402

from hydromech.components import hydraulic as hy  # noqa: E402
from hydromech.components import line as ln  # noqa: E402
from hydromech.components import power_unit as pu  # noqa: E402
from hydromech.components import signal as sg  # noqa: E402

#: the power unit and the hoses (a small HPU for a 10 kN actuator)
HPU = dict(
    pump_D=2.5e-6,            # m3/rev: 2.5 cm3/rev
    pump_speed=151.84,        # rad/s: 1450 rpm
    pump_eta_v=0.95,          # at 210 bar and its running speed
    p_crack=200e5,            # relief cracking pressure [Pa]
    p_set=210e5,              # relief pressure at the full pump flow (the rig's P_s)
    acc_V_g=1e-3,             # accumulator gas volume [m3] (1 l)
    acc_p_pre=140e5,          # precharge [Pa]
    filter_dp=1e5,            # pressure filter: 1 bar at 20 l/min
    filter_q=20e-3 / 60,
    supply_L=5.0, supply_d=0.0127,      # supply hose: 5 m of 1/2"
    return_L=5.0, return_d=0.019,       # return hose: 5 m of 3/4"
    hose_L=2.34,                        # valve -> cylinder hoses [m], volume V_l each
    E_hose=1.295e9,                     # effective bulk modulus of the hoses [Pa]
)
#: stroke used with the A/B hoses: the chamber left in the cylinder (V_0 - V_l = 3.16e-5 m3)
#: must exceed A_p S, so the end stops move to +-50 mm (the profiles travel a few mm)
S_HOSES = 0.05


def pump_flow(p=None, h=HPU):
    """Delivered pump flow [m3/s] against the gauge pressure p [Pa] (default: the relief
    setting p_set), eta_v rated at 210 bar and the running speed."""
    p = h["p_set"] if p is None else p
    ideal = h["pump_D"] * h["pump_speed"] / (2 * np.pi)
    return ideal - (1 - h["pump_eta_v"]) * ideal * p / 210e5


def hose_diameter(L=None):
    """Bore [m] of a valve-cylinder hose of length L that holds the line volume V_l."""
    return np.sqrt(4 * 7.42e-5 / (np.pi * (L or HPU["hose_L"])))


def build_hpu_rig(params="updated", *, hoses=True, supply=True, segments=6, hpu=None,
                  name="hpu_rig", **kw):
    """The demo rig with its ideal supply replaced by the power unit and hoses (supply=True)
    and/or with valve-cylinder hoses (hoses=True); further keywords go to build_rig
    (control, friction, interface, K_p, ...).  segments: n of every Line."""
    h = dict(HPU, **(hpu or {}))
    p = dict(PARAMETERS[params]) if isinstance(params, str) else dict(params)
    overrides = {}
    if hoses:
        overrides = dict(V_0=p["V_0"] - 7.42e-5, S=S_HOSES)
    s = build_rig(params, name=name, **overrides, **kw)
    valve, cyl, tank = s["valve"], s["cyl"], s["tank"]
    P_s = p["P_s"]
    if supply:
        s.disconnect(s["supply"].port, valve.port_P)
        s.remove("supply")
        Q = pump_flow(h=h)
        pump = s.add(pu.Pump("pump", D=h["pump_D"], eta_v=h["pump_eta_v"],
                             w_nom=h["pump_speed"], p_nom=210e5))
        speed = s.add(sg.Constant("pump_speed", k=h["pump_speed"]))
        outlet = s.add(hy.Volume("pump_outlet", V=0.05e-3, E=p["E"], p0=P_s))
        check = s.add(pu.CheckValve("check", rho=p["rho"]))
        acc = s.add(pu.Accumulator("acc", V_g=h["acc_V_g"], p_pre=h["acc_p_pre"],
                                   V_f_max=0.9 * h["acc_V_g"], p0=P_s))
        relief = s.add(pu.ReliefValve("relief", p_crack=h["p_crack"],
                                      G=Q / (h["p_set"] - h["p_crack"])))
        filt = s.add(pu.PressureDrop("filter", dp_nom=h["filter_dp"], q_nom=h["filter_q"]))
        sup = s.add(ln.Line("supply_hose", n=segments, ends="av_vb", L=h["supply_L"],
                            d=h["supply_d"], E_eff=h["E_hose"], rho=p["rho"], p0=P_s))
        ret = s.add(ln.Line("return_hose", n=segments, ends="av_b", L=h["return_L"],
                            d=h["return_d"], E_eff=h["E_hose"], rho=p["rho"]))
        s.connect(speed.y, pump.w_in)
        s.connect(tank.port, pump.port_a, relief.port_b)
        s.connect(pump.port_b, outlet.port, check.port_a)
        s.connect(check.port_b, acc.port, relief.port_a, filt.port_a)
        s.connect(filt.port_b, sup.port_a)
        s.connect(sup.port_b, valve.port_P)
        s.insert(ret, valve.port_T, tank.port, port_a="port_a", port_b="port_b")
        s.add_output("p_acc", acc.p, unit="Pa", nominal=1e7,
                     description="pressure at the accumulator (HPU node)")
        s.add_output("V_acc", acc.V_f, unit="m3", nominal=1e-4,
                     description="fluid volume in the accumulator")
        s.add_output("q_relief", relief.q, unit="m3/s", nominal=1e-5,
                     description="flow over the relief valve")
        s.add_output("q_pump", pump.q, unit="m3/s", nominal=1e-5,
                     description="delivered pump flow")
        s.add_output("p_pump", pump.port_b.p, unit="Pa", nominal=1e7,
                     description="pump outlet pressure")
    if hoses:
        d = hose_diameter(h["hose_L"])
        for side in "AB":
            hose = ln.Line(f"hose_{side}", n=segments, ends="av_b", L=h["hose_L"], d=d,
                           E_eff=h["E_hose"], rho=p["rho"], p0=P_s / 2)
            s.insert(hose, getattr(valve, f"port_{side}"), getattr(cyl, f"port_{side}"),
                     port_a="port_a", port_b="port_b")
    return s


def fatigue_run(fmu, amplitude, params="updated"):
    """The demo rig's fatigue profile (0.2 s steps) at ``amplitude`` [V]: (the result array,
    the flow demand A_p |d x_ref / dt| [m3/s] of the reference on the result's times)."""
    import hydromech
    times, loads = fatigue_reference(amplitude=amplitude)
    t = np.arange(0, times[-1] + 0.5, 1e-3)
    inp = np.zeros(t.size, dtype=[("time", float), ("reference", float)])
    inp["time"], inp["reference"] = t, profile_signal(times, loads, t)
    res = hydromech.simulate(fmu, stop_time=t[-1], input=inp, output_interval=1e-3,
                             output=["x_piston", "p_supply", "p_acc", "V_acc", "q_relief",
                                     "p_A", "p_B"])
    p = PARAMETERS[params]
    x_ref = np.interp(res["time"], t, inp["reference"]) / p["K_sx"]
    return res, p["A_p"] * np.abs(np.gradient(x_ref, res["time"]))


def coupled_modes(workdir, segments, name, **variant):
    """Lightly damped (zeta < 0.1) eigenfrequencies [Hz] of the open-loop plant (friction
    linearised to its viscous part, as the thesis and examples/rig_numbers.py do), and the
    frequency response u -> x_piston on a grid, for one variant of the rig."""
    from hydromech.analysis import linearise
    hpu = variant.pop("hpu", None)
    rig = build_hpu_rig("updated", control="open", friction="viscous", segments=segments,
                        name=name, hpu=hpu, **variant)
    fmu = rig.export_fmu(os.path.join(workdir, f"{name}.fmu"), overwrite=True)
    lin = linearise(fmu, inputs=["reference"], outputs=["x_piston"])
    f, z = lin.eig(oscillatory_only=True)
    grid = np.logspace(0, np.log10(600), 800)
    return np.sort(f[z < 0.1]), grid, lin.freqresp(grid, "reference", "x_piston")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=".")
    ap.add_argument("--segments", type=int, default=6)
    ap.add_argument("--amplitudes", default="0.4,2.0")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="hpu_rig_")
    fmt = lambda v: ", ".join(f"{x:.4g}" for x in v if x < 600)  # noqa: E731

    # -- coupled eigenfrequencies: lumped line volume vs hoses --------------------------------
    variants = [("ideal supply, line volume lumped into V_0 (demo rig)",
                 dict(hoses=False, supply=False)),
                ("power unit + supply/return hoses, line volume lumped",
                 dict(hoses=False, supply=True)),
                ("ideal supply, valve-cylinder hoses (E_eff = 1.295e9 Pa)",
                 dict(hoses=True, supply=False)),
                ("ideal supply, valve-cylinder hoses (E_eff = 0.6e9 Pa)",
                 dict(hoses=True, supply=False, hpu=dict(E_hose=0.6e9)))]
    modes = []
    for k, (label, variant) in enumerate(variants):
        f, grid, H = coupled_modes(work, args.segments, f"plant_{k}", **dict(variant))
        modes.append((label, f, grid, H))
        print(f"coupled eigenfrequencies, {label}: {fmt(f)} Hz")

    # -- supply sag under the fatigue profile --------------------------------------------------
    rig = build_hpu_rig("updated", segments=args.segments)
    fmu = rig.export_fmu(os.path.join(work, "hpu_rig.fmu"), overwrite=True)
    from fmpy.validation import validate_fmu
    problems = validate_fmu(str(fmu))
    print(f"{os.path.basename(fmu)}: {len(rig.components)} components, fmpy validation "
          f"{'passed' if not problems else problems}")
    print(f"pump flow at the relief setting {pump_flow() * 6e4:.2f} l/min; relief "
          f"{HPU['p_crack'] / 1e5:.0f} bar cracking, {HPU['p_set'] / 1e5:.0f} bar at full flow")
    runs = []
    for amp in (float(a) for a in args.amplitudes.split(",")):
        res, demand = fatigue_run(fmu, amp)
        ps = res["p_supply"]
        runs.append((amp, res))
        print(f"fatigue profile {amp:g} V ({amp / 80 * 1e3:.1f} mm): supply at the valve "
              f"min {ps.min() / 1e5:.2f} bar, mean {ps.mean() / 1e5:.2f} bar, max "
              f"{ps.max() / 1e5:.2f} bar (sag {(HPU['p_set'] - ps.min()) / 1e5:.2f} bar); "
              f"accumulator {res['V_acc'].min() * 1e6:.0f}..{res['V_acc'].max() * 1e6:.0f} "
              f"cm3, relief flow min {res['q_relief'].min() * 6e4:.2f} l/min; actuator "
              f"demand mean {demand.mean() * 6e4:.2f}, peak {demand.max() * 6e4:.2f} l/min")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(9, 9))
    for amp, res in runs:
        ax[0].plot(res["time"], res["p_supply"] / 1e5, label=f"valve port P, {amp:g} V")
        ax[0].plot(res["time"], res["p_acc"] / 1e5, "--", lw=0.8, label=f"accumulator, {amp:g} V")
        ax[1].plot(res["time"], res["x_piston"] * 1e3, label=f"{amp:g} V")
    ax[0].set_ylabel("supply pressure [bar]"), ax[0].legend(fontsize=7, ncol=2)
    ax[0].set_title("supply sag under the fatigue profile (updated rig, position control)")
    ax[1].set_ylabel("x_piston [mm]"), ax[1].set_xlabel("time [s]"), ax[1].legend(fontsize=7)
    for label, f, grid, H in modes:
        ax[2].loglog(grid, np.abs(H), label=label, lw=0.9)
    ax[2].set_xlabel("frequency [Hz]"), ax[2].set_ylabel("|x_piston / u| [m/V]")
    ax[2].set_title("open-loop plant, friction viscous: hoses shift the coupled modes")
    ax[2].legend(fontsize=7)
    fig.tight_layout()
    png = os.path.join(args.out, "hpu_rig.png")
    fig.savefig(png, dpi=100)
    print(f"saved {png}")


if __name__ == "__main__":
    sys.exit(main())
