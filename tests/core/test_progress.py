"""The one progress bar (hydromech.core.progress): tqdm when it is installed, nothing and no
error when it is not; off when not asked for; the diagnosis's (done, total, task) calls and
export_fmu's stages."""
import io
import logging
import sys
import types

import pytest

from hydromech import System
from hydromech.components import translational as tr
from hydromech.core import progress as pr


@pytest.fixture
def no_tqdm(monkeypatch):
    """As if tqdm were not installed (an import of it raises ImportError)."""
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    monkeypatch.setattr(pr, "_TOLD", False)


def small_system():
    s = System("tiny")
    m = s.add(tr.Mass("m", m=1.0, s0=0.1))
    k = s.add(tr.Spring("k", c=10.0))
    fx = s.add(tr.Fixed("fx"))
    s.connect(m.flange, k.flange_b)
    s.connect(fx.flange, k.flange_a)
    s.add_output("x", m.s)
    return s


def test_without_tqdm_there_is_no_bar_and_no_error(no_tqdm, caplog):
    out = io.StringIO()
    with caplog.at_level(logging.INFO, logger="hydromech.progress"):
        bar = pr.Progress(3, enabled=True, stream=out, desc="study")
        bar.update()
        bar.update(failed=True)
        bar.stage("x")
        bar(1, 2, "fitting")
        bar.close()
        pr.Progress(3, enabled=True, stream=out).close()
    assert not bar.enabled and out.getvalue() == ""
    assert bar.done == 2 and bar.failed == 1            # still counted
    told = [r for r in caplog.records if "tqdm is not installed" in r.getMessage()]
    assert len(told) == 1                               # said once, as INFO, not raised


def test_the_bar_counts_runs_and_failures():
    pytest.importorskip("tqdm")
    out = io.StringIO()
    with pr.Progress(4, enabled=True, stream=out, desc="study", unit="run") as bar:
        for k in range(4):
            bar.update(failed=(k == 2))
    text = out.getvalue()
    assert "study" in text and "4/4" in text and "1 failed" in text


def test_off_unless_asked_for_or_on_a_terminal_or_in_a_notebook(monkeypatch):
    pytest.importorskip("tqdm")
    out = io.StringIO()                                  # not a terminal
    for enabled in (None, False):
        bar = pr.Progress(2, enabled=enabled, stream=out)
        bar.update()
        bar.close()
        assert not bar.enabled
    assert out.getvalue() == ""

    class Tty(io.StringIO):
        def isatty(self):
            return True
    assert pr.wanted(None, Tty()) and not pr.wanted(None, out) and pr.wanted(True, out)
    # a Jupyter kernel: IPython's shell has an IPKernelApp configuration
    shell = types.SimpleNamespace(config={"IPKernelApp": {}})
    monkeypatch.setitem(sys.modules, "IPython", types.SimpleNamespace(get_ipython=lambda: shell))
    assert pr.wanted(None, out)
    plain = types.SimpleNamespace(config={"TerminalInteractiveShell": {}})
    monkeypatch.setitem(sys.modules, "IPython", types.SimpleNamespace(get_ipython=lambda: plain))
    assert not pr.wanted(None, out)


def test_the_diagnosis_calls_start_a_bar_per_task():
    pytest.importorskip("tqdm")
    out = io.StringIO()
    bar = pr.Progress(enabled=True, stream=out, desc="diagnosis", unit="run")
    for done in range(1, 4):
        bar(done, 3, "screening")
    for done in range(1, 3):
        bar(done, 2, "fitting")
    bar.close()
    text = out.getvalue()
    assert "diagnosis screening" in text and "3/3" in text
    assert "diagnosis fitting" in text and "2/2" in text


def test_export_shows_its_stages_only_when_asked(tmp_path, capsys):
    pytest.importorskip("tqdm")
    s = small_system()
    s.export_fmu(tmp_path / "a.fmu")
    assert capsys.readouterr().err == ""
    s.export_fmu(tmp_path / "b.fmu", progress=True)
    err = capsys.readouterr().err
    # four compiler passes + BLT sort, C code generation, the C compiler
    assert "export tiny" in err and "7/7" in err and "C compiler" in err
    s.export_fmu(tmp_path / "c.fmu", compiled=s.compile(), progress=True)
    err = capsys.readouterr().err
    assert "2/2" in err and "index reduction" not in err


def test_export_without_tqdm_still_exports(no_tqdm, tmp_path, capsys):
    path = small_system().export_fmu(tmp_path / "a.fmu", progress=True)
    assert path.is_file() and capsys.readouterr().err == ""
