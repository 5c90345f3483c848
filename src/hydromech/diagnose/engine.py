"""hydromech.diagnose: where a model and a recording differ, what physics is missing, added,
refitted and shown to improve the fit.

1. The recorded inputs are played back inside the model (a table, exact between samples) and
   the nominal model is simulated; the mismatch is measured per channel (NRMSE) and located in
   time, frequency and operating state.
2. Every candidate effect that applies to the model (see candidates.py) is screened cheaply,
   the most promising are fitted by least squares on the first part of the record, and all are
   judged on the held-out rest with an information criterion.
3. The best candidate is accepted only if it clearly pays on held-out data; then the search
   repeats on the improved model (greedy), until nothing pays.  Among candidates that explain
   the data about equally well the simpler one wins: a parameter of the model before new
   physics.
"""
from __future__ import annotations

import os
import sys
import tempfile
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from ..components import signal as sg
from ..core.errors import ModelError
from ..core.system import System
from . import fitting
from .candidates import EFFECTS, Candidate, candidates_for
from .localise import Located, locate
from .recording import Recording, RecordingError, load_recording

#: a candidate must cut the held-out error power by this fraction to be accepted
MIN_GAIN = 0.25
MAX_FIT_RATE = 1000.0       # Hz: the fit grid is the recording decimated to at most this rate
MAX_FIT_SPAN = 8.0          # s of record used for fitting and held-out judgement
MIN_COHERENCE = 0.7         # the fit band ends where the model stops being reproducible
MODEL_TOLERANCE = 0.005     # relative: see the irreducible error in diagnose()
AMBIGUITY = 2.0             # criterion difference the data cannot tell apart (BIC: "not worth
                            # more than a bare mention")
BAND_CHANGE = 1.25          # refit when an improved model's band changes by this factor
SIGNAL_TO_NOISE = 10.0      # the fit band ends where the record's PSD nears its noise floor
N_FIT = 4                   # candidates fitted after screening, per round


@dataclass
class Effect:
    """One accepted (or evaluated) missing effect."""
    effect: str
    component: str
    description: str
    parameters: dict
    uncertainty: dict
    fmu_parameters: dict
    nrmse_after: dict
    sse_valid: float = float("nan")
    #: other effects that explain the held-out data about as well (brief dicts)
    alternatives: list = field(default_factory=list)

    def brief(self) -> dict:
        return {"effect": self.effect, "component": self.component,
                "parameters": _clean(self.parameters)}

    def to_dict(self):
        return {"effect": self.effect, "component": self.component,
                "description": self.description,
                "parameters": _clean(self.parameters), "uncertainty": _clean(self.uncertainty),
                "nrmse_after": _clean(self.nrmse_after), "alternatives": self.alternatives}


@dataclass
class Diagnosis:
    """The answer: mismatch before and after, where it was, what was missing."""
    channels: list[str]
    nrmse_before: dict
    nrmse_after: dict
    located: list[Located]
    missing: list[Effect]
    rejected: list[Effect]
    improved_system: System
    times: np.ndarray
    recorded: np.ndarray
    nominal: np.ndarray
    improved: np.ndarray
    noise: dict
    elapsed: float = 0.0
    improved_fmu: str | None = None
    log: list[str] = field(default_factory=list)

    @property
    def found(self) -> list[str]:
        return [m.effect for m in self.missing]

    def summary(self) -> str:
        """A short ranked answer in words."""
        lines = []
        if not self.missing:
            lines.append("Nothing is missing: the model explains the recording within its "
                         "noise.")
        for i, m in enumerate(self.missing, 1):
            params = ", ".join(f"{k} = {_fmt(v)}" + (f" +- {_fmt(self_unc)}" if (self_unc := m.uncertainty.get(k)) else "")
                               for k, v in m.parameters.items())
            lines.append(f"{i}. {m.effect}: {m.description} ({params})")
            if m.alternatives:
                lines.append("   the data explain about as well: " + "; ".join(
                    f"{a['effect']} at {a['component']}" for a in m.alternatives))
        for loc in self.located:
            if loc.condition or loc.where:
                where = f"{len(loc.where)} segment(s) from {loc.where[0][0]:g} s" if loc.where else ""
                lines.append(f"   {loc.channel}: error " + ", ".join(
                    x for x in (loc.condition and f"concentrated at {loc.condition}",
                                where, loc.band and f"band {loc.band[0]:g}-{loc.band[1]:g} Hz")
                    if x))
        lines.append("NRMSE before -> after: " + ", ".join(
            f"{c} {self.nrmse_before[c]:.3g} -> {self.nrmse_after[c]:.3g}" for c in self.channels))
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The report.json content (stable keys: other tools read them)."""
        missing = [m.to_dict() for m in self.missing] or [
            {"effect": "none", "component": "", "description": "nothing is missing",
             "parameters": {}, "uncertainty": {}, "nrmse_after": _clean(self.nrmse_after)}]
        return {"nrmse_before": _clean(self.nrmse_before),
                "nrmse_after": _clean(self.nrmse_after),
                "located": [l.to_dict() for l in self.located],
                "missing": missing,
                "rejected": [m.to_dict() for m in self.rejected],
                "noise": _clean(self.noise), "elapsed_s": round(self.elapsed, 2),
                "improved_fmu": self.improved_fmu}

    def plot(self, path=None):
        """Figure: recording vs nominal vs improved per channel, and the residuals."""
        from .report import plot_diagnosis
        return plot_diagnosis(self, path)


def _fmt(v):
    return f"{v:.4g}" if isinstance(v, (float, int, np.floating)) else str(v)


def _clean(d):
    out = {}
    for k, v in d.items():
        if isinstance(v, (float, np.floating)):
            out[k] = float(v) if np.isfinite(v) else None
        else:
            out[k] = v
    return out


class _Progress:
    """A one-line progress bar on a terminal; silent when stderr is not a TTY."""

    def __init__(self, enabled=None):
        self.on = sys.stderr.isatty() if enabled is None else enabled

    def __call__(self, done, total, what=""):
        if not self.on:
            return
        n = 30
        k = int(n * done / max(total, 1))
        sys.stderr.write(f"\r[{'#' * k}{'.' * (n - k)}] {done}/{total} {what[:40]:<40}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _prepare(system: System, rec: Recording, inputs, outputs):
    """Copy of the model with the recorded inputs played back inside it."""
    for ch in list(inputs) + list(outputs):
        if ch not in rec:
            raise RecordingError(f"{rec.source}: no channel '{ch}'; it has "
                                 f"{', '.join(rec.channels)}")
    for u in inputs:
        if u not in system.inputs:
            raise ModelError(f"model '{system.name}' has no input '{u}' for recorded channel "
                             f"'{u}'; its inputs are {', '.join(system.inputs) or 'none'}")
    for y in outputs:
        if y not in system.outputs:
            raise ModelError(f"model '{system.name}' has no output '{y}' for recorded channel "
                             f"'{y}'; its outputs are {', '.join(system.outputs) or 'none'}")
    s = system.copy()
    for u in inputs:
        pb = s.add(sg.TablePlayback(f"{u}_recorded", rec.time, rec[u]))
        s.drive_input(u, pb.y)
    for u in list(s.inputs):          # inputs not recorded stay at their start value
        info = s.inputs[u].vars["v"]
        c = s.add(sg.Constant(f"{u}_constant", k=info.start))
        s.drive_input(u, c.y)
    return s


def _noise(rec: Recording, ch: str) -> float:
    """Standard deviation of the sensor noise: what a local quadratic fit leaves over 9 samples,
    scaled for the fit's own smoothing."""
    from scipy.signal import savgol_filter
    x = rec[ch]
    if x.size < 11:
        return 0.0
    r = x - savgol_filter(x, 9, 2)
    # the median absolute deviation, not the standard deviation: impacts and valve clicks are
    # sparse spikes that a quadratic cannot follow, and they are signal, not sensor noise
    mad = 1.4826 * np.median(np.abs(r - np.median(r)))
    return float(mad / np.sqrt(1 - 0.42))   # savgol(9,2) leaves ~58 % of white noise power


def _signal_band(data, sigma, dt) -> float:
    """Highest frequency [Hz] up to which the recording carries signal well above its sensor
    noise (median over channels): above it a comparison only compares noise."""
    from scipy.signal import welch
    fs = 1.0 / dt
    n = int(min(data.shape[0] // 4, 2 ** int(np.log2(max(fs, 64)))))
    ends = []
    for j in range(data.shape[1]):
        f, P = welch(data[:, j], fs=fs, nperseg=max(n, 32))
        floor = 2.0 * sigma[j] ** 2 / fs          # one-sided PSD of white noise of std sigma
        above = np.flatnonzero((f > 0) & (P > SIGNAL_TO_NOISE * floor))
        ends.append(f[above[-1]] if above.size else 0.0)
    return float(np.median(ends))


def _reproducible_band(sim, retuned, dt) -> float:
    """Upper end [Hz] of the band where the model's response does not depend on the solver's
    tolerance (median coherence over channels of two runs): above it the model is chaotic
    (stick-slip chatter) and no parameter can match a recording sample by sample."""
    from scipy.signal import coherence
    fs = 1.0 / dt
    if retuned is None:
        return 0.4 * fs
    n = int(min(sim.shape[0] // 4, 2 ** int(np.log2(max(fs, 64)))))
    nseg = min(max(n, 32), sim.shape[0])
    f = np.fft.rfftfreq(nseg, dt)
    cs = []
    for j in range(sim.shape[1]):
        if np.allclose(sim[:, j], retuned[:, j], rtol=0, atol=1e-12 * np.ptp(sim[:, j]) + 1e-300):
            cs.append(np.ones(f.size))          # identical runs: reproducible at every frequency
            continue
        f, c = coherence(sim[:, j], retuned[:, j], fs=fs, nperseg=nseg)
        cs.append(c)
    med = np.median(np.array(cs), axis=0)
    low = np.flatnonzero((f > 1.0) & (med < MIN_COHERENCE))
    return float(f[low[0]]) if low.size else 0.4 * fs


def _lowpass(f_c, dt):
    from scipy.signal import butter
    return butter(4, f_c, fs=1.0 / dt, output="sos")


class _Cache:
    """Compiled FMUs of model variants, one per structure."""

    def __init__(self, workdir):
        self.dir = workdir
        self.paths = {}

    def fmu(self, key, system: System):
        if key not in self.paths:
            safe = "".join(ch if ch.isalnum() else "_" for ch in key)[:80] or "base"
            path = os.path.join(self.dir, f"{len(self.paths):02d}_{safe}.fmu")
            system.export_fmu(path, overwrite=True)
            self.paths[key] = path
        return self.paths[key]


def diagnose(system: System, recording, inputs=(), outputs=(), candidates=None, *,
             band=None, max_effects: int = 3, workdir=None, processes=None, progress=None,
             rtol: float | None = None) -> Diagnosis:
    """Locate where ``system`` and ``recording`` differ, name the missing physics, add it,
    refit and report the improvement.

    recording: a Recording or a file (.csv/.mat/.npz); inputs: recorded channels that drive
    model inputs of the same name (e.g. ['reference']); outputs: recorded channels compared
    with model outputs of the same name (e.g. ['x_piston', 'F_loadcell', 'p_A', 'p_B']);
    candidates: effect names to consider (default: all that apply, see EFFECTS); band:
    (f0, f1) Hz the analysis must resolve (checked against the record's length and rate);
    max_effects: most effects added; workdir: where the FMUs go (default: a temp dir);
    processes: worker processes (default: all cores); progress: True/False/None (terminal)."""
    t_start = _time.perf_counter()
    rec = recording if isinstance(recording, Recording) else load_recording(recording)
    outputs, inputs = list(outputs), list(inputs)
    if not outputs:
        raise ModelError("diagnose: name at least one recorded output channel")
    if candidates is not None:
        bad = set(candidates) - set(EFFECTS)
        if bad:
            raise ValueError(f"unknown candidate effect(s) {', '.join(sorted(bad))}; known: "
                             f"{', '.join(EFFECTS)}")
    if band is not None:
        f0, f1 = band
        if rec.duration < 4.0 / max(f0, 1e-12):
            raise RecordingError(f"{rec.source}: {rec.duration:g} s is too short to resolve "
                                 f"{f0:g} Hz (needs at least {4.0 / f0:g} s)")
        if rec.fs < 2.5 * f1:
            raise RecordingError(f"{rec.source}: sampled at {rec.fs:g} Hz, too slow for "
                                 f"{f1:g} Hz (needs {2.5 * f1:g} Hz)")
    progress = _Progress(progress)
    workdir = workdir or tempfile.mkdtemp(prefix="hydromech_diagnose_")
    os.makedirs(workdir, exist_ok=True)
    cache = _Cache(workdir)
    log = []

    base_system = _prepare(system, rec, inputs, outputs)
    q = max(1, int(np.ceil(rec.fs / MAX_FIT_RATE)))
    grid = rec.time[::q]
    data = np.column_stack([rec[ch][::q] for ch in outputs])
    noise = {ch: _noise(rec, ch) for ch in outputs}
    scale = np.array([max(np.std(data[:, j]), 0.01 * np.max(np.abs(data[:, j])), 1e-300)
                      for j in range(len(outputs))])
    span = grid <= grid[0] + MAX_FIT_SPAN
    split = grid[0] + 0.6 * min(MAX_FIT_SPAN, grid[-1] - grid[0])
    train, valid = span & (grid <= split), span & (grid > split)
    n_valid = int(valid.sum()) * len(outputs)

    base_fmu = cache.fmu("base", base_system)
    problem = fitting.Problem(base_fmu, outputs, grid, data, scale, train, valid, rtol=rtol)
    try:
        raw_nominal = fitting._runner(problem).run({})
    except Exception as exc:
        raise ModelError(f"model '{system.name}' fails to simulate the recording as it is: "
                         f"{exc}") from None
    everywhere = np.ones(grid.size, bool)
    nrmse_full = fitting.nrmse_by_channel(problem, raw_nominal, everywhere)
    dt = grid[1] - grid[0]
    data_raw = data
    sensor = np.array([noise[ch] for ch in outputs])

    t_end = grid[span][-1]

    def _run_raw(fmu, values=None, rtol=None):
        try:
            return fitting._runner(_problem_like(problem, fmu)).run(values or {}, t_end, rtol)
        except Exception:
            return None

    def calibrate(fmu, raw_sim=None, values=None):
        """Compare where the recording carries signal and the model (``fmu``) is
        reproducible: above that band the record is noise, or the model chaotic (stick-slip
        chatter) so that no parameter can match it sample by sample; not where model and
        recording are coherent, since missing physics (play's impacts) is exactly what makes
        them incoherent.  Sets the problem's filter, filtered data, the irreducible error per
        channel and the effective sample ratio; returns the band [Hz].  values: the FMU
        parameters to simulate ``fmu`` with."""
        if raw_sim is None:
            raw_sim = _run_raw(fmu, values)
        raw_retuned = _run_raw(fmu, values, rtol=(rtol or 1e-6) * 0.1)
        f_c = float(np.clip(min(_signal_band(data_raw, sensor, dt),
                                _reproducible_band(raw_sim, raw_retuned, dt)), 3.0, 0.4 / dt))
        problem.sos = _lowpass(f_c, dt)
        problem.data = problem.filt(data_raw)
        sim = problem.filt(raw_sim)
        # the irreducible error: sensor noise in the band, and what a change of the solver's
        # tolerance alone changes (stick-slip chatter drifts in phase: no model can follow it
        # sample by sample, so such channels must weigh less)
        retuned = problem.filt(raw_retuned)
        chaos = np.std(retuned - sim, axis=0) if retuned is not None else np.zeros(len(outputs))
        band_noise = np.array([noise[ch] * np.sqrt(min(1.0, 2 * f_c * dt)) for ch in outputs])
        # MODEL_TOLERANCE of each channel's spread is what no engineer would call a mismatch
        # (a sample-and-hold in the acquisition, a solver's tolerance): differences below it
        # do not make an effect "missing"
        problem.sigma = np.sqrt(chaos**2 + band_noise**2 + (MODEL_TOLERANCE * scale) ** 2)
        n = sim.shape[0]
        problem.n_eff_ratio = float(np.mean([
            fitting.effective_ratio((sim[:, j] - problem.data[:n, j])[span[:n]])
            for j in range(len(outputs))]))
        return f_c

    f_c = calibrate(base_fmu, raw_nominal[span])
    nominal = problem.filt(raw_nominal)
    units = {ch: system.outputs[ch][0].unit for ch in outputs}
    located = locate(grid, {ch: raw_nominal[:, j] for j, ch in enumerate(outputs)},
                     {ch: rec[ch][::q] for ch in outputs}, units)

    # ---- greedy search over the candidate library ---------------------------------------------
    current, current_fmu = base_system, base_fmu
    accepted: list[Effect] = []
    rejected: list[Effect] = []
    sse_cur = fitting.sse(problem, problem.filt(raw_nominal), valid)
    tried = set()
    with fitting.pool(processes) as ex:
        for round_ in range(max_effects):
            # residuals are in units of the irreducible error: at the truth each sample ~ 1
            if sse_cur <= 1.5 * n_valid:
                log.append(f"round {round_ + 1}: held-out error at the noise floor; stop")
                break
            cands = [c for c in candidates_for(current, outputs, dict(zip(outputs, scale)))
                     if (candidates is None or c.effect in candidates) and c.key not in tried]
            if not cands:
                break
            problems = {}
            for c in cands:
                sys_c = c.build(current) if c.build else current
                fmu = cache.fmu(f"{round_}:{c.key}",
                                sys_c) if c.build else current_fmu
                problems[c.key] = (sys_c, _problem_like(problem, fmu))
            # screening: a few simulations each
            jobs = [(problems[c.key][1], c.spec()) for c in cands]
            screened = {}
            for i, (key, s, x) in enumerate(ex.map(fitting.worker_screen, jobs)):
                screened[key] = (s, x)
                progress(i + 1, len(jobs), f"screening {key}")
            order = sorted(cands, key=lambda c: (screened[c.key][0], c.complexity))
            to_fit = order[:N_FIT]
            jobs = [(problems[c.key][1], c.spec(), screened[c.key][1])
                    for c in to_fit]
            results = {}
            for i, r in enumerate(ex.map(fitting.worker_fit, jobs)):
                results[r.key] = r
                progress(i + 1, len(jobs), f"fitting {r.key}")
            # a model parameter refitted to within its own uncertainty of the value it had is
            # no finding (it only soaks up what the fit of an added effect left over)
            ranked = sorted(((results[c.key], c) for c in to_fit
                             if results[c.key].ok and not _insignificant(results[c.key], c)),
                            key=lambda rc: rc[0].sse_valid)
            if not ranked:
                break
            log.append("  held-out SSE: " + ", ".join(f"{c.key} {r.sse_valid:.4g}"
                                                      for r, c in ranked)
                       + f" (screened {len(cands)} in {_time.perf_counter() - t_start:.0f} s)")
            # information criterion on held-out data; new physics counts as extra parameters
            # (complexity), so a parameter of the model wins when it explains the data as well
            def crit(rc):
                r, c = rc
                return fitting.criterion(r.sse_valid, n_valid, len(c.params) + c.complexity,
                                         problem.n_eff_ratio)
            # candidates the data cannot tell apart: the held-out residuals are in units of
            # the irreducible error, so with known variance -2 log L is the effective chi^2
            # (SSE times the effective sample ratio) and candidates within AMBIGUITY of the
            # best BIC are alike.  Among them prefer a fit that stays inside its physical
            # bounds (a parameter pinned at a bound says the effect is not this one), then
            # the simpler physics
            def bic_known(rc):
                r, c = rc
                n = max(n_valid * problem.n_eff_ratio, 30.0)
                return (r.sse_valid * problem.n_eff_ratio
                        + (len(c.params) + c.complexity) * np.log(n))
            best_known = min(bic_known(rc) for rc in ranked)
            close = [rc for rc in ranked if bic_known(rc) <= best_known + AMBIGUITY]
            r, c = min(close, key=lambda rc: (_pinned(*rc), rc[1].complexity, crit(rc)))
            crit_new = crit((r, c))
            crit_old = fitting.criterion(sse_cur, n_valid, 0, problem.n_eff_ratio)
            gain = 1 - r.sse_valid / sse_cur
            log.append(f"round {round_ + 1}: best {c.key} held-out SSE {sse_cur:.4g} -> "
                       f"{r.sse_valid:.4g} (gain {gain:.1%}), criterion {crit_old:.1f} -> "
                       f"{crit_new:.1f}")
            effect = _effect(c, r)
            alts = [_effect(cc, rr).brief() for rr, cc in close if cc is not c]
            effect.alternatives = alts
            for rr, cc in ranked:
                if cc is not c:
                    rejected.append(_effect(cc, rr))
            if gain < MIN_GAIN or crit_new >= crit_old:
                rejected.insert(0, effect)
                break
            tried.add(c.key)
            k = round_ + 1
            # the model now explains more, so the band where it is reproducible may have
            # changed (an added friction chatters): compare there from now on
            f_old = f_c
            f_c = calibrate(problems[c.key][1].fmu, values=r.values)
            pc = _problem_like(problem, problems[c.key][1].fmu)
            if not 1 / BAND_CHANGE < f_c / f_old < BAND_CHANGE:
                log.append(f"  fit band 0-{f_old:.1f} Hz -> 0-{f_c:.1f} Hz with {c.key}")
            sse_r = fitting.sse(pc, fitting.simulate(pc, r.values), valid)
            # polish the accepted fit: a half-converged fit leaves a residual that the next
            # round would mistake for another missing effect
            x_best = np.array([p.to_unit(r.values[p.name]) for p in c.params])
            polished = fitting.fit(pc, c.spec(), x_best, max_nfev=80)
            if polished.ok and polished.sse_valid < sse_r:
                log.append(f"  polished {c.key}: held-out SSE {sse_r:.4g} -> "
                           f"{polished.sse_valid:.4g}")
                r, effect, sse_r = polished, _effect(c, polished), polished.sse_valid
            current = _bake(problems[c.key][0], r.values)
            current_fmu = cache.fmu(f"accepted_{k}", current)
            sse_cur = sse_r
            effect.alternatives = alts
            same = [a for a in accepted if a.effect == effect.effect and c.complexity == 0]
            if same:            # a refit of an effect added before: one effect, better values
                same[0].parameters, same[0].uncertainty = effect.parameters, effect.uncertainty
                same[0].fmu_parameters = {**same[0].fmu_parameters, **effect.fmu_parameters}
            else:
                accepted.append(effect)

    # ---- final comparison on the whole record ---------------------------------------------------
    final_problem = _problem_like(problem, current_fmu)
    nominal = problem.filt(raw_nominal)             # in the final band
    nrmse_before = fitting.nrmse_by_channel(problem, nominal, everywhere)
    improved = fitting.simulate(final_problem, {}, stop=grid[-1]) if accepted else nominal
    nrmse_after = fitting.nrmse_by_channel(final_problem, improved, np.ones(grid.size, bool))
    if accepted:
        accepted[-1].nrmse_after = nrmse_after
    for e in accepted[:-1]:
        e.nrmse_after = e.nrmse_after or nrmse_after
    improved_system = system.copy()
    if accepted:
        improved_system = _transfer(improved_system, current, inputs)
    log.insert(0, f"fit band 0-{f_c:.1f} Hz (signal above noise, model reproducible); "
               "full-band NRMSE "
               "before: " + ", ".join(f"{c} {v:.3g}" for c, v in nrmse_full.items()))
    return Diagnosis(outputs, nrmse_before, nrmse_after, located, accepted,
                     rejected[:10], improved_system, grid, problem.data, nominal, improved,
                     {ch: noise[ch] / scale[j] for j, ch in enumerate(outputs)},
                     _time.perf_counter() - t_start, current_fmu if accepted else None, log)


def _problem_like(problem: fitting.Problem, fmu) -> fitting.Problem:
    """The same fit problem (data, band, weights) for another compiled model."""
    return replace(problem, fmu=fmu)


def _insignificant(r: fitting.FitResult, c: Candidate) -> bool:
    """A change of model parameters (complexity 0) that stays within two standard deviations
    of their values in the model."""
    if c.complexity != 0:
        return False
    return all(abs(r.values[p.name] - p.initial) <= 2 * r.std.get(p.name, 0.0) for p in c.params)


def _pinned(r: fitting.FitResult, c: Candidate) -> int:
    """How many of the candidate's fitted parameters sit on a bound of their range."""
    n = 0
    for p in c.params:
        x, lo, hi = p.to_unit(r.values[p.name]), p.to_unit(p.lower), p.to_unit(p.upper)
        if min(x - lo, hi - x) <= 1e-3 * (hi - lo):
            n += 1
    return n


def _effect(c: Candidate, r: fitting.FitResult) -> Effect:
    params = c.translate(r.values)
    unc = {}
    for k, v in params.items():
        if not isinstance(v, (float, int, np.floating)):
            continue
        var = 0.0
        for name, sd in r.std.items():
            if not sd:
                continue
            bumped = dict(r.values)
            bumped[name] = r.values[name] + sd
            for tied, src in c.tie.items():
                if src == name:
                    bumped[tied] = bumped[name]
            dv = c.translate(bumped).get(k)
            if isinstance(dv, (float, int, np.floating)):
                var += (dv - v) ** 2
        unc[k] = float(np.sqrt(var))
    return Effect(c.effect, c.component, c.description, params, unc, r.values, r.nrmse_valid,
                  r.sse_valid)


def _bake(system: System, values: dict) -> System:
    """Copy of ``system`` with fitted parameter values as its defaults."""
    s = system.copy()
    for full, v in values.items():
        comp, _, p = full.partition(".")
        if comp in s.components and p in s[comp].params:
            info = s[comp].params[p]
            info.value = float(np.clip(v, info.min if info.min is not None else -np.inf,
                                       info.max if info.max is not None else np.inf))
    return s


def _transfer(original: System, improved: System, inputs) -> System:
    """The improved model with the original top-level inputs instead of the recorded tables."""
    s = improved.copy(original.name)
    for u in inputs:
        pb = f"{u}_recorded"
        port = original.inputs[u]
        new = s.add_input(u, unit=port.vars["v"].unit, description=port.vars["v"].description,
                          start=port.vars["v"].start)
        for other in s.connections_of(s[pb].y):
            s.disconnect(s[pb].y, other)
            s.connect(new, other)
        s.remove(pb)
    return s
