"""Fitting a candidate's parameters to a recording, and judging it on held-out data.

The residual is the simulation minus the recording on the training part of the time grid,
each channel divided by its scale so every channel counts alike.  scipy's least_squares works
on the parameters' log (scale parameters) or their scaled values, within physical bounds.
Candidates are compared on the held-out part with an information criterion whose sample count
is the *effective* one (neighbouring samples of a smooth residual are not independent).
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from ..core.errors import SimulationError
from ..core.functions import register_tables
from .candidates import Candidate
from .spectra import Spectra, residual as band_residual



@dataclass
class Problem:
    """The data a fit needs, picklable so worker processes can take it."""
    fmu: str
    outputs: list[str]
    grid: np.ndarray            # simulation time grid [s]
    data: np.ndarray            # recording on the grid, (n, n_channels)
    scale: np.ndarray           # per-channel scale for NRMSE (the recording's spread)
    train: np.ndarray           # boolean mask on the grid
    valid: np.ndarray           # boolean mask on the grid
    n_eff_ratio: float = 1.0    # effective samples per sample (autocorrelation)
    rtol: float | None = None
    sos: np.ndarray | None = None   # zero-phase low-pass applied to simulations (data: already)
    sigma: np.ndarray | None = None  # per-channel irreducible error (noise + chaos) [SI]
    #: band-power comparison above the time-domain band where the model is chaotic (or None)
    spectra: Spectra | None = None
    #: per channel: the part of ``sigma`` that is the model's own chaos in the band [SI]
    chaos: np.ndarray | None = None
    #: per channel: the irreducible error of the model the search stands at, when ``sigma``
    #: is a candidate's own (larger: it chatters more); see :func:`sse`
    sigma_ref: np.ndarray | None = None

    @property
    def weight(self):
        return 1.0 / (self.sigma if self.sigma is not None else self.scale)

    def filt(self, sim):
        """The simulation seen through the same low-pass as the data."""
        if sim is None or self.sos is None or sim.shape[0] < 16:
            return sim
        from scipy.signal import sosfiltfilt
        return sosfiltfilt(self.sos, sim, axis=0)


@dataclass
class FitResult:
    """Outcome of fitting one candidate."""
    key: str
    values: dict                          # fitted FMU parameters
    sse_train: float
    sse_valid: float
    nrmse_valid: dict                     # per channel, on the held-out part
    std: dict = field(default_factory=dict)   # standard deviation of each fitted FMU parameter
    nfev: int = 0
    message: str = ""
    ok: bool = True
    #: the search range each parameter ended with (widened where a fit hit a bound) [SI]
    ranges: dict = field(default_factory=dict)
    #: fitted parameters that sit on a bound of their final range
    at_bound: list = field(default_factory=list)


class Runners:
    """The open FMU runners of this process, one per compiled model, outputs and time grid.

    A runner is found again by the FMU file's identity (path, size, modification time), the
    outputs and the grid, never by the path alone: a diagnosis writes ``00_base.fmu`` into
    its work folder every time, and a second diagnosis in the same process must not be
    answered by the first one's model.  The diagnosis that opened them closes them."""

    def __init__(self):
        self._open: dict = {}

    @staticmethod
    def key(problem: "Problem"):
        st = os.stat(problem.fmu)
        g = problem.grid
        return (os.path.realpath(problem.fmu), st.st_size, st.st_mtime_ns,
                tuple(problem.outputs), g.size, float(g[0]), float(g[-1]), problem.rtol)

    def get(self, problem: "Problem"):
        from .runner import Runner
        key = self.key(problem)
        r = self._open.get(key)
        if r is None:
            r = self._open[key] = Runner(problem.fmu, problem.outputs, problem.grid,
                                         problem.rtol)
        return r

    def close(self):
        """Free every instance and forget them."""
        for r in self._open.values():
            try:
                r.close()
            except Exception:       # noqa: BLE001 - a failed instance is freed anyway
                pass
        self._open.clear()


#: this process's runners (a worker process has its own)
RUNNERS = Runners()


def _runner(problem: Problem):
    return RUNNERS.get(problem)


#: the zero-phase low-pass' memory ends where its impulse response has fallen to this share
#: of its peak: what a cut leaves in the filtered run is then a millionth of the signal's
#: variation, below the noise of any recording (120 dB)
FILTER_MEMORY = 1e-6


@functools.lru_cache(maxsize=64)
def _filter_memory(sos_bytes: bytes, dt: float) -> float:
    from scipy.signal import sosfilt
    sos = np.frombuffer(sos_bytes).reshape(-1, 6).copy()
    n = 1024
    while True:
        impulse = np.zeros(n)
        impulse[0] = 1.0
        h = np.abs(sosfilt(sos, impulse))
        above = np.flatnonzero(h > FILTER_MEMORY * h.max())
        if above[-1] < n - 1 or n >= 1 << 22:
            return float((above[-1] + 1) * dt)
        n *= 4


def filter_memory(problem: Problem) -> float:
    """[s] How long the problem's zero-phase low-pass remembers (0 without one): the time its
    impulse response takes to fall to FILTER_MEMORY of its peak, from the filter and the
    grid step.  The data are filtered over the whole record, so a run cut at t is seen
    through the filter as the data are only up to t minus this."""
    if problem.sos is None or problem.grid.size < 2:
        return 0.0
    sos = np.ascontiguousarray(problem.sos, dtype=float)
    return _filter_memory(sos.tobytes(), float(problem.grid[1] - problem.grid[0]))


def simulate(problem: Problem, values: dict, stop=None, rtol=None):
    """The model's raw simulated channels (n, n_channels), or None when the FMU fails.
    stop [s]: the last sample the caller compares (default: the last sample the fit or its
    judgement uses).  Through a low-pass the run goes on past it by the filter's memory
    (:func:`filter_memory`, up to the record's end): a run cut at the last sample would be
    filtered with an edge the data, filtered over the whole record, do not have.  Measured
    on a 4 s leakage case whose fit band ends at 6.8 Hz: cut at the training window's end,
    the last 34 ms of it carried 95 % of the training error of the true model and the
    leakage was fitted 65 % off."""
    if stop is None and (problem.valid.any() or problem.train.any()):
        stop = problem.grid[problem.valid | problem.train][-1]
    if stop is not None:
        stop = min(float(problem.grid[-1]), stop + filter_memory(problem))
    try:
        return _runner(problem).run(values, stop, rtol)
    except SimulationError:
        return None


def residuals(problem: Problem, raw, mask) -> np.ndarray | None:
    """The weighted residual vector of a raw simulation on the samples ``mask`` selects: the
    time-domain part in the fit band (in units of each channel's irreducible error), then the
    band-power part above it where the model is chaotic (spectra.py).  None for a failed run."""
    if raw is None or not np.all(np.isfinite(raw)):
        return None
    n = raw.shape[0]
    r = ((problem.filt(raw) - problem.data[:n]) * problem.weight)[mask[:n]].ravel()
    if problem.spectra is None:
        return r
    return np.concatenate([r, band_residual(problem.spectra, raw, mask)])


def sse(problem: Problem, raw, mask) -> float:
    """Sum of squared weighted residuals (see :func:`residuals`); inf for a failed run.

    Where the problem carries a candidate's own irreducible error (``sigma_ref`` set: the
    candidate chatters more than the model the search stands at), the sum is -2 log L of
    Gaussian residuals up to the same constant as the reference's: each channel's squared
    residuals in units of its own sigma plus n log(sigma^2 / sigma_ref^2) for its n
    time-domain samples.  A model cannot explain a mismatch by chattering more: its larger
    error pays in the logarithm."""
    r = residuals(problem, raw, mask)
    with np.errstate(over="ignore"):         # a run far off is just that: inf
        if r is None:
            return float("inf")
        return float(np.sum(r**2)) + own_error_penalty(problem, raw.shape[0], mask)


def own_error_penalty(problem: Problem, n: int, mask) -> float:
    """sum over channels of n_mask log(sigma^2 / sigma_ref^2): see :func:`sse` (0 without a
    candidate's own sigma)."""
    if problem.sigma_ref is None or problem.sigma is None:
        return 0.0
    k = int(np.count_nonzero(mask[:n]))
    return float(k * np.sum(np.log(problem.sigma**2 / problem.sigma_ref**2)))


def judged_residual(problem: Problem, values: dict, stop, mask):
    """(residual vector, raw run) of the model at ``values`` on the samples ``mask`` selects.
    Judged with the candidate's own irreducible error (``sigma_ref`` set), that error is
    measured again at ``values`` (a second run at a 10x tighter tolerance: how much it
    chatters depends on the parameters) and the vector ends with one entry per channel,
    sqrt(n log(sigma^2 / sigma_ref^2)), so that its sum of squares is :func:`sse`'s -2 log L
    and least squares minimises that, never a fit that wanders to where the error it was
    given flatters it.  (None, raw) for a failed run."""
    raw = simulate(problem, values, stop)
    if problem.sigma_ref is None:
        return residuals(problem, raw, mask), raw
    own = own_sigma(problem, values, stop, raw)
    if own is None:
        return None, raw
    p = replace(problem, sigma=own)
    r = residuals(p, raw, mask)
    if r is None:
        return None, raw
    k = int(np.count_nonzero(mask[: raw.shape[0]]))
    return np.concatenate([r, np.sqrt(k * np.log(own**2 / problem.sigma_ref**2))]), raw


def is_chaotic(problem: Problem) -> bool:
    """Whether the model the problem was calibrated on chatters (its comparison needed band
    powers): only then may a candidate's own chaos differ enough to need measuring."""
    return problem.spectra is not None and problem.chaos is not None


def own_sigma(problem: Problem, values: dict, stop, raw=None) -> np.ndarray | None:
    """A candidate's own irreducible error per channel at ``values``: the problem's sigma
    with the reference model's chaos replaced by the candidate's (two runs at solver
    tolerances 10x apart, in the band), never below the reference's sigma; None when a run
    fails.  Play or an added friction can make the model chatter in a band where it did not:
    judged against the reference's error the true effect would look wrong.  raw: the run
    at ``values`` when it is at hand."""
    a = simulate(problem, values, stop) if raw is None else raw
    b = simulate(problem, values, stop, rtol=(problem.rtol or 1e-6) * 0.1)
    if a is None or b is None or a.shape != b.shape or not np.all(np.isfinite(b)):
        return None
    c = np.std(problem.filt(b) - problem.filt(a), axis=0)
    ref = problem.sigma_ref if problem.sigma_ref is not None else problem.sigma
    own = np.sqrt(np.maximum(ref**2 - problem.chaos**2, 0.0) + c**2)
    return np.maximum(own, ref)


def with_own_sigma(problem: Problem, sigma) -> Problem:
    """The problem judged with a candidate's own irreducible error ``sigma`` (None: as is)."""
    if sigma is None:
        return problem
    ref = problem.sigma_ref if problem.sigma_ref is not None else problem.sigma
    if np.all(sigma <= ref):
        return problem
    return replace(problem, sigma=np.asarray(sigma, float), sigma_ref=ref)


def nrmse_by_channel(problem: Problem, raw, mask) -> dict:
    """{channel: RMS error / the recording's spread} of a raw simulation in the fit band."""
    sim = problem.filt(raw)
    out = {}
    for j, ch in enumerate(problem.outputs):
        if sim is None:
            out[ch] = float("inf")
            continue
        n = sim.shape[0]
        d = problem.data[:n, j][mask[:n]]
        e = sim[:, j][mask[:n]] - d
        out[ch] = float(np.sqrt(np.mean(e**2)) / problem.scale[j])
    return out


def _values(cand: Candidate, x) -> dict:
    v = {p.name: p.from_unit(xi) for p, xi in zip(cand.params, x)}
    for tied, src in cand.tie.items():
        v[tied] = v[src]
    return {**cand.fixed, **v}


def screen(problem: Problem, cand: Candidate) -> tuple[float, np.ndarray]:
    """Training SSE at a few cheap starting points; returns (best SSE, best start in optimiser
    coordinates).  The points: the candidate's guess, one Gauss-Newton step from it (finds a
    smooth effect such as a gain or a parameter wherever it lies in its range), and two points
    across the range of the first parameter (finds a rough one such as play)."""
    s, x, _ = _screen_points(problem, cand)
    return s, x


def _screen_points(problem: Problem, cand: Candidate):
    """:func:`screen`'s search: (best SSE, best start, the raw run there)."""
    x0 = np.array([p.to_unit(p.initial) for p in cand.params])
    lo = np.array([p.to_unit(p.lower) for p in cand.params])
    hi = np.array([p.to_unit(p.upper) for p in cand.params])
    stop = problem.grid[problem.train][-1]

    def resid(x):
        raw = simulate(problem, _values(cand, x), stop)
        return residuals(problem, raw, problem.train), raw

    def cost(r):
        with np.errstate(over="ignore"):
            return float(np.sum(r**2)) if r is not None else float("inf")

    r0, raw0 = resid(x0)
    best = (cost(r0), x0, raw0)

    def consider(x):
        nonlocal best
        r, raw = resid(x)
        c = cost(r)
        if c < best[0]:
            best = (c, x, raw)
            return True
        return False

    if r0 is not None:
        h = 0.02 * (hi - lo)
        cols = []
        for i in range(x0.size):
            xi = x0.copy()
            xi[i] = xi[i] + h[i] if xi[i] + h[i] <= hi[i] else xi[i] - h[i]
            ri, _ = resid(xi)
            if ri is None or ri.size != r0.size:
                cols = None
                break
            cols.append((ri - r0) / (xi[i] - x0[i]))
        if cols:
            step = np.linalg.lstsq(np.column_stack(cols), -r0, rcond=None)[0]
            for f in (1.0, 0.5):
                if consider(np.clip(x0 + f * step, lo, hi)):
                    break
    grid = (np.arange(1, 12) / 12) if getattr(cand, "rough", False) else (0.25, 0.75)
    for f in grid:
        consider(np.r_[lo[0] + f * (hi[0] - lo[0]), x0[1:]])
    return best


def screen_own(problem: Problem, cand: Candidate) -> tuple[float, np.ndarray, object]:
    """:func:`screen`, and on a chaotic problem the candidate judged with its own chaos
    (:func:`own_sigma` at its best start, the SSE there with :func:`sse`'s log term): returns
    (SSE, start, own sigma or None)."""
    s, x, raw = _screen_points(problem, cand)
    if not is_chaotic(problem) or x is None or not np.isfinite(s):
        return s, x, None
    stop = problem.grid[problem.train][-1]
    own = own_sigma(problem, _values(cand, x), stop, raw)
    p = with_own_sigma(problem, own)
    if p is problem:
        return s, x, None
    s_own = sse(p, raw, problem.train)
    return (s_own, x, p.sigma) if s_own < s else (s, x, None)


def fit(problem: Problem, cand: Candidate, x0=None, max_nfev: int = 30,
        diff_step: float = 1e-2) -> FitResult:
    """Least-squares fit of ``cand``'s parameters on the training data; diff_step: the
    finite-difference step in the optimiser's coordinates."""
    if x0 is None:
        x0 = np.array([p.to_unit(p.initial) for p in cand.params])
    lo = np.array([p.to_unit(p.lower) for p in cand.params])
    hi = np.array([p.to_unit(p.upper) for p in cand.params])
    x0 = np.clip(x0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    stop = problem.grid[problem.train][-1]
    n_train = int(problem.train.sum()) * len(problem.outputs)
    spec = problem.spectra
    size = (n_train + (len(spec.channels) * spec.n_bands if spec is not None else 0)
            + (len(problem.outputs) if problem.sigma_ref is not None else 0))

    def residual(x):
        r, _ = judged_residual(problem, _values(cand, x), stop, problem.train)
        if r is None or r.size != size:
            return np.full(size, 1e3)           # a failed (or cut short) run: far off
        return r

    try:
        # steps of 1 % in the optimiser's coordinates: an adaptive solver with events makes
        # the residual rough on finer scales
        res = least_squares(residual, x0, bounds=(lo, hi), x_scale=1.0, diff_step=diff_step,
                            max_nfev=max_nfev, method="trf")
    except Exception as exc:     # a model that cannot even be evaluated at the start
        return FitResult(cand.key, {}, float("inf"), float("inf"), {}, ok=False,
                         message=str(exc))
    values = _values(cand, res.x)
    judged, full = judged_valid(problem, values)
    s_train = float(2 * res.cost)
    s_valid = sse(judged, full, problem.valid)
    # parameter uncertainty from the Gauss-Newton covariance, inflated for correlated samples
    std = {}
    try:
        J = res.jac
        dof = max(n_train * problem.n_eff_ratio - len(res.x), 1.0)
        s2 = s_train * problem.n_eff_ratio / dof
        cov = np.linalg.pinv(J.T @ J) * s2 / problem.n_eff_ratio
        for p, xi, var in zip(cand.params, res.x, np.diag(cov)):
            sd = np.sqrt(max(var, 0.0))
            std[p.name] = float(p.from_unit(xi) * sd) if p.log else float(sd * p.scale)
    except Exception:
        pass
    return FitResult(cand.key, values, s_train, s_valid,
                     nrmse_by_channel(problem, full, problem.valid), std, int(res.nfev),
                     res.message, ok=bool(np.isfinite(s_valid)))


def judged_valid(problem: Problem, values: dict):
    """(problem to judge with, raw run of the whole record) at ``values``: with a candidate's
    own irreducible error measured there when it is judged with its own (else as is)."""
    full = simulate(problem, values)
    if problem.sigma_ref is None or full is None:
        return problem, full
    own = own_sigma(problem, values, None, full)
    return (replace(problem, sigma=np.maximum(own, problem.sigma_ref))
            if own is not None else problem), full


def at_tolerance(problem: Problem, factor: float) -> Problem:
    """The problem run at ``factor`` times its solver tolerance (the FMU's default 1e-6 when
    it has none): another realisation of a chaotic model's chaos (a tolerance change
    re-draws the chatter's phase and leaves the smooth response as it is)."""
    return replace(problem, rtol=(problem.rtol or 1e-6) * factor)


def realised_sse(problem: Problem, values: dict, factor: float) -> float:
    """Judged SSE (valid blocks, whole record, as :func:`judged_valid` judges) of one more
    realisation of a chaotic model's chaos at ``values``: the run at_tolerance ``factor``.
    inf for a failed run."""
    judged, full = judged_valid(at_tolerance(problem, factor), values)
    return sse(judged, full, problem.valid)


#: how often a fit that ends on a bound is repeated with that bound moved out
WIDENINGS = 2


def on_bound(p, value, lower=None, upper=None) -> str:
    """'lower' / 'upper' when ``value`` sits on that bound of p's range (within 0.1 % of the
    range in the optimiser's coordinates), else ''."""
    lo = p.to_unit(p.lower if lower is None else lower)
    hi = p.to_unit(p.upper if upper is None else upper)
    x = p.to_unit(value)
    tol = 1e-3 * (hi - lo)
    return "lower" if x - lo <= tol else "upper" if hi - x <= tol else ""


def _widened(p, side: str):
    """p with its range moved out past ``side`` as far as its physical limit allows: a decade
    for a scale parameter, the range's width for a signed one; None when it cannot move."""
    lim = p.limit
    if lim is None:
        return None
    if side == "upper":
        new = p.upper * 10.0 if p.log else p.upper + (p.upper - p.lower)
        new = min(new, lim[1])
        return replace(p, upper=new) if new > p.upper + 1e-12 * abs(p.upper) else None
    new = p.lower / 10.0 if p.log else p.lower - (p.upper - p.lower)
    new = max(new, lim[0])
    if p.log and new <= 0:
        return None
    return replace(p, lower=new) if new < p.lower - 1e-12 * abs(p.lower) else None


def _rescan(problem: Problem, cand, r: FitResult, max_nfev: int) -> FitResult:
    """A rough residual (impacts: play) has local minima a gradient fit stops in, down to
    fractions of a per cent of the parameter: scan the principal parameter around the fit,
    coarse to fine (half-widths of 30 %, 3 % and 0.3 %, 13 points each, each scan centred on
    the best point so far), then refit from the best point when it beats the fit."""
    p0 = cand.params[0]
    x = np.array([p.to_unit(r.values[p.name]) for p in cand.params])
    lo, hi = p0.to_unit(p0.lower), p0.to_unit(p0.upper)
    stop = problem.grid[problem.train][-1]
    best, best_x, evaluations = r.sse_train, x, 0
    for width in (0.3, 0.03, 0.003):
        half = width if p0.log else width * (hi - lo)
        centre = best_x.copy()
        for d in np.linspace(-half, half, 13):
            xi = centre.copy()
            xi[0] = np.clip(centre[0] + d, lo, hi)
            r_i, _ = judged_residual(problem, _values(cand, xi), stop, problem.train)
            s = float(np.sum(r_i**2)) if r_i is not None else float("inf")
            evaluations += 1
            if s < best:
                best, best_x = s, xi
    if best_x is x:
        return r
    again = fit(problem, cand, best_x, max_nfev, diff_step=1e-3)
    if again.ok and again.sse_train < best:
        return again
    # the scan's point itself: evaluated like a fit, with the fit's covariance
    return _result_at(problem, r, _values(cand, best_x), best, r.std, r.nfev + evaluations + 1,
                      "coarse-to-fine scan of a rough residual")


def _result_at(problem: Problem, r: FitResult, values: dict, s_train: float, std: dict,
               nfev: int, message: str) -> FitResult:
    """The FitResult of a scanned point ``values`` (a scan's best or a bowl's vertex, not a
    least-squares optimum): its training SSE as scanned, judged on the valid blocks like a
    fit's (one run over the whole record)."""
    judged, full = judged_valid(problem, values)
    return FitResult(r.key, values, s_train, sse(judged, full, problem.valid),
                     nrmse_by_channel(problem, full, problem.valid), std, nfev, message,
                     ok=bool(np.isfinite(s_train)))


#: points of one scan of :func:`_bowl_scan`, and its half-widths in the optimiser's
#: coordinates (a fraction of the range, or of a decade's natural log for a scale
#: parameter): the first as wide as :func:`_rescan`'s coarse scan, the second a third of it
BOWL_POINTS = 13
BOWL_WIDTHS = (0.3, 0.1)
#: the fewest floor points a bowl's parabola is fitted through (three coefficients, three
#: degrees of freedom left for the scatter about it)
BOWL_MIN_POINTS = 6
#: solver-tolerance factors of the realisations of a chaotic model's chaos (each re-draws the
#: chatter's phase): the diagnosis calibrates a model and judges a fit on their mean
REALISATIONS = (1.0, 0.1, 0.03)
#: the message of a FitResult whose principal parameter is a bowl's vertex
BOWL_MESSAGE = "vertex of the judged error's bowl through the chaos"


def _bowl(xs, ss):
    """(a, b, c) of the least-squares parabola s = a x^2 + b x + c through the scanned
    points of the bowl's floor when it is a bowl, its curvature a positive by more than two
    standard errors (from the scatter about it); None when it is not, or the finite points
    are too few.  The floor is the lower half of the finite points by judged error: a
    parabola is the bowl's local (second-order) shape, and the walls beyond it are not
    parabolic (measured on the friction-on clamping-length case, beam.f_scale: over
    0.75-1.37 the error rose 5x more steeply on one side than the other, and the parabola
    through all 14 points put the vertex at 0.939, where the scanned floor lay at 1.04-1.07)."""
    xs, ss = np.asarray(xs, float), np.asarray(ss, float)
    ok = np.isfinite(ss)
    if ok.sum() < 2 * BOWL_MIN_POINTS:
        return None
    ok &= ss <= np.median(ss[ok])
    q, cov = np.polyfit(xs[ok], ss[ok], 2, cov=True)
    return q if q[0] > 2.0 * np.sqrt(max(cov[0, 0], 0.0)) else None


def _train_sse(problem: Problem, cand, x, u, stop) -> float:
    """Training SSE (:func:`judged_residual`) with the principal parameter at ``u`` and the
    others as in ``x`` (optimiser coordinates); inf for a failed run."""
    xi = x.copy()
    xi[0] = u
    r_i, _ = judged_residual(problem, _values(cand, xi), stop, problem.train)
    return float(np.sum(r_i**2)) if r_i is not None else float("inf")


def _floor_of(problem: Problem, cand, x, vertex, s_vertex, xs, ss, near, stop):
    """The bowl's floor: its parabola's ``vertex`` (training SSE ``s_vertex``), unless one
    of the two lowest scanned points of the span ``near`` is lower on the mean of
    REALISATIONS replicates (the scanned run and one at_tolerance each further factor) by
    more than twice the standard error of the difference (a floor need not be a parabola:
    measured on the friction-on clamping-length case, beam.f_scale, a shelf at 1.00-1.05
    and a notch about 4 % wide at 1.065 where the judged error falls to 0.4x the shelf's;
    the floor's parabola put the vertex on the shelf, at 1.047).  Replicates, not single
    draws: the lowest of 13 single draws is the luckiest one.  Returns (value, its training
    SSE at the problem's own tolerance, runs made)."""
    pts = sorted((ss[i], xs[i]) for i in near if np.isfinite(ss[i]))
    step = np.median(np.diff(sorted({xs[i] for i in near}))) if len(near) > 2 else 0.0
    lows = [(u, s) for s, u in pts if abs(u - vertex) > 0.5 * step][:2]
    if not lows:
        return vertex, s_vertex, 0
    points = [(vertex, s_vertex)] + lows
    reps = np.array([[s] + [_train_sse(at_tolerance(problem, f), cand, x, u, stop)
                            for f in REALISATIONS[1:]] for u, s in points])
    runs = len(points) * (len(REALISATIONS) - 1)
    if not np.all(np.isfinite(reps)):
        return vertex, s_vertex, runs
    mean, var = reps.mean(axis=1), reps.var(axis=1, ddof=1) / reps.shape[1]
    k = int(np.argmin(mean))
    if k and mean[0] - mean[k] > 2.0 * np.sqrt(var[0] + var[k]):
        return points[k][0], points[k][1], runs
    return vertex, s_vertex, runs


def _bowl_scan(problem: Problem, cand, r: FitResult) -> FitResult:
    """On a chaotic problem the judged error is a smooth bowl plus the chaos' own scatter: a
    0.1 % parameter change re-draws the chatter and moves the error by about ``sse_jitter``,
    so the finite differences of a gradient fit measure the scatter and the fit stops on the
    bowl's wall (measured on the friction-on driver-gain case: the fit stopped at a factor of
    1.304, judged SSE 8.0e4; scanned, the bowl's floor lies at 1.36-1.45, 1.5e4-4.2e4, the
    truth 1.4).  The principal parameter is scanned around the fit (BOWL_POINTS points over
    each of BOWL_WIDTHS, each centred on the vertex before), a parabola is fitted to
    the scanned judged errors, and its vertex is taken when the parabola is a bowl (its
    curvature significant against the scatter about it) whose vertex lies within the scan
    and below the fit.  Where no bowl shows (a parameter the data leave open) the fit stays
    as it was.  The value is the mean bowl's, not the luckiest realisation's, and its
    uncertainty comes from the parabola's curvature with the fit's error variance (the
    Gauss-Newton one measured the scatter's slope).  The other parameters are held."""
    p0 = cand.params[0]
    x = np.array([p.to_unit(r.values[p.name]) for p in cand.params])
    lo, hi = p0.to_unit(p0.lower), p0.to_unit(p0.upper)
    stop = problem.grid[problem.train][-1]
    xs, ss = [x[0]], [r.sse_train]

    def judged(u):
        return _train_sse(problem, cand, x, u, stop)

    centre, vertex, last, evaluations = x[0], None, None, 0
    for width in BOWL_WIDTHS:
        half = width if p0.log else width * (hi - lo)
        for u in np.linspace(max(lo, centre - half), min(hi, centre + half), BOWL_POINTS):
            xs.append(float(u))
            ss.append(judged(u))
            evaluations += 1
        near = [i for i, u in enumerate(xs) if abs(u - centre) <= half * (1 + 1e-9)]
        q = _bowl([xs[i] for i in near], [ss[i] for i in near])
        v = -q[1] / (2 * q[0]) if q is not None else None
        if q is None or not centre - half <= v <= centre + half or not lo <= v <= hi:
            break                   # no bowl within the span, or its floor beyond it
        vertex, centre, curvature, last = v, v, q[0], q
    # judged on the finest parabola (the coarse one's vertex is where the fine scan centred)
    if vertex is None or not np.polyval(last, vertex) < np.polyval(last, x[0]):
        return r
    # the finest span scanned (where the loop stopped) is the floor the vertex lies in
    vertex, s_train, runs = _floor_of(problem, cand, x, vertex, judged(vertex), xs, ss, near,
                                      stop)
    evaluations += runs
    xv = x.copy()
    xv[0] = vertex
    std = dict(r.std)
    n_train = int(problem.train.sum()) * len(problem.outputs)
    dof = max(n_train * problem.n_eff_ratio - len(x), 1.0)
    sd = np.sqrt(max(s_train, 0.0) / dof / curvature)
    std[p0.name] = float(p0.from_unit(vertex) * sd) if p0.log else float(sd * p0.scale)
    return _result_at(problem, r, _values(cand, xv), s_train, std, r.nfev + evaluations + 1,
                      BOWL_MESSAGE)


def fit_within_limits(problem: Problem, cand, x0=None, max_nfev: int = 30) -> FitResult:
    """:func:`fit`, repeated with a bound moved out (up to WIDENINGS times, never past the
    parameter's physical limit) wherever the fit ended on it: a range set from the problem's
    scales is a first guess, not a finding.  The result names the parameters still on a bound
    of their final range (``at_bound``)."""
    r = fit(problem, cand, x0, max_nfev)
    if getattr(cand, "rough", False) and r.ok:
        r = _rescan(problem, cand, r, max_nfev)
    if is_chaotic(problem) and r.ok:
        r = _bowl_scan(problem, cand, r)
    for _ in range(WIDENINGS):
        if not r.ok:
            break
        params, moved = [], False
        for p in cand.params:
            side = on_bound(p, r.values[p.name])
            q = _widened(p, side) if side else None
            params.append(q or p)
            moved = moved or q is not None
        if not moved:
            break
        cand = replace(cand, params=params)
        x = np.array([p.to_unit(np.clip(r.values[p.name], p.lower, p.upper)) for p in params])
        wider = fit(problem, cand, x, max_nfev)
        if is_chaotic(problem) and wider.ok:
            wider = _bowl_scan(problem, cand, wider)
        if not (wider.ok and wider.sse_train <= r.sse_train):
            r.ranges = {p.name: (p.lower, p.upper) for p in params}
            break
        r = wider
    if not r.ranges:
        r.ranges = {p.name: (p.lower, p.upper) for p in cand.params}
    if r.ok:
        r.at_bound = [p.name for p in cand.params
                      if on_bound(p, r.values[p.name], *r.ranges[p.name])]
    return r


def at_limit(r: FitResult, cand) -> list:
    """The fitted parameters of ``r`` (a fit of ``cand``) that end on a bound of their final
    range which is their physical limit: the data ask for more than the effect's physics
    allows."""
    return [p.name for p in cand.params
            if p.name in r.values and at_physical_limit(p, r.values[p.name],
                                                         *r.ranges.get(p.name, (p.lower, p.upper)))]


def at_physical_limit(p, value, lower, upper) -> bool:
    """Whether ``value`` sits on a bound of the range [lower, upper] that is p's physical
    limit: no widening (:func:`_widened`) can move it (a range without a declared limit is
    the limit itself)."""
    side = on_bound(p, value, lower, upper)
    return bool(side) and _widened(replace(p, lower=lower, upper=upper), side) is None


def criterion(sse_valid: float, n_valid: int, k: int, n_eff_ratio: float) -> float:
    """BIC on the held-out data with the effective number of samples (at least 30: a
    held-out record carries more than a handful of independent facts, even when its
    residual is as smooth as a drift)."""
    n = max(n_valid * n_eff_ratio, 30.0)
    return n * np.log(max(sse_valid, 1e-300) / n) + k * np.log(n)


def effective_ratio(resid: np.ndarray) -> float:
    """Effective independent samples per sample of a residual: 1 / (1 + 2 sum rho_k), from
    its autocorrelation up to the first zero crossing."""
    r = resid - resid.mean()
    if not np.any(r):
        return 1.0
    n = r.size
    f = np.fft.rfft(r, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n]
    ac = ac / ac[0]
    first_neg = np.argmax(ac <= 0) if np.any(ac <= 0) else n
    tau = 1 + 2 * np.sum(ac[1:first_neg])
    return float(np.clip(1.0 / tau, 1.0 / n, 1.0))


def worker_screen(args):
    problem, cand = args
    s, x, own = screen_own(problem, cand)
    return cand.key, s, x, own


def worker_fit(args):
    problem, cand, x0 = args
    return fit_within_limits(problem, cand, x0)


def worker_realised(args):
    problem, values, factor = args
    return realised_sse(problem, values, factor)


def crashed_realised(args):
    """What a realisation whose worker died yields: a failed run."""
    return float("inf")


def worker_polish(args):
    """The accepted fit refined: more evaluations and a finer difference step (the first fit's
    1 % steps see past the small-scale roughness of an adaptive solver with events; once in
    the right basin a finer step resolves the optimum)."""
    problem, cand, x0 = args
    return fit(problem, cand, x0, max_nfev=80, diff_step=2e-3)


def worker_export(args):
    """Compile one candidate's System to its FMU: (True, '') or (False, what stopped it)."""
    system, path, tables = args
    try:
        register_tables(tables)
        system.export_fmu(path, overwrite=True)
        return True, ""
    except Exception as exc:        # noqa: BLE001 - a candidate that cannot be built is out
        return False, f"{type(exc).__name__}: {exc}"


def crashed_export(args):
    """What a compile whose worker died yields."""
    return False, "the worker process died while compiling"


def crashed_screen(args):
    """What a screening job whose worker died yields: no candidate."""
    return args[1].key, float("inf"), None, None


def crashed_fit(args):
    """What a fit whose worker died yields: a failed fit."""
    return FitResult(args[1].key, {}, float("inf"), float("inf"), {}, ok=False,
                     message="the worker process died while fitting (a crash in the FMU)")


class _Direct:
    """The setup of a diagnosis worker (see study.backends.LocalPool.imap): its task is the
    job function itself."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self):
        return self.fn


class Pool:
    """The diagnosis' jobs (screening, fits) on hydromech's one process pool
    (study.backends.LocalPool: fork server on Linux, spawn elsewhere, never a raw fork of a
    process that holds FMU instances).  A job whose worker dies (a crash inside an FMU) costs
    that job only: ``on_crash`` says what it yields; the other jobs go on."""

    def __init__(self, processes=None):
        self.n = int(processes or os.cpu_count() or 1)

    def map(self, fn, jobs, on_crash, progress=None):
        """[fn(job) for job in jobs], computed in the workers, in order."""
        from ..study.backends import LocalPool
        jobs = list(jobs)
        out = [None] * len(jobs)
        if not jobs:
            return out
        workers = LocalPool(min(self.n, len(jobs)), preload=[__name__])
        for done, (i, status, payload, _) in enumerate(
                workers.imap(_Direct(fn), list(enumerate(jobs)), hide_main=True), 1):
            out[i] = payload if status == "ok" else on_crash(jobs[i])
            if progress:
                progress(done, len(jobs))
        return out



def pool(processes=None) -> Pool:
    """The diagnosis' worker pool (see :class:`Pool`)."""
    return Pool(processes)
