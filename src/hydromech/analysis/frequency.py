"""Frequency responses of linear models and of sampled loops: Bode data, loop margins,
closed-loop bandwidth.

Frequencies are in Hz throughout (s = j 2 pi f); magnitudes in dB (20 log10 |H|), phases in
degrees.  A transfer function given as polynomials uses numpy's convention: coefficients in
descending powers of s, so ``([K], [1, 0])`` is K/s.

Sampled responses (measured FRFs, loops on a grid) are interpolated between grid points, linearly
in log f: magnitude in dB and unwrapped phase are close to linear in log f over a small step, so
a grid of 50 points per decade places a crossover to a few 1e-4 relative.  Where the response can
be evaluated at any frequency (a callable, a LinearModel) each crossover found on the grid is
then refined to machine precision with a bracketing root finder.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

__all__ = ["freqresp", "tf_response", "db_phase", "bode", "plot_bode", "log_grid", "Margins",
           "margins", "loop_margins", "closed_loop_bandwidth", "Loop", "loop_transfer",
           "close_loop"]

_CHUNK = 256     # frequencies solved per batched call (bounds the n x n x chunk work array)


# ---- evaluating responses -----------------------------------------------------------------

def log_grid(f_min: float, f_max: float, points_per_decade: int = 100) -> np.ndarray:
    """Logarithmically spaced frequencies [Hz] from f_min to f_max (both included, > 0)."""
    if not (0 < f_min < f_max):
        raise ValueError(f"log_grid: need 0 < f_min < f_max, got f_min = {f_min} Hz, "
                         f"f_max = {f_max} Hz")
    n = max(2, int(np.ceil(np.log10(f_max / f_min) * points_per_decade)) + 1)
    return np.logspace(np.log10(f_min), np.log10(f_max), n)


def freqresp(A, B, C, D, f) -> np.ndarray:
    """Frequency response H(j 2 pi f) = C (j w I - A)^-1 B + D of a state-space model.

    A [n x n], B [n x m], C [p x n], D [p x m] in the model's units (A in 1/s); f [Hz], scalar
    or 1-D.  Returns a complex array of shape (len(f), p, m), units of output per unit of input.
    (j w I - A) X = B is solved at each frequency (batched LU), never inverted."""
    A, B, C, D = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C, D))
    f = np.atleast_1d(np.asarray(f, dtype=float))
    if f.ndim != 1:
        raise ValueError(f"freqresp: f must be a scalar or 1-D array of Hz, got shape {f.shape}")
    n = A.shape[0] if A.size else 0
    p, m = D.shape
    H = np.empty((f.size, p, m), dtype=complex)
    H[:] = D
    if n == 0:
        return H
    if A.shape != (n, n) or B.shape != (n, m) or C.shape != (p, n):
        raise ValueError(f"freqresp: inconsistent shapes A {A.shape}, B {B.shape}, "
                         f"C {C.shape}, D {D.shape}")
    eye = np.eye(n)
    for lo in range(0, f.size, _CHUNK):
        jw = 2j * np.pi * f[lo:lo + _CHUNK]
        M = jw[:, None, None] * eye - A                   # (k, n, n)
        X = np.linalg.solve(M, np.broadcast_to(B, (jw.size, n, m)))
        H[lo:lo + _CHUNK] += C @ X
    return H


def tf_response(num, den, f) -> np.ndarray:
    """Response of the transfer function num(s)/den(s) at s = j 2 pi f, f [Hz].

    num, den: polynomial coefficients in descending powers of s (numpy.polyval order), units
    such that the ratio has the transfer function's unit.  Returns a complex array like f."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    if not np.any(den):
        raise ValueError("tf_response: the denominator polynomial is zero")
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.polyval(num, s) / np.polyval(den, s)


def db_phase(H) -> tuple[np.ndarray, np.ndarray]:
    """(magnitude [dB] = 20 log10 |H|, phase [deg], unwrapped along the array) of a sampled
    complex response H."""
    H = np.asarray(H, dtype=complex)
    with np.errstate(divide="ignore"):
        mag = 20.0 * np.log10(np.abs(H))
    return mag, np.degrees(np.unwrap(np.angle(H)))


def bode(lin, input=None, output=None, f=None) -> tuple[np.ndarray, np.ndarray]:
    """Bode data of one channel of a LinearModel: (magnitude [dB], phase [deg, unwrapped]) at
    the frequencies f [Hz].  input/output: names or indices (may be omitted for a
    single-input/single-output model)."""
    if f is None:
        raise ValueError("bode: give the frequencies f [Hz]")
    return db_phase(lin.freqresp(f, input, output))


# ---- plotting -------------------------------------------------------------------------------

def _pyplot():
    """matplotlib.pyplot, imported on first use; Agg when there is no display."""
    import os
    import sys

    import matplotlib
    if "matplotlib.pyplot" not in sys.modules and sys.platform.startswith("linux") \
            and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_bode(f, H, *, label=None, measured=None, coherence=True, fig=None, title=None):
    """Bode plot (magnitude [dB], phase [deg] over frequency [Hz], log axis); returns the
    matplotlib Figure.

    f [Hz]: the frequencies of H.  H: a complex array, a single-input/single-output LinearModel,
    or a dict {label: array or LinearModel} for several model curves.  measured: an FRF (from
    estimate_frf), a list of them, or a dict {label: FRF}, drawn as dots over the model curves;
    points outside the FRF's coherent band (coherence <= 0.9) are drawn faded.  With coherence
    True and measured FRFs given, a third axis shows their coherence [-].  fig: an existing
    figure to draw into (its axes are reused when there are enough)."""
    plt = _pyplot()
    f = np.asarray(f, dtype=float)
    curves = H if isinstance(H, dict) else {label: H}
    if measured is None:
        meas = {}
    elif isinstance(measured, dict):
        meas = measured
    elif isinstance(measured, (list, tuple)):
        meas = {f"measured {i + 1}" if len(measured) > 1 else "measured": m
                for i, m in enumerate(measured)}
    else:
        meas = {"measured": measured}
    n_ax = 3 if (coherence and meas) else 2
    if fig is None:
        fig = plt.figure(figsize=(8, 2.6 * n_ax + 0.6))
    axes = list(fig.axes)
    if len(axes) < n_ax:
        fig.clear()
        axes = list(fig.subplots(n_ax, 1, sharex=True))
    ax_m, ax_p = axes[0], axes[1]
    for name, resp in curves.items():
        if hasattr(resp, "freqresp"):
            resp = resp.freqresp(f)
        mag, ph = db_phase(resp)
        line, = ax_m.semilogx(f, mag, label=name)
        ax_p.semilogx(f, ph, color=line.get_color())
    for name, frf in meas.items():
        mag, ph = db_phase(frf.H)
        good = frf.coherent_band()
        pts, = ax_m.semilogx(frf.f[good], mag[good], ".", ms=3, label=name)
        c = pts.get_color()
        ax_m.semilogx(frf.f[~good], mag[~good], ".", ms=3, color=c, alpha=0.2)
        ax_p.semilogx(frf.f[good], ph[good], ".", ms=3, color=c)
        ax_p.semilogx(frf.f[~good], ph[~good], ".", ms=3, color=c, alpha=0.2)
        if n_ax == 3:
            axes[2].semilogx(frf.f, frf.coherence, color=c)
    ax_m.set_ylabel("magnitude [dB]")
    ax_p.set_ylabel("phase [deg]")
    if n_ax == 3:
        axes[2].set_ylabel("coherence [-]")
        axes[2].set_ylim(0, 1.05)
    axes[n_ax - 1].set_xlabel("frequency [Hz]")
    for ax in axes[:n_ax]:
        ax.grid(True, which="both", alpha=0.3)
    if any(name is not None for name in list(curves) + list(meas)):
        ax_m.legend(loc="best", fontsize="small")
    if title:
        ax_m.set_title(title)
    return fig


# ---- crossovers -----------------------------------------------------------------------------

def _check_grid(f, n, who):
    f = np.asarray(f, dtype=float)
    if f.ndim != 1 or f.size < 2:
        raise ValueError(f"{who}: f must be a 1-D grid of at least 2 frequencies [Hz]")
    if f.size != n:
        raise ValueError(f"{who}: the response has {n} samples but f has {f.size}")
    if not (np.all(f > 0) and np.all(np.diff(f) > 0)):
        raise ValueError(f"{who}: f must be positive and strictly increasing [Hz]")
    return f


def _sample(H, f, who):
    """(samples, evaluator or None) of a response given as samples, a callable or a model."""
    if hasattr(H, "freqresp"):
        lin = H
        H = lambda ff: lin.freqresp(ff)                     # noqa: E731
    if callable(H):
        return np.asarray(H(f), dtype=complex).reshape(-1), H
    return np.asarray(H, dtype=complex).reshape(-1), None


def _crossings(x, y, level):
    """Interpolated abscissae where the sampled y crosses ``level``: [(i, x_c)] with the
    crossing between samples i and i + 1 (a sample exactly at the level counts once)."""
    d = y - level
    out = []
    for i in range(len(x) - 1):
        a, b = d[i], d[i + 1]
        if not (np.isfinite(a) and np.isfinite(b)):
            continue
        if (a < 0 < b) or (b < 0 < a):
            out.append((i, x[i] + a / (a - b) * (x[i + 1] - x[i])))
        elif b == 0 and a != 0:
            out.append((i, x[i + 1]))
        elif i == 0 and a == 0:
            out.append((0, x[0]))
    return out


def _refine(g, lo, hi, guess):
    """Root of g in [lo, hi] (log-frequency) if g changes sign there, else the guess."""
    try:
        ga, gb = g(lo), g(hi)
        if np.isfinite(ga) and np.isfinite(gb) and ga * gb < 0:
            return brentq(g, lo, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps)
    except (ValueError, FloatingPointError):
        pass
    return guess


def _wrap180(deg):
    """Angle [deg] into (-180, 180]."""
    return 180.0 - np.mod(180.0 - np.asarray(deg, dtype=float), 360.0)


@dataclass(frozen=True)
class Margins:
    """Stability margins of an open loop L (negative feedback).

    gain_margin_db [dB]: -20 log10 |L| at the phase crossover (phase = -180 deg mod 360), the
        one of all crossovers nearest to 0 dB; inf when the phase never crosses.

    phase_crossover_hz [Hz]: where that is (nan when none).

    phase_margin_deg [deg]: 180 + phase of L at the gain crossover (|L| = 1), wrapped into
        (-180, 180], the one nearest to 0; inf when |L| never crosses 1.

    gain_crossover_hz [Hz]: where that is (nan when none).

    all_gain_margins / all_phase_margins: every crossover as (frequency [Hz], margin), in
    increasing frequency.

    A positive GM and PM at the single crossovers of a loop that is open-loop stable (MATLAB's
    ``margin`` convention) mean a stable closed loop; with several crossovers or unstable
    open-loop poles, decide stability from the closed-loop poles (close_loop(...).eig())."""
    gain_margin_db: float
    phase_crossover_hz: float
    phase_margin_deg: float
    gain_crossover_hz: float
    all_gain_margins: tuple = field(default=(), repr=False)
    all_phase_margins: tuple = field(default=(), repr=False)

    def __str__(self):
        gm = (f"GM {self.gain_margin_db:.3g} dB at {self.phase_crossover_hz:.4g} Hz"
              if np.isfinite(self.gain_margin_db) else "GM inf (no phase crossover)")
        pm = (f"PM {self.phase_margin_deg:.3g} deg at {self.gain_crossover_hz:.4g} Hz"
              if np.isfinite(self.phase_margin_deg) else "PM inf (no gain crossover)")
        return f"{gm}, {pm}"


def margins(L, f) -> Margins:
    """Gain and phase margins of an open-loop frequency response L sampled at f [Hz].

    L: complex samples [-] (e.g. a measured FRF, or Loop.L), or a callable f_hz -> complex
    array, or a single-input/single-output LinearModel of the loop.  f: positive, increasing
    grid [Hz] that must span the crossovers.  Crossovers are located between grid points by
    linear interpolation in log f (dB and unwrapped phase); for a callable or a model they are
    then refined to machine precision by evaluating L itself.  See Margins for the results."""
    Ls, ev = _sample(L, f, "margins")
    f = _check_grid(f, Ls.size, "margins")
    x = np.log(f)
    mag, ph = db_phase(Ls)

    def at(xc):
        """(dB, unwrapped phase) at log-frequency xc: L itself if possible, else interpolated."""
        if ev is not None:
            val = np.asarray(ev(np.array([np.exp(xc)])), dtype=complex).reshape(-1)[0]
            ph_grid = np.interp(xc, x, ph)          # put the exact angle on the grid's branch
            a = np.degrees(np.angle(val))
            return 20 * np.log10(abs(val)), a + 360.0 * np.round((ph_grid - a) / 360.0)
        return np.interp(xc, x, mag), np.interp(xc, x, ph)

    pms = []
    for i, xc in _crossings(x, mag, 0.0):
        if ev is not None:
            xc = _refine(lambda xx: 20 * np.log10(abs(complex(
                np.asarray(ev(np.array([np.exp(xx)]))).reshape(-1)[0]))), x[i], x[i + 1], xc)
        _, p = at(xc)
        pms.append((float(np.exp(xc)), float(_wrap180(p + 180.0))))

    gms = []
    finite = ph[np.isfinite(ph)]
    if finite.size:
        k_lo = int(np.floor((finite.min() + 180.0) / 360.0))
        k_hi = int(np.ceil((finite.max() + 180.0) / 360.0))
        found = []
        for k in range(k_lo, k_hi + 1):
            level = -180.0 + 360.0 * k
            for i, xc in _crossings(x, ph, level):
                if ev is not None:
                    # angle of -L is 0 on the negative real axis and continuous near it
                    xc = _refine(lambda xx: np.angle(-complex(np.asarray(
                        ev(np.array([np.exp(xx)]))).reshape(-1)[0])), x[i], x[i + 1], xc)
                found.append(xc)
        for xc in sorted(found):
            m, _ = at(xc)
            gms.append((float(np.exp(xc)), float(-m)))

    def nearest_zero(items):
        if not items:
            return np.inf, np.nan
        fz, val = min(items, key=lambda it: abs(it[1]))
        return val, fz

    gm, f_pc = nearest_zero(gms)
    pm, f_gc = nearest_zero(pms)
    return Margins(gm, f_pc, pm, f_gc, tuple(gms), tuple(pms))


def loop_margins(lin, f=None, *, input=None, output=None) -> Margins:
    """Margins (see Margins) of an open loop given as a LinearModel: L is its channel
    input -> output (names or indices; may be omitted when it has one of each).

    f [Hz]: the search grid; by default 200 points per decade from 1/100 of the slowest to 100
    times the fastest non-zero eigenfrequency.  Crossovers found on the grid are refined on
    the model itself, so the result does not depend on the grid's density."""
    if f is None:
        f = _default_grid(lin.A)
    return margins(lambda ff: lin.freqresp(ff, input, output), f)


def _default_grid(A):
    lam = np.abs(np.linalg.eigvals(np.atleast_2d(A))) / (2 * np.pi) if np.size(A) else []
    lam = np.asarray([v for v in np.atleast_1d(lam) if v > 1e-12])
    if lam.size == 0:
        return log_grid(1e-3, 1e3, 200)
    return log_grid(lam.min() / 100.0, lam.max() * 100.0, 200)


def closed_loop_bandwidth(T, f, *, drop_db: float = 3.0) -> float:
    """-3 dB bandwidth [Hz] of a closed-loop response: the first frequency where |T| falls
    ``drop_db`` [dB] below its low-frequency gain |T(f[0])|.

    T: complex samples at f [Hz] (e.g. Loop.T), a callable f_hz -> complex array, or a
    single-input/single-output LinearModel.  f must start well below the bandwidth: its first
    point defines the low-frequency gain.  Interpolated in log f between grid points (refined on
    T itself for a callable or a model).  Raises ValueError when |T| never falls that far on
    the grid (extend f)."""
    Ts, ev = _sample(T, f, "closed_loop_bandwidth")
    f = _check_grid(f, Ts.size, "closed_loop_bandwidth")
    mag, _ = db_phase(Ts)
    if not np.isfinite(mag[0]):
        raise ValueError(f"closed_loop_bandwidth: |T| at f[0] = {f[0]:.4g} Hz is "
                         f"{abs(Ts[0]):.4g}: no finite low-frequency gain to refer to")
    level = mag[0] - drop_db
    below = np.nonzero(mag < level)[0]
    if below.size == 0:
        raise ValueError(f"closed_loop_bandwidth: |T| stays within {drop_db} dB of its "
                         f"low-frequency gain ({mag[0]:.3g} dB at {f[0]:.4g} Hz) up to "
                         f"f[-1] = {f[-1]:.4g} Hz; extend the frequency grid")
    i = below[0] - 1
    x = np.log(f)
    a, b = mag[i] - level, mag[i + 1] - level
    xc = x[i] + a / (a - b) * (x[i + 1] - x[i])
    if ev is not None:
        xc = _refine(lambda xx: 20 * np.log10(abs(complex(np.asarray(
            ev(np.array([np.exp(xx)]))).reshape(-1)[0]))) - level, x[i], x[i + 1], xc)
    return float(np.exp(xc))


# ---- loops ---------------------------------------------------------------------------------

def _controller_response(controller, f):
    if controller is None:
        return np.ones(np.size(f), dtype=complex)
    if np.isscalar(controller):
        return np.full(np.size(f), complex(controller))
    if hasattr(controller, "freqresp"):
        return np.asarray(controller.freqresp(f), dtype=complex).reshape(-1)
    if callable(controller):
        return np.asarray(controller(f), dtype=complex).reshape(-1)
    if isinstance(controller, tuple) and len(controller) == 2:
        return tf_response(controller[0], controller[1], f)
    raise ValueError("controller must be a gain, a (num, den) pair of polynomials in s, a "
                     "LinearModel or a callable f_hz -> complex; got "
                     f"{type(controller).__name__}")


@dataclass
class Loop:
    """A negative-feedback loop e = r - K_s y, u = C e, y = P u, sampled at f [Hz].

    P: plant u -> y [y/u]; C: controller e -> u [u/e]; L = C K_s P the open loop [-];
    S = 1/(1 + L) the sensitivity; T = L/(1 + L) reference -> sensor signal K_s y [-]."""
    f: np.ndarray
    P: np.ndarray
    C: np.ndarray
    sensor_gain: float
    _exact: object = field(default=None, repr=False)   # f_hz -> L, when L can be evaluated

    @property
    def L(self) -> np.ndarray:
        """Open loop C K_s P [-]."""
        return self.C * self.sensor_gain * self.P

    @property
    def S(self) -> np.ndarray:
        """Sensitivity 1/(1 + L) [-]."""
        return 1.0 / (1.0 + self.L)

    @property
    def T(self) -> np.ndarray:
        """Complementary sensitivity L/(1 + L): reference -> sensor signal [-]."""
        L = self.L
        return L / (1.0 + L)

    def margins(self) -> Margins:
        """Gain and phase margins of L (refined on the model when the plant is a model)."""
        return margins(self._exact if self._exact is not None else self.L, self.f)

    def bandwidth(self, drop_db: float = 3.0) -> float:
        """Closed-loop -3 dB bandwidth [Hz] of T (see closed_loop_bandwidth)."""
        if self._exact is not None:
            ex = self._exact
            return closed_loop_bandwidth(lambda ff: (lambda L: L / (1 + L))(ex(ff)), self.f,
                                         drop_db=drop_db)
        return closed_loop_bandwidth(self.T, self.f, drop_db=drop_db)


def loop_transfer(plant, f, *, controller=None, sensor_gain: float = 1.0, input=None,
                  output=None) -> Loop:
    """The loop of a plant closed by a controller through a sensor gain, sampled at f [Hz].

    plant: a LinearModel (channel input -> output, e.g. valve command u [V] -> piston position
    [m]; names or indices, may be omitted when it has one of each), or complex samples at f
    (e.g. a measured FRF's H), or a callable f_hz -> complex.  controller: a gain, a (num, den)
    pair of polynomials in s (descending powers), a LinearModel, or a callable; it acts on the
    error e = r - K_s y in sensor units.  sensor_gain K_s [sensor unit per unit of y], e.g.
    80 V/m.  Returns a Loop with P, C, L, S, T; its margins() and bandwidth() are refined on the
    model when the plant and controller can be evaluated at any frequency."""
    f = np.asarray(f, dtype=float)
    exact = None
    if hasattr(plant, "freqresp"):
        lin = plant
        P = np.asarray(lin.freqresp(f, input, output), dtype=complex).reshape(-1)
        if not isinstance(controller, np.ndarray):
            exact = lambda ff: (_controller_response(controller, ff) * sensor_gain   # noqa
                                * np.asarray(lin.freqresp(ff, input, output)).reshape(-1))
    elif callable(plant):
        P = np.asarray(plant(f), dtype=complex).reshape(-1)
        if not isinstance(controller, np.ndarray):
            exact = lambda ff: (_controller_response(controller, ff) * sensor_gain   # noqa
                                * np.asarray(plant(ff), dtype=complex).reshape(-1))
    else:
        P = np.asarray(plant, dtype=complex).reshape(-1)
    if P.size != f.size:
        raise ValueError(f"loop_transfer: plant response has {P.size} samples, f has {f.size}")
    C = np.asarray(controller, dtype=complex).reshape(-1) if isinstance(controller, np.ndarray) \
        else _controller_response(controller, f)
    if C.size != f.size:
        raise ValueError(f"loop_transfer: controller response has {C.size} samples, f has "
                         f"{f.size}")
    return Loop(f, P, C, float(sensor_gain), exact)


def _controller_ss(controller):
    """(A, B, C, D) of a SISO controller given as a gain, (num, den) or a LinearModel."""
    from scipy.signal import tf2ss

    if controller is None:
        controller = 1.0
    if np.isscalar(controller):
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[float(controller)]])
    if hasattr(controller, "A"):
        if controller.B.shape[1] != 1 or controller.C.shape[0] != 1:
            raise ValueError("close_loop: a LinearModel controller must have one input and "
                             "one output; use .select(...)")
        return controller.A, controller.B, controller.C, controller.D
    if isinstance(controller, tuple) and len(controller) == 2:
        num = np.trim_zeros(np.atleast_1d(np.asarray(controller[0], float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(controller[1], float)), "f")
        if den.size == 0:
            raise ValueError("close_loop: the controller's denominator is zero")
        if num.size > den.size:
            raise ValueError(f"close_loop: controller is improper (numerator degree "
                             f"{num.size - 1} > denominator degree {den.size - 1})")
        if num.size == 0:
            num = np.zeros(1)
        a, b, c, d = tf2ss(num, den)
        return a, b, c, d
    raise ValueError("close_loop: controller must be a gain, a (num, den) pair or a "
                     f"LinearModel, got {type(controller).__name__}")


def close_loop(plant, controller=None, *, sensor_gain: float = 1.0, input=None, output=None):
    """Closed-loop LinearModel of plant channel input -> output under negative feedback
    e = r - K_s y, u = controller(e).

    States: the plant's, then the controller's (named ``controller.x1``...).  Input:
    ``reference`` [sensor units]; outputs: the plant output y, the plant input u (the
    controller output, under the plant input's name) and ``e`` [sensor units].
    is_stable() / eig() tell closed-loop stability; freqresp(f, 'reference', y) times K_s is T.
    controller: a gain, a proper (num, den) pair of polynomials in s, or a SISO LinearModel."""
    from .linearise import LinearModel

    P = plant.select(inputs=[input] if input is not None else None,
                     outputs=[output] if output is not None else None)
    if P.B.shape[1] != 1 or P.C.shape[0] != 1:
        raise ValueError("close_loop: name the plant's input and output (it has "
                         f"{P.B.shape[1]} inputs, {P.C.shape[0]} outputs)")
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.asarray(M, float)) for M in _controller_ss(controller))
    nc = Ac.shape[0] if Ac.size else 0
    Ac, Bc, Cc = Ac.reshape(nc, nc), Bc.reshape(nc, 1), Cc.reshape(1, nc)
    Ap, Bp, Cp, Dp = P.A, P.B, P.C, P.D
    ks = float(sensor_gain)
    # u = Cc xc + Dc (r - ks (Cp x + Dp u))  ->  g u = Cc xc + Dc r - Dc ks Cp x
    g = 1.0 + float(Dc[0, 0]) * ks * float(Dp[0, 0])
    if abs(g) < 1e-12:
        raise ValueError("close_loop: the loop is algebraically singular (1 + Dc K_s Dp = 0)")
    # u = Ku_x x + Ku_c xc + Ku_r r
    Ku_x, Ku_c, Ku_r = -Dc * ks * Cp / g, Cc / g, Dc / g
    # y = Cp x + Dp u ; e = r - ks y
    Cy_x, Cy_c, Dy_r = Cp + Dp @ Ku_x, Dp @ Ku_c, Dp @ Ku_r
    A = np.block([[Ap + Bp @ Ku_x, Bp @ Ku_c],
                  [Bc @ (-ks * Cy_x), Ac + Bc @ (-ks * Cy_c)]])
    B = np.vstack([Bp @ Ku_r, Bc @ (1.0 - ks * Dy_r)])
    C = np.vstack([np.hstack([Cy_x, Cy_c]), np.hstack([Ku_x, Ku_c]),
                   np.hstack([-ks * Cy_x, -ks * Cy_c])])
    D = np.vstack([Dy_r, Ku_r, 1.0 - ks * Dy_r])
    names = list(P.state_names) + [f"controller.x{i + 1}" for i in range(nc)]
    return LinearModel(A, B, C, D, names, ["reference"],
                       [P.output_names[0], P.input_names[0], "e"])
