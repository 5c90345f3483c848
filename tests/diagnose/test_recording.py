"""Recordings: every defect that would corrupt a comparison is refused, naming file and channel."""
import warnings

import numpy as np
import pytest

from hydromech.diagnose.recording import Recording, RecordingError, load_recording


def write_csv(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


def good_rows(n=100, dt=1e-3):
    t = np.arange(n) * dt
    return [(ti, np.sin(50 * ti), 1e7 + ti) for ti in t]


def test_csv_round_trip_keeps_values(tmp_path):
    t = np.arange(200) * 5e-4
    rec = Recording(t, {"x_piston": 1e-3 * np.sin(40 * t), "p_A": 1e7 + 1e5 * np.cos(40 * t)})
    rec.to_csv(tmp_path / "r.csv")
    back = load_recording(tmp_path / "r.csv")
    np.testing.assert_allclose(back["x_piston"], rec["x_piston"], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(back.time, t, atol=1e-12)
    assert back.fs == pytest.approx(2000.0)


def test_decreasing_time_is_refused(tmp_path):
    rows = good_rows()
    rows[40], rows[41] = rows[41], rows[40]
    p = write_csv(tmp_path / "r.csv", ["time", "x_piston", "p_A"], rows)
    with pytest.raises(RecordingError, match=r"r.csv: time decreases .* row 41"):
        load_recording(p)


def test_duplicated_time_is_refused(tmp_path):
    rows = good_rows()
    rows[10] = (rows[9][0],) + rows[10][1:]
    p = write_csv(tmp_path / "r.csv", ["time", "x_piston", "p_A"], rows)
    with pytest.raises(RecordingError, match="duplicated time stamp"):
        load_recording(p)


def test_nan_sample_names_channel_and_time(tmp_path):
    rows = good_rows()
    rows[30] = (rows[30][0], "nan", rows[30][2])
    p = write_csv(tmp_path / "r.csv", ["time", "x_piston", "p_A"], rows)
    with pytest.raises(RecordingError, match=r"channel 'x_piston' has 1 NaN/inf sample\(s\), the first at t = 0.03"):
        load_recording(p)


def test_a_diverged_channel_whose_squares_overflow_is_refused(tmp_path):
    """A recording of a machine that went unstable: finite values, but 1e170 squared is
    past double precision (1.8e308), so every residual sum would be inf or NaN."""
    rows = good_rows()
    rows[40] = (rows[40][0], rows[40][1], "3.5e170")
    p = write_csv(tmp_path / "r.csv", ["time", "x_piston", "p_A"], rows)
    with pytest.raises(RecordingError, match=r"channel 'p_A' reaches 3.5e\+170 at t = 0.04 s "
                                             r"\(row 40\).*overflows"):
        load_recording(p)
    rows[40] = (rows[40][0], rows[40][1], "3.5e150")     # large, but its squares still sum
    load_recording(write_csv(tmp_path / "ok.csv", ["time", "x_piston", "p_A"], rows))


def test_truncated_file_is_refused(tmp_path):
    p = tmp_path / "r.csv"
    write_csv(p, ["time", "x_piston", "p_A"], good_rows())
    text = p.read_text()
    p.write_text(text[:text.rindex(",") + 1])     # the last row cut after its second field
    with pytest.raises(RecordingError):
        load_recording(p)


def test_uneven_sampling_is_resampled_with_a_warning(tmp_path):
    t = np.cumsum(np.r_[0, np.full(99, 1e-3) * (1 + 0.2 * np.sin(np.arange(99)))])
    rec = Recording(t, {"x": np.sin(20 * t)})
    rec.to_csv(tmp_path / "u.csv")
    with pytest.warns(UserWarning, match="uneven sampling"):
        back = load_recording(tmp_path / "u.csv")
    assert np.ptp(np.diff(back.time)) < 1e-9
    np.testing.assert_allclose(back["x"], np.sin(20 * back.time), atol=2e-4)


def test_pressure_in_bar_warns_and_converts_when_told(tmp_path):
    rows = [(r[0], r[1], 100.0 + r[0]) for r in good_rows()]
    p = write_csv(tmp_path / "b.csv", ["time", "x_piston", "p_A"], rows)
    with pytest.warns(UserWarning, match="if it is in bar"):
        load_recording(p)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = load_recording(p, units={"p_A": "bar"})
    assert rec["p_A"][0] == pytest.approx(100e5)


def test_missing_channel_and_missing_time(tmp_path):
    p = write_csv(tmp_path / "r.csv", ["time", "x_piston", "p_A"], good_rows())
    rec = load_recording(p)
    with pytest.raises(RecordingError, match=r"no channel 'F_loadcell'; it has x_piston, p_A"):
        rec["F_loadcell"]
    q = write_csv(tmp_path / "n.csv", ["t_s", "x_piston", "p_A"], good_rows())
    with pytest.raises(RecordingError, match="no 'time' column"):
        load_recording(q)


def test_real_mat_recording_loads(tmp_path):
    import os
    path = os.path.join(os.path.dirname(__file__), "../../../shared/data/real/emps/DATA_EMPS.mat")
    if not os.path.exists(path):
        pytest.skip("shared data not beside the repository")
    rec = load_recording(path)
    assert rec.fs == pytest.approx(1000.0, rel=1e-6)
    assert {"qm", "qg", "vir"} <= set(rec.channels)
