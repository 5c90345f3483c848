"""A study streams its rows to CSV as runs finish; killed midway, it resumes where it stopped
and never reruns a finished point."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from hydromech import study
from study_models import slow_logged_x_final, x_final

POINTS = study.grid({"m.m": np.linspace(1.0, 3.0, 10), "d.d": [2.0, 4.0]})       # 20 points
SIM = dict(stop_time=0.5, output=["x"], output_interval=1e-3)

SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {here!r})
    import numpy as np
    from hydromech import study
    from study_models import slow_logged_x_final
    from test_study_resume import POINTS, SIM
    if __name__ == "__main__":
        study.run({fmu!r}, POINTS, {{"x_final": slow_logged_x_final}}, **SIM,
                  backend="local", workers=2, out={out!r})
""")


def data_rows(path):
    with open(path) as fh:
        return fh.read().splitlines()[1:]


@pytest.mark.slow
def test_a_killed_study_resumes_without_rerunning_finished_points(msd_fmu, tmp_path):
    out, log = tmp_path / "killed.csv", tmp_path / "calls.log"
    script = tmp_path / "study_script.py"
    script.write_text(SCRIPT.format(here=os.path.dirname(__file__), fmu=str(msd_fmu),
                                    out=str(out)))
    env = dict(os.environ, HM_STUDY_LOG=str(log), HM_STUDY_PHASE="first")
    proc = subprocess.Popen([sys.executable, str(script)], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while not (out.exists() and len(data_rows(out)) >= 6):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "the study wrote no rows"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)            # the driver and its workers
        proc.wait()
    before = data_rows(out)
    assert 6 <= len(before) < 20
    finished = {line.split(",")[0] for line in before}

    os.environ["HM_STUDY_LOG"], os.environ["HM_STUDY_PHASE"] = str(log), "resume"
    try:
        table = study.run(msd_fmu, POINTS, {"x_final": slow_logged_x_final}, **SIM,
                          backend="local", workers=2, out=out)
    finally:
        del os.environ["HM_STUDY_LOG"], os.environ["HM_STUDY_PHASE"]

    after = data_rows(out)
    assert after[:len(before)] == before                      # finished rows untouched
    # the keys the killed process wrote (its own hash seed) are the keys of this one
    keys = [line.split(",")[0] for line in after]
    assert len(keys) == 20 and set(keys) == {study.point_key(p) for p in POINTS}
    rerun = {line.split()[1] for line in log.read_text().splitlines()
             if line.startswith("resume")}
    assert rerun and not (rerun & finished)
    assert len(table) == 20 and len(table.ok) == 20
    # the resumed table is the table of an uninterrupted study
    fresh = study.run(msd_fmu, POINTS, {"x_final": x_final}, **SIM, backend="serial")
    np.testing.assert_array_equal(table["x_final"], fresh["x_final"])


def test_a_record_cut_off_mid_line_is_dropped_and_rerun(msd_fmu, tmp_path):
    out = tmp_path / "cut.csv"
    full = study.run(msd_fmu, POINTS[:4], {"x_final": x_final}, **SIM, backend="serial",
                     out=out)
    text = out.read_text().splitlines(keepends=True)
    out.write_text("".join(text[:3]) + text[3][:25])           # header, 2 rows, half a row
    again = study.run(msd_fmu, POINTS[:4], {"x_final": x_final}, **SIM, backend="serial",
                      out=out)
    rows = data_rows(out)
    assert len(rows) == 4 and len({r.split(",")[0] for r in rows}) == 4
    np.testing.assert_array_equal(again["x_final"], full["x_final"])


def test_rows_of_another_fmu_are_not_reused(msd_fmu, tmp_path):
    out = tmp_path / "other.csv"
    study.run(msd_fmu, POINTS[:2], {"x_final": x_final}, **SIM, backend="serial", out=out)
    text = out.read_text()
    guid = study.load(out)["fmu_guid"][0]
    out.write_text(text.replace(guid, "{another-build}"))
    with pytest.warns(UserWarning, match="2 rows .* another FMU"):
        table = study.run(msd_fmu, POINTS[:2], {"x_final": x_final}, **SIM, backend="serial",
                          out=out)
    assert len(data_rows(out)) == 4 and len(table.ok) == 2


def test_a_file_of_another_study_is_refused(msd_fmu, tmp_path):
    out = tmp_path / "x.csv"
    study.run(msd_fmu, POINTS[:1], {"x_final": x_final}, **SIM, backend="serial", out=out)
    with pytest.raises(study.StudyError, match="columns"):
        study.run(msd_fmu, POINTS[:1], {"other": x_final}, **SIM, backend="serial", out=out)
