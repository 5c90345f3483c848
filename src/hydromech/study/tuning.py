"""Virtual tuning of the thesis controller [@thesis §4.3.3, §5.4.3]: the gains K_p, K_i, K_d that
minimise the load error on a fatigue profile, subject to gain and phase margins of the
linearised loop.

The thesis tunes by hand, in the time domain ("engineering sense") and in the frequency domain.
Here both are automated and combined:

1. frequency domain: the open-loop plant (valve command -> feedback) is linearised once from the
   closed-loop rig FMU (``loop_plant``); every candidate's loop L = H(s) K_s P(s) is then a
   product of sampled responses, so thousands of candidates are screened for closed-loop
   stability, gain margin and phase margin in seconds (``assess_loop``);
2. the feasible candidates are ranked by the tracking error of the linear closed loop on the
   profile (a cheap stand-in for the nonlinear one);
3. time domain: the best of them run on the nonlinear FMU (friction, saturation, ...) through
   ``study.run``; a second round samples around the best time-domain results.

The error that decides is always the nonlinear one; the margins are always the linear ones.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis import (LinearModel, Margins, close_loop, db_phase, linearise, log_grid,
                        margins, tf_response)
from ..analysis.frequency import closed_loop_bandwidth
from .metrics import rms_error, tracking_error
from .points import sample
from .runner import StudyError
from .runner import run as run_study
from .table import StudyTable

__all__ = ["thesis_controller", "loop_plant", "margin_grid", "LoopAssessment", "assess_loop",
           "LinearProfile", "Tuning", "tune_controller"]

K_W, T_C = 293.0, 2.3       # the controller architecture's constants [1/s], [s] [@thesis §5.4.2]


def thesis_controller(K_p: float, K_i: float, K_d: float, k_w: float = K_W,
                      T_c: float = T_C) -> tuple:
    """H(s) of the thesis controller [@thesis §5.4.2; @RIG_SPEC §3] as (num, den), descending powers of s:
    (K_p s^2 + (k_w K_i + K_p/T_c) s + k_w K_i/T_c) / (s^2 + (k_w K_d + 1/T_c) s)."""
    return ([K_p, k_w * K_i + K_p / T_c, k_w * K_i / T_c], [1.0, k_w * K_d + 1.0 / T_c, 0.0])


def loop_plant(fmu, feedback: str, *, sensor_gain: float, controller: str = "ctrl",
               reference: str = "reference", command: str = "u_valve", start_values=None,
               t: float = 0.0) -> LinearModel:
    """The open-loop plant, valve command [V] -> ``feedback`` (e.g. x_piston [m] or
    F_loadcell [N]), of a closed-loop rig FMU with the thesis controller ``controller``.

    The FMU is linearised (hydromech.analysis.linearise, at its initial state) with the
    controller set to K_p = 1, K_i = K_d = 0, for which H(s) = 1 exactly: the loop is then
    u = r - K_s y, and the plant follows algebraically from the closed loop,
    A_p = A + K_s B C / g, B_p = B / g, C_p = C / g, D_p = D / g with g = 1 - K_s D (the
    controller's two states drop out).  The command output checks that this is so.
    start_values: e.g. {"friction.F_s": 0, "friction.F_c": 0} to linearise friction to its
    viscous part as the thesis does [@thesis §5.3].  Returns a LinearModel command -> feedback."""
    sv = dict(start_values or {})
    sv.update({f"{controller}.K_p": 1.0, f"{controller}.K_i": 0.0, f"{controller}.K_d": 0.0})
    lin = linearise(fmu, inputs=[reference], outputs=[feedback, command], start_values=sv, t=t)
    ctrl = [i for i, n in enumerate(lin.state_names) if n.startswith(controller + ".")]
    plant = [i for i in range(len(lin.state_names)) if i not in ctrl]
    scale = max(1.0, float(np.max(np.abs(lin.A))))
    if ctrl and np.max(np.abs(lin.A[np.ix_(plant, ctrl)])) > 1e-12 * scale:
        raise StudyError(f"loop_plant: with {controller}.K_p = 1, K_i = K_d = 0 the plant still "
                         f"depends on the controller states {[lin.state_names[i] for i in ctrl]}"
                         f"; is {controller!r} the thesis controller?")
    ks = float(sensor_gain)
    A, B = lin.A[np.ix_(plant, plant)], lin.B[plant]
    Cy, Dy = lin.C[[0]][:, plant], lin.D[[0]]
    Cu, Du = lin.C[[1]][:, plant], lin.D[[1]]
    tol = 1e-6 * max(1.0, float(np.max(np.abs(Cu))), ks * float(np.max(np.abs(Cy))))
    if np.max(np.abs(Cu + ks * Cy)) > tol or abs(float(Du[0, 0]) - (1 - ks * Dy[0, 0])) > 1e-6:
        raise StudyError(f"loop_plant: {command} is not {reference} - {ks:g} * {feedback} with "
                         f"the controller at unity gain; check the sensor gain and the names")
    g = 1.0 - ks * float(Dy[0, 0])
    Ap = A + ks * (B @ Cy) / g
    x0 = lin.x0[plant]
    return LinearModel(Ap, B / g, Cy / g, Dy / g, [lin.state_names[i] for i in plant],
                       [command], [feedback], x0, np.zeros(1), lin.y0[:1], lin.t0)


@dataclass
class LoopAssessment:
    """Stability and margins of one set of gains on the linear loop L = H(s) K_s P(s).

    stable: closed-loop eigenvalues (marginal zeros allowed, see LinearModel.is_stable).
    gain_margin_db [dB]: the smallest distance of |L| from 0 dB over all phase crossovers
        (|GM|; for one crossover of a stable loop the classical gain margin), at gain_margin_hz.
    phase_margin_deg [deg]: the smallest distance of the phase from -180 deg over all gain
        crossovers (|PM|; a lightly damped mode that lifts |L| above 1 adds crossovers, and
        each must keep its distance), at phase_margin_hz.
    crossover_hz: the first gain crossover; first_phase_margin_deg: the PM there (the number
        usually quoted).  bandwidth_hz: closed-loop -3 dB bandwidth of T = L/(1 + L).
    margins: the full hydromech.analysis.Margins."""
    gains: tuple
    stable: bool
    gain_margin_db: float
    gain_margin_hz: float
    phase_margin_deg: float
    phase_margin_hz: float
    crossover_hz: float
    first_phase_margin_deg: float
    bandwidth_hz: float
    margins: object = field(repr=False, default=None)

    def feasible(self, gm_min: float = 6.0, pm_min: float = 45.0) -> bool:
        return bool(self.stable and self.gain_margin_db >= gm_min
                    and self.phase_margin_deg >= pm_min)

    def __str__(self):
        K_p, K_i, K_d = self.gains
        return (f"K_p = {K_p:.4g}, K_i = {K_i:.4g}, K_d = {K_d:.4g}: "
                f"{'stable' if self.stable else 'UNSTABLE'}, GM {self.gain_margin_db:.3g} dB "
                f"at {self.gain_margin_hz:.4g} Hz, PM {self.phase_margin_deg:.3g} deg at "
                f"{self.phase_margin_hz:.4g} Hz (first crossover {self.crossover_hz:.4g} Hz, "
                f"PM {self.first_phase_margin_deg:.3g} deg), bandwidth "
                f"{self.bandwidth_hz:.3g} Hz")


def margin_grid(plant: LinearModel, f_min: float = 0.01, f_max: float = 2000.0,
                points_per_decade: int = 100) -> np.ndarray:
    """Frequencies [Hz] for the margins of loops around ``plant``: a log grid from f_min to
    f_max, plus 41 points across every lightly damped pole and zero of the plant (zeta < 0.2,
    over f_n (1 +- 10 zeta)), where |L| and its phase change within a fraction of a grid step
    (a resonance of zeta = 0.006 is 0.6 Hz wide at 50 Hz; the log grid's step there is 1.2
    Hz)."""
    import warnings

    from scipy.signal import ss2zpk

    f = [log_grid(f_min, f_max, points_per_decade)]
    roots = list(plant.eigenvalues())
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")            # BadCoefficients of the intermediate tf
            roots += list(ss2zpk(plant.A, plant.B, plant.C, plant.D)[0])
    except Exception:                                  # noqa: BLE001 - zeros are a refinement
        pass
    for lam in roots:
        w = abs(lam)
        if w == 0 or abs(lam.imag) < 1e-9 * w:
            continue
        zeta, fn = -lam.real / w, w / (2 * np.pi)
        if abs(zeta) < 0.2 and f_min < fn < f_max:
            f.append(fn * (1 + max(abs(zeta), 1e-4) * np.linspace(-10, 10, 41)))
    f = np.unique(np.concatenate(f))
    return f[(f >= f_min) & (f <= f_max)]


def assess_loop(plant: LinearModel, gains, *, sensor_gain: float, f=None, P=None,
                refine: bool = True) -> LoopAssessment:
    """Margins, stability and bandwidth of the thesis controller with gains (K_p, K_i, K_d) on
    the plant (a LinearModel command -> feedback, e.g. from loop_plant).

    f [Hz]: the grid (default margin_grid(plant)); P: the plant's response on it, if already
    computed (screening many gains); refine: locate crossovers on the model itself (exact)
    rather than by interpolation on the grid (to about 1e-4)."""
    f = margin_grid(plant) if f is None else np.asarray(f, float)
    ks = float(sensor_gain)
    num, den = thesis_controller(*gains)
    if P is None:
        P = plant.freqresp(f)
    L = tf_response(num, den, f) * ks * P
    if refine:
        m = margins(lambda ff: tf_response(num, den, ff) * ks * plant.freqresp(ff), f)
    else:
        m = _grid_margins(L, f)
    gms = [(fz, abs(g)) for fz, g in m.all_gain_margins]
    pms = [(fz, abs(p)) for fz, p in m.all_phase_margins]
    f_gm, gm = min(gms, key=lambda x: x[1]) if gms else (math.nan, math.inf)
    f_pm, pm = min(pms, key=lambda x: x[1]) if pms else (math.nan, math.inf)
    f_c, pm1 = (m.all_phase_margins[0] if m.all_phase_margins else (math.nan, math.inf))
    try:
        bw = closed_loop_bandwidth(L / (1 + L), f)
    except ValueError:
        bw = math.nan
    stable = close_loop(plant, (num, den), sensor_gain=ks).is_stable()
    return LoopAssessment(tuple(float(g) for g in gains), stable, gm, f_gm, pm, f_pm, f_c, pm1,
                          bw, m)


def _grid_margins(L, f) -> Margins:
    """Every crossover of the sampled loop L on the grid f, interpolated linearly in log f
    (dB and unwrapped phase) as analysis.margins does, vectorised for screening many loops
    (no refinement on the model)."""
    x = np.log(f)
    mag, ph = db_phase(L)
    pms, gms = [], []
    i = np.nonzero(np.signbit(mag[:-1]) != np.signbit(mag[1:]))[0]
    if i.size:
        w = mag[i] / (mag[i] - mag[i + 1])
        xc = x[i] + w * (x[i + 1] - x[i])
        p = ph[i] + w * (ph[i + 1] - ph[i])
        pms = list(zip(np.exp(xc), 180.0 - np.mod(180.0 - (p + 180.0), 360.0)))
    q = np.floor((ph + 180.0) / 360.0)
    i = np.nonzero(q[:-1] != q[1:])[0]
    if i.size:
        level = -180.0 + 360.0 * np.maximum(q[i], q[i + 1])
        w = (level - ph[i]) / (ph[i + 1] - ph[i])
        xc = x[i] + w * (x[i + 1] - x[i])
        gms = list(zip(np.exp(xc), -(mag[i] + w * (mag[i + 1] - mag[i]))))
    gm = min(gms, key=lambda it: abs(it[1])) if gms else (math.nan, math.inf)
    pm = min(pms, key=lambda it: abs(it[1])) if pms else (math.nan, math.inf)
    return Margins(gm[1], gm[0], pm[1], pm[0], tuple(gms), tuple(pms))


class LinearProfile:
    """The linear closed loop's tracking error on one reference profile, for many gains: the
    plant's response is computed once on the FFT grid of the zero-padded profile, so each set
    of gains costs one controller response and one inverse FFT.

    reference: (t [s], r [V]) on a uniform grid; the profile is resampled to ``dt`` [s] and
    padded with ``pad`` [s] of zeros (the closed loop must settle within it: the periodic
    extension of the FFT is then the response to the profile).  The error r / K_s - y of a
    linear loop is S r / K_s with S = 1 / (1 + L)."""

    def __init__(self, plant: LinearModel, reference, *, sensor_gain: float,
                 dt: float = 2e-3, pad: float = 20.0):
        t, r = (np.asarray(v, float) for v in reference)
        self.t = np.arange(t[0], t[-1] + dt / 2, dt)
        self.r = np.interp(self.t, t, r)
        n = 1 << int(np.ceil(np.log2(self.t.size + pad / dt)))
        self.n, self.ks, self.plant = n, float(sensor_gain), plant
        self.f = np.fft.rfftfreq(n, dt)
        self.R = np.fft.rfft(self.r, n)
        # f = 0 is taken a millionth of the first bin up: finite even when the plant
        # integrates (a cylinder under flow), where S(0) is then ~0 as it should be
        self.P = plant.freqresp(np.r_[self.f[1] * 1e-6, self.f[1:]])
        self.amp = float(np.max(np.abs(self.r))) / self.ks

    def error(self, gains) -> float:
        """Largest |r / K_s - y| [% of max |r| / K_s] of the linear loop; inf if unstable."""
        num, den = thesis_controller(*gains)
        if not close_loop(self.plant, (num, den), sensor_gain=self.ks).is_stable():
            return math.inf
        with np.errstate(divide="ignore", invalid="ignore"):
            L = tf_response(num, den, self.f) * self.ks * self.P
            S = 1.0 / (1.0 + L)
        S[~np.isfinite(L)] = 0.0
        e = np.fft.irfft(S * self.R, self.n)[: self.t.size] / self.ks
        return float(np.max(np.abs(e)) / self.amp * 100.0)


@dataclass
class Tuning:
    """Result of tune_controller.

    gains: the best (K_p, K_i, K_d); assessment: its LoopAssessment; error_pct / rms_pct: its
    time-domain load error on the profile (nonlinear FMU) in % of the amplitude.
    baseline: {label: (gains, LoopAssessment, error_pct, rms_pct)} of the given reference gains.
    screened: structured array of every candidate of the frequency screen (K_p, K_i, K_d,
    stable, gm_db, pm_deg, bandwidth_hz, linear_err_pct, feasible, round).
    runs: StudyTable of the time-domain runs; plant: the linearised plant (loop_plant)."""
    gains: tuple
    assessment: LoopAssessment
    error_pct: float
    rms_pct: float
    baseline: dict
    screened: np.ndarray
    runs: object
    plant: LinearModel = field(repr=False, default=None)

    def __str__(self):
        lines = [f"tuned: {self.assessment}", f"       load error {self.error_pct:.3g} % max, "
                 f"{self.rms_pct:.3g} % rms of the amplitude"]
        for label, (g, a, e, r) in self.baseline.items():
            lines.append(f"{label}: {a}")
            lines.append(f"       load error {e:.3g} % max, {r:.3g} % rms")
        return "\n".join(lines)


def tune_controller(fmu, reference, *, feedback: str = "x_piston", sensor_gain: float = 80.0,
                    controller: str = "ctrl", bounds=None, gm_min: float = 6.0,
                    pm_min: float = 45.0, linear_start_values=None, baseline=None,
                    n_screen: int = 3000, n_time: int = 12, rounds: int = 2, seed=0,
                    output_interval: float = 1e-3, backend="local", workers=None, out=None,
                    timeout: float | None = None, progress=None) -> Tuning:
    """Gains (K_p, K_i, K_d) of the thesis controller in a closed-loop rig FMU that minimise
    the largest load error on the reference profile, subject to GM >= gm_min [dB] and
    PM >= pm_min [deg] (every crossover, see LoopAssessment) and closed-loop stability of the
    linearised loop.

    reference: (t [s], r [V]), the profile fed to the FMU input ``reference``; the load error is
    max |feedback - r / K_s| in % of max |r / K_s|.  bounds: {"K_p": (lo, hi), "K_i": (lo, hi),
    "K_d": (lo, hi)}; K_p and K_i are sampled log-uniformly (lo > 0), K_d uniformly (default
    K_p 1e-3..10, K_i 1e-4..10, K_d 0..1).  linear_start_values: start values for the
    linearisation only (e.g. friction reduced to its viscous part).  baseline: {label:
    (K_p, K_i, K_d)} of gains to evaluate the same way for comparison.
    n_screen: candidates per round of the frequency screen; n_time: feasible candidates per
    round run in the time domain (the best by the linear closed loop's error); rounds: the
    second and later rounds sample a box of a factor 2 around the three best time-domain
    results.  backend, workers, out, timeout, progress: as study.run (out: CSV of the
    time-domain runs, resumable)."""
    t, r = (np.asarray(v, float) for v in reference)
    ks = float(sensor_gain)
    b = {"K_p": (1e-3, 10.0), "K_i": (1e-4, 10.0), "K_d": (0.0, 1.0)}
    b.update(bounds or {})
    for k in ("K_p", "K_i"):
        if not 0 < b[k][0] < b[k][1]:
            raise StudyError(f"tune_controller: bounds {k} = {b[k]} must satisfy 0 < lo < hi")
    plant = loop_plant(fmu, feedback, sensor_gain=ks, controller=controller,
                       start_values=linear_start_values)
    f = margin_grid(plant)
    P = plant.freqresp(f)
    lin_profile = LinearProfile(plant, (t, r), sensor_gain=ks)
    names = [f"{controller}.K_p", f"{controller}.K_i", f"{controller}.K_d"]
    inp = np.zeros(t.size, dtype=[("time", float), ("reference", float)])
    inp["time"], inp["reference"] = t, r
    err = functools.partial(_load_error, feedback=feedback, sensor_gain=ks,
                            amplitude=float(np.max(np.abs(r))) / ks)

    def time_domain(gain_sets):
        pts = [dict(zip(names, (float(g) for g in gs))) for gs in gain_sets]
        return run_study(fmu, pts, {("error_pct", "rms_pct"): err}, input=inp,
                         stop_time=float(t[-1]), output=[feedback],
                         output_interval=output_interval, out=out, backend=backend,
                         workers=workers, timeout=timeout, progress=progress)

    dtype = [("K_p", float), ("K_i", float), ("K_d", float), ("stable", bool),
             ("gm_db", float), ("pm_deg", float), ("bandwidth_hz", float),
             ("linear_err_pct", float), ("feasible", bool), ("round", int)]

    def screen(space, n, round_no, rng):
        rows = []
        for p in sample(space, n, seed=rng):
            g = (10 ** p["lK_p"], 10 ** p["lK_i"], p["K_d"])
            a = assess_loop(plant, g, sensor_gain=ks, f=f, P=P, refine=False)
            ok = a.feasible(gm_min, pm_min)
            rows.append((*g, a.stable, a.gain_margin_db, a.phase_margin_deg, a.bandwidth_hz,
                         lin_profile.error(g) if ok else math.nan, ok, round_no))
        return np.array(rows, dtype=dtype)

    lo_b = {"lK_p": np.log10(b["K_p"][0]), "lK_i": np.log10(b["K_i"][0]), "K_d": b["K_d"][0]}
    hi_b = {"lK_p": np.log10(b["K_p"][1]), "lK_i": np.log10(b["K_i"][1]), "K_d": b["K_d"][1]}
    space = {k: (lo_b[k], hi_b[k]) for k in lo_b}
    rng = np.random.default_rng(seed)
    screened, tried = [], {}
    for round_no in range(max(1, int(rounds))):
        arr = screen(space, n_screen, round_no, rng)
        screened.append(arr)
        feas = arr[arr["feasible"]]
        if feas.size == 0:
            if round_no == 0:
                raise StudyError(f"tune_controller: none of {n_screen} candidates meets GM >= "
                                 f"{gm_min} dB and PM >= {pm_min} deg; widen the bounds")
            continue
        best = feas[np.argsort(feas["linear_err_pct"], kind="stable")[:n_time]]
        for row in time_domain([(c["K_p"], c["K_i"], c["K_d"]) for c in best]):
            tried[row["key"]] = row
        top = _ranked(tried.values())[:3]
        if not top:
            continue
        # the next round samples a box of a factor 2 (K_d: +-50 %) around the best three
        gp = [np.log10([row[n] for row in top]) for n in names[:2]]
        kd = [row[names[2]] for row in top]
        space = {"lK_p": (max(lo_b["lK_p"], min(gp[0]) - 0.3),
                          min(hi_b["lK_p"], max(gp[0]) + 0.3)),
                 "lK_i": (max(lo_b["lK_i"], min(gp[1]) - 0.3),
                          min(hi_b["lK_i"], max(gp[1]) + 0.3)),
                 "K_d": (max(lo_b["K_d"], 0.5 * min(kd)),
                         min(hi_b["K_d"], 1.5 * max(kd) + 1e-3))}
    # the best time-domain result whose margins hold also when located exactly on the model
    best = None
    for row in _ranked(tried.values()):
        g = (row[names[0]], row[names[1]], row[names[2]])
        a = assess_loop(plant, g, sensor_gain=ks, f=f)
        if a.feasible(gm_min, pm_min):
            best = (g, a, row)
            break
    if best is None:
        raise StudyError("tune_controller: no feasible candidate ran successfully in the time "
                         "domain; see the runs' errors" + (f" in {out}" if out else ""))
    base = {}
    if baseline:
        for (label, g), row in zip(baseline.items(), time_domain(list(baseline.values()))):
            base[label] = (tuple(float(v) for v in g),
                           assess_loop(plant, g, sensor_gain=ks, f=f), row["error_pct"],
                           row["rms_pct"])
    runs = StudyTable(list(tried.values()), names, ["error_pct", "rms_pct"])
    g, a, row = best
    return Tuning(g, a, row["error_pct"], row["rms_pct"], base, np.concatenate(screened), runs,
                  plant)


def _load_error(run, *, feedback, sensor_gain, amplitude):
    """Time-domain metric of tune_controller: error_pct, rms_pct of feedback against
    reference / K_s [% of amplitude] (module level, so plain pickle reaches the workers)."""
    y, ref = run[feedback], run.input_at("reference") / sensor_gain
    return {"error_pct": tracking_error(y, ref, amplitude=amplitude),
            "rms_pct": rms_error(y, ref, amplitude=amplitude)}


def _ranked(rows):
    """Successful time-domain rows, smallest load error first."""
    return sorted((r for r in rows if r["status"] == "ok" and math.isfinite(r["error_pct"])),
                  key=lambda r: r["error_pct"])
