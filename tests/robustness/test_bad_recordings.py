"""Hostile recordings: every defect is a RecordingError naming the file and what is wrong, or a
documented repair with a warning (diagnose/recording.py) - never another exception, and never
a value that silently differs from what the file holds.  tests/diagnose/test_recording.py has
one example of each basic defect; here they are generated, and combined with the defects real
files have (cut while being written, spreadsheet exports, channels at other rates, units)."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hydromech.diagnose.recording import Recording, RecordingError, load_recording

COUNTS = {"bad": 0}
RELAXED = dict(deadline=None, suppress_health_check=list(HealthCheck), database=None)
CHANNELS = ("x_piston", "p_A", "F_load")


def table(n: int, dt: float = 1e-3):
    """n samples [s] of three channels in SI: position [m], pressure [Pa], force [N]."""
    t = np.arange(n) * dt
    return t, {"x_piston": 0.01 * np.sin(30 * t), "p_A": 1e7 + 1e5 * np.cos(30 * t),
               "F_load": 500.0 * np.sin(7 * t)}


def csv_text(t, ch, fmt="{:.10g}") -> str:
    lines = [",".join(["time", *ch])]
    lines += [",".join(fmt.format(v) for v in (t[i], *(c[i] for c in ch.values())))
              for i in range(t.size)]
    return "\n".join(lines) + "\n"


def load(path, **kw):
    """load_recording, counting the attempt; any exception but RecordingError escapes."""
    COUNTS["bad"] += 1
    return load_recording(path, **kw)


def parsed(text: str):
    """The numbers a CSV text holds, row by row, as Python would read them."""
    return [[float(c) for c in line.split(",")] for line in text.splitlines()[1:] if line]


# ---- cut files ---------------------------------------------------------------------------------

@settings(max_examples=60, **RELAXED)
@given(n=st.integers(10, 60), cut=st.floats(0.0, 1.0))
def test_a_file_cut_anywhere_loads_what_it_holds_or_is_refused(tmp_path_factory, n, cut):
    """A CSV cut at any byte: either a RecordingError, or exactly the complete lines before the
    cut - a number cut short ("1.0e7" -> "1.0") never becomes a sample."""
    t, ch = table(n)
    text = csv_text(t, ch)
    cut_text = text[:int(cut * len(text))]
    path = tmp_path_factory.mktemp("cut") / "rec.csv"
    path.write_text(cut_text)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rec = load(path)
    except RecordingError as e:
        assert "rec.csv" in str(e)
        return
    complete = parsed(cut_text[:cut_text.rfind("\n") + 1])      # whole lines only
    got = np.column_stack([rec.time] + [rec[c] for c in CHANNELS])
    np.testing.assert_array_equal(got, np.array(complete)[:got.shape[0]])
    assert got.shape[0] >= len(complete) - 1 and got.shape[0] <= len(complete)


def test_an_unterminated_last_line_is_dropped_with_a_warning(tmp_path):
    """A file without the line end of its last line may have been cut inside a number; the
    line is not trusted (the documented repair), whereas a complete file keeps every row."""
    t, ch = table(40)
    text = csv_text(t, ch)
    (tmp_path / "cut.csv").write_text(text[:-4])               # "...10000000" -> "...10000"
    with pytest.warns(UserWarning, match=r"last line \(41\) has no line end.*dropped"):
        rec = load(tmp_path / "cut.csv")
    assert rec.time.size == 39 and rec["p_A"].min() > 9e6
    (tmp_path / "whole.csv").write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load(tmp_path / "whole.csv").time.size == 40


# ---- bad samples -------------------------------------------------------------------------------

BAD_CELLS = ("nan", "NaN", "inf", "-inf", "1e999", "", " ", "abc", "0x1F", "1.2.3", "--1")


@settings(max_examples=60, **RELAXED)
@given(row=st.integers(0, 39), col=st.integers(0, 3), token=st.sampled_from(BAD_CELLS))
def test_a_bad_sample_is_refused_naming_its_channel(tmp_path_factory, row, col, token):
    t, ch = table(40)
    lines = csv_text(t, ch).splitlines()
    cells = lines[row + 1].split(",")
    cells[col] = token
    lines[row + 1] = ",".join(cells)
    path = tmp_path_factory.mktemp("cell") / "rec.csv"
    path.write_text("\n".join(lines) + "\n")
    name = ("time", *CHANNELS)[col]
    with pytest.raises(RecordingError) as e:
        load(path)
    msg = str(e.value)
    assert "rec.csv" in msg and (f"'{name}'" in msg or (name == "time" and "time" in msg)), msg


@settings(max_examples=40, **RELAXED)
@given(row=st.integers(1, 38), defect=st.sampled_from(["duplicate", "decrease", "gap", "nan"]))
def test_time_stamp_defects_are_refused_saying_where(tmp_path_factory, row, defect):
    t, ch = table(40)
    t = t.copy()
    if defect == "duplicate":
        t[row] = t[row - 1]
    elif defect == "decrease":
        t[row] = t[row - 1] - 5e-4
    elif defect == "gap":
        t[row:] += 0.5                              # half a second with nothing measured
    else:
        t[row] = np.nan
    path = tmp_path_factory.mktemp("time") / "rec.csv"
    path.write_text(csv_text(t, ch))
    with pytest.raises(RecordingError, match=r"rec\.csv: .*(row|after t =)"):
        load(path)


# ---- garbage -----------------------------------------------------------------------------------

@settings(max_examples=60, **RELAXED)
@given(data=st.binary(max_size=600), ext=st.sampled_from([".csv", ".npz", ".mat"]))
def test_arbitrary_bytes_are_a_recording_error(tmp_path_factory, data, ext):
    path = tmp_path_factory.mktemp("junk") / f"junk{ext}"
    path.write_bytes(data)
    with pytest.raises(RecordingError, match="junk"):
        load(path)


@settings(max_examples=40, **RELAXED)
@given(ext=st.sampled_from([".csv", ".npz", ".mat"]),
       flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(1, 255)), min_size=1,
                      max_size=4))
def test_corrupted_files_load_clean_data_or_are_refused(tmp_path_factory, ext, flips):
    """Bytes of a valid file flipped: a RecordingError, or a recording that passes validation
    (strictly increasing time, finite samples, equal lengths)."""
    t, ch = table(64)
    path = tmp_path_factory.mktemp("flip") / f"rec{ext}"
    if ext == ".csv":
        path.write_text(csv_text(t, ch))
    elif ext == ".npz":
        np.savez(path, time=t, **ch)
    else:
        scipy.io.savemat(path, {"time": t, **ch})
    raw = bytearray(path.read_bytes())
    for pos, mask in flips:
        raw[min(int(pos * len(raw)), len(raw) - 1)] ^= mask
    path.write_bytes(bytes(raw))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            rec = load(path)
    except RecordingError:
        return
    assert np.all(np.diff(rec.time) > 0) and np.all(np.isfinite(rec.time))
    for v in rec.channels.values():
        assert v.size == rec.time.size and np.all(np.isfinite(v))


def test_empty_header_only_and_unreadable_files(tmp_path):
    cases = {"empty.csv": b"", "header.csv": b"time,x_piston\n", "latin1.csv":
             "time,p_\xe4\n0,1\n".encode("latin-1"), "object.npz": None, "dir": "dir"}
    (tmp_path / "dir").mkdir()
    np.savez(tmp_path / "object.npz", time=np.arange(20.0), x=np.array([None] * 20, dtype=object))
    for name, content in cases.items():
        if isinstance(content, bytes):
            (tmp_path / name).write_bytes(content)
        with pytest.raises(RecordingError, match=name):
            load(tmp_path / name)


# ---- channels ------------------------------------------------------------------------------------

def test_missing_and_extra_fields_and_names(tmp_path):
    t, ch = table(40)
    lines = csv_text(t, ch).splitlines()
    extra = lines[:10] + [lines[10] + ",7"] + lines[11:]
    (tmp_path / "extra.csv").write_text("\n".join(extra) + "\n")
    with pytest.raises(RecordingError, match=r"line 11 has 5 fields, the header 4"):
        load(tmp_path / "extra.csv")
    unnamed = ["time,,p_A,F_load"] + lines[1:]
    (tmp_path / "unnamed.csv").write_text("\n".join(unnamed) + "\n")
    with pytest.raises(RecordingError, match=r"column 2 of the header has no name"):
        load(tmp_path / "unnamed.csv")
    dup = ["time,p_A,p_A,F_load"] + lines[1:]
    (tmp_path / "dup.csv").write_text("\n".join(dup) + "\n")
    with pytest.raises(RecordingError, match=r"duplicated column name\(s\) p_A"):
        load(tmp_path / "dup.csv")
    (tmp_path / "ok.csv").write_text(csv_text(t, ch))
    with pytest.raises(RecordingError, match=r"units given for channel 'p_B', which the file "
                                             r"does not have; it has x_piston, p_A, F_load"):
        load(tmp_path / "ok.csv", units={"p_B": "bar"})


def test_spreadsheet_exports_load_as_written(tmp_path):
    """A byte-order mark, CRLF line ends and a delimiter ending every line (an empty last
    column, ignored with a warning) are what spreadsheets write; the values are unchanged."""
    t, ch = table(40)
    text = csv_text(t, ch)
    (tmp_path / "bom.csv").write_text("\ufeff" + text, encoding="utf-8")
    (tmp_path / "crlf.csv").write_bytes(text.replace("\n", "\r\n").encode())
    (tmp_path / "comma.csv").write_text("\n".join(line + "," for line in text.splitlines()) + "\n")
    for name in ("bom.csv", "crlf.csv", "comma.csv"):
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            rec = load(tmp_path / name)
        assert [str(x.message) for x in w if "delimiter" in str(x.message)] == \
            ([f"{tmp_path / name}: every line ends with a delimiter; the empty last column was "
              "ignored"] if name == "comma.csv" else [])
        np.testing.assert_allclose(rec["p_A"], ch["p_A"], rtol=1e-9)


def test_unit_guesses_warn_and_given_units_convert(tmp_path):
    t, ch = table(40)
    wrong = {"x_piston": ch["x_piston"] * 1e3, "p_A": ch["p_A"] / 1e5, "F_load": ch["F_load"]}
    (tmp_path / "daq.csv").write_text(csv_text(t * 1e3, wrong))     # time in ms, too
    with pytest.warns(UserWarning) as w:
        load(tmp_path / "daq.csv")
    said = " ".join(str(x.message) for x in w)
    assert "units={'p_A': 'bar'}" in said and "units={'x_piston': 'mm'}" in said
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = load(tmp_path / "daq.csv", units={"time": "ms", "x_piston": "mm", "p_A": "bar"})
    np.testing.assert_allclose(rec.time, t, atol=1e-12)
    np.testing.assert_allclose(rec["p_A"], ch["p_A"], rtol=1e-9)
    np.testing.assert_allclose(rec["x_piston"], ch["x_piston"], rtol=1e-9, atol=1e-15)
    with pytest.raises(RecordingError, match=r"unit 'bar' given for the time channel"):
        load(tmp_path / "daq.csv", units={"time": "bar"})
    with pytest.raises(RecordingError, match=r"unknown unit 'Bar' for channel 'p_A'"):
        load(tmp_path / "daq.csv", units={"p_A": "Bar"})


def test_mixed_sample_rates(tmp_path):
    """A channel of another length is refused unless it brings its own time stamps; then it is
    interpolated onto the main time base (a warning says so), if they cover it."""
    t, ch = table(100)
    slow_t = np.linspace(0.0, t[-1], 26)
    np.savez(tmp_path / "lost.npz", time=t, x_piston=ch["x_piston"], p_B=2.0 * slow_t)
    with pytest.raises(RecordingError, match=r"channel 'p_B' has 26 samples, time has 100; .* "
                                             r"'time_p_B'"):
        load(tmp_path / "lost.npz")
    scipy.io.savemat(tmp_path / "own.mat", {"t": t, "x_piston": ch["x_piston"], "p_B": 2.0 * slow_t,
                                            "t_p_B": slow_t, "Ts": 1e-3})
    with pytest.warns(UserWarning, match=r"channel 'p_B' \(26 samples at its own time stamps "
                                         r"'t_p_B'\) was interpolated"):
        rec = load(tmp_path / "own.mat")
    np.testing.assert_allclose(rec["p_B"], 2.0 * t, rtol=1e-12, atol=1e-15)   # linear: exact
    assert set(rec.channels) == {"x_piston", "p_B"}          # Ts is metadata, t_p_B a time base
    np.savez(tmp_path / "short.npz", time=t, p_B=slow_t[:-5], time_p_B=slow_t[:-5])
    with pytest.raises(RecordingError, match="cannot be extrapolated"):
        load(tmp_path / "short.npz")
    np.savez(tmp_path / "matrix.npz", time=t, x=np.c_[t, t])
    with pytest.raises(RecordingError, match=r"channel 'x' has shape \(100, 2\)"):
        load(tmp_path / "matrix.npz")
    np.savez(tmp_path / "complex.npz", time=t, x=t + 1j)
    with pytest.raises(RecordingError, match=r"channel 'x' is complex"):
        load(tmp_path / "complex.npz")
    # a CSV channel logged at half the rate leaves every other field empty
    lines = csv_text(t, ch).splitlines()
    half = [lines[0]] + [line if k % 2 == 0 else line.rsplit(",", 1)[0] + ","
                         for k, line in enumerate(lines[1:])]
    (tmp_path / "half.csv").write_text("\n".join(half) + "\n")
    with pytest.raises(RecordingError, match=r"line 3, column 'F_load' is empty \(a channel "
                                             r"sampled at a lower rate"):
        load(tmp_path / "half.csv")


def test_a_change_of_sample_rate_is_resampled_and_a_gap_refused(tmp_path):
    t1 = np.arange(50) * 1e-3
    t2 = t1[-1] + np.arange(1, 101) * 5e-4                   # then twice as fast
    t = np.r_[t1, t2]
    rec = Recording(t, {"x_piston": 0.1 * t})
    rec.to_csv(tmp_path / "rates.csv")
    with pytest.warns(UserWarning, match="uneven sampling"):
        back = load(tmp_path / "rates.csv")
    np.testing.assert_allclose(back["x_piston"], 0.1 * back.time, atol=1e-12)
    Recording(np.r_[t1, t1[-1] + 0.2 + t1], {"x_piston": np.ones(100)}).to_csv(tmp_path / "gap.csv")
    with pytest.raises(RecordingError, match=r"a gap of 0.2 s after t = 0.049 s"):
        load(tmp_path / "gap.csv")


@pytest.fixture(scope="module", autouse=True)
def report_counts():
    yield
    print(f"\nbad recordings tried: {COUNTS['bad']}")
