"""What the design studies of the demonstration rig share (study_play.py, study_speed.py,
tune_controller.py): the rig FMUs, built once into the output directory; fatigue load profiles
in newtons and the reference voltages that apply them; the load metrics.

Loads are forces on the test article [N].  Under force control the reference is K_sf F; under
position control it is K_sx F / k, the piston position that puts the load F on the beam
statically (k: the modal model's static tip stiffness), so both controllers are judged by the
same number, the load-cell force against the load profile, as a fatigue test is (thesis §2.2.1,
Figure 2.6).
"""
from __future__ import annotations

import functools
import os

import numpy as np

from demo_rig import GAINS, PARAMETERS, build_rig, fatigue_reference, profile_signal
from hydromech import study
from hydromech.components import structure as st

#: gains (K_p, K_i, K_d) found by examples/tune_controller.py (position control, updated plant,
#: fatigue profile of 0.2 s steps, 5 mm amplitude; GM >= 6 dB and PM >= 45 deg at every
#: crossover of the linearised loop).  K_i / K_d is then an effective proportional gain and
#: 293 K_d [rad/s] a low-pass that rolls the loop off before the 50 and 89 Hz modes.
TUNED_POSITION_GAINS = (0.08366, 1.421, 0.7573)

#: the same for force control, tuned on a profile of 1 s steps (python
#: examples/tune_controller.py --control force --t-step 1): the margins cap the bandwidth at
#: 1.5 Hz (the 50 and 89 Hz modes stand 30-50 dB above the loop's low-frequency gain in the
#: force channel); on 0.2 s steps no gains that meet them track at all
TUNED_FORCE_GAINS = (0.009467, 0.01083, 0.02266)

#: friction without its breakaway hump (F_s = F_c): the Stribeck curve of the updated rig
#: (F_s = 650 N against F_c = 250 N) makes the piston stick and slip at 85-90 Hz whatever the
#: gains (RIG_SPEC §3), a few hundred newtons in the load cell; the thesis recommends
#: low-friction (hydrostatic) actuators for exactly this (§5.2.1)
NO_STICTION = {"friction.F_s": 250.0}

#: the load profile of the studies: condition loads within +-LOAD_AMPLITUDE [N]
LOAD_AMPLITUDE = 600.0
N_CONDITIONS = 20


def rig_fmu(out_dir, *, params="updated", interface="rigid", control="position",
            rebuild=False):
    """Path of the rig FMU for these build options, exported once into out_dir (gains and the
    play gap are FMU parameters, so they are not build options)."""
    path = os.path.join(out_dir, f"rig_{params}_{interface}_{control}.fmu")
    if rebuild or not os.path.exists(path):
        os.makedirs(out_dir, exist_ok=True)
        build_rig(params, interface=interface, control=control).export_fmu(path,
                                                                           overwrite=True)
    return path


def gain_values(gains, controller="ctrl"):
    """{ctrl.K_p: ..., ctrl.K_i: ..., ctrl.K_d: ...} of a gain triple."""
    return dict(zip((f"{controller}.K_p", f"{controller}.K_i", f"{controller}.K_d"),
                    (float(g) for g in gains)))


def static_stiffness(params="updated") -> float:
    """Static tip stiffness [N/m] of the rig's modal beam model (its n_modes modes)."""
    p = PARAMETERS[params]
    beam = st.EulerBernoulliBeam("beam", L=p["L"], E_b=p["E_b"], I=p["I"], rho_b=p["rho_b"],
                                 A_b=p["A_b"], n_el=int(p["n_el"]), n_modes=int(p["n_modes"]))
    phi = beam.Phi[beam.tip_dof]
    return 1.0 / float(np.sum(phi**2 / beam.omega**2))


def volts_per_newton(control, params="updated") -> float:
    """Reference voltage per newton of load: K_sf, or K_sx / k for position control."""
    p = PARAMETERS[params]
    return p["K_sf"] if control == "force" else p["K_sx"] / static_stiffness(params)


def load_profile(t_step, amplitude=LOAD_AMPLITUDE, n=N_CONDITIONS, seed=1):
    """(condition times [s], condition loads [N]): the demo rig's fatigue profile."""
    return fatigue_reference(t_step=t_step, amplitude=amplitude, n=n, seed=seed)


def reference_input(t_step, v_per_n, *, amplitude=LOAD_AMPLITUDE, n=N_CONDITIONS,
                    dt=1e-3, settle=0.5):
    """The FMU input table (time, reference [V]) of the load profile, with ``settle`` s of
    zero load after the last condition."""
    times, loads = load_profile(t_step, amplitude, n)
    t = np.arange(0.0, times[-1] + settle + dt / 2, dt)
    inp = np.zeros(t.size, dtype=[("time", float), ("reference", float)])
    inp["time"], inp["reference"] = t, v_per_n * profile_signal(times, loads, t)
    return inp


def fatigue_experiment(point, *, v_per_n, amplitude=LOAD_AMPLITUDE, n=N_CONDITIONS):
    """Study experiment: the profile with the point's step time ``t_step`` [s] (or load
    frequency ``f_load`` [Hz], one reversal per half period: t_step = 1 / (2 f_load))."""
    t_step = point["t_step"] if "t_step" in point else 0.5 / point["f_load"]
    inp = reference_input(t_step, v_per_n, amplitude=amplitude, n=n)
    return {"input": inp, "stop_time": float(inp["time"][-1])}


def lowpass(t, x, f_c, order=4):
    """x filtered forward and backward (zero phase) by a Butterworth low-pass at f_c [Hz]: the
    load in the band of the fatigue profile, without the friction chatter (85-90 Hz) and the
    contact spikes."""
    from scipy.signal import butter, sosfiltfilt
    dt = float(np.median(np.diff(t)))
    sos = butter(order, f_c, fs=1.0 / dt, output="sos")
    return sosfiltfilt(sos, x)


def load_metrics(run, *, v_per_n, amplitude=LOAD_AMPLITUDE, n=N_CONDITIONS, feedback=None,
                 k_fb=None, f_band=20.0):
    """Load metrics of a run, in % of the load amplitude (F: the load-cell force as recorded,
    F_band: F low-passed at f_band [Hz], F_target: the load profile):

    load_err: max |F - F_target|; load_rms: its rms; band_err: max |F_band - F_target|, the
    error in the profile's band; cond_err: |F_band - F_target| at the condition instants (the
    thesis' rig holds 1 % there); rev_err: max |F - F_target| within a quarter step of a load
    reversal (F_target crossing zero: where a play gap is traversed); overshoot:
    max (|F| - |F_target|), the load beyond the target's magnitude; cycles: rainflow cycles of
    F with a range above 10 % of the amplitude (target_cycles: the same count of F_target);
    track_err: the controlled signal's error, max |feedback - reference / k_fb| in % of its
    amplitude (feedback, k_fb: x_piston and K_sx for position control).  amplitude, n: those
    of the profile the run was driven with."""
    t, F = run.time, run["F_loadcell"]
    target = run.input_at("reference") / v_per_n
    t_step = run.point["t_step"] if "t_step" in run.point else 0.5 / run.point["f_load"]
    times, _ = load_profile(t_step, amplitude, n)
    F_band = lowpass(t, F, f_band)
    cond = np.interp(times, t, F_band) - np.interp(times, t, target)
    rev = study.near_crossings(t, target, half_width=t_step / 4)
    out = {"load_err": study.tracking_error(F, target, amplitude=amplitude),
           "load_rms": study.rms_error(F, target, amplitude=amplitude),
           "band_err": study.tracking_error(F_band, target, amplitude=amplitude),
           "cond_err": float(np.max(np.abs(cond)) / amplitude * 100),
           "rev_err": study.tracking_error(F, target, amplitude=amplitude, where=rev),
           "overshoot": float(np.max(np.abs(F) - np.abs(target)) / amplitude * 100),
           "cycles": study.count_cycles(F, 0.1 * amplitude),
           "target_cycles": study.count_cycles(target, 0.1 * amplitude)}
    if feedback is not None:
        ref = run.input_at("reference") / k_fb
        out["track_err"] = study.tracking_error(run[feedback], ref)
    return out


LOAD_COLUMNS = ("load_err", "load_rms", "band_err", "cond_err", "rev_err", "overshoot",
                "cycles", "target_cycles")


def study_metrics(control, params="updated", amplitude=LOAD_AMPLITUDE, n=N_CONDITIONS):
    """The metrics dict of a rig study: the load metrics, plus the position error for
    position control."""
    v = volts_per_newton(control, params)
    if control == "position":
        fn = functools.partial(load_metrics, v_per_n=v, amplitude=amplitude, n=n,
                               feedback="x_piston", k_fb=PARAMETERS[params]["K_sx"])
        return {(*LOAD_COLUMNS, "track_err"): fn}
    return {LOAD_COLUMNS: functools.partial(load_metrics, v_per_n=v, amplitude=amplitude,
                                            n=n)}


def backend_args(args):
    """study.run keywords from the --workers / --dask command-line options.  For Dask, the
    example modules travel with the functions (by value): the workers need only hydromech."""
    if getattr(args, "dask", None):
        import sys

        import cloudpickle
        for name in ("rig_studies", "demo_rig"):
            cloudpickle.register_pickle_by_value(sys.modules[name])
        return {"backend": args.dask}
    return {"backend": "local", "workers": args.workers}


def add_common_options(ap):
    ap.add_argument("--out", default="study_out", help="directory for FMUs, CSVs and plots")
    ap.add_argument("--quick", action="store_true", help="a smaller grid")
    ap.add_argument("--workers", type=int, default=None, help="local processes (default: "
                    "all cores)")
    ap.add_argument("--dask", default=None, metavar="ADDRESS",
                    help="run on the Dask scheduler at ADDRESS (tcp://host:8786)")
    ap.add_argument("--rebuild", action="store_true", help="export the FMUs again")
    ap.add_argument("--fresh", action="store_true", help="discard earlier results in --out "
                    "(by default an interrupted study resumes)")


__all__ = ["GAINS", "TUNED_POSITION_GAINS", "TUNED_FORCE_GAINS", "NO_STICTION", "lowpass",
           "rig_fmu", "gain_values", "static_stiffness", "volts_per_newton", "load_profile",
           "reference_input", "fatigue_experiment", "load_metrics", "study_metrics",
           "backend_args", "add_common_options"]
