"""The FMU host layer: one FmuHost per instance, its extraction folder removed after use and
after an exception, names unique across simultaneous instances, messages collected per
instance, the event iteration bounded -- and every host of hydromech (simulate, steady_state,
linearise, the diagnosis runner) leaving no folder behind.

The model is a mass (m [kg]) on a spring (800 N/m) and a damper (4 N s/m) released from
x0 = 0.01 m; its free response is compared with the closed form
x(t) = x0 exp(-zeta w0 t) (cos(wd t) + zeta w0 / wd sin(wd t))."""
import os
import tempfile
from unittest import mock

import numpy as np
import pytest

import hydromech
from hydromech import SimulationError, System
from hydromech.analysis.linearise import linearise
from hydromech.components import translational as tr
from hydromech.diagnose.runner import Runner
from hydromech.host import FmuHost
from hydromech.initialise import steady_state

C, D, X0 = 800.0, 4.0, 0.01


def free_response(t, m):
    """Closed-form position [m] of the released mass-spring-damper."""
    w0 = np.sqrt(C / m)
    zeta = D / (2 * np.sqrt(C * m))
    wd = w0 * np.sqrt(1 - zeta ** 2)
    return X0 * np.exp(-zeta * w0 * t) * (np.cos(wd * t) + zeta * w0 / wd * np.sin(wd * t))


@pytest.fixture(scope="module")
def msd_fmu(tmp_path_factory):
    s = System("msd")
    mass = s.add(tr.Mass("m", m=2.0, s0=X0))
    k = s.add(tr.Spring("k", c=C))
    d = s.add(tr.Damper("d", d=D))
    fx = s.add(tr.Fixed("fx"))
    s.connect(mass.flange, k.flange_b, d.flange_b)
    s.connect(fx.flange, k.flange_a, d.flange_a)
    s.add_output("x", mass.s, unit="m")
    return os.fspath(s.export_fmu(tmp_path_factory.mktemp("host") / "msd.fmu"))


def vr_of(host, name):
    return next(v.valueReference for v in host.md.modelVariables if v.name == name)


def run_free(host, m, times):
    """Initialise with mass m [kg] and step through ``times`` in one hm_run_table call."""
    host.fmu.setupExperiment(tolerance=1e-8, startTime=float(times[0]))
    host.fmu.setReal([vr_of(host, "m.m")], [m])
    host.fmu.enterInitializationMode()
    host.fmu.exitInitializationMode()
    out = np.zeros((times.size, 1))
    return host.run_table(np.ascontiguousarray(times), [vr_of(host, "x")], out)[:, 0]


@pytest.fixture
def own_tmp(tmp_path, monkeypatch):
    """Temporary folders (the hosts' extraction folders among them) go to a fresh folder."""
    d = tmp_path / "tmp"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    return d


def test_the_extraction_folder_is_removed_after_use_and_after_an_exception(msd_fmu, own_tmp):
    with FmuHost(msd_fmu) as host:
        folder = host.unzipdir
        assert os.path.dirname(folder) == str(own_tmp)
        assert os.path.isfile(os.path.join(folder, "modelDescription.xml"))
        assert os.path.isdir(os.path.join(folder, "binaries"))
        t = np.linspace(0.0, 0.5, 51)
        np.testing.assert_allclose(run_free(host, 2.0, t), free_response(t, 2.0), atol=2e-6)
        host.terminate()
    assert host.closed and not os.path.exists(folder)

    with pytest.raises(ZeroDivisionError):
        with FmuHost(msd_fmu, "ModelExchange") as host:
            folder = host.unzipdir
            assert os.path.isdir(folder)
            1 / 0
    assert host.closed and host.failed and not os.path.exists(folder)
    assert os.listdir(own_tmp) == []


def test_two_hosts_at_once_have_names_states_and_messages_of_their_own(msd_fmu, own_tmp):
    t = np.linspace(0.0, 0.4, 41)
    with FmuHost(msd_fmu, name="a") as a, FmuHost(msd_fmu, name="a") as b:
        assert a.name != b.name and a.name.startswith("a-") and b.name.startswith("a-")
        assert a.unzipdir != b.unzipdir
        xa = run_free(a, 2.0, t)
        xb = run_free(b, 8.0, t)
        # the two instances do not share a state: each follows its own mass
        np.testing.assert_allclose(xa, free_response(t, 2.0), atol=2e-6)
        np.testing.assert_allclose(xb, free_response(t, 8.0), atol=2e-6)
        with pytest.raises(Exception):
            a.fmu.setReal([99999], [1.0])       # refused, and logged by instance a only
        assert any("99999" in text for _, _, text in a.messages)
        assert not any("99999" in text for _, _, text in b.messages)
    assert os.listdir(own_tmp) == []


def test_messages_are_collected_and_handed_on_as_they_come(msd_fmu):
    seen = []
    with FmuHost(msd_fmu, on_message=lambda *m: seen.append(m)) as host:
        with pytest.raises(Exception):
            host.fmu.setReal([424242], [1.0])
        assert host.said(1) and "424242" in host.said(1)
    assert seen and seen == host.messages           # the list stays readable after close
    status, category, text = seen[0]
    assert status == 3 and "424242" in text and isinstance(category, str)


def test_the_event_iteration_is_bounded_with_the_fmu_named():
    host = FmuHost("rig.fmu", max_event_iterations=7)
    host.fmu = mock.Mock()
    host.fmu.newDiscreteStates.return_value = (True, False, False, False, False, 0.0)
    with pytest.raises(SimulationError, match=r"rig\.fmu: the event iteration did not settle.*"
                                              r"after 7 rounds"):
        host.event_iteration()
    assert host.fmu.newDiscreteStates.call_count == 7
    assert host.failed

    settles = FmuHost("rig.fmu", max_event_iterations=7)
    settles.fmu = mock.Mock()
    answers = [(True,) + (False,) * 5] * 2 + [(False, False, False, True, True, 0.25)]
    settles.fmu.newDiscreteStates.side_effect = answers
    assert settles.event_iteration() == answers[-1]
    assert settles.fmu.newDiscreteStates.call_count == 3 and not settles.failed


def test_a_missing_file_or_interface_is_refused_by_name(tmp_path, own_tmp):
    with pytest.raises(SimulationError, match="does not exist"):
        FmuHost(tmp_path / "none.fmu").open()
    with pytest.raises(ValueError, match="interface must be"):
        FmuHost(tmp_path / "none.fmu", "Scheduled")
    assert os.listdir(own_tmp) == []


def test_no_host_of_hydromech_leaves_an_extraction_folder(msd_fmu, own_tmp):
    t = np.linspace(0.0, 0.3, 31)
    for fast in (False, True):
        res = hydromech.simulate(msd_fmu, stop_time=0.3, output_interval=0.01, output=["x"],
                                 start_values={"m.m": 2.0}, tolerance=1e-8, fast=fast)
        np.testing.assert_allclose(res["x"], free_response(t, 2.0), atol=2e-6)
        with pytest.raises(SimulationError):
            hydromech.simulate(msd_fmu, stop_time=0.3, start_values={"nope": 1.0},
                               fast=fast)
    res = hydromech.simulate(msd_fmu, stop_time=0.3, output_interval=0.01, output=["x"],
                             fmi_type="ModelExchange", tolerance=1e-8)
    np.testing.assert_allclose(res["x"], free_response(t, 2.0), atol=2e-6)
    x = steady_state(msd_fmu)
    assert x["m.s"] == pytest.approx(0.0, abs=1e-12)
    lin = linearise(msd_fmu, outputs=["x"])
    f, zeta = lin.eig()
    assert f[0] == pytest.approx(np.sqrt(C / 2.0) / (2 * np.pi), rel=1e-9)
    assert zeta[0] == pytest.approx(D / (2 * np.sqrt(C * 2.0)), rel=1e-9)
    r1, r2 = Runner(msd_fmu, ["x"], t, rtol=1e-8), Runner(msd_fmu, ["x"], t, rtol=1e-8)
    try:
        assert r1.name != r2.name and r1.name.startswith("diagnosis-")
        np.testing.assert_allclose(r1.run({"m.m": 8.0})[:, 0], free_response(t, 8.0),
                                   atol=2e-6)
        np.testing.assert_allclose(r1.run({"m.m": 2.0})[:, 0], free_response(t, 2.0),
                                   atol=2e-6)                      # after a reset
        with pytest.raises(SimulationError, match="msd.fmu failed"):
            r2.run({"m.m": -1.0})
        folders = [r1._dir, r2._dir]
        assert all(os.path.isdir(f) for f in folders)
    finally:
        r1.close()
        r2.close()
    assert not any(os.path.exists(f) for f in folders)
    assert os.listdir(own_tmp) == []


def x_at_point_3(run):
    """The position [m] at t = 0.3 s."""
    return float(np.interp(0.3, run["time"], run["x"]))


def test_a_study_runs_its_points_on_one_instance_reset_between_them(msd_fmu, own_tmp,
                                                                     monkeypatch):
    from hydromech import study
    from hydromech.host import session
    opened = []
    real_open = session.FmuHost.open

    def counted_open(self):
        opened.append(self.name)
        return real_open(self)
    monkeypatch.setattr(session.FmuHost, "open", counted_open)
    # the second point sets no mass: after the reset it is the FMU's 2 kg again, not 8 kg;
    # the third fails (a negative mass), the fourth runs on a new instance
    points = [{"m.m": 8.0}, {"d.d": D}, {"m.m": -1.0}, {"m.m": 2.0}]
    table = study.run(msd_fmu, points, {"x": x_at_point_3}, stop_time=0.5, output=["x"],
                      output_interval=0.01, tolerance=1e-8, backend="serial")
    assert list(table["status"]) == ["ok", "ok", "failed", "ok"]
    expected = [free_response(0.3, 8.0), free_response(0.3, 2.0), np.nan,
                free_response(0.3, 2.0)]
    np.testing.assert_allclose(list(table["x"]), expected, atol=2e-6)
    assert len(opened) == 2 and len(set(opened)) == 2
    assert os.listdir(own_tmp) == []                    # the study closed its hosts


def test_simulate_on_an_open_host_resets_it_between_runs(msd_fmu, own_tmp):
    t = np.linspace(0.0, 0.3, 31)
    with FmuHost(msd_fmu) as host:
        for fast in (True, False, True):
            for m in (8.0, 2.0):
                res = hydromech.simulate(msd_fmu, stop_time=0.3, output_interval=0.01,
                                         output=["x"], start_values={"m.m": m},
                                         tolerance=1e-8, fast=fast, host=host)
                np.testing.assert_allclose(res["x"], free_response(t, m), atol=2e-6)
        folder = host.unzipdir
        assert os.path.isdir(folder) and not host.failed
        with pytest.raises(ValueError, match="not ModelExchange"):
            hydromech.simulate(msd_fmu, stop_time=0.3, fmi_type="ModelExchange", host=host)
    assert not os.path.exists(folder) and os.listdir(own_tmp) == []


def test_solver_counters_grow_with_a_run_and_the_tolerance(msd_fmu):
    """hm_get_stats through the host: accepted steps grow with the simulated time and with a
    tighter tolerance (an error-controlled method of order p takes ~ tol^(-1/p) steps), a
    linear model has no events, and the dense 2x2 model never takes the sparse LU."""
    def counts(tol, span):
        with FmuHost(msd_fmu, name="counters") as host:
            host.fmu.setupExperiment(tolerance=tol, startTime=0.0)
            host.fmu.enterInitializationMode()
            host.fmu.exitInitializationMode()
            before = host.solver_stats()
            host.run_table(np.linspace(0.0, span, 51), [vr_of(host, "x")], np.zeros((51, 1)))
            return before, host.solver_stats(), host.lu_stats()
    before, short, lu = counts(1e-6, 0.5)
    _, long, _ = counts(1e-6, 2.0)
    _, tight, _ = counts(1e-10, 0.5)
    assert before == (0, 0, 0)
    assert 0 < short[0] < long[0] and short[0] < tight[0]
    assert short[2] == 0 and lu == (0, 0)
