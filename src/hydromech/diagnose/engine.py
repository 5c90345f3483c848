"""hydromech.diagnose: where a model and a recording differ, what physics is missing, added,
refitted and shown to improve the fit.

The driver :func:`diagnose` is a loop over named steps, each a function that returns new
values (nothing shared is changed in place):

1. ``_setup``: the recorded inputs are played back inside a copy of the model (tables, exact
   between samples), the record is put on the fit grid and cut into interleaved blocks (fit /
   judge, over the *whole* record), and each channel's sensor noise is estimated from the
   recording alone (noise.py).
2. ``_calibrate``: the band where the recording carries signal above its noise and the model
   is reproducible (chaotic stick-slip is not), and each channel's irreducible error there.
3. ``_judge``: the statistical test of the current model's residual against that error; a
   model that passes is consistent with the recording and the search stops.
4. one round: ``_screen`` every candidate the model's structure offers (candidates.py),
   ``_fit`` the most promising by least squares on the fit blocks (bounds widened where a
   fit ends on one), ``_choose`` on the judging blocks with an information criterion
   (ambiguity, pinned parameters, nested effects), ``_accept`` the winner if it pays on the
   whole record (polished, baked into the model, the band recalibrated).
5. the verdict: ``consistent``, ``explained``, ``improved`` or ``unexplained``, with what
   remains located.
"""
from __future__ import annotations

import os
import tempfile
import time as _time
from dataclasses import dataclass, field, replace

import numpy as np

from ..components import signal as sg
from ..core.errors import ModelError
from ..core.functions import tables_snapshot
from ..core.progress import Progress
from ..core.system import System
from . import fitting
from .candidates import EFFECTS, Candidate, Context, candidates_for
from .localise import Located, locate
from .noise import ChannelTest, noise_std, residual_tests, satterthwaite
from .spectra import make_spectra, residual as band_residual
from .recording import Recording, RecordingError, check_units, load_recording

#: a candidate must remove this fraction of the judged error above the irreducible one
#: (see _gain)
MIN_GAIN = 0.25
MAX_FIT_RATE = 1000.0       # Hz: the fit grid is the recording decimated to at most this rate
N_BLOCKS = 6                # interleaved blocks over the whole record: even fit, odd judge
MIN_COHERENCE = 0.7         # the fit band ends where the model stops being reproducible
MODEL_TOLERANCE = 0.005     # relative to a channel's spread: what no engineer calls a mismatch
NOISE_TOLERANCE = 0.1       # relative uncertainty of the noise estimate, allowed in the test
AMBIGUITY = 2.0             # criterion difference the data cannot tell apart (BIC: "not worth
                            # more than a bare mention")
BAND_CHANGE = 1.25          # refit when an improved model's band changes by this factor
SIGNAL_TO_NOISE = 10.0      # the fit band ends where the record's PSD nears its noise floor
N_FIT = 4                   # candidates fitted after screening, per round
CHAOS_Z = 3.0               # standard deviations of the chaos' own SSE spread a gain must pass
SCREEN_LOGGED = 12          # best screened candidates the log lists, per round
ALTERNATES = 2              # runners-up tried when the whole record rejects the round's best
VERDICTS = ("consistent", "explained", "improved", "unexplained")
#: solver-tolerance factors of the realisations of a chaotic model's chaos that calibrate it
#: and that judge a fitted candidate (the first: the model's own run)
REALISATIONS = fitting.REALISATIONS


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
    #: other effects that explain the judged data about as well (brief dicts with their
    #: ``judged_sse``): within the criterion's AMBIGUITY, or on a chaotic model within the
    #: acceptance bar through its chaos (see _alternatives)
    alternatives: list = field(default_factory=list)
    #: fitted FMU parameters that ended on a bound of their (widened) range
    at_bound: list = field(default_factory=list)
    round: int = 0                      # search round (1-based) it was evaluated in
    reason: str = ""                    # why it was rejected ('' when accepted)
    #: whole-record NRMSE per channel before / after this effect, in the fit band
    whole_record: dict = field(default_factory=dict)
    added: str = ""                     # name of the component it added to the model
    #: on a chaotic model: {parameter: {"low", "high", "low_open", "high_open",
    #: "best_scanned"}}, the range of the principal parameter's values that fit the recording
    #: as well as the best one scanned, within the judged error's spread over realisations of
    #: the model's chaos (an open side: the scan's last value still fits); see _chaos_range
    consistent_range: dict = field(default_factory=dict)

    def brief(self) -> dict:
        return {"effect": self.effect, "component": self.component,
                "parameters": _clean(self.parameters), "judged_sse": _num(self.sse_valid)}

    def to_dict(self):
        return {"effect": self.effect, "component": self.component,
                "description": self.description,
                "parameters": _clean(self.parameters), "uncertainty": _clean(self.uncertainty),
                "nrmse_after": _clean(self.nrmse_after), "alternatives": self.alternatives,
                "at_bound": list(self.at_bound), "round": self.round,
                "reason": self.reason,
                "whole_record": {c: [_num(a), _num(b)] for c, (a, b) in
                                 self.whole_record.items()},
                "consistent_range": {k: {n: _num(x) for n, x in r.items()}
                                     for k, r in self.consistent_range.items()}}


@dataclass
class Diagnosis:
    """The answer: mismatch before and after, where it was, what was missing, the verdict."""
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
    verdict: str = "unexplained"
    #: the consistency test of the final model per channel (noise.ChannelTest)
    tests: dict = field(default_factory=dict)
    #: where the final model's significant residual sits (channels that fail the test)
    remaining: list[Located] = field(default_factory=list)
    band: tuple = (0.0, 0.0)              # the fit band [Hz]
    nrmse_full_before: dict = field(default_factory=dict)
    nrmse_full_after: dict = field(default_factory=dict)
    #: residual RMS at the largest quarter of |signal| over the smallest quarter, per channel
    amplitude_dependence: dict = field(default_factory=dict)
    #: the same test as ``tests`` for the nominal model, judged in the final model's
    #: comparison (its band, irreducible error and band powers): before / after on one scale
    tests_before: dict = field(default_factory=dict)

    def excess_drop(self) -> dict:
        """{channel: excess before / excess after} (ChannelTest.excess: the residual above
        the irreducible error, in units of it): the improvement measure that the model's own
        chaos does not floor, as the NRMSE is floored on a chattering channel; inf where the
        final model's residual is all irreducible error and the nominal model's was not."""
        out = {}
        for ch, t in self.tests.items():
            b = self.tests_before.get(ch)
            if b is None:
                continue
            out[ch] = (b.excess / t.excess if t.excess > 0 else
                       float("inf") if b.excess > 0 else 1.0)
        return out

    @property
    def found(self) -> list[str]:
        return [m.effect for m in self.missing]

    def summary(self) -> str:
        """A short ranked answer in words, led by the verdict."""
        worst = ", ".join(f"{c} {t.ratio:.3g}x" for c, t in self.tests.items()
                          if not t.consistent)
        lines = [{
            "consistent": "Nothing is missing: the model explains the recording within its "
                          "noise and model tolerance (chi-square test, every channel).",
            "explained": "Explained: the effects below were missing; with them the model "
                         "explains the recording within its noise.",
            "improved": "Improved, not explained: the effects below were missing, and a "
                        f"significant residual remains (RMS over irreducible error: {worst}).",
            "unexplained": "Unexplained: no candidate effect pays, and a significant residual "
                           f"remains (RMS over irreducible error: {worst}).",
        }[self.verdict]]
        for i, m in enumerate(self.missing, 1):
            params = ", ".join(
                f"{k} = {_fmt(v)}" + (f" +- {_fmt(u)}" if (u := m.uncertainty.get(k)) else "")
                for k, v in m.parameters.items())
            lines.append(f"{i}. {m.effect}: {m.description} ({params})"
                         + (f" [at a bound: {', '.join(m.at_bound)}]" if m.at_bound else ""))
            for k, r in m.consistent_range.items():
                lines.append(
                    f"   through the model's chaos the recording fits as well with {k} from "
                    f"{_fmt(r['low'])}{' or less' if r['low_open'] else ''} to "
                    f"{_fmt(r['high'])}{' or more' if r['high_open'] else ''}")
            if m.alternatives:
                lines.append(f"   the data explain about as well (judged error "
                             f"{_fmt(m.sse_valid)} here): " + "; ".join(
                                 f"{a['effect']} at {a['component']}"
                                 + (f" {_fmt(a['judged_sse'])}" if a.get("judged_sse")
                                    is not None else "") for a in m.alternatives))
            worse = [c for c, (a, b) in m.whole_record.items() if b > a * 1.02]
            if worse:
                lines.append(f"   whole-record NRMSE worse on {', '.join(worse)}")
        for loc in (self.remaining if self.verdict in ("improved", "unexplained")
                    else self.located):
            bits = [x for x in (loc.condition and f"concentrated at {loc.condition}",
                                loc.where and f"{len(loc.where)} segment(s) from "
                                              f"{loc.where[0][0]:g} s",
                                loc.band and f"band {loc.band[0]:g}-{loc.band[1]:g} Hz")
                    if x]
            a = self.amplitude_dependence.get(loc.channel)
            if a is not None and self.verdict in ("improved", "unexplained") and (a > 2 or a < 0.5):
                bits.append(f"{a:.2g}x larger at large amplitude")
            if bits:
                lines.append(f"   {loc.channel}: residual " + ", ".join(bits))
        lines.append("NRMSE before -> after: " + ", ".join(
            f"{c} {self.nrmse_before[c]:.3g} -> {self.nrmse_after[c]:.3g}" for c in self.channels))
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The report.json content (stable keys: other tools read them; README defines each)."""
        missing = [m.to_dict() for m in self.missing] or [
            {"effect": "none", "component": "",
             "description": {"consistent": "nothing is missing",
                             "unexplained": "no candidate explains the residual"}.get(
                                 self.verdict, ""),
             "parameters": {}, "uncertainty": {}, "nrmse_after": _clean(self.nrmse_after)}]
        return {"verdict": self.verdict,
                "nrmse_before": _clean(self.nrmse_before),
                "nrmse_after": _clean(self.nrmse_after),
                "nrmse_full_before": _clean(self.nrmse_full_before),
                "nrmse_full_after": _clean(self.nrmse_full_after),
                "band": [round(float(b), 4) for b in self.band],
                "located": [l.to_dict() for l in self.located],
                "residual": {c: {**{k: _num(v) for k, v in t.to_dict().items()},
                                 "amplitude_dependence": _num(self.amplitude_dependence.get(c))}
                             for c, t in self.tests.items()},
                "residual_before": {c: {k: _num(v) for k, v in t.to_dict().items()}
                                    for c, t in self.tests_before.items()},
                "remaining": [l.to_dict() for l in self.remaining],
                "missing": missing,
                "rejected": [m.to_dict() for m in self.rejected],
                "noise": _clean(self.noise), "elapsed_s": round(self.elapsed, 2),
                "improved_fmu": self.improved_fmu}

    def plot(self, path=None):
        """Figure: recording vs nominal vs improved per channel, and the residuals."""
        from .report import plot_diagnosis
        return plot_diagnosis(self, path)


def _num(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (float, int, np.floating, np.integer)):
        return float(v) if np.isfinite(v) else None
    return v


def _fmt(v):
    return f"{v:.4g}" if isinstance(v, (float, int, np.floating)) else str(v)


def _clean(d):
    return {k: _num(v) for k, v in d.items()}


# ---- step 1: the problem ----------------------------------------------------------------------
def play_back(system: System, rec: Recording, inputs, outputs=()) -> System:
    """Copy of ``system`` with the recorded channels ``inputs`` played back inside it (a
    TablePlayback per model input of the same name, exact between samples) and every other
    input held at its start value; ``outputs``: recorded channels the model must have as
    outputs (checked, with the file and the channel named)."""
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
    check_units(rec, system)      # a channel in another quantity than its variable: refused
    s = system.copy()
    for u in inputs:
        pb = s.add(sg.TablePlayback(f"{u}_recorded", rec.time, rec[u]))
        s.drive_input(u, pb.y)
    for u in list(s.inputs):          # inputs not recorded stay at their start value
        info = s.inputs[u].vars["v"]
        c = s.add(sg.Constant(f"{u}_constant", k=info.start))
        s.drive_input(u, c.y)
    return s


def _blocks(n: int, n_blocks: int = N_BLOCKS) -> np.ndarray:
    """Block index of each of n samples: the record cut into ``n_blocks`` contiguous blocks,
    even ones fitted, odd ones judged, so both span the whole record (an output-error model
    never sees the data it is judged on, whichever block comes first)."""
    k = max(2, min(n_blocks, n // 32))
    return np.minimum((np.arange(n) * k) // n, k - 1)


@dataclass(frozen=True)
class _Setup:
    """The recording on the fit grid, before any model is run."""
    rec: Recording
    inputs: list
    outputs: list
    grid: np.ndarray
    data: np.ndarray            # raw recording on the grid (n, n_channels)
    noise: np.ndarray           # sensor noise std per channel [SI]
    scale: np.ndarray           # spread per channel [SI]
    blocks: np.ndarray          # block index of every grid sample (see _blocks)
    units: dict

    @property
    def train(self) -> np.ndarray:
        return self.blocks % 2 == 0

    @property
    def valid(self) -> np.ndarray:
        return self.blocks % 2 == 1

    @property
    def dt(self) -> float:
        return float(self.grid[1] - self.grid[0])

    def context(self) -> Context:
        return Context(list(self.outputs), list(self.inputs),
                       dict(zip(self.outputs, map(float, self.scale))), dict(self.units),
                       float(self.grid[-1] - self.grid[0]), self.dt)


def _setup(system, rec, inputs, outputs) -> _Setup:
    q = max(1, int(np.ceil(rec.fs / MAX_FIT_RATE)))
    grid = rec.time[::q]
    data = np.column_stack([rec[ch][::q] for ch in outputs])
    noise = np.array([noise_std(rec[ch], rec.dt) for ch in outputs])
    scale = np.array([max(np.std(data[:, j]), 0.01 * np.max(np.abs(data[:, j])), 1e-300)
                      for j in range(len(outputs))])
    units = {ch: system.outputs[ch][0].unit for ch in outputs}
    return _Setup(rec, list(inputs), list(outputs), grid, data, noise, scale,
                  _blocks(grid.size), units)


# ---- step 2: where to compare, and how much error no model can remove ---------------------
def _signal_bands(data, sigma, dt) -> np.ndarray:
    """Highest frequency [Hz] per channel up to which the recording carries signal well above
    its sensor noise: above it a comparison only compares noise."""
    from scipy.signal import welch
    fs = 1.0 / dt
    n = int(min(data.shape[0] // 4, 2 ** int(np.log2(max(fs, 64)))))
    ends = []
    for j in range(data.shape[1]):
        f, P = welch(data[:, j], fs=fs, nperseg=max(n, 32))
        floor = 2.0 * sigma[j] ** 2 / fs          # one-sided PSD of white noise of std sigma
        above = np.flatnonzero((f > 0) & (P > SIGNAL_TO_NOISE * floor))
        ends.append(f[above[-1]] if above.size else 0.0)
    return np.array(ends)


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
    f_low = min(1.0, 4.0 / (sim.shape[0] * dt))
    low = np.flatnonzero((f > f_low) & (med < MIN_COHERENCE))
    return float(f[low[0]]) if low.size else 0.4 * fs


def _lowpass(f_c, dt):
    from scipy.signal import butter
    return butter(4, f_c, fs=1.0 / dt, output="sos")


@dataclass(frozen=True)
class _Comparison:
    """How one model is compared with the recording: the problem (band filter, filtered data,
    weights) and the model's own irreducible error."""
    problem: fitting.Problem
    f_c: float                  # upper end of the fit band [Hz]
    chaos_full: np.ndarray      # per channel: full-band change with the solver tolerance [SI]
    raw: np.ndarray             # the model's raw simulation of the whole record
    sse_jitter: float = 0.0     # spread of the judged SSE over realisations of its chaos
    #: the judged SSE of each realisation of its chaos (the runs at the solver tolerances of
    #: REALISATIONS, the first the model's own); one value on a model without chaos
    sse_runs: tuple = ()
    #: per channel: (band RMS, band dof, full-band dof) of the chaos (independent samples of
    #: the difference of two realisations: it is correlated over many samples)
    chaos_dof: tuple = ()


def _run_raw(problem, values=None, rtol=None):
    try:
        return fitting._runner(problem).run(values or {}, problem.grid[-1], rtol)
    except Exception:           # noqa: BLE001 - a model that fails is judged as failing
        return None


def _calibrate(setup: _Setup, problem: fitting.Problem, raw=None, values=None) -> _Comparison:
    """Compare where the recording carries signal and the model is reproducible: above that
    band the record is noise, or the model chaotic (stick-slip chatter) so that no parameter
    matches it sample by sample; not where model and recording are coherent, since missing
    physics (play's impacts) is exactly what makes them incoherent.  values: the FMU
    parameters of the model to calibrate for."""
    dt, out = setup.dt, setup.outputs
    if raw is None:
        raw = _run_raw(problem, values)
    if raw is None:
        raise ModelError(f"{os.path.basename(problem.fmu)}: the model fails to simulate the "
                         "recording")
    retuned = _run_raw(problem, values, rtol=(problem.rtol or 1e-6) * REALISATIONS[1])
    f_sig = _signal_bands(setup.data, setup.noise, dt)
    f_rep = _reproducible_band(raw, retuned, dt)
    f_c = float(np.clip(min(float(np.median(f_sig)), f_rep), min(3.0, 0.1 / dt), 0.4 / dt))
    # where chaos, not noise, ends the time-domain band, channels that carry signal above it
    # are compared there in band powers
    chaotic = [j for j in range(len(out)) if f_sig[j] > 1.5 * f_c and f_rep < f_sig[j]]
    p = replace(problem, sos=_lowpass(f_c, dt))
    data = p.filt(setup.data)
    p = replace(p, data=data)
    sim = p.filt(raw)
    # the irreducible error: sensor noise in the band, what a change of the solver's
    # tolerance alone changes (stick-slip chatter drifts in phase: no model follows it sample
    # by sample, so such channels must weigh less) and the stated model tolerance.  Where the
    # tolerance changes anything, a third realisation (another tolerance) is drawn and the
    # largest difference of the three pairs taken: one perturbation may part the runs less
    # than another does
    n = raw.shape[0]
    runs = [r for r in (raw, retuned) if r is not None]
    band_noise = setup.noise * (1 + NOISE_TOLERANCE) * np.sqrt(min(1.0, 2 * f_c * dt))
    if len(runs) == 2 and np.any(np.std(p.filt(retuned) - sim, axis=0) > 0.1 * band_noise):
        third = _run_raw(problem, values, rtol=(problem.rtol or 1e-6) * REALISATIONS[2])
        runs += [third] if third is not None else []
    zeros = np.zeros(len(out))
    chaos, chaos_full = zeros, zeros
    dof_band, dof_full = np.full(len(out), float(n)), np.full(len(out), float(n))
    for a in range(len(runs)):
        for b in range(a + 1, len(runs)):
            d_band, d_full = p.filt(runs[b]) - p.filt(runs[a]), runs[b] - runs[a]
            cb, cf = np.std(d_band, axis=0), np.std(d_full, axis=0)
            for j in range(len(out)):
                if cb[j] > chaos[j]:
                    dof_band[j] = n * fitting.effective_ratio(d_band[:, j])
                if cf[j] > chaos_full[j]:
                    dof_full[j] = n * fitting.effective_ratio(d_full[:, j])
            chaos, chaos_full = np.maximum(chaos, cb), np.maximum(chaos_full, cf)
    chaos_dof = (chaos, dof_band, dof_full)
    spec = None
    if chaotic and len(runs) > 1:
        spec = make_spectra(setup.data, raw, runs[1:], chaotic, setup.blocks, 1.0 / dt, f_c,
                            min(float(np.max(f_sig[chaotic])), 0.45 / dt), setup.noise,
                            MODEL_TOLERANCE)
    sigma = np.sqrt(chaos**2 + band_noise**2 + (MODEL_TOLERANCE * setup.scale) ** 2)
    sigma = np.maximum(sigma, 1e-12 * setup.scale)
    ratio = float(np.mean([fitting.effective_ratio(sim[:, j] - data[:, j])
                           for j in range(len(out))]))
    p = replace(p, sigma=sigma, n_eff_ratio=ratio, spectra=spec, chaos=chaos)
    # a chaotic model's judged error changes from one realisation of its chaos to the next
    # (any perturbation, a tolerance or a 0.01 % parameter change, re-draws it): an effect
    # must pay more than that spread
    sse_runs = tuple(fitting.sse(p, r, setup.valid) for r in runs)
    jitter = float(np.std(sse_runs, ddof=1)) if len(runs) == 3 else 0.0
    return _Comparison(p, f_c, chaos_full, raw, jitter, chaos_dof=chaos_dof,
                       sse_runs=sse_runs if jitter > 0 else sse_runs[:1])


# ---- step 3: is the model consistent with the recording? --------------------------------------
def _judge(setup: _Setup, comp: _Comparison, raw=None) -> dict:
    """The consistency test of a model's whole-record residual, per channel: in the fit band
    (against noise in the band, chaos and tolerance, with the band's number of independent
    samples) and over the full band (against the sensor noise, the full-band chaos and the
    tolerance).  Returns {channel: ChannelTest}, the worse of the two tests per channel."""
    raw = comp.raw if raw is None else raw
    p, dt, n = comp.problem, setup.dt, setup.grid.size
    chaos_band, dof_band, dof_full = comp.chaos_dof
    # independent samples: white noise has n (n 2 f_c dt in the band), the chaos far fewer
    n_band = n * min(1.0, 2 * comp.f_c * dt)
    rest_band = np.maximum(p.sigma**2 - chaos_band**2, 0.0)
    band = residual_tests(setup.outputs, p.filt(raw) - p.data, p.sigma,
                          [satterthwaite([rest_band[j], chaos_band[j] ** 2],
                                         [n_band, dof_band[j]]) for j in range(p.sigma.size)])
    white = (setup.noise * (1 + NOISE_TOLERANCE)) ** 2 + (MODEL_TOLERANCE * setup.scale) ** 2
    sigma_full = np.sqrt(white + comp.chaos_full**2)
    full = residual_tests(setup.outputs, raw - setup.data,
                          np.maximum(sigma_full, 1e-12 * setup.scale),
                          [satterthwaite([white[j], comp.chaos_full[j] ** 2], [n, dof_full[j]])
                           for j in range(white.size)])
    def worse(a: ChannelTest, b: ChannelTest) -> ChannelTest:
        if a.consistent != b.consistent:
            return b if a.consistent else a
        return a if a.ratio >= b.ratio else b
    out = {ch: worse(b, f) for ch, b, f in zip(setup.outputs, band, full)}
    spec = p.spectra
    if spec is not None:           # the band powers where the model is chaotic
        r = band_residual(spec, raw, np.ones(n, bool)).reshape(len(spec.channels), -1)
        for i, j in enumerate(spec.channels):
            ch = setup.outputs[j]
            t = residual_tests([ch], r[i][:, None], np.ones(1), r.shape[1])[0]
            if not t.consistent:
                out[ch] = worse(out[ch], t)
    return out


def _consistent(tests: dict) -> bool:
    return all(t.consistent for t in tests.values())


# ---- step 4: one round of the search ------------------------------------------------------
@dataclass(frozen=True)
class _Model:
    """The model the search stands at: the prepared System, its FMU and its comparison."""
    system: System
    fmu: str
    comp: _Comparison

    @property
    def problem(self) -> fitting.Problem:
        return self.comp.problem

    def judged_sse(self) -> float:
        """The judged SSE the search compares fits with: on a chaotic model the mean over
        the realisations of its chaos that calibrated it (see _rejudged), else the one run's."""
        return float(np.mean(self.comp.sse_runs))


class _Session:
    """What one diagnosis owns and closes at its end: the compiled FMUs of its model variants
    (one per structure, in its work folder), the worker pool and this process's runners."""

    def __init__(self, workdir, processes):
        self.dir = workdir
        #: {key: (FMU path, the System it is compiled from)}: a key names one model, never two
        self.compiled: dict[str, tuple[str, System]] = {}
        self._numbered = 0                  # FMU files are numbered in the order asked for
        self.pool = fitting.pool(processes)

    def _claim(self, key, system) -> bool:
        """Whether ``key`` is compiled already (from this very System); a key asked for with
        another System is a defect (it would hand out the other model's FMU)."""
        if key not in self.compiled:
            return False
        if self.compiled[key][1] is not system:
            raise RuntimeError(f"diagnosis session: the FMU key {key!r} was asked for with a "
                               "second model; each model needs its own key")
        return True

    def _path(self, key) -> str:
        safe = "".join(ch if ch.isalnum() else "_" for ch in key)[:80] or "base"
        self._numbered += 1
        return os.path.join(self.dir, f"{self._numbered - 1:02d}_{safe}.fmu")

    def fmu(self, key, system: System) -> str:
        """The FMU of ``system`` under ``key`` (compiled on first use)."""
        if not self._claim(key, system):
            path = self._path(key)
            system.export_fmu(path, overwrite=True)
            self.compiled[key] = (path, system)
        return self.compiled[key][0]

    def fmus(self, items) -> dict:
        """{key: FMU path or the error that stopped its build} of every (key, System) in
        ``items``, compiled on the worker pool (a compile is seconds of sympy and gcc: a
        round's candidates compile side by side)."""
        jobs, out = [], {}
        for key, system in items:
            if self._claim(key, system):
                out[key] = self.compiled[key][0]
                continue
            path = self._path(key)
            self.compiled[key] = (path, system)     # claims the key while it compiles
            jobs.append((key, system, path))
        tables = tables_snapshot() if jobs else {}      # a pickled Table carries its id only
        for (key, _, path), (ok, why) in zip(jobs, self.pool.map(
                fitting.worker_export, [(system, path, tables) for _, system, path in jobs],
                fitting.crashed_export)):
            if ok:
                out[key] = path
            else:
                del self.compiled[key]
                out[key] = ModelError(why)
        return out

    def close(self):
        fitting.RUNNERS.close()


def _variants(session, model: _Model, cands, round_, log):
    """{key: (System, Problem)} of every candidate whose model builds and compiles."""
    built = {}
    for c in cands:
        try:
            built[c.key] = c.build(model.system) if c.build else model.system
        except Exception as exc:       # noqa: BLE001 - a candidate that cannot be built is out
            log.append(f"  {c.key}: not built ({type(exc).__name__}: {exc})")
    by_key = {c.key: c for c in cands}
    fmus = session.fmus([(f"{round_}:{k}", sys_c) for k, sys_c in built.items()
                         if by_key[k].build])
    failed = [f for f in fmus.values() if isinstance(f, Exception)]
    if len(failed) >= 2 and len(failed) == len(fmus):
        # one candidate may not compile; every one failing is a defect, never a finding
        raise ModelError(f"no candidate model of '{model.system.name}' compiles: {failed[0]}")
    out = {}
    for k, sys_c in built.items():
        fmu = fmus[f"{round_}:{k}"] if by_key[k].build else model.fmu
        if isinstance(fmu, Exception):
            log.append(f"  {k}: not built ({fmu})")
            continue
        out[k] = (sys_c, replace(model.problem, fmu=fmu))
    return out


def _screen(session, cands, variants, progress) -> dict:
    """{key: (training SSE, start point)} from a few simulations per candidate."""
    jobs = [(variants[c.key][1], c.spec()) for c in cands]
    res = session.pool.map(fitting.worker_screen, jobs, fitting.crashed_screen,
                           lambda i, n: progress(i, n, "screening"))
    return {key: (s, x, own) for key, s, x, own in res}


def _fit(session, cands, variants, screened, progress) -> dict:
    """{key: FitResult} of the least-squares fits of ``cands`` from their screened starts."""
    # a candidate that chatters more than the model is fitted and judged with its own error
    jobs = [(fitting.with_own_sigma(variants[c.key][1], screened[c.key][2]), c.spec(),
             screened[c.key][1]) for c in cands]
    res = session.pool.map(fitting.worker_fit, jobs, fitting.crashed_fit,
                           lambda i, n: progress(i, n, "fitting"))
    return {r.key: r for r in res}


def _insignificant(r: fitting.FitResult, c: Candidate) -> bool:
    """A change of model parameters (complexity 0) that stays within two standard deviations
    of their values in the model."""
    if c.complexity != 0:
        return False
    return all(abs(r.values[p.name] - p.initial) <= 2 * r.std.get(p.name, 0.0) for p in c.params)


def _nested(r: fitting.FitResult, c: Candidate) -> bool:
    """Whether the fit is the simpler effect in disguise: the parameter pair the candidate
    declares (``equal_when_simpler``, e.g. the two sliding directions' friction levels)
    agrees within two combined standard deviations, neither of them on a bound."""
    pair = c.equal_when_simpler
    if not pair or any(name in r.at_bound for name in pair):
        # a level pinned at a bound has no Gauss-Newton uncertainty (the bound is active):
        # one direction's level driven to its bound is no agreement with the other's
        return False
    a, b = pair
    sd = np.hypot(r.std.get(a, 0.0), r.std.get(b, 0.0))
    return abs(r.values[a] - r.values[b]) <= 2 * sd


def _pinned(r: fitting.FitResult) -> int:
    """How many of the fitted parameters ended on a bound of their range."""
    return len(r.at_bound)


@dataclass(frozen=True)
class _Choice:
    """The outcome of one round's judgement."""
    winner: tuple | None            # (FitResult, Candidate) or None
    close: list                     # [(FitResult, Candidate)] the data cannot tell apart
    ranked: list                    # every valid fit, best judged SSE first
    reason: str = ""                # why nothing was chosen
    #: the winner, then the other fits whose principal parameter is off its bounds, best
    #: criterion first: the order in which the whole-record gate is asked
    queue: list = field(default_factory=list)


def _choose(results, cands, n_valid, ratio, log) -> _Choice:
    """Rank the fits on the judged blocks.  Candidates within AMBIGUITY of the best known-
    variance BIC are ones the data cannot tell apart (the judged residuals are in units of
    the irreducible error, so -2 log L is the effective chi-square): among them a fit whose
    principal parameter ended on a bound of its physical range is no finding, then a fit
    with fewer parameters on a bound, then the simpler physics, then the better criterion."""
    ranked = []
    for c in cands:
        r = results.get(c.key)
        if r is None or not r.ok:
            continue
        if _insignificant(r, c):
            log.append(f"  {c.key}: refit within its own uncertainty, no finding")
            continue
        if _nested(r, c):
            log.append(f"  {c.key}: its two levels agree within their uncertainty: the "
                       "simpler effect")
            continue
        limited = fitting.at_limit(r, c)
        if limited:
            # the data ask the effect for what its physics cannot be (a mode damped past
            # critical, a fraction of one): whatever it explains, it is not this effect
            log.append(f"  {c.key}: {', '.join(limited)} ended on the physical limit of "
                       "the effect, no finding")
            continue
        ranked.append((r, c))
    ranked.sort(key=lambda rc: rc[0].sse_valid)
    if not ranked:
        return _Choice(None, [], [], "no candidate could be fitted")
    n = max(n_valid * ratio, 30.0)

    def bic(rc):
        r, c = rc
        return r.sse_valid * ratio + (len(c.params) + c.complexity) * np.log(n)

    best = min(bic(rc) for rc in ranked)
    close = [rc for rc in ranked if bic(rc) <= best + AMBIGUITY]
    def principal_free(rc):
        return rc[1].params[0].name not in rc[0].at_bound

    eligible = [rc for rc in close if principal_free(rc)]
    if not eligible:
        return _Choice(None, close, ranked, "the best fits end on a bound of their range "
                       f"({', '.join(c.key for _, c in close)})")
    winner = min(eligible, key=lambda rc: (_pinned(rc[0]), rc[1].complexity, bic(rc)))
    rest = sorted((rc for rc in ranked if rc is not winner and principal_free(rc)), key=bic)
    return _Choice(winner, close, ranked, queue=[winner] + rest)


def _accept(session, setup, model: _Model, c: Candidate, r: fitting.FitResult, variant,
            k: int, log):
    """The model with the winner baked in, recalibrated (an added friction may chatter and
    move the band) and polished there; returns (new _Model, FitResult) or (None, r) when
    the effect makes the whole record worse."""
    sys_c, problem_c = variant
    comp_c = _calibrate(setup, problem_c, values=r.values)
    if not 1 / BAND_CHANGE < comp_c.f_c / model.comp.f_c < BAND_CHANGE:
        log.append(f"  fit band 0-{model.comp.f_c:.1f} Hz -> 0-{comp_c.f_c:.1f} Hz with {c.key}")
    pc = comp_c.problem
    sse_r = fitting.sse(pc, comp_c.raw, setup.valid)
    # polish: a half-converged fit leaves a residual the next round would mistake for
    # another missing effect
    x_best = np.array([p.to_unit(np.clip(r.values[p.name], *r.ranges.get(p.name, (p.lower, p.upper))))
                       for p in c.params])
    spec = c.spec()
    spec = replace(spec, params=[replace(p, lower=r.ranges.get(p.name, (p.lower, p.upper))[0],
                                         upper=r.ranges.get(p.name, (p.lower, p.upper))[1])
                                 for p in spec.params])
    # (not a fit made through a chaotic model's scatter: there the fit is the bowl's vertex,
    # a gradient sees the scatter, and a lower judged error is a luckier realisation)
    polished = (session.pool.map(fitting.worker_polish, [(pc, spec, x_best)],
                                 fitting.crashed_fit)[0]
                if not fitting.is_chaotic(problem_c) else None)
    if polished is not None and polished.ok and polished.sse_valid < sse_r:
        log.append(f"  polished {c.key}: judged SSE {sse_r:.4g} -> {polished.sse_valid:.4g}")
        polished.ranges, polished.at_bound = r.ranges, [
            p.name for p in spec.params if fitting.on_bound(p, polished.values[p.name])]
        r = polished
    baked = _bake(sys_c, r.values)
    # the key names the candidate: the runners-up of a round are other models
    fmu = session.fmu(f"accepted_{k}_{c.key}", baked)
    new = _Model(baked, fmu, _calibrate(setup, replace(pc, fmu=fmu)))
    return new, r


def _whole_record(new: _Model, old: _Model) -> tuple[float, float, dict]:
    """(old SSE, new SSE, {channel: (old NRMSE, new NRMSE)}) over the whole record, both
    seen in the new model's band.  (Judging a chattering model's gate in the comparison the
    effect was chosen in, the new model with its own error, was tried and let a friction
    refit that worsens x_piston, p_A and p_B over the whole record through on the play case:
    the gate stays in the new model's own calibrated comparison.)"""
    p = new.problem
    every = np.ones(p.grid.size, bool)
    a, b = old.comp.raw, new.comp.raw
    na, nb = fitting.nrmse_by_channel(p, a, every), fitting.nrmse_by_channel(p, b, every)
    return (fitting.sse(p, a, every), fitting.sse(p, b, every),
            {ch: (na[ch], nb[ch]) for ch in p.outputs})


def _round(session, setup, ctx, model: _Model, allowed, tried, k, progress, log):
    """One round: (new model or None, accepted Effect or None, rejected Effects)."""
    cands = [c for c in candidates_for(model.system, ctx)
             if (allowed is None or c.effect in allowed) and c.key not in tried]
    if not cands:
        log.append(f"round {k}: no candidate left")
        return None, None, []
    t0 = _time.perf_counter()
    variants = _variants(session, model, cands, k - 1, log)
    cands = [c for c in cands if c.key in variants]
    t1 = _time.perf_counter()
    screened = _screen(session, cands, variants, progress)
    order = sorted(cands, key=lambda c: (screened[c.key][0], c.complexity))
    to_fit = _to_fit([c for c in order if np.isfinite(screened[c.key][0])], screened,
                     _chaos_bar(model.comp.sse_jitter))
    t2 = _time.perf_counter()
    log.append("  screened: " + ", ".join(
        f"{c.key} {screened[c.key][0]:.4g}" for c in order[:SCREEN_LOGGED]))
    results = _fit(session, to_fit, variants, screened, progress)
    if model.comp.sse_jitter > 0:
        results = _rejudged(session, to_fit, variants, screened, results, log)
    log.append(f"round {k}: time: compile {t1 - t0:.0f} s ({sum(1 for c in cands if c.build)} "
               f"models), screen {t2 - t1:.0f} s ({len(cands)}), fit "
               f"{_time.perf_counter() - t2:.0f} s ({len(to_fit)}, "
               f"{sum(r.nfev for r in results.values())} least-squares nfev)")
    n_valid = fitting.residuals(model.problem, model.comp.raw, setup.valid).size
    ratio = model.problem.n_eff_ratio
    choice = _choose(results, to_fit, n_valid, ratio, log)
    sse_cur = model.judged_sse()
    rejected = [_effect(cc, rr, k, "") for rr, cc in choice.ranked]
    if choice.ranked:
        log.append("  judged SSE: " + ", ".join(
            f"{c.key} {r.sse_valid:.4g}" + (" (bowl vertex)" if r.message == fitting.BOWL_MESSAGE
                                            else "") for r, c in choice.ranked)
                   + f" (screened {len(cands)})")
    if choice.winner is None:
        for e in rejected:
            e.reason = choice.reason
        log.append(f"round {k}: nothing chosen: {choice.reason}")
        return None, None, rejected
    labels = iter(("best",) + ("next",) * ALTERNATES)
    new, effect, lost = _first_passing(
        choice.queue[:1 + ALTERNATES],
        lambda r, c: _try(session, setup, model, choice, r, c, sse_cur, n_valid, ratio,
                          variants[c.key], k, log, next(labels)))
    done = {(e.component, e.effect) for e in lost + ([effect] if effect else [])}
    rejected = [e for e in rejected if (e.component, e.effect) not in done]
    for e in rejected:
        e.reason = ("explains the judged blocks less well than the chosen effect" if new
                    else "explains the judged blocks less well than "
                         f"{choice.queue[0][1].key}, which was rejected")
    return new, effect, lost + rejected


def _rejudged(session, cands, variants, screened, results, log) -> dict:
    """The fits of a round on a chaotic model, each judged by the mean over the realisations
    of its chaos (REALISATIONS: the fit's own run and runs at tighter solver tolerances), as
    the model they are compared with is (_Model.judged_sse).  One realisation's judged error
    is the smooth misfit plus a draw of the chatter's phase: ranked by single draws the
    round picks the luckiest draw, not the best physics (measured on the friction-on
    leakage case, 4 s: underlap 1638 against leakage 2022, the acceptance bar through the
    chaos 1665).  The mean's spread is the draw's over sqrt(len(REALISATIONS))."""
    by_key = {c.key: c for c in cands}
    keys = [k for k, r in results.items() if r.ok and np.isfinite(r.sse_valid)]
    jobs = [(fitting.with_own_sigma(variants[k][1], screened[k][2]), results[k].values, f)
            for k in keys for f in REALISATIONS[1:]]
    sses = iter(session.pool.map(fitting.worker_realised, jobs, fitting.crashed_realised))
    out = dict(results)
    for k in keys:
        draws = [results[k].sse_valid] + [next(sses) for _ in REALISATIONS[1:]]
        if not np.all(np.isfinite(draws)):
            continue                # a realisation that fails leaves the one judged run
        out[k] = replace(results[k], sse_valid=float(np.mean(draws)))
        log.append(f"  {by_key[k].key}: judged SSE over {len(draws)} realisations "
                   + ", ".join(f"{x:.4g}" for x in draws) + f", mean {np.mean(draws):.4g}")
    return out


def _to_fit(order, screened: dict, bar: float = 0.0) -> list:
    """The candidates to fit from the screened order (``screened``: {key: (SSE, ...)}): the
    N_FIT best, the best of each effect first (an effect's look-alikes at neighbouring places
    screen alike, play at both sides of a load cell, and would take the slots of other
    physics), then the rest in order.  On a chaotic model (``bar``: the acceptance bar
    through its chaos, 0 without) the screen cannot rank the candidates whose screened error
    lies within the bar of the best one, so each of them is fitted too (measured on the
    friction-on clamping-length case: the 12 best within 2.94e4-3.47e4, the bar 6.0e3, the
    true beam stiffness scale fifth, and the one slot a parameter refit had went to ctrl.K_i)."""
    seen, first, rest = set(), [], []
    for c in order:
        (rest if c.effect in seen else first).append(c)
        seen.add(c.effect)
    out = (first + rest)[:N_FIT]
    if bar > 0 and order:
        best = screened[order[0].key][0]
        chosen = {c.key for c in out}
        out += [c for c in order if c.key not in chosen and screened[c.key][0] <= best + bar]
    return out


def _first_passing(queue, attempt):
    """(new model, Effect, [rejected Effects]) of the first (FitResult, Candidate) of
    ``queue`` that ``attempt`` accepts, or (None, None, rejected).  A fit rejected because it
    worsens the whole record leaves the round to the next one (a runner-up within the
    criterion's reach may be the effect the best one imitated on the judged blocks); one
    that misses the gain bars ends it, since every later one gains less, and so does one
    that the chaos cannot tell from no change: every later one fits the judged blocks less
    well than that, so no better than the model as it is (measured on the friction-on
    leakage case: after the valve gain and E refits, both no change through the chaos, the
    round went on to accept a 1.6 Hz mode at the cylinder)."""
    lost = []
    for r, c in queue:
        new, effect, why = attempt(r, c)
        if new is not None:
            return new, effect, lost
        lost.append(effect)
        if why != "whole record":
            break
    return None, None, lost


def _chaos_bar(jitter: float) -> float:
    """The judged-SSE change a fit must exceed on a chaotic model: CHAOS_Z standard
    deviations of the difference of two realisations of its chaos, each spread by ``jitter``
    (hence sqrt(2)); 0 on a model without chaos."""
    return CHAOS_Z * np.sqrt(2.0) * jitter


def _alternatives(choice: _Choice, r, c: Candidate, chaos_bar: float) -> list:
    """Brief dicts of the round's other fits that the judged data cannot tell from (r, c),
    best judged first: those within the criterion's AMBIGUITY (``choice.close``) and, on a
    chaotic model, those whose judged error differs from r's by less than the acceptance
    bar through its chaos (two realisations of one model differ by that much; measured on
    the friction-on supply-sag case: a 0.4 % lower supply pressure judged 1.49e4, the sag
    1.87e4, the bar 9.6e3).  Reporting only: the choice among them is _choose's."""
    close = {id(cc) for _, cc in choice.close}
    return [_effect(cc, rr).brief() for rr, cc in choice.ranked
            if cc is not c and (id(cc) in close or abs(rr.sse_valid - r.sse_valid) < chaos_bar)]


def _with(c: Candidate, values: dict, name: str, x: float) -> dict:
    """``values`` with the fit parameter ``name`` and the parameters tied to it (c.tie) set
    to ``x``."""
    return dict(values, **{name: x}, **{t: x for t, src in c.tie.items() if src == name})


def _gain(sse_cur: float, sse_new: float, n_valid: int) -> float:
    """The share of the judged error above the irreducible one that a fit removes (MIN_GAIN
    asks for it).  Each judged residual is in units of the irreducible error (noise, chaos,
    model tolerance), so a model right but for that error is judged about ``n_valid`` (the
    number of judged residuals) and no model goes far below: measured on the friction-on
    clamping-length case, 8 s, nominal 3.79e4 against about 1.6e4 irreducible, so the true
    stiffness scale's 21 % cut of the whole was 37 % of what can be removed.  Where the
    error is all irreducible on the whole (one channel failing the test), the share of
    the whole."""
    excess = sse_cur - n_valid
    if excess > 0:
        return (sse_cur - sse_new) / excess
    return 1.0 - sse_new / sse_cur


def _try(session, setup, model: _Model, choice: _Choice, r, c: Candidate, sse_cur, n_valid,
         ratio, variant, k, log, label="best"):
    """Ask the bars of one round of a fitted candidate: (new model, Effect, '') when it is
    accepted, else (None, Effect with its reason, 'gain' or 'whole record')."""
    gain = _gain(sse_cur, r.sse_valid, n_valid)
    crit_old = fitting.criterion(sse_cur, n_valid, 0, ratio)
    crit_new = fitting.criterion(r.sse_valid, n_valid, len(c.params) + c.complexity, ratio)
    log.append(f"round {k}: {label} {c.key} judged SSE {sse_cur:.4g} -> {r.sse_valid:.4g} "
               f"(gain {gain:.1%} of the error above the irreducible {n_valid}), "
               f"criterion {crit_old:.1f} -> {crit_new:.1f}")
    chaos_bar = _chaos_bar(model.comp.sse_jitter)
    alts = _alternatives(choice, r, c, chaos_bar)
    effect = _effect(c, r, k)
    effect.alternatives = alts
    if gain < MIN_GAIN or crit_new >= crit_old or sse_cur - r.sse_valid <= chaos_bar:
        effect.reason = (f"cuts the judged error above the irreducible one by {gain:.0%} "
                         f"only (needs {MIN_GAIN:.0%})"
                         if gain < MIN_GAIN else "does not pay for its parameters"
                         if crit_new >= crit_old else
                         f"its gain ({sse_cur - r.sse_valid:.4g}) is within what the model's "
                         f"chaos alone changes ({chaos_bar:.4g})")
        log.append(f"  {c.key}: {effect.reason}")
        return None, effect, "gain"
    t3 = _time.perf_counter()
    new, r = _accept(session, setup, model, c, r, variant, k, log)
    log.append(f"  accepting {c.key} (recalibrate, polish, bake, recompile): "
               f"{_time.perf_counter() - t3:.0f} s")
    old_sse, new_sse, per_channel = _whole_record(new, model)
    effect = _effect(c, r, k)
    effect.alternatives, effect.whole_record = alts, per_channel
    if not new_sse < old_sse:
        effect.reason = (f"worse on the whole record (SSE {old_sse:.4g} -> {new_sse:.4g}) "
                         "although better on the judged blocks")
        log.append(f"  {c.key}: {effect.reason}")
        return None, effect, "whole record"
    effect.consistent_range, (x_lo, x_hi) = _chaos_range(setup, new, c, r, log)
    neutral = _neutral(c, model.system)
    if neutral is not None and x_lo <= neutral <= x_hi:
        effect.reason = (f"the recording fits as well without it: through the model's chaos "
                         f"{c.params[0].name} from {x_lo:.4g} to {x_hi:.4g} fits, which holds "
                         f"{neutral:.4g}, where the candidate changes nothing")
        log.append(f"  {c.key}: {effect.reason}")
        return None, effect, "no change"
    return new, effect, ""


def _neutral(c: Candidate, system: System) -> float | None:
    """The value of ``c``'s principal parameter at which it changes nothing in ``system``:
    its declared ``neutral`` (an inserted gain's 1), else for a refit (no build) the
    system's own value of that parameter; None for an effect that is not there at any value
    of its range (a friction, a play, a delay)."""
    if c.neutral is not None:
        return c.neutral
    if c.build is not None:
        return None
    comp, _, name = c.params[0].name.rpartition(".")
    try:
        return float(system[comp].params[name].value)
    except (KeyError, AttributeError, ModelError):
        return None


#: factors of the principal parameter's fitted value the chaos range is scanned at: a
#: quarter to four times it, a third of an octave apart
RANGE_FACTORS = tuple(2.0 ** (k / 3) for k in range(-6, 7) if k)


def _chaos_range(setup: _Setup, new: _Model, c: Candidate, r: fitting.FitResult, log) -> dict:
    """How far the principal parameter of an accepted effect is pinned down through the
    model's chaos: the Gauss-Newton uncertainty is local (on a rough residual it measures the
    roughness around the fit), while a chaotic model's judged error changes from one
    realisation to the next by ``sse_jitter``.  The parameter is scanned over factors
    1/4 .. 4 of its value (within its physical limit), the others held; the values whose
    judged error lies within the acceptance bar (CHAOS_Z sqrt(2) sse_jitter) of the best one
    fit as well.  Returns ({translated parameter: range}, (low, high) of the principal
    parameter itself); ({}, (nan, nan)) on a model without chaos (there the uncertainty is
    the answer) or when the fitted value is 0.  _try refuses an effect whose range holds
    the value at which it changes nothing (_neutral)."""
    jitter = new.comp.sse_jitter
    p0 = c.params[0]
    x0 = r.values.get(p0.name)
    if not jitter > 0 or not x0:
        return {}, (np.nan, np.nan)
    lim = p0.limit or (p0.lower, p0.upper)
    xs = [x0] + [x0 * f for f in RANGE_FACTORS if lim[0] <= x0 * f <= lim[1]]
    t0 = _time.perf_counter()
    sses = {}
    for x in xs:
        sses[x] = fitting.sse(new.problem, _run_raw(new.problem, _with(c, {}, p0.name, x)),
                              setup.valid)
    grid = sorted(sses)
    i = min(range(len(grid)), key=lambda j: sses[grid[j]])
    bar = sses[grid[i]] + _chaos_bar(jitter)
    # the contiguous run of values that fit, around the best one
    lo = hi = i
    while lo > 0 and sses[grid[lo - 1]] <= bar:
        lo -= 1
    while hi < len(grid) - 1 and sses[grid[hi + 1]] <= bar:
        hi += 1

    # the grid is geometric: a parabola in ln x, or in -ln(-x) for a negative parameter (the
    # real EMPS recording's fit of a negative level made ln x NaN and np.polyfit raise)
    sign = 1.0 if grid[0] > 0 else -1.0

    def to_u(x):
        return sign * np.log(sign * x)

    def from_u(u):
        return float(sign * np.exp(sign * u))

    def edge(inside, outside):
        # where the judged error crosses the bar between a scanned value within it and the
        # next one beyond: on the parabola (in u: the grid is geometric) through these two
        # and the next value further in, else on the chord.  A bowl is steep next to its
        # floor on this grid, so a chord would put the edge next to the scanned value and
        # report a range far narrower than the bowl's.  A failed run beyond (an infinite
        # error) leaves the edge at the scanned value within: nothing fits is known past it
        if outside is None:
            return grid[inside]
        further = inside + (inside - outside)
        u_in, u_out = to_u(grid[inside]), to_u(grid[outside])
        s_in, s_out = sses[grid[inside]], sses[grid[outside]]
        if 0 <= further < len(grid) and np.isfinite([s_in, s_out, sses[grid[further]]]).all():
            u3 = to_u(grid[further])
            q = np.polyfit([u_out, u_in, u3], [s_out, s_in, sses[grid[further]]], 2)
            roots = np.roots(q - np.array([0.0, 0.0, bar]))
            ok = [float(u.real) for u in roots if abs(u.imag) < 1e-12
                  and min(u_in, u_out) <= u.real <= max(u_in, u_out)]
            if ok:
                return from_u(min(ok, key=lambda u: abs(u - u_in)))
        t = (bar - s_in) / (s_out - s_in) if np.isfinite(s_out) and s_out > s_in else 0.0
        return from_u(u_in + float(np.clip(t, 0.0, 1.0)) * (u_out - u_in))
    x_lo = edge(lo, lo - 1 if lo > 0 else None)
    x_hi = edge(hi, hi + 1 if hi < len(grid) - 1 else None)

    def translated(x):
        return c.translate(_with(c, r.values, p0.name, x))
    base, probe = c.translate(r.values), translated(2.0 * x0)
    at_lo, at_hi, at_best = translated(x_lo), translated(x_hi), translated(grid[i])
    ranges = {}
    for key, v in base.items():
        if not isinstance(v, (float, int, np.floating)) or probe.get(key) == v:
            continue                # a parameter the principal one does not move
        a, b = float(at_lo[key]), float(at_hi[key])
        opens = (lo == 0, hi == len(grid) - 1)
        if a > b:                   # a parameter falling with the principal one
            a, b, opens = b, a, opens[::-1]
        ranges[key] = {"low": a, "high": b, "low_open": opens[0], "high_open": opens[1],
                       "best_scanned": float(at_best[key])}
    log.append(f"  chaos range of {p0.name} (judged SSE within {bar - sses[grid[i]]:.4g} of the "
               f"best, x {RANGE_FACTORS[0]:g} .. {RANGE_FACTORS[-1]:g} of the fit): "
               f"{x_lo:.4g} .. {x_hi:.4g}, best {grid[i]:.4g}, fit {x0:.4g}; "
               f"{_time.perf_counter() - t0:.0f} s; judged SSE "
               + ", ".join(f"{x:.3g}: {sses[x]:.4g}" for x in grid))
    return ranges, tuple(sorted((x_lo, x_hi)))


# ---- the driver -------------------------------------------------------------------------------
def diagnose(system: System, recording, inputs=(), outputs=(), candidates=None, *,
             band=None, max_effects: int = 3, workdir=None, processes=None, progress=None,
             rtol: float | None = None) -> Diagnosis:
    """Locate where ``system`` and ``recording`` differ, name the missing physics, add it,
    refit and report the improvement with a verdict.

    recording: a Recording or a file (.csv/.mat/.npz); inputs: recorded channels that drive
    model inputs of the same name (e.g. ['reference']); outputs: recorded channels compared
    with model outputs of the same name (e.g. ['x_piston', 'F_loadcell', 'p_A', 'p_B']);
    candidates: effect names to consider (default: all that apply, see EFFECTS); band:
    (f0, f1) Hz the analysis must resolve (checked against the record's length and rate);
    max_effects: most effects added; workdir: where the FMUs go (default: a temp dir);
    processes: worker processes (default: all cores); progress: True/False/None (a terminal
    or a notebook; a tqdm bar, none without tqdm);
    rtol: the FMU solver's relative tolerance (default: the FMU's own)."""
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
    progress = Progress(enabled=progress, desc="diagnosis", unit="run")
    workdir = os.fspath(workdir or tempfile.mkdtemp(prefix="hydromech_diagnose_"))
    os.makedirs(workdir, exist_ok=True)
    log: list[str] = []
    setup = _setup(system, rec, inputs, outputs)
    ctx = setup.context()
    session = _Session(workdir, processes)
    try:
        prepared = play_back(system, rec, inputs, outputs)
        fmu = session.fmu("base", prepared)
        problem = fitting.Problem(fmu, outputs, setup.grid, setup.data, setup.scale,
                                  setup.train, setup.valid, rtol=rtol)
        raw = _run_raw(problem)
        if raw is None:
            try:
                fitting._runner(problem).run({})
            except Exception as exc:        # noqa: BLE001 - reported with the model named
                raise ModelError(f"model '{system.name}' fails to simulate the recording as "
                                 f"it is: {exc}") from None
        base = _Model(prepared, fmu, _calibrate(setup, problem, raw))
        model, accepted, rejected, tried = base, [], [], set()
        for k in range(1, max_effects + 1):
            tests = _judge(setup, model.comp)
            if _consistent(tests):
                log.append(f"round {k}: the model is consistent with the recording; stop")
                break
            new, effect, lost = _round(session, setup, ctx, model, candidates, tried, k,
                                       progress, log)
            rejected += lost
            if new is None:
                break
            tried.add(f"{effect.effect}:{effect.component}")
            # a refit of an effect added before (its own component refitted): one effect
            same = [a for a in accepted if a.effect == effect.effect
                    and effect.component in (a.component, a.added)]
            if same:
                same[0].at_bound = effect.at_bound
                same[0].parameters, same[0].uncertainty = effect.parameters, effect.uncertainty
                same[0].consistent_range = effect.consistent_range
                same[0].fmu_parameters = {**same[0].fmu_parameters, **effect.fmu_parameters}
                same[0].whole_record = effect.whole_record
            else:
                accepted.append(effect)
            model = new
        return _conclude(session, setup, system, base, model, accepted, rejected, log,
                         t_start)
    finally:
        session.close()


def _conclude(session, setup, system, base: _Model, model: _Model, accepted, rejected, log,
              t_start) -> Diagnosis:
    """Step 5: the whole-record comparison, the verdict and what remains."""
    p = model.problem
    grid, outputs = setup.grid, setup.outputs
    every = np.ones(grid.size, bool)
    nominal, improved = p.filt(base.comp.raw), p.filt(model.comp.raw)
    nrmse_before = fitting.nrmse_by_channel(p, base.comp.raw, every)
    nrmse_after = fitting.nrmse_by_channel(p, model.comp.raw, every)
    raw_p = replace(p, data=setup.data, sos=None)
    tests = _judge(setup, model.comp)
    tests_before = tests if model is base else _judge(setup, model.comp, base.comp.raw)
    consistent = _consistent(tests)
    verdict = (("explained" if consistent else "improved") if accepted
               else ("consistent" if consistent else "unexplained"))
    for e in accepted:
        e.nrmse_after = e.nrmse_after or nrmse_after
    if accepted:
        accepted[-1].nrmse_after = nrmse_after
    rec_grid = {ch: setup.data[:, j] for j, ch in enumerate(outputs)}
    located = locate(grid, {ch: base.comp.raw[:, j] for j, ch in enumerate(outputs)},
                     rec_grid, setup.units)
    remaining = [l for l in locate(grid, {ch: model.comp.raw[:, j]
                                          for j, ch in enumerate(outputs)},
                                   rec_grid, setup.units)
                 if not tests[l.channel].consistent]
    amp = {}
    for j, ch in enumerate(outputs):
        y = np.abs(setup.data[:, j] - np.median(setup.data[:, j]))
        r = model.comp.raw[:, j] - setup.data[:, j]
        lo, hi = np.quantile(y, [0.25, 0.75])
        small, large = r[y <= lo], r[y >= hi]
        if small.size > 8 and large.size > 8 and np.any(small):
            amp[ch] = float(np.sqrt(np.mean(large**2) / np.mean(small**2)))
    improved_system, improved_fmu = system.copy(), None
    if accepted:
        improved_system = _transfer(improved_system, model.system, setup.inputs)
        improved_fmu = improved_system.export_fmu(
            os.path.join(session.dir, f"{improved_system.name}_improved.fmu"), overwrite=True)
        improved_fmu = os.fspath(improved_fmu)
    log.insert(0, f"fit band 0-{model.comp.f_c:.1f} Hz (signal above noise, model "
               f"reproducible); verdict {verdict}")
    return Diagnosis(
        outputs, nrmse_before, nrmse_after, located, accepted, rejected[:12], improved_system,
        grid, p.data, nominal, improved,
        {ch: float(setup.noise[j] / setup.scale[j]) for j, ch in enumerate(outputs)},
        _time.perf_counter() - t_start, improved_fmu, log, verdict, tests, remaining,
        (0.0, float(model.comp.f_c)),
        fitting.nrmse_by_channel(raw_p, base.comp.raw, every),
        fitting.nrmse_by_channel(raw_p, model.comp.raw, every), amp, tests_before)



def _effect(c: Candidate, r: fitting.FitResult, round_: int = 0, reason: str = "") -> Effect:
    params = c.translate(r.values)
    unc = {}
    for k, v in params.items():
        if not isinstance(v, (float, int, np.floating)):
            continue
        var = 0.0
        for name, sd in r.std.items():
            if not sd:
                continue
            dv = c.translate(_with(c, r.values, name, r.values[name] + sd)).get(k)
            if isinstance(dv, (float, int, np.floating)):
                var += (dv - v) ** 2
        unc[k] = float(np.sqrt(var))
    return Effect(c.effect, c.component, c.description, params, unc, r.values, r.nrmse_valid,
                  r.sse_valid, at_bound=list(r.at_bound), round=round_, reason=reason,
                  added=c.adds)


def _bake(system: System, values: dict) -> System:
    """Copy of ``system`` with fitted parameter values as its defaults.  A name is split at
    its last dot (a sub-component's parameter: ``cyl.chamber.E``); a value that names no
    parameter of the model is a candidate's defect and raises, never a value dropped."""
    s = system.copy()
    for full, v in values.items():
        comp, _, p = full.rpartition(".")
        if comp not in s.components or p not in s[comp].params:
            raise ModelError(f"diagnose: the fitted value {full} = {v:g} names no parameter "
                             f"of model '{system.name}'")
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
