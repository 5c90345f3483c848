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
from dataclasses import dataclass, field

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
MIN_COHERENCE = 0.7         # the fit band ends where model and recording stop being coherent
MODEL_TOLERANCE = 0.005     # relative: see the irreducible error in diagnose()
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

    def to_dict(self):
        return {"effect": self.effect, "component": self.component,
                "description": self.description,
                "parameters": _clean(self.parameters), "uncertainty": _clean(self.uncertainty),
                "nrmse_after": _clean(self.nrmse_after)}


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
    return float(np.std(r) / np.sqrt(1 - 0.42))   # savgol(9,2) leaves ~58 % of white noise power


def _fit_band(sim, data, dt) -> float:
    """Upper end [Hz] of the band where the nominal simulation is coherent with the record
    (median over channels), at least 3 Hz and at most 0.4 of the sample rate."""
    from scipy.signal import coherence
    fs = 1.0 / dt
    n = int(min(sim.shape[0] // 4, 2 ** int(np.log2(max(fs, 64)))))
    cs = []
    for j in range(sim.shape[1]):
        f, c = coherence(sim[:, j], data[:, j], fs=fs, nperseg=max(n, 32))
        cs.append(c)
    med = np.median(np.array(cs), axis=0)
    low = np.flatnonzero((f > 1.0) & (med < MIN_COHERENCE))
    f_c = f[low[0]] if low.size else 0.4 * fs
    return float(np.clip(f_c, 3.0, 0.4 * fs))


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
    # compare where model and recording are coherent: above that band the response is
    # noise or chaos (stick-slip chatter) that no parameter can match sample by sample
    f_c = _fit_band(raw_nominal, data, grid[1] - grid[0])
    problem.sos = _lowpass(f_c, grid[1] - grid[0])
    data = problem.filt(data)
    problem.data = data
    nominal = problem.filt(raw_nominal)
    nrmse_before = fitting.nrmse_by_channel(problem, nominal, everywhere)
    units = {ch: system.outputs[ch][0].unit for ch in outputs}
    located = locate(grid, {ch: raw_nominal[:, j] for j, ch in enumerate(outputs)},
                     {ch: rec[ch][::q] for ch in outputs}, units)
    # the irreducible error per channel: sensor noise in the band, and what a change of the
    # solver's tolerance alone changes (stick-slip chatter drifts in phase: no model can
    # follow it sample by sample, so such channels must weigh less)
    retuned = fitting.simulate(problem, {}, rtol=(rtol or 1e-6) * 0.1)
    chaos = np.std(retuned - nominal, axis=0) if retuned is not None else np.zeros(len(outputs))
    band_noise = np.array([noise[ch] * np.sqrt(min(1.0, 2 * f_c * (grid[1] - grid[0])))
                           for ch in outputs])
    # MODEL_TOLERANCE of each channel's spread is what no engineer would call a mismatch (a
    # sample-and-hold in the acquisition, a solver's tolerance): differences below it do not
    # make an effect "missing"
    problem.sigma = np.sqrt(chaos**2 + band_noise**2 + (MODEL_TOLERANCE * scale) ** 2)
    problem.n_eff_ratio = float(np.mean([
        fitting.effective_ratio((nominal[:, j] - data[:, j])[span]) for j in range(len(outputs))]))

    # ---- greedy search over the candidate library ---------------------------------------------
    current, current_fmu, current_values = base_system, base_fmu, {}
    accepted: list[Effect] = []
    rejected: list[Effect] = []
    sse_cur = fitting.sse(problem, nominal, valid)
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
                fmu = cache.fmu(f"{len(accepted)}:{c.key}" if c.build else f"{len(accepted)}:base",
                                sys_c) if c.build else current_fmu
                problems[c.key] = (sys_c, fitting.Problem(fmu, outputs, grid, data, scale,
                                                          train, valid, problem.n_eff_ratio, rtol,
                                                          problem.sos, problem.sigma))
            # screening: a few simulations each
            jobs = [(problems[c.key][1], c.spec(), current_values) for c in cands]
            screened = {}
            for i, (key, s, x) in enumerate(ex.map(fitting.worker_screen, jobs)):
                screened[key] = (s, x)
                progress(i + 1, len(jobs), f"screening {key}")
            order = sorted(cands, key=lambda c: (screened[c.key][0], c.complexity))
            to_fit = order[:N_FIT]
            jobs = [(problems[c.key][1], c.spec(), current_values, screened[c.key][1])
                    for c in to_fit]
            results = {}
            for i, r in enumerate(ex.map(fitting.worker_fit, jobs)):
                results[r.key] = r
                progress(i + 1, len(jobs), f"fitting {r.key}")
            ranked = sorted(((results[c.key], c) for c in to_fit if results[c.key].ok),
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
            r, c = min(ranked, key=crit)
            crit_new = crit((r, c))
            crit_old = fitting.criterion(sse_cur, n_valid, 0, problem.n_eff_ratio)
            gain = 1 - r.sse_valid / sse_cur
            log.append(f"round {round_ + 1}: best {c.key} held-out SSE {sse_cur:.4g} -> "
                       f"{r.sse_valid:.4g} (gain {gain:.1%}), criterion {crit_old:.1f} -> "
                       f"{crit_new:.1f}")
            effect = _effect(c, r)
            for rr, cc in ranked:
                if cc is not c:
                    rejected.append(_effect(cc, rr))
            if gain < MIN_GAIN or crit_new >= crit_old:
                rejected.insert(0, effect)
                break
            # polish the accepted fit: a half-converged fit leaves a residual that the next
            # round would mistake for another missing effect
            x_best = np.array([p.to_unit(r.values[p.name]) for p in c.params])
            polished = fitting.fit(problems[c.key][1], c.spec(), current_values, x_best,
                                   max_nfev=80)
            if polished.ok and polished.sse_valid < r.sse_valid:
                log.append(f"  polished {c.key}: held-out SSE {r.sse_valid:.4g} -> "
                           f"{polished.sse_valid:.4g}")
                r, effect = polished, _effect(c, polished)
            accepted.append(effect)
            tried.add(c.key)
            current = _bake(problems[c.key][0], r.values)
            current_values = {}
            current_fmu = cache.fmu(f"accepted_{len(accepted)}", current)
            sse_cur = r.sse_valid

    # ---- final comparison on the whole record ---------------------------------------------------
    final_problem = fitting.Problem(current_fmu, outputs, grid, data, scale, train, valid,
                                    rtol=rtol, sos=problem.sos)
    improved = fitting.simulate(final_problem, {}) if accepted else nominal
    nrmse_after = fitting.nrmse_by_channel(final_problem, improved, np.ones(grid.size, bool))
    if accepted:
        accepted[-1].nrmse_after = nrmse_after
    for e in accepted[:-1]:
        e.nrmse_after = e.nrmse_after or nrmse_after
    improved_system = system.copy()
    if accepted:
        improved_system = _transfer(improved_system, current, inputs)
    log.insert(0, f"fit band 0-{f_c:.1f} Hz (model and recording coherent); full-band NRMSE "
               "before: " + ", ".join(f"{c} {v:.3g}" for c, v in nrmse_full.items()))
    return Diagnosis(outputs, nrmse_before, nrmse_after, located, accepted,
                     rejected[:10], improved_system, grid, data, nominal, improved,
                     {ch: noise[ch] / scale[j] for j, ch in enumerate(outputs)},
                     _time.perf_counter() - t_start, current_fmu if accepted else None, log)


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
