"""The demonstration rig split into two FMUs at its compliant interface, coupled by a
co-simulation master, against the monolithic FMU on the same fatigue profile.

The interface is the rig's play interface with the gap closed (RIG_SPEC §2-3: contact
stiffness K_is = 100e6 N/m, damping D_is = 1e5 N s/m between the load cell and the beam tip
with m_tip), i.e. a compliant load path.  The split:

    FMU 1 "actuator": controller, servo valve, cylinder, friction, rod mass, load cell, and the
        interface compliance K_is, D_is computing the force from the rod motion (states) and
        the beam tip position/velocity received as inputs (FlangeMotionInput,
        DamperToMotionInput); inputs s_tip, v_tip; outputs x_piston, F_loadcell, F_tip
    FMU 2 "beam": the modal beam with m_tip driven by the force input F_tip (FlangeForceInput);
        outputs s_tip, v_tip (and a_tip, unused here)

The compliance sits on the side that receives motion, so neither FMU differentiates an input.
The reference is a FatigueProfile inside FMU 1 and inside the monolithic FMU (build_rig with
interface='play', gap=0), so both see exactly the same excitation.

    python examples/cosim_split.py [--t-end 2] [--steps 1e-5,2e-5,5e-5,7e-5,1e-4,2e-4,5e-4,1e-3] [--no-libcosim]

prints a table of NRMSE (normalised by the monolithic signal's range) against the
communication step, for three fmpy masters (Jacobi and Gauss-Seidel with inputs held over a
step; Jacobi with the inputs extrapolated linearly through fmi2SetRealInputDerivatives),
friction on and off, then libcosim's fixed-step algorithm on the same FMUs, and last the line
``cosim vs monolithic: NRMSE x_piston <v>, F_loadcell <v>, comm step <h> s`` for the largest
step up to which the extrapolating Jacobi master is stable without friction (with friction on,
the stick-slip chatter of the updated rig amplifies any perturbation, so the error there
measures that sensitivity more than the coupling).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap

import numpy as np

from demo_rig import PARAMETERS, build_rig, fatigue_reference
from hydromech import System
from hydromech.components import adaptors as ad
from hydromech.components import signal as sg
from hydromech.components import structure as st
from hydromech.components import translational as tr


def _profile(s: System):
    """Drive the rig's ``reference`` input with the fatigue profile of demo_rig (internal, so
    every FMU sees the same smooth excitation, not a sampled one)."""
    times, loads = fatigue_reference()
    prof = s.add(sg.FatigueProfile("profile", loads, t_step=float(times[1] - times[0])))
    s.drive_input("reference", prof.y)
    return s


def build_monolithic(friction=True, params="updated") -> System:
    """The reference: the whole rig, interface = play with the gap closed (spring-damper)."""
    return _profile(build_rig(params, interface="play", gap=0.0, friction=friction,
                              name="rig_mono"))


def build_actuator(friction=True, params="updated") -> System:
    """FMU 1: the rig without the beam; the interface compliance reads the tip motion from
    inputs.  Outputs: the rig's channels and F_tip, the force on the beam tip [N]."""
    p = PARAMETERS[params]
    s = build_rig(params, interface="play", gap=0.0, friction=friction, name="rig_actuator")
    s.disconnect(s["play"].flange_b, s["beam"].tip)
    s.disconnect(s["loadcell"].flange_b, s["play"].flange_a)
    s.remove("play")
    s.remove("beam")
    rod_side = s["loadcell"].flange_b
    spring = s.add(tr.Spring("interface_spring", c=p["K_is"]))
    damper = s.add(ad.DamperToMotionInput("interface_damper", d=p["D_is"]))
    tip = s.add(ad.FlangeMotionInput("tip"))
    s.connect(rod_side, spring.flange_a, damper.flange)
    s.connect(spring.flange_b, tip.flange)
    s.connect(s.add_input("s_tip", unit="m", description="beam tip position", nominal=1e-3),
              tip.s)
    s.connect(s.add_input("v_tip", unit="m/s", description="beam tip velocity", nominal=1e-2),
              damper.v)
    s.add_output("F_tip", tip.f.v + damper.y.v, unit="N", nominal=1e3,
                 description="force of the actuator on the beam tip, +x")
    return _profile(s)


def build_beam(params="updated") -> System:
    """FMU 2: the modal beam with the interface mass m_tip, pushed by the input F_tip."""
    p = PARAMETERS[params]
    s = System("rig_beam", "the rig's beam driven by a tip force")
    beam = s.add(st.EulerBernoulliBeam("beam", L=p["L"], E_b=p["E_b"], I=p["I"],
                                       rho_b=p["rho_b"], A_b=p["A_b"], n_el=int(p["n_el"]),
                                       n_modes=int(p["n_modes"]), zeta=p["zeta_b"],
                                       m_tip=p["m_tip"]))
    tip = s.add(ad.FlangeForceInput("tip"))
    s.connect(tip.flange, beam.tip)
    f = s.add_input("F_tip", unit="N", nominal=1e3, description="force on the beam tip, +x")
    s.connect(f, tip.f)
    for name, port, unit in (("s_tip", tip.s, "m"), ("v_tip", tip.v, "m/s"),
                             ("a_tip", tip.a, "m/s2")):
        s.add_output(name, port, unit=unit)
    return s


# ---- a small fmpy master -------------------------------------------------------------------
class Slave:
    """One FMU as a co-simulation slave (fmpy's FMU2Slave), variables by name."""

    def __init__(self, fmu, name):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        self.md = read_model_description(str(fmu))
        self.dir = extract(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def set(self, values: dict):
        if values:
            self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def set_slopes(self, slopes: dict):
        """First time derivatives of inputs over the next step (fmi2SetRealInputDerivatives:
        the FMU then takes u(t) = u(t_c) + u' (t - t_c) inside the step)."""
        if slopes:
            self.fmu.setRealInputDerivatives([self.vr[n] for n in slopes], [1] * len(slopes),
                                             list(slopes.values()))

    def close(self):
        import shutil
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.dir, ignore_errors=True)


def run_master(fmus: dict, connections, step, t_end, record, method="jacobi", order=None,
               extrapolate=False):
    """Couple FMUs at the fixed communication step ``step`` [s] up to ``t_end``.

    fmus: {slave name: fmu path}; connections: [(src slave, output, dst slave, input)];
    record: [(slave, variable)] sampled at every communication point; method: 'jacobi' (all
    slaves step from the outputs of t_k) or 'gauss-seidel' (slaves step in ``order``, each
    from the newest outputs: those of t_{k+1} for the slaves already stepped).
    Inputs are held constant over a step (zero-order hold), or with ``extrapolate`` (Jacobi
    only) continued linearly from the last two exchanged values, (u_k - u_{k-1}) / step being
    passed as the input derivative, which removes the half-step lag of the hold.  Returns (times, {(slave,
    variable): array}, ok): ok is False when a slave refused a step or an output left the
    finite range (the run stops there)."""
    slaves = {n: Slave(f, n) for n, f in fmus.items()}
    order = list(order or fmus)
    n = int(round(t_end / step))
    times = step * np.arange(n + 1)
    out = {k: np.full(n + 1, np.nan) for k in record}
    srcs = {}
    for a, ya, b, ub in connections:
        srcs.setdefault(a, []).append(ya)
    latest = {a: dict(zip(ys, slaves[a].get(ys))) for a, ys in srcs.items()}

    def inputs_of(b):
        return {ub: latest[a][ya] for a, ya, bb, ub in connections if bb == b}

    def sample(k):
        for sl, v in record:
            out[(sl, v)][k] = slaves[sl].get([v])[0]

    before = {b: {} for b in order}
    ok = True
    try:
        for _ in order:                       # consistent start: inputs from initial outputs,
            for b in order:                   # passed along the chain until it settles
                slaves[b].set(inputs_of(b))
            for a, ys in srcs.items():
                latest[a] = dict(zip(ys, slaves[a].get(ys)))
        sample(0)
        for k in range(n):
            t = times[k]
            if method == "jacobi":
                for b in order:
                    now = inputs_of(b)
                    slaves[b].set(now)
                    if extrapolate:
                        slaves[b].set_slopes({u: (x - before[b].get(u, x)) / step
                                              for u, x in now.items()} if k else
                                             {u: 0.0 for u in now})
                        before[b] = now
                for b in order:
                    slaves[b].fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
                for a, ys in srcs.items():
                    latest[a] = dict(zip(ys, slaves[a].get(ys)))
            else:
                for b in order:
                    slaves[b].set(inputs_of(b))
                    slaves[b].fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
                    if b in srcs:
                        latest[b] = dict(zip(srcs[b], slaves[b].get(srcs[b])))
            sample(k + 1)
            if not all(np.isfinite(out[r][k + 1]) and abs(out[r][k + 1]) < 1e12 for r in record):
                ok = False
                break
    except Exception:                         # a slave refused the step: coupling diverged
        ok = False
    finally:
        for sl in slaves.values():
            sl.close()
    return times, out, ok


SPLIT_CONNECTIONS = [("actuator", "F_tip", "beam", "F_tip"),
                     ("beam", "s_tip", "actuator", "s_tip"),
                     ("beam", "v_tip", "actuator", "v_tip")]


def nrmse(y, ref):
    """Root-mean-square error of y against ref, over the range of ref."""
    return float(np.sqrt(np.mean((y - ref) ** 2)) / (np.max(ref) - np.min(ref)))


# ---- libcosim (OSP), in its own process: it segfaults on FMUs it dislikes -----------------
LIBCOSIM_SCRIPT = textwrap.dedent("""
    import json, sys
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    act, beam, step, t_end, conns, rec = (sys.argv[1], sys.argv[2], float(sys.argv[3]),
                                          float(sys.argv[4]), json.loads(sys.argv[5]),
                                          json.loads(sys.argv[6]))
    ex = CosimExecution.from_step_size(step_size=round(step * 1e9))
    idx = {}
    for name, path in (("actuator", act), ("beam", beam)):
        sl = CosimLocalSlave(fmu_path=path, instance_name=name)
        assert sl.ptr(), f"libcosim could not load {path}"
        idx[name] = ex.add_local_slave(local_slave=sl)
    vr = {name: {v.name.decode(): v.reference for v in ex.slave_variables(idx[name])}
          for name in idx}
    for a, ya, b, ub in conns:
        assert ex.connect_real_variables(idx[a], vr[a][ya], idx[b], vr[b][ub]) == 0, (a, ya, b, ub)
    n = round(t_end / step) + 10
    obs = CosimObserver.create_time_series(buffer_size=n)     # default keeps 10000 samples
    ex.add_observer(observer=obs)
    for sl, v in rec:
        obs.start_time_series(idx[sl], value_reference=vr[sl][v],
                              variable_type=CosimVariableType.REAL)
    ok = ex.simulate_until(target_time=round(t_end * 1e9))
    res = {}
    for sl, v in rec:
        t, _, y = obs.time_series_real_samples(idx[sl], vr[sl][v], from_step=0, sample_count=n)
        res[f"{sl}.{v}"] = list(y)
    print(json.dumps({"ok": bool(ok), "t": [x * 1e-9 for x in t], **res}))
""")


def run_libcosim(act, beam, step, t_end, record):
    """The split in libcosim's fixed-step (Jacobi) algorithm; returns (times, {key: array})
    or raises RuntimeError with what libcosim said."""
    proc = subprocess.run([sys.executable, "-c", LIBCOSIM_SCRIPT, str(act), str(beam),
                           str(step), str(t_end), json.dumps(SPLIT_CONNECTIONS),
                           json.dumps(record)], capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        raise RuntimeError(f"libcosim failed (exit {proc.returncode}): {proc.stderr[-1500:]}")
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    return np.array(got["t"]), {tuple(k.split(".", 1)): np.array(v) for k, v in got.items()
                                if "." in k}, got["ok"]


def _row(label, h, errors):
    cells = "".join(f"{e:>18.2e}" if isinstance(e, float) else f"{e:>18}" for e in errors)
    print(f"{label:<14}{h:>14.1e}{cells}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--steps", default="1e-5,2e-5,5e-5,7e-5,1e-4,2e-4,5e-4,1e-3")
    ap.add_argument("--no-libcosim", action="store_true")
    ap.add_argument("--out", default=None, help="folder for the FMUs (default: a temporary one)")
    args = ap.parse_args(argv)
    from fmpy.validation import validate_fmu
    steps = sorted(float(h) for h in args.steps.split(","))
    out = args.out or tempfile.mkdtemp(prefix="cosim_split_")
    os.makedirs(out, exist_ok=True)
    record = [("actuator", "x_piston"), ("actuator", "F_loadcell")]
    final = None
    for friction in (True, False):
        tag = "friction" if friction else "nofriction"
        paths = {}
        for key, build in (("mono", build_monolithic), ("actuator", build_actuator),
                           ("beam", build_beam)):
            system = build(friction) if key != "beam" else build()
            paths[key] = system.export_fmu(os.path.join(out, f"{key}_{tag}.fmu"), overwrite=True)
            problems = validate_fmu(str(paths[key]))
            assert not problems, f"{key}: fmpy validation: {problems}"
        print(f"\nfriction {'on' if friction else 'off'}: monolithic, actuator and beam FMUs "
              f"exported to {out}, fmpy validation passed; {args.t_end:g} s of the fatigue "
              "profile")
        t_m, mono, _ = run_master({"mono": paths["mono"]}, [], steps[0], args.t_end,
                                  [("mono", "x_piston"), ("mono", "F_loadcell")])

        def errors(t, res, n=None):
            n = len(t) if n is None else n
            return [nrmse(res[r][:n], np.interp(t[:n], t_m, mono[("mono", r[1])]))
                    for r in record]

        print(f"{'master':<14}{'comm step [s]':>14}{'NRMSE x_piston':>18}{'NRMSE F_loadcell':>18}")
        jacobi = {}
        for label, method, extrap in (("jacobi", "jacobi", False),
                                      ("gauss-seidel", "gauss-seidel", False),
                                      ("jacobi+extrap", "jacobi", True)):
            stable_so_far = True
            for h in steps:
                t, res, ok = run_master({"beam": paths["beam"], "actuator": paths["actuator"]},
                                        SPLIT_CONNECTIONS, h, args.t_end, record, method=method,
                                        order=["beam", "actuator"], extrapolate=extrap)
                if not ok:
                    _row(label, h, ["unstable"] * 2)
                    stable_so_far = False
                    continue
                ex, ef = errors(t, res)
                _row(label, h, [ex, ef])
                if label == "jacobi":
                    jacobi[h] = (t, res)
                if extrap and not friction and stable_so_far:
                    final = (ex, ef, h)       # the largest step of the stable range from below
        if args.no_libcosim:
            continue
        for h in steps:
            try:
                t, res, ok = run_libcosim(paths["actuator"], paths["beam"], h, args.t_end, record)
            except RuntimeError as e:
                print(f"libcosim could not run the split: {e}")
                break
            n = min(len(t), *(len(v) for v in res.values()))
            if not ok or not all(np.all(np.isfinite(v[:n])) for v in res.values()):
                _row("libcosim", h, ["unstable"] * 2)
                continue
            ex, ef = errors(t, res, n)
            same = ""
            if h in jacobi:
                tj, rj = jacobi[h]
                d = max(np.max(np.abs(res[r][:n] - np.interp(t[:n], tj, rj[r])))
                        / np.ptp(rj[r]) for r in record)
                same = f"   (vs the fmpy Jacobi master: {d:.1e} of the range)"
            _row("libcosim", h, [ex, ef])
            if same:
                print(same)
    if final is None:
        print("cosim vs monolithic: NRMSE x_piston nan, F_loadcell nan, comm step nan s "
              "(unstable at every step)")
    else:
        print(f"cosim vs monolithic: NRMSE x_piston {final[0]:.2e}, F_loadcell {final[1]:.2e}, "
              f"comm step {final[2]:g} s")


if __name__ == "__main__":
    sys.exit(main())
