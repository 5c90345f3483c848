"""The diagnosis engine on small models whose answers are known in closed form: a second
diagnosis in the same process and work folder sees its own model, verdicts follow the
chi-square test, a bound that the truth lies beyond is widened, and the CLI passes --set to
build()."""
import json
import subprocess
import sys

import numpy as np
import pytest

import hydromech
from hydromech import System
from hydromech.components import signal as sg
from hydromech.diagnose import Recording


def lag_model(k=1.0, T=0.05, name="lag"):
    """y = k / (T s + 1) u: input u, output y."""
    s = System(name)
    u = s.add_input("u", unit="")
    g = s.add(sg.Gain("g", k=k))
    tf = s.add(sg.TransferFunction("tf", [1.0], [T, 1.0]))
    s.connect(u, g.u)
    s.connect(g.y, tf.u)
    s.add_output("y", tf.y.v, unit="")
    return s


def lag_recording(k, T=0.05, noise=0.01, seed=3, duration=6.0, fs=500.0):
    """The exact response of k/(T s + 1) to a random staircase, plus white noise."""
    from scipy.signal import lsim
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1 / fs)
    levels = rng.uniform(-1, 1, int(duration / 0.25) + 1)
    u = levels[(t / 0.25).astype(int)]
    # the model plays the input back linearly between samples: so does the truth here
    _, y, _ = lsim(([k], [T, 1.0]), u, t, interp=True)
    return Recording(t, {"u": u, "y": y + rng.normal(0, noise, t.size)}, "lag.csv")


@pytest.mark.slow
def test_a_second_diagnosis_in_the_same_folder_answers_for_its_own_model(tmp_path):
    rec = lag_recording(k=2.0)
    work = tmp_path / "w"
    wrong = hydromech.diagnose(lag_model(k=1.0), rec, inputs=["u"], outputs=["y"],
                               candidates=["parameter"], max_effects=1, workdir=work,
                               processes=1, progress=False)
    right = hydromech.diagnose(lag_model(k=2.0), rec, inputs=["u"], outputs=["y"],
                               candidates=["parameter"], max_effects=1, workdir=work,
                               processes=1, progress=False)
    # the right model's error is the noise alone: 0.01 against a spread of about 1
    assert right.nrmse_before["y"] < 0.03
    assert wrong.nrmse_before["y"] > 0.3
    assert right.verdict == "consistent"
    assert wrong.missing and wrong.missing[0].effect == "parameter"
    assert wrong.missing[0].parameters["value"] == pytest.approx(2.0, rel=0.02)
    assert wrong.verdict == "explained"


def test_a_residual_far_above_the_noise_is_never_consistent(tmp_path):
    rec = lag_recording(k=2.0)
    d = hydromech.diagnose(lag_model(k=1.0), rec, inputs=["u"], outputs=["y"],
                           candidates=["sensor_offset"], max_effects=1, workdir=tmp_path,
                           processes=1, progress=False)
    assert d.verdict == "unexplained"
    assert not d.tests["y"].consistent and d.tests["y"].ratio > 10
    assert "Nothing is missing" not in d.summary()
    report = d.to_json()
    assert report["verdict"] == "unexplained" and report["improved_fmu"] is None
    assert report["remaining"] and report["remaining"][0]["channel"] == "y"


@pytest.mark.slow
def test_a_gain_beyond_its_first_search_range_is_found_by_widening(tmp_path):
    # the gain candidate searches 0.05-20 x nominal first; the truth is 60 x
    rec = lag_recording(k=60.0, noise=0.3)
    d = hydromech.diagnose(lag_model(k=1.0), rec, inputs=["u"], outputs=["y"],
                           candidates=["parameter"], max_effects=1, workdir=tmp_path,
                           processes=1, progress=False)
    assert d.missing, d.log
    top = d.missing[0]
    assert top.parameters["value"] == pytest.approx(60.0, rel=0.02)
    assert not top.at_bound


@pytest.mark.slow
def test_cli_passes_set_to_build_and_names_the_verdict(tmp_path):
    rec = lag_recording(k=2.0)
    csv = tmp_path / "lag.csv"
    rec.to_csv(csv)
    model = tmp_path / "lag_model.py"
    model.write_text(
        "from hydromech import System\n"
        "from hydromech.components import signal as sg\n"
        "def build(k=1.0, T=0.05):\n"
        "    s = System('lag')\n"
        "    u = s.add_input('u')\n"
        "    g = s.add(sg.Gain('g', k=k))\n"
        "    tf = s.add(sg.TransferFunction('tf', [1.0], [T, 1.0]))\n"
        "    s.connect(u, g.u); s.connect(g.y, tf.u)\n"
        "    s.add_output('y', tf.y.v)\n"
        "    return s\n")
    out = tmp_path / "report"
    proc = subprocess.run([sys.executable, "-m", "hydromech.cli", "diagnose", str(model),
                           str(csv), "--inputs", "u", "--outputs", "y", "--report", str(out),
                           "--candidates", "parameter", "--set", "k=2.0", "--processes", "1"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["verdict"] == "consistent"
    assert report["improved_fmu"] is None
    assert "no improved model" in proc.stdout
    bad = subprocess.run([sys.executable, "-m", "hydromech.cli", "export", str(model),
                          str(tmp_path / "x.fmu"), "--set", "gain=2"],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode != 0 and "gain" in bad.stderr and "k, T" in bad.stderr


def _square_or_crash(x):
    """A job that kills its own worker process for x == 2 (as a crash in an FMU would)."""
    import os
    import signal
    if x == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return x * x


def test_a_job_that_crashes_its_worker_costs_that_job_only():
    from hydromech.diagnose.fitting import Pool
    out = Pool(2).map(_square_or_crash, [1, 2, 3, 4], on_crash=lambda job: "crashed")
    assert out == [1, "crashed", 9, 16]


def test_candidate_models_with_recorded_tables_compile_in_the_workers(tmp_path):
    """A round's candidates compile on the worker pool; their Systems hold the recording as
    a table, whose data a pickled System does not carry: every one must still build (and
    simulate the playback like the model compiled here does)."""
    from hydromech.diagnose import engine
    rec = lag_recording(1.0, duration=2.0)
    prepared = engine.play_back(lag_model(), rec, ["u"], ["y"])
    session = engine._Session(str(tmp_path), 2)
    try:
        built = session.fmus([("a", prepared), ("b", prepared.copy("lag_b"))])
    finally:
        session.close()
    assert all(isinstance(v, str) for v in built.values()), built
    here = prepared.export_fmu(tmp_path / "here.fmu")
    y = [hydromech.simulate(f, stop_time=1.0, output=["y"], output_interval=0.01)["y"]
         for f in (built["a"], here)]
    assert np.max(np.abs(y[0] - y[1])) <= 1e-12


def _fake_fit(key, sse, value, at_bound=(), limit=(0.0, float("inf"))):
    """A fit of one parameter in [0.1, 10] (widenable up to ``limit``; None: the range is
    the physical limit)."""
    from hydromech.diagnose.candidates import Candidate, FitParam
    from hydromech.diagnose.fitting import FitResult
    c = Candidate("parameter", key, key, [FitParam(f"{key}.a", 0.1, 10.0, 1.0, limit=limit)],
                  None, lambda v: v)
    return FitResult(c.key, {f"{key}.a": value}, sse, sse, {}, {f"{key}.a": 0.01},
                     at_bound=list(at_bound)), c


def test_the_whole_record_gate_leaves_a_round_to_the_runners_up_in_criterion_order():
    """The queue a round asks: the winner, then every other fit with its principal parameter
    off its bounds, by criterion; the first the whole record accepts is the round's effect,
    and a fit missing the gain bar ends the round (every later one gains less)."""
    from hydromech.diagnose import engine
    fits = [_fake_fit("a", 100.0, 2.0), _fake_fit("b", 101.0, 3.0),
            _fake_fit("c", 100.5, 10.0, at_bound=["c.a"]), _fake_fit("d", 150.0, 4.0)]
    results = {c.key: r for r, c in fits}
    choice = engine._choose(results, [c for _, c in fits], 1000, 1.0, [])
    assert [c.component for _, c in choice.queue] == ["a", "b", "d"]   # c is pinned

    asked = []

    def gate(verdicts):
        def attempt(r, c):
            asked.append(c.component)
            why = verdicts[c.component]
            return (None if why else f"model+{c.component}"), f"effect {c.component}", why
        return attempt

    new, effect, lost = engine._first_passing(
        choice.queue, gate({"a": "whole record", "b": "", "d": ""}))
    assert (new, effect, lost, asked) == ("model+b", "effect b", ["effect a"], ["a", "b"])
    asked.clear()
    new, effect, lost = engine._first_passing(
        choice.queue, gate({"a": "gain", "b": "", "d": ""}))
    assert (new, effect, lost, asked) == (None, None, ["effect a"], ["a"])
    # a best fit the chaos cannot tell from no change ends the round: the runners-up fit
    # the judged blocks less well, so no better than the model as it is
    asked.clear()
    new, effect, lost = engine._first_passing(
        choice.queue, gate({"a": "no change", "b": "", "d": ""}))
    assert (new, effect, lost, asked) == (None, None, ["effect a"], ["a"])


def test_the_value_at_which_a_candidate_changes_nothing():
    """A refit changes nothing at the model's own value, an inserted gain at 1; an added
    component (a friction, a delay) is not there at any value of its range."""
    from hydromech.diagnose import engine
    from hydromech.diagnose.candidates import Context, candidates_for
    s = System("loop")
    u = s.add_input("u", unit="")
    k = s.add(sg.Gain("k", k=2.5))
    pt = s.add(sg.SecondOrder("pt", f=3.0, zeta=0.7))
    s.connect(u, k.u)
    s.connect(k.y, pt.u)
    s.add_output("y", pt.y.v, unit="")
    ctx = Context(["y"], ["u"], {"y": 1.0}, {"y": ""}, 5.0, 1e-3)
    cands = {c.key: c for c in candidates_for(s, ctx)}
    assert engine._neutral(cands["parameter:k.k"], s) == 2.5
    assert engine._neutral(cands["parameter:pt.zeta"], s) == pytest.approx(0.7)
    s = System("filter")                 # no gain block on the path: a gain is inserted
    u = s.add_input("u", unit="")
    pt = s.add(sg.SecondOrder("pt", f=3.0, zeta=0.7))
    s.connect(u, pt.u)
    s.add_output("y", pt.y.v, unit="")
    cands = {c.key: c for c in candidates_for(s, ctx)}
    gains = [c for c in cands.values() if c.effect in ("gain", "sensor_gain")]
    assert len(gains) == 2 and all(engine._neutral(c, s) == 1.0 for c in gains)
    offsets = [c for c in cands.values() if c.effect == "sensor_offset"]
    assert len(offsets) == 1 and engine._neutral(offsets[0], s) == 0.0
    delays = [c for c in cands.values() if c.effect == "dead_time"]
    assert delays and all(engine._neutral(c, s) is None for c in delays)


def test_fits_within_the_chaos_bar_are_reported_as_alternatives():
    """Two realisations of a chaotic model's chatter differ in judged error by up to the
    acceptance bar, so a fit judged within the bar of the chosen one is one the data cannot
    tell from it (the friction-on supply sag against a lower supply pressure) and is listed
    with its judged error; on a calm model (bar 0) only the criterion's ambiguity counts."""
    from hydromech.diagnose import engine
    fits = [_fake_fit("a", 100.0, 2.0), _fake_fit("b", 101.0, 3.0),
            _fake_fit("d", 150.0, 4.0), _fake_fit("e", 400.0, 5.0)]
    results = {c.key: r for r, c in fits}
    choice = engine._choose(results, [c for _, c in fits], 1000, 1.0, [])
    (r, c) = choice.winner
    assert c.component == "a"
    calm = engine._alternatives(choice, r, c, engine._chaos_bar(0.0))
    assert [a["component"] for a in calm] == ["b"]          # BIC 1.0 apart, within 2
    bar = engine._chaos_bar(20.0)                            # 3 sqrt(2) 20 = 84.9
    chaotic = engine._alternatives(choice, r, c, bar)
    assert [(a["component"], a["judged_sse"]) for a in chaotic] == [("b", 101.0), ("d", 150.0)]
    effect = engine._effect(c, r, 1)
    effect.alternatives = chaotic
    d = engine.Diagnosis(["y"], {"y": 1.0}, {"y": 0.5}, [], [effect], [], None, *[None] * 4,
                         noise={}, verdict="explained")
    line = [l for l in d.summary().splitlines() if "about as well" in l][0]
    assert "judged error 100 here" in line and "parameter at d 150" in line


def test_on_a_chaotic_model_every_candidate_the_screen_cannot_rank_is_fitted():
    """The screened order beyond N_FIT: calm (bar 0), the N_FIT best with one of each effect
    first; chaotic, also every candidate screened within the acceptance bar through the
    chaos of the best (their order is the chaos' draw), none beyond it."""
    from types import SimpleNamespace as C

    from hydromech.diagnose import engine
    order = [C(key=f"{e}:{i}", effect=e) for i, e in
             enumerate(["parameter", "parameter", "play", "play", "gain", "mode", "parameter",
                        "leakage"])]
    sse = [100.0, 101.0, 102.0, 103.0, 104.0, 150.0, 160.0, 400.0]
    screened = {c.key: (s, None, None) for c, s in zip(order, sse)}
    calm = [c.key for c in engine._to_fit(order, screened)]
    assert calm == ["parameter:0", "play:2", "gain:4", "mode:5"][:engine.N_FIT]
    bar = engine._chaos_bar(20.0)                            # 84.9: up to 184.9
    chaotic = [c.key for c in engine._to_fit(order, screened, bar)]
    assert chaotic[:len(calm)] == calm
    assert sorted(chaotic) == sorted(c.key for c in order[:7])


def test_a_fit_on_the_physical_limit_of_its_effect_is_no_finding():
    """A parameter on a bound its range cannot be widened past (a mode's damping at its
    limit: no resonance left) takes the fit out of the ranking, whatever it explains; a bound
    a widening could still move is a search range, and the fit stays (marked at_bound)."""
    from hydromech.diagnose import engine
    from hydromech.diagnose.candidates import FitParam
    from hydromech.diagnose.fitting import at_physical_limit
    zeta = FitParam("m.zeta", 1e-3, 0.5, 0.05, limit=(0.0, 2.0))
    assert at_physical_limit(zeta, 2.0, 1e-3, 2.0)          # widened up to the limit
    assert not at_physical_limit(zeta, 0.5, 1e-3, 0.5)      # could still be widened
    assert not at_physical_limit(zeta, 1.0, 1e-3, 2.0)      # inside
    level = FitParam("f.F_c", 1.0, 100.0, 10.0, limit=(0.0, float("inf")))
    assert not at_physical_limit(level, 1.0, 1.0, 100.0)    # a log scale: /10 is always there
    fixed = FitParam("p.k", 0.5, 2.0, 1.0, log=False)        # no limit: the range is the limit
    assert at_physical_limit(fixed, 2.0, 0.5, 2.0)
    # the mode's parameter on the top of a range that is its physical limit
    mode = _fake_fit("mode", 50.0, 10.0, at_bound=["mode.a"], limit=None)
    friction = _fake_fit("friction", 90.0, 3.0)
    log = []
    choice = engine._choose({r.key: r for r, _ in (mode, friction)},
                            [mode[1], friction[1]], 1000, 1.0, log)
    assert choice.winner[1].component == "friction"
    assert [c.component for _, c in choice.ranked] == ["friction"]
    assert any("physical limit" in line for line in log)


def test_an_fmu_key_names_one_model_and_never_hands_out_another(tmp_path):
    # the runners-up of a round used to share the first one's key ("accepted_<round>"), so
    # each runner-up was judged on the whole record with the first one's FMU
    from hydromech.diagnose import engine
    session = engine._Session(str(tmp_path), 1)
    try:
        first, second = lag_model(name="first"), lag_model(k=2.0, name="second")
        path = session.fmu("accepted_1", first)
        assert session.fmu("accepted_1", first) == path          # the same model: cached
        with pytest.raises(RuntimeError, match="accepted_1.*second model"):
            session.fmu("accepted_1", second)
        with pytest.raises(RuntimeError, match="second model"):
            session.fmus([("accepted_1", second)])
        assert session.fmu("accepted_1_other", second) != path
    finally:
        session.close()


def test_the_chaos_range_is_where_the_judged_error_stays_within_the_chaos_bar(monkeypatch):
    """On a chaotic model the principal parameter is reported with the range of values that
    fit as well as the best one scanned: a judged error parabolic in ln(x), SSE = S0 +
    A ln(x / x_best)^2, stays within the bar b = CHAOS_Z sqrt(2) jitter of the best scanned
    value x_s for ln(x / x_best)^2 <= ln(x_s / x_best)^2 + b / A.  Between the last
    scanned value within the bar and the first beyond it the edge is interpolated on the
    parabola through three scanned values, exact for this error: the reported edges are the
    closed-form ones.  A falling translation swaps the sides; a model without chaos gets
    none."""
    from types import SimpleNamespace
    from hydromech.diagnose import engine, fitting
    from hydromech.diagnose.candidates import Candidate, FitParam
    from hydromech.diagnose.fitting import FitResult
    x_best, S0, A, jitter = 2.0, 100.0, 400.0, 10.0
    monkeypatch.setattr(engine, "_run_raw", lambda problem, values: values["p.a"])
    monkeypatch.setattr(fitting, "sse", lambda p, x, mask: S0 + A * np.log(x / x_best) ** 2)
    c = Candidate("parameter", "p", "p", [FitParam("p.a", 0.01, 100.0, 1.0, limit=(0.0, 1e3))],
                  None, lambda v: {"a": v["p.a"], "inverse": 1.0 / v["p.a"], "fixed": 7.0})
    r = FitResult(c.key, {"p.a": 2.2}, S0, S0, {}, {"p.a": 1e-4})
    setup = SimpleNamespace(valid=None)
    chaotic = SimpleNamespace(comp=SimpleNamespace(sse_jitter=jitter), problem=None)
    out, principal = engine._chaos_range(setup, chaotic, c, r, [])
    grid = sorted([2.2] + [2.2 * f for f in engine.RANGE_FACTORS])
    x_s = min(grid, key=lambda x: abs(np.log(x / x_best)))
    half = np.sqrt(np.log(x_s / x_best) ** 2 + engine.CHAOS_Z * np.sqrt(2.0) * jitter / A)
    inside = [x for x in grid if abs(np.log(x / x_best)) <= half]
    assert 3 <= len(inside) < len(grid)        # the bar closes the range on both sides
    edges = x_best * np.exp(-half), x_best * np.exp(half)
    low, high = out["a"]["low"], out["a"]["high"]
    assert (low, high) == pytest.approx(edges, rel=1e-9)
    assert principal == pytest.approx(edges, rel=1e-9)     # p.a itself, untranslated
    assert low < min(inside) and max(inside) < high
    assert out["a"]["best_scanned"] == pytest.approx(x_s)
    assert not out["a"]["low_open"] and not out["a"]["high_open"]
    assert out["inverse"]["low"] == pytest.approx(1 / high)
    assert out["inverse"]["high"] == pytest.approx(1 / low)
    assert "fixed" not in out                  # not moved by the principal parameter
    # a flat judged error: every scanned value fits, both sides stay open
    monkeypatch.setattr(fitting, "sse", lambda p, x, mask: S0)
    flat = engine._chaos_range(setup, chaotic, c, r, [])[0]["a"]
    assert flat["low_open"] and flat["high_open"]
    assert (flat["low"], flat["high"]) == pytest.approx((2.2 / 4, 2.2 * 4))
    # a run that fails just beyond the range (an infinite judged error; measured on the real
    # EMPS recording, where the parabola through it raised LinAlgError): that edge stays at
    # the last value within the bar, the other side keeps its closed form
    beyond = min(x for x in grid if x > max(inside))
    monkeypatch.setattr(fitting, "sse", lambda p, x, mask: np.inf if x == beyond
                        else S0 + A * np.log(x / x_best) ** 2)
    failed = engine._chaos_range(setup, chaotic, c, r, [])[0]["a"]
    assert failed["high"] == pytest.approx(max(inside))
    assert failed["low"] == pytest.approx(edges[0], rel=1e-9)
    # a negative parameter (a level fitted below zero; the real EMPS recording): the same
    # bowl mirrored, so the same range mirrored, where ln x was NaN and np.polyfit raised
    monkeypatch.setattr(fitting, "sse", lambda p, x, mask: S0 + A * np.log(x / -x_best) ** 2)
    c_neg = Candidate("parameter", "p", "p",
                      [FitParam("p.a", -100.0, -0.01, -1.0, log=False, limit=(-1e3, 0.0))],
                      None, c.translate)
    neg = engine._chaos_range(setup, chaotic, c_neg,
                              FitResult(c.key, {"p.a": -2.2}, S0, S0, {}, {"p.a": 1e-4}), [])[0]
    assert (neg["a"]["low"], neg["a"]["high"]) == pytest.approx((-high, -low), rel=1e-9)
    # without chaos the Gauss-Newton uncertainty is the answer
    calm = SimpleNamespace(comp=SimpleNamespace(sse_jitter=0.0), problem=None)
    assert engine._chaos_range(setup, calm, c, r, [])[0] == {}


def test_a_fitted_value_of_a_sub_components_parameter_is_baked_into_that_parameter():
    """A composite's parameters carry full names with two dots (cyl.chamber.E): the fitted
    value lands in that parameter of the copy and nowhere else, the original keeps its own,
    and a value naming no parameter is refused, never dropped."""
    from hydromech import System
    from hydromech.components.hydraulic import SingleActingCylinder
    from hydromech.core.errors import ModelError
    from hydromech.diagnose import engine
    s = System("ram")
    s.add(SingleActingCylinder("cyl"))
    E0 = s["cyl.chamber"].params["E"].value
    baked = engine._bake(s, {"cyl.chamber.E": 0.5 * E0})
    assert baked["cyl.chamber"].params["E"].value == pytest.approx(0.5 * E0)
    assert s["cyl.chamber"].params["E"].value == E0
    with pytest.raises(ModelError, match="cyl.chamber.no_such"):
        engine._bake(s, {"cyl.chamber.no_such": 1.0})
