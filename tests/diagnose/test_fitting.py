"""The fit through a chaotic model's judged error: a smooth bowl plus a scatter that any
parameter change re-draws (the chatter's phase).  A gradient fit stops on the bowl's wall;
the bowl scan must find its floor within the estimation error of a parabola fitted to the
scattered points (closed form), and must not invent a floor where there is no bowl."""
import numpy as np

from hydromech.diagnose import fitting
from hydromech.diagnose.candidates import FitParam, FitSpec

N = 200
TRUTH = np.log(1.75)                 # the bowl's floor, ln of the parameter
SCATTER = 1.65e4                     # the judged error's spread over realisations
FLOOR = 1.0e5


def chaotic_problem():
    every = np.ones(2 * N, bool)
    train = np.r_[np.ones(N, bool), np.zeros(N, bool)]
    return fitting.Problem("unused.fmu", ["y"], np.arange(2 * N) * 1e-3, np.zeros((2 * N, 1)),
                           np.ones(1), train, ~train & every, sigma=np.ones(1))


def draw(seed, u, problem):
    """The chaos' standard normal draw at parameter value u (ln) and the problem's solver
    tolerance: a new realisation for every value and every tolerance, a fixed seed."""
    tol = int(round(-np.log10(problem.rtol or 1e-6) * 1e6))
    return np.random.default_rng([seed, int(round(u * 1e12)) % 2**32, tol]).standard_normal()


def judged_error(u, curvature, problem, seed=3):
    """Bowl plus scatter (see draw)."""
    z = draw(seed, u, problem)
    return FLOOR + curvature * (u - TRUTH) ** 2 + SCATTER * z


def install(monkeypatch, curvature):
    def simulate(problem, values, stop=None, rtol=None):
        s = judged_error(np.log(values["valve.K_v"]), curvature, problem)
        return np.full((2 * N, 1), np.sqrt(max(s, 0.0) / N))   # sum of squares s per half
    monkeypatch.setattr(fitting, "simulate", simulate)


def stuck_fit(problem, spec, k_v):
    s = fitting.sse(problem, fitting.simulate(problem, {"valve.K_v": k_v}), problem.train)
    return fitting.FitResult(spec.key, {"valve.K_v": k_v}, s, s, {}, {"valve.K_v": 1e-3})


SPEC = FitSpec("gain:valve", [FitParam("valve.K_v", 0.0625, 25.0, 1.25)], {}, {})


def test_the_bowl_scan_finds_the_floor_a_gradient_fit_stopped_short_of(monkeypatch):
    curvature = 1.2e7               # measured on the friction-on gain case: ~6e4 over 0.07
    install(monkeypatch, curvature)
    problem = chaotic_problem()
    start = np.log(1.63)            # where the gradient fit stopped (factor 1.304 of 1.25)
    r = fitting._bowl_scan(problem, SPEC, stuck_fit(problem, SPEC, 1.63))
    got = np.log(r.values["valve.K_v"])
    # the vertex of a least-squares parabola through the floor of 13 points over +-h (the
    # lower half by error: |u| <= h / sqrt(2) where the bowl outweighs the scatter), each
    # scattered by SCATTER: its slope's standard error over 2 a
    h = fitting.BOWL_WIDTHS[1]
    u = np.linspace(-h, h, fitting.BOWL_POINTS)
    u = u[np.abs(u) <= h / np.sqrt(2)]
    vertex_sd = SCATTER / np.sqrt(np.sum(u**2)) / (2 * curvature)
    assert abs(got - TRUTH) < 4 * vertex_sd < 0.5 * abs(start - TRUTH)
    # its uncertainty is the bowl's, not the scatter's slope: about the vertex's spread
    sd = r.std["valve.K_v"] / r.values["valve.K_v"]
    assert 0.2 * vertex_sd < sd < 20 * vertex_sd


def test_without_a_bowl_the_fit_stays_where_it_was(monkeypatch):
    install(monkeypatch, 0.0)       # a parameter the data leave open: scatter only
    problem = chaotic_problem()
    r0 = stuck_fit(problem, SPEC, 1.63)
    assert fitting._bowl_scan(problem, SPEC, r0) is r0


def test_a_bowl_with_one_steep_wall_is_fitted_on_its_floor(monkeypatch):
    """A bowl is parabolic only near its floor: measured on the friction-on clamping-length
    case (beam.f_scale over 0.75-1.37) one wall rose 5-8x more steeply than the other, and a
    parabola through every scanned point put the vertex off the floor (0.939 where the floor
    lay at 1.04-1.07).  Here the right wall is 25x steeper; the vertex must land where the
    noise-free bowl is within one scatter of its floor."""
    curvature, steep = 1.2e7, 25.0

    def simulate(problem, values, stop=None, rtol=None):
        u = np.log(values["valve.K_v"])
        d = u - TRUTH
        z = draw(3, u, problem)
        s = FLOOR + curvature * d * d * (steep if d > 0 else 1.0) + SCATTER * z
        return np.full((2 * N, 1), np.sqrt(max(s, 0.0) / N))
    monkeypatch.setattr(fitting, "simulate", simulate)
    problem = chaotic_problem()
    for start in (1.5, 1.63, 2.0):      # stuck below, near and above the floor
        r = fitting._bowl_scan(problem, SPEC, stuck_fit(problem, SPEC, start))
        assert r.message == fitting.BOWL_MESSAGE
        d = np.log(r.values["valve.K_v"]) - TRUTH
        assert curvature * d * d * (steep if d > 0 else 1.0) < SCATTER, (start, d)


def test_a_floor_with_a_narrow_notch_is_fitted_in_the_notch(monkeypatch):
    """A bowl's floor need not be a parabola: measured on the friction-on clamping-length
    case (beam.f_scale), a shelf at 1.00-1.05 and a notch about 4 % wide at 1.065 where the
    judged error falls to 0.4x the shelf's, the scatter a tenth of the notch's depth.  Here a
    bowl of that curvature with a Gaussian notch 0.017 off its centre; the fit must land in
    the notch (within half its width), where the error is below the shelf's."""
    curvature, depth, width, scatter = 8e6, 2.4e4, 0.015, 2e3
    notch = TRUTH + 0.017

    def error(u, z=0.0):
        return FLOOR + curvature * (u - TRUTH) ** 2 - depth * np.exp(-((u - notch) / width) ** 2) \
            + scatter * z

    def simulate(problem, values, stop=None, rtol=None):
        u = np.log(values["valve.K_v"])
        z = draw(5, u, problem)
        return np.full((2 * N, 1), np.sqrt(max(error(u, z), 0.0) / N))
    monkeypatch.setattr(fitting, "simulate", simulate)
    problem = chaotic_problem()
    for start in (1.6, 1.75 * 0.955, 2.2):
        r = fitting._bowl_scan(problem, SPEC, stuck_fit(problem, SPEC, start))
        assert r.message == fitting.BOWL_MESSAGE
        got = np.log(r.values["valve.K_v"])
        assert abs(got - notch) < width / 2, (start, got - notch)
        assert error(got) < error(TRUTH) - depth / 2


# ---- a run for a window is filtered as the data are: past the window by the filter's memory --
def _lowpass_problem(f_c, dt=1e-3, n=4000):
    from scipy.signal import butter
    grid = np.arange(n) * dt
    return fitting.Problem("none.fmu", ["y"], grid, np.zeros((n, 1)), np.ones(1),
                           np.ones(n, bool), np.ones(n, bool),
                           sos=butter(4, f_c, fs=1 / dt, output="sos"))


def test_the_filter_memory_is_the_decay_of_its_slowest_pole_pair():
    """A 4th-order Butterworth's slowest pole pair has the real part -w_c sin(pi/8), so its
    impulse response falls to FILTER_MEMORY of its peak after about
    ln(1/FILTER_MEMORY) / (w_c sin(pi/8)); the memory scales as 1/f_c."""
    for f_c in (3.0, 6.8, 40.0):
        decay = np.log(1 / fitting.FILTER_MEMORY) / (2 * np.pi * f_c * np.sin(np.pi / 8))
        assert 0.85 * decay < fitting.filter_memory(_lowpass_problem(f_c)) < 1.25 * decay
    assert fitting.filter_memory(fitting.replace(_lowpass_problem(6.8), sos=None)) == 0.0


def test_a_run_past_the_window_by_the_memory_is_filtered_as_the_whole_record():
    """Filtered over the whole record (as the data are), cut at the window's end (the fault:
    an edge the data do not have), and cut past it by the filter's memory: only the last
    agrees with the whole record on the window, to a millionth of the signal."""
    rng = np.random.default_rng(7)
    p = _lowpass_problem(6.8)
    y = np.cumsum(rng.normal(size=(p.grid.size, 1)), axis=0)     # a wandering signal
    whole = p.filt(y)
    end = 2000                                # the window: samples 0 .. end - 1
    cut = p.filt(y[:end])
    past = p.filt(y[:end + int(round(fitting.filter_memory(p) / 1e-3))])
    spread = np.ptp(y)
    assert np.max(np.abs(cut - whole[:end])) > 1e-2 * spread
    assert np.max(np.abs(past[:end] - whole[:end])) < 1e-5 * spread
