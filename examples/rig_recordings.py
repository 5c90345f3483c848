"""Recordings of the demonstration rig made with hydromech's own simulator, with one effect
concealed at a time, realistic sensor noise and a choice of excitation.  They are the proof
cases of the diagnosis (tests/diagnose, examples/diagnose_demo.py): the diagnosis only ever
sees the CSV, never the model that made it.
"""
from __future__ import annotations

import os

import numpy as np
from scipy.signal import chirp

import hydromech
from demo_rig import CHANNELS, build_rig, fatigue_reference, profile_signal
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.diagnose import Recording

#: sensor noise (standard deviation, SI) of a typical rig's data acquisition
NOISE = {"u_valve": 1e-3, "x_spool": 1e-3, "x_piston": 2e-6, "F_loadcell": 5.0, "p_A": 2e4,
         "p_B": 2e4, "p_supply": 2e4}


#: supply sag case: the line's pressure drop at the valve's rated flow over the supply pressure
SAG_DROP = 0.1

#: clamping length [m] of the 'parameter' case's truth (the model has RIG_SPEC's updated 3.1013)
TRUE_L = 3.0


def excitation(kind: str, T: float, fs: float, seed: int = 0):
    """(t, reference [V]): 'fatigue' (0.2 s steps), 'sweep' (0.5-30 Hz log), 'wide_sweep'
    (1-200 Hz log: reaches the oil-column resonance) or 'sine' (3 Hz)."""
    t = np.arange(0, T, 1 / fs)
    if kind == "fatigue":
        times, loads = fatigue_reference(t_step=0.2, amplitude=0.4, n=int(T / 0.2) + 2, seed=seed)
        return t, profile_signal(times, loads, t)
    if kind == "sweep":
        return t, 0.15 * chirp(t, 0.5, T, 30.0, method="logarithmic") * np.minimum(t / 0.5, 1)
    if kind == "wide_sweep":
        return t, 0.1 * chirp(t, 1.0, T, 200.0, method="logarithmic") * np.minimum(t / 0.5, 1)
    if kind == "sine":
        return t, 0.3 * np.sin(2 * np.pi * 3.0 * t) * np.minimum(t / 0.5, 1)
    raise ValueError(f"excitation {kind!r}: use 'fatigue', 'sweep', 'wide_sweep' or 'sine'")


def truth_rig(effect: str, **rig):
    """The 'real' rig: build_rig(**rig) with ``effect`` concealed in it."""
    if effect == "play":
        return build_rig(interface="play", gap=0.2e-3, name="truth", **rig)
    if effect == "parameter":       # the beam is clamped shorter than modelled: 3.0 m, the
        return build_rig(name="truth", **{**rig, "L": TRUE_L})   # thesis' first estimate
    s = build_rig(name="truth", **rig)
    if effect == "none":
        return s
    if effect == "dead_time":
        d = s.add(sg.TransportDelay("true_delay", order=4, T=5e-3))
        s.insert(d, s["ctrl"].y, s["valve"].u, port_a="u", port_b="y")
    elif effect == "gain":
        s["valve"].params["K_v"].value *= 1.4
    elif effect == "leakage":
        s["cyl"].params["C_leak"].value = 3e-12
    elif effect == "valve_underlap":
        s["valve"].params["A_leak"].value = 0.03 * s["valve"].params["A_port"].value
    elif effect == "entrained_air":
        old = s["cyl"]
        p = {k: v.value for k, v in old.params.items()}
        s.replace("cyl", hy.EntrainedAirCylinder("cyl", p_A0=old.vars["p_A"].start,
                                                 p_B0=old.vars["p_B"].start,
                                                 air_fraction=0.02, **p))
    elif effect == "supply_sag":
        # a supply line between the pressure source and the valve: its resistance drops
        # SAG_DROP of the supply pressure at the valve's rated flow, its hose holds 0.5 l
        v = s["valve"]
        P_s = s["supply"].params["p"].value
        q_rated = (v.params["C_d"].value * v.params["A_port"].value
                   * np.sqrt(2 * P_s / v.params["rho"].value))
        line = hy.LaminarResistance("true_line", R=SAG_DROP * P_s / q_rated)
        s.insert(line, s["supply"].port, v.port_P, port_a="port_a", port_b="port_b")
        hose = s.add(hy.Volume("true_hose", V=0.5e-3, p0=P_s))
        s.connect(hose.port, v.port_P)
    elif effect == "friction":
        from hydromech.components import translational as tr
        g = s.add(tr.Fixed("true_ground"))
        f = s.add(tr.CoulombFriction("true_friction", F_c_pos=300.0, F_c_neg=300.0, F_v=200.0))
        s.connect(g.flange, f.flange_a)
        s.connect(f.flange_b, s["cyl"].flange)
    elif effect == "friction_asymmetric":
        from hydromech.components import translational as tr
        g = s.add(tr.Fixed("true_ground"))
        f = s.add(tr.CoulombFriction("true_friction", F_c_pos=400.0, F_c_neg=150.0, F_v=200.0))
        s.connect(g.flange, f.flange_a)
        s.connect(f.flange_b, s["cyl"].flange)
    else:
        raise ValueError(f"unknown concealed effect {effect!r}")
    return s


def make_recording(effect: str, path, *, kind="fatigue", T=8.0, fs=2000.0, seed=0,
                   **rig) -> Recording:
    """Simulate the truth rig with ``effect`` concealed, add sensor noise, write ``path``
    (CSV with the RIG_SPEC §5 channels) and return the Recording."""
    return record(truth_rig(effect, **rig), path, kind=kind, T=T, fs=fs, seed=seed)


def record(truth, path, *, kind="fatigue", T=8.0, fs=2000.0, seed=0, channels=None,
           noise=None) -> Recording:
    """Simulate the System ``truth`` (a rig with the 'reference' input and the RIG_SPEC §5
    outputs) on excitation ``kind`` (T [s], fs [Hz], seed of the fatigue profile), add the
    sensor noise NOISE, write ``path`` (CSV) and return the Recording.  Another machine
    gives its own ``channels`` (the input 'reference' first, then its outputs) and ``noise``
    (channel: standard deviation, SI)."""
    channels = CHANNELS if channels is None else channels
    noise = NOISE if noise is None else noise
    t, ref = excitation(kind, T, fs, seed)
    # the reference is a continuous signal that the acquisition samples: played back inside
    # the truth, exact between samples (an FMU input would be held over each step)
    pb = truth.add(sg.TablePlayback("reference_signal", t, ref))
    truth.drive_input("reference", pb.y)
    fmu = truth.export_fmu(os.path.splitext(os.fspath(path))[0] + "_truth.fmu", overwrite=True)
    res = hydromech.simulate(fmu, stop_time=t[-1], output=list(channels[1:]),
                             output_interval=1 / fs)
    n = min(t.size, res.size)
    rng = np.random.default_rng(seed + 1000)
    ch = {"reference": ref[:n]}
    for c in channels[1:]:
        ch[c] = res[c][:n] + rng.normal(0.0, noise[c], n)
    rec = Recording(res["time"][:n], ch, os.fspath(path))
    rec.to_csv(path)
    return rec


def equivalent_f_scale(L_model: float, L_true: float) -> float:
    """The modal frequency factor that gives the model's beam (clamping length L_model [m])
    the static tip compliance sum(phi_tip^2 / w^2) of a beam clamped at L_true: the truth of
    the 'parameter' case expressed in the model's own parameter beam.f_scale."""
    def compliance(L):
        beam = build_rig("updated", friction=False, L=L)["beam"]
        phi = beam.Phi[beam.tip_dof]
        return float(np.sum(phi**2 / beam.omega**2))
    return float(np.sqrt(compliance(L_model) / compliance(L_true)))


#: the proof cases: effect -> (excitation, principal parameter, truth, model value or None,
#: rig overrides of truth and model).  With a model value the fitted *deviation* from it must
#: match the true deviation (a 5 % stiffness error is not found by landing within 20 % of 1).
PROOF_CASES = {
    "none": ("fatigue", None, None, None, {}),
    "play": ("fatigue", "gap", 0.2e-3, None, {}),
    "dead_time": ("sweep", "delay", 5e-3, None, {}),   # a sweep tells a delay from a slow valve
    "friction": ("fatigue", "coulomb", 300.0, None, {}),
    "friction_asymmetric": ("sine", "coulomb_pos", 400.0, None, {}),
    "gain": ("fatigue", "factor", 1.4, 1.0, {}),
    "leakage": ("fatigue", "coefficient", 3e-12, None, {}),
    # entrained air only shows where the chamber pressure is low: a test at 50 bar supply
    "entrained_air": ("wide_sweep", "air_fraction", 0.02, None, {"P_s": 5e6}),
    "parameter": ("fatigue", "value", "f_scale", 1.0, {}),
    "supply_sag": ("fatigue", "resistance", "sag", None, {}),
}


def proof_truth(effect: str):
    """(excitation, parameter, truth value, model value, rig overrides) of a proof case."""
    kind, key, truth, ref, rig = PROOF_CASES[effect]
    if truth == "f_scale":
        from demo_rig import PARAMETERS
        truth = equivalent_f_scale(PARAMETERS["updated"]["L"], TRUE_L)
    elif truth == "sag":
        s = truth_rig("supply_sag", **rig)
        truth = s["true_line"].params["R"].value
    return kind, key, truth, ref, rig


def improvement(diagnosis) -> tuple[float, float]:
    """(NRMSE drop, excess drop) of the most improved channel: the whole-record NRMSE before
    over after, and the residual above the irreducible error (noise, the model's own chaos,
    tolerance) before over after (Diagnosis.excess_drop).  On a chattering rig the NRMSE of
    force and pressure is floored by the chaos' own error, the excess is not."""
    d = diagnosis
    drop = max(d.nrmse_before[c] / max(d.nrmse_after[c], 1e-12) for c in d.channels)
    excess = max(d.excess_drop().values(), default=1.0)
    return drop, excess


def top_answer(diagnosis, where: bool = False) -> str:
    """The top answer as a proof table prints it: the effect (and with ``where`` its
    component), then the alternatives the data cannot tell it from; 'none' if nothing."""
    if not diagnosis.missing:
        return "none"
    top = diagnosis.missing[0]
    text = f"{top.effect} at {top.component}" if where else top.effect
    if top.alternatives:
        text += " (or " + ", ".join(a["effect"] for a in top.alternatives) + ")"
    return text


def fit_cell(got, truth) -> str:
    """'fit / truth' of a proof table's principal parameter ('- / truth' without a fit)."""
    if isinstance(got, float):
        return f"{got:.4g} / {truth:.4g}"
    return f"- / {truth:.4g}" if truth is not None else ""


def answer_verdict(diagnosis, effect: str, key, truth, ref=None,
                   friction: bool = False) -> tuple[bool, str, float | None]:
    """(pass, why, fitted principal parameter) of a diagnosis of a concealed ``effect``: the
    top answer names it, its parameter ``key`` lies within 20 % of ``truth`` (with a model
    value ``ref``: the fitted deviation from ``ref`` within 20 % of the true one), and the
    most improved channel's error drops at least 5x (the NRMSE; with ``friction``, where the
    chatter floors the NRMSE, the excess over the irreducible error); for 'none', nothing is
    reported."""
    d = diagnosis
    if effect == "none":
        return (not d.missing, "nothing reported" if not d.missing else
                f"reported {d.missing[0].effect}", None)
    if not d.missing:
        return False, "nothing reported", None
    top = d.missing[0]
    got = top.parameters.get(key)
    drop, excess = improvement(d)
    if not isinstance(got, float):
        return False, f"top answer {top.effect} has no {key}", None
    err = abs((got - ref) / (truth - ref) - 1) if ref is not None else abs(got / truth - 1)
    shown = excess if friction else drop
    ok = top.effect == effect and err <= 0.2 and shown >= 5
    return ok, (f"{top.effect}, {key} {got:.4g} (truth {truth:.4g}), NRMSE drop {drop:.1f}x, "
                f"excess drop {excess:.1f}x"), got


def answered_truth(effect: str, truth, diagnosis, friction: bool = False):
    """The truth of a proof case's principal parameter (``truth``, from proof_truth) as the
    diagnosis answers it: with the rig's own friction on (``friction``), a refit of that
    friction (component 'friction') answers in total levels, so its truth is the concealed
    level plus the model's own Coulomb level [N]."""
    d = diagnosis
    if (friction and d.missing and d.missing[0].component == "friction"
            and effect.startswith("friction")):
        from demo_rig import PARAMETERS
        truth = truth + PARAMETERS["updated"]["F_c"]
    return truth


def proof_verdict(effect: str, diagnosis, friction: bool = False) -> tuple[bool, str]:
    """Whether a diagnosis of the proof case passes: answer_verdict with the case's truth
    as the diagnosis answers it (answered_truth); friction: the rig's own Stribeck friction
    is on in truth and model."""
    _, key, truth, ref, _ = proof_truth(effect)
    truth = answered_truth(effect, truth, diagnosis, friction)
    ok, why, _ = answer_verdict(diagnosis, effect, key, truth, ref, friction)
    return ok, why
