"""The command line: exit code 0 when done, 1 with one line naming the file, channel or
component when the run fails, 2 for a wrong command line; simulate and linearise checked
against the closed forms of a third-order lag L(s) = K / (T s + 1)^3."""
from __future__ import annotations

import argparse
import math
import subprocess
import sys

import numpy as np
import pytest

import hydromech
from hydromech import cli

K, T = 4.0, 0.01

MODEL = '''
from hydromech import System
from hydromech.components import signal as sg


def build(K={K}, T={T}):
    """L(s) = K / (T s + 1)^3 from input u [V] to output y [V]."""
    s = System("lag3")
    u = s.add_input("u", unit="V")
    tf = s.add(sg.TransferFunction("tf", [K], [T ** 3, 3 * T ** 2, 3 * T, 1.0]))
    s.connect(u, tf.u)
    s.add_output("y", tf.y.v, unit="V")
    return s
'''


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """{'model': MODEL.py, 'fmu': its FMU exported by `hydromech export`, 'step': a CSV of a
    unit step in u from t = 0, 'dir': a directory for the outputs}."""
    d = tmp_path_factory.mktemp("cli")
    model = d / "lag3.py"
    model.write_text(MODEL.format(K=K, T=T))
    fmu = d / "lag3.fmu"
    assert cli.main(["export", str(model), str(fmu)]) == 0
    t = np.linspace(0.0, 0.2, 41)
    step = d / "step.csv"
    step.write_text("time,u\n" + "".join(f"{ti:.6g},1\n" for ti in t))
    return {"model": model, "fmu": fmu, "step": step, "dir": d}


def run(argv, capsys):
    """(exit code, stdout, stderr) of cli.main(argv); argparse's SystemExit is the code."""
    try:
        code = cli.main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def failed(code, err, *words):
    """A runtime failure: exit 1, one line on stderr that names every one of words."""
    assert code == 1, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hydromech: error: "), err
    for w in words:
        assert str(w) in lines[0], (w, err)


# ---- 0: done ------------------------------------------------------------------------------------
def test_version_from_the_package_and_python_dash_m():
    proc = subprocess.run([sys.executable, "-m", "hydromech", "--version"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == f"hydromech {hydromech.__version__}"


def test_simulate_writes_the_step_response_of_the_lag(files, capsys):
    """y(t) = K (1 - e^-tau (1 + tau + tau^2/2)), tau = t/T, for a unit step of u."""
    out, png = files["dir"] / "step_out.csv", files["dir"] / "step_out.png"
    code, stdout, err = run(["simulate", files["fmu"], "--input", files["step"], "--stop", 0.1,
                             "--interval", 1e-3, "--out", out, "--plot", png], capsys)
    assert code == 0, err
    assert f"wrote {out}" in stdout and png.stat().st_size > 5_000
    header = out.read_text().splitlines()[0]
    assert header == "time,y"
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    t, y = data[:, 0], data[:, 1]
    np.testing.assert_allclose(t, np.arange(101) * 1e-3, atol=1e-12)
    tau = t / T
    exact = K * (1 - np.exp(-tau) * (1 + tau + tau ** 2 / 2))
    np.testing.assert_allclose(y, exact, atol=2e-4 * K)


def test_a_time_stamp_given_twice_in_the_input_is_a_step(files, capsys):
    """Four breakpoints (fewer than a recording needs): u steps from 0 to 1 at 0.05 s, so y is
    zero until then and the lag's step response after."""
    drive = files["dir"] / "late_step.csv"
    drive.write_text("time,u\n0,0\n0.05,0\n0.05,1\n0.2,1\n")
    out = files["dir"] / "late_step_out.csv"
    code, _, err = run(["simulate", files["fmu"], "--input", drive, "--stop", 0.1,
                        "--interval", 1e-3, "--out", out], capsys)
    assert code == 0, err
    t, y = np.loadtxt(out, delimiter=",", skiprows=1).T
    tau = np.clip(t - 0.05, 0.0, None) / T
    np.testing.assert_allclose(y, K * (1 - np.exp(-tau) * (1 + tau + tau ** 2 / 2)),
                               atol=2e-4 * K)
    assert np.all(y[t < 0.05 - 1e-9] == 0.0)


def test_linearise_prints_the_margins_of_the_closed_form(files, capsys):
    """Phase crossover where 3 atan(w T) = 180 deg: w T = sqrt(3), |L| = K / 8, so
    GM = 20 log10(8 / K); gain crossover where (1 + (w T)^2)^(3/2) = K, PM = 180 - 3 atan(w T)."""
    png = files["dir"] / "bode.png"
    code, stdout, err = run(["linearise", files["model"], "--inputs", "u", "--outputs", "y",
                             "--bode", png], capsys)
    assert code == 0, err
    line = next(s for s in stdout.splitlines() if s.startswith("u -> y"))
    wgc = math.sqrt(K ** (2 / 3) - 1) / T
    expect = {"static gain": K, "gain margin": 20 * math.log10(8 / K),
              "phase margin": 180 - 3 * math.degrees(math.atan(wgc * T))}
    for key, value in expect.items():
        number = float(line.split(key, 1)[1].split()[0])
        assert number == pytest.approx(value, rel=1e-3), (key, line)
    f_pc = float(line.split("dB at ", 1)[1].split()[0])
    f_gc = float(line.split("deg at ", 1)[1].split()[0])
    assert f_pc == pytest.approx(math.sqrt(3) / T / (2 * math.pi), rel=1e-3)
    assert f_gc == pytest.approx(wgc / (2 * math.pi), rel=1e-3)
    assert png.stat().st_size > 5_000


def test_every_option_has_help():
    def walk(p):
        yield p
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for sub in a.choices.values():
                    yield from walk(sub)
    for p in walk(cli.parser()):
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                continue
            assert a.help and a.help != argparse.SUPPRESS, (p.prog, a.dest)


def test_verbosity_shows_and_hides_the_librarys_messages(files, capsys):
    """-v shows the hydromech logger's info lines; -q hides its warnings (here: the input file
    ends before --stop)."""
    out = files["dir"] / "verbose.csv"
    code, _, err = run(["simulate", files["fmu"], "--input", files["step"], "--stop", 0.3,
                        "--out", out], capsys)
    assert code == 0 and "ends at 0.2 s, before --stop 0.3 s" in err
    code, _, err = run(["-q", "simulate", files["fmu"], "--input", files["step"], "--stop", 0.3,
                        "--out", out, "--overwrite"], capsys)
    assert code == 0 and err == ""
    code, _, err = run(["simulate", files["model"], "--stop", 0.01, "--out", out,
                        "--overwrite", "-v"], capsys)
    assert code == 0 and f"exporting {files['model']}" in err


# ---- 1: the run failed --------------------------------------------------------------------------
def test_a_missing_model_or_fmu_is_named(files, capsys):
    out = files["dir"] / "x.csv"
    for missing in (files["dir"] / "nothere.py", files["dir"] / "nothere.fmu"):
        code, _, err = run(["simulate", missing, "--stop", 1, "--out", out], capsys)
        failed(code, err, missing)


def test_a_model_file_without_build_is_named(files, capsys):
    bad = files["dir"] / "nobuild.py"
    bad.write_text("x = 1\n")
    code, _, err = run(["linearise", bad], capsys)
    failed(code, err, bad, "build_rig() nor build()")
    code, _, err = run(["export", files["model"], files["dir"] / "y.fmu", "--set", "gain=2"],
                       capsys)
    failed(code, err, "gain", "K, T")


def test_an_existing_output_names_overwrite(files, capsys):
    out = files["dir"] / "exists.csv"
    out.write_text("keep me\n")
    code, _, err = run(["simulate", files["fmu"], "--stop", 0.01, "--out", out], capsys)
    failed(code, err, out, "--overwrite")
    assert out.read_text() == "keep me\n"
    code, _, err = run(["export", files["model"], files["fmu"]], capsys)
    failed(code, err, files["fmu"], "--overwrite")


def test_an_input_channel_the_model_lacks_or_of_another_unit_is_named(files, capsys):
    other = files["dir"] / "other.csv"
    other.write_text("time,v\n" + "".join(f"{i * 0.01:g},1\n" for i in range(20)))
    out = files["dir"] / "z.csv"
    code, _, err = run(["simulate", files["fmu"], "--input", other, "--stop", 0.1,
                        "--out", out], capsys)
    failed(code, err, other, "'v'", "inputs are u")
    code, _, err = run(["simulate", files["fmu"], "--input", files["step"], "--units", "u=bar",
                        "--stop", 0.1, "--out", out], capsys)
    failed(code, err, files["step"], "'u'", "'bar'", "'V'")
    code, _, err = run(["linearise", files["fmu"], "--outputs", "nope"], capsys)
    failed(code, err, "nope", "outputs are y")


def test_diagnose_refuses_a_recorded_unit_of_another_quantity_before_it_starts(files, capsys):
    rec = files["dir"] / "recorded.csv"
    t = np.arange(64) * 1e-3
    rec.write_text("time,u,y\n" + "".join(f"{ti:g},1,{ti:g}\n" for ti in t))
    code, _, err = run(["diagnose", files["model"], rec, "--inputs", "u", "--outputs", "y",
                        "--units", "y=kPa", "--report", files["dir"] / "report"], capsys)
    failed(code, err, rec, "'y'", "'kPa'", "'V'", "model 'lag3'")
    assert not (files["dir"] / "report").exists()


# ---- 2: a wrong command line --------------------------------------------------------------------
@pytest.mark.parametrize("argv", [
    [],
    ["simulate", "m.py", "--out", "x.csv"],                        # no --stop
    ["simulate", "m.py", "--stop", "soon", "--out", "x.csv"],
    ["simulate", "m.py", "--stop", "-1", "--out", "x.csv"],
    ["linearise", "m.py", "--bogus"],
    ["diagnose", "m.py", "r.csv", "--outputs", "y", "--candidates", "bogus"],
    ["diagnose", "m.py", "r.csv", "--outputs", "y", "--max-effects", "0"],
    ["frobnicate"],
])
def test_usage_errors_exit_2(argv, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2 and "usage: hydromech" in err and "Traceback" not in err
    if "--candidates" in argv:
        assert "unknown effect(s) bogus" in err and "friction" in err
