"""Recordings beyond plain CSV: the numpy CSV reader against the row-by-row one, units from the
one unit table checked against the model's, and the optional DAQ readers (MATLAB v7.3 through
h5py, NI TDMS through npTDMS, ASAM MDF4 through asammdf), each on a file its own library
wrote."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

from hydromech import System
from hydromech.components import signal as sg
from hydromech.diagnose import recording as recmod
from hydromech.diagnose.recording import (Recording, RecordingError, check_units,
                                          load_inputs, load_recording)

# 1 psi from its definition: a pound-force (0.45359237 kg x g_n) per square inch (0.0254 m)^2
PSI = 0.45359237 * 9.80665 / 0.0254 ** 2


def channels(n=400, dt=1e-3):
    """n samples of a rig's channels in SI: time [s], x_piston [m], p_A [Pa], F_loadcell [N]."""
    t = np.arange(n) * dt
    return t, {"x_piston": 0.02 * np.sin(2 * np.pi * 5 * t),
               "p_A": 1e7 + 2e6 * np.cos(2 * np.pi * 5 * t),
               "F_loadcell": 3e3 * np.sin(2 * np.pi * 3 * t + 0.3)}


def test_the_numpy_reader_and_the_row_reader_read_the_same_numbers(tmp_path):
    """The same file, once plain (numpy's one call) and once with every number quoted (which
    only the row-by-row reader reads): identical arrays, and both equal what was written."""
    t, ch = channels()
    plain = tmp_path / "plain.csv"
    Recording(t, ch).to_csv(plain)
    lines = plain.read_text().splitlines()
    quoted = tmp_path / "quoted.csv"
    quoted.write_text("\n".join([lines[0]] + [",".join(f'"{c}"' for c in line.split(","))
                                              for line in lines[1:]]) + "\n")
    for path, numpy_reads in ((plain, True), (quoted, False)):
        text = path.read_text()
        fast = recmod._read_csv_fast(str(path), text, text.splitlines(), "time")
        assert (fast is not None) == numpy_reads
    a, b = load_recording(plain), load_recording(quoted)
    np.testing.assert_array_equal(a.time, b.time)
    for name in ch:
        np.testing.assert_array_equal(a[name], b[name])
        np.testing.assert_allclose(a[name], ch[name], rtol=1e-9, atol=1e-12)


def test_a_cut_last_line_is_dropped_by_the_numpy_reader_with_the_same_warning(tmp_path):
    t, ch = channels(100)
    p = tmp_path / "cut.csv"
    Recording(t, ch).to_csv(p)
    p.write_text(p.read_text().rstrip("\n")[:-3])          # the last number cut short
    with pytest.warns(UserWarning, match=r"the last line \(101\) has no line end"):
        rec = load_recording(p)
    assert rec.time.size == 99 and rec.time[-1] == pytest.approx(t[98])


def test_units_convert_through_the_one_unit_table(tmp_path):
    t, ch = channels()
    raw = {"x_piston": ch["x_piston"] * 1e3, "p_A": ch["p_A"] / PSI,
           "F_loadcell": ch["F_loadcell"] / 1e3}
    p = tmp_path / "daq.csv"
    Recording(t * 1e3, raw).to_csv(p)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = load_recording(p, units={"time": "ms", "x_piston": "mm", "p_A": "psi",
                                       "F_loadcell": "kN"})
    np.testing.assert_allclose(rec.time, t, rtol=1e-9, atol=1e-12)
    for name in ch:
        np.testing.assert_allclose(rec[name], ch[name], rtol=1e-8, atol=1e-12)
    assert rec.units == {"x_piston": "mm", "p_A": "psi", "F_loadcell": "kN"}
    assert rec.segment(0.0, 0.1).units == rec.units


def model():
    """A System with an input 'reference' [V] and outputs x_piston [m] and p_A [Pa]."""
    s = System("units_model")
    u = s.add_input("reference", unit="V")
    g = s.add(sg.Gain("g", k=1.0))
    s.connect(u, g.u)
    s.add_output("x_piston", g.y.v, unit="m")
    s.add_output("p_A", g.y.v, unit="Pa")
    return s


def test_a_channel_of_another_quantity_than_its_model_variable_is_refused(tmp_path):
    t, ch = channels()
    p = tmp_path / "r.csv"
    Recording(t, {"x_piston": ch["x_piston"], "p_A": ch["p_A"] / 1e5}).to_csv(p)
    with pytest.raises(RecordingError, match=r"channel 'p_A' is recorded in 'mm' \(m\), but "
                                             r"variable 'p_A' of model 'units_model' is in "
                                             r"'Pa' \(kg m-1 s-2\)"):
        load_recording(p, units={"p_A": "mm"}, model=model())
    rec = load_recording(p, units={"p_A": "bar", "x_piston": "m"}, model=model())  # same kind
    np.testing.assert_allclose(rec["p_A"], ch["p_A"], rtol=1e-9)
    with pytest.raises(RecordingError, match=r"'x_piston' is recorded in 'N' .* in 'm'"):
        check_units(load_recording(p, units={"x_piston": "N", "p_A": "bar"}), {"x_piston": "m"})
    check_units(load_recording(p, units={"x_piston": "mm", "p_A": "bar"}),
                {"x_piston": ""})                                    # '': not declared


def test_the_unit_check_reads_the_fmus_model_description(tmp_path, export):
    fmu = export(model())
    t, ch = channels()
    p = tmp_path / "r.csv"
    Recording(t, {"reference": np.sin(t)}).to_csv(p)
    load_recording(p, units={"reference": "mV"}, model=fmu)
    with pytest.raises(RecordingError, match=r"'reference' is recorded in 'bar' .* in 'V'"):
        load_recording(p, units={"reference": "bar"}, model=fmu)


def test_an_input_table_takes_few_breakpoints_and_steps_but_not_disorder(tmp_path):
    p = tmp_path / "drive.csv"
    p.write_text("time,reference\n0,0\n0.5,0\n0.5,2000\n1,2000\n")
    table = load_inputs(p, units={"reference": "mV"}, model=model())
    np.testing.assert_array_equal(table.time, [0.0, 0.5, 0.5, 1.0])
    np.testing.assert_allclose(table.channels["reference"], [0.0, 0.0, 2.0, 2.0])
    arr = table.as_fmpy_input()
    assert arr.dtype.names == ("time", "reference") and arr["reference"][2] == 2.0
    with pytest.raises(RecordingError, match=r"'reference' is recorded in 'mm' .* in 'V'"):
        load_inputs(p, units={"reference": "mm"}, model=model())
    p.write_text("time,reference\n0,0\n0.5,1\n0.4,2\n")
    with pytest.raises(RecordingError, match=r"drive.csv: time decreases from 0.5 s to 0.4 s "
                                             r"at row 2"):
        load_inputs(p)
    p.write_text("time,reference\n0,0\n0.5,1\n0.5,2\n0.5,3\n")
    with pytest.raises(RecordingError, match=r"0.5 s given more than twice"):
        load_inputs(p)
    p.write_text("time,reference\n0,0\n")
    with pytest.raises(RecordingError, match=r"only 1 sample"):
        load_inputs(p)


# ---- MATLAB v7.3 (HDF5) ---------------------------------------------------------------------
def write_mat73(path, arrays):
    """A MATLAB v7.3 file as MATLAB writes one: HDF5 behind a 512-byte header, each numeric
    vector a dataset of shape (1, n) (column-major n x 1) with its MATLAB_class."""
    h5py = pytest.importorskip("h5py")
    with h5py.File(path, "w", userblock_size=512) as f:
        for k, v in arrays.items():
            v = np.asarray(v)
            if v.dtype.kind in "US":
                d = f.create_dataset(k, data=np.frombuffer(str(v).encode("utf-16-le"),
                                                           dtype=np.uint16)[None, :])
                d.attrs["MATLAB_class"] = np.bytes_("char")
            else:
                d = f.create_dataset(k, data=np.atleast_1d(v).astype(float)[None, :])
                d.attrs["MATLAB_class"] = np.bytes_("double")
    with open(path, "r+b") as fh:
        head = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Fri Dec 18 2026 HDF5 schema"
        fh.write(head.ljust(116) + b"\x00" * 8 + b"\x00\x02IM")


def test_a_matlab_v73_file_written_by_h5py_is_read(tmp_path):
    t, ch = channels()
    p = tmp_path / "rig.mat"
    write_mat73(p, {"time": t, **ch, "Ts": 1e-3, "operator": "A. N. Other"})
    assert recmod._is_hdf5(str(p))
    rec = load_recording(p, units={"x_piston": "m"})
    np.testing.assert_array_equal(rec.time, t)
    assert set(rec.channels) == set(ch)                  # Ts is metadata, text is not data
    for name in ch:
        np.testing.assert_array_equal(rec[name], ch[name])
    bad = tmp_path / "bad.mat"
    write_mat73(bad, {"time": t, "p_A": ch["p_A"][:-1]})
    with pytest.raises(RecordingError, match=r"channel 'p_A' has 399 samples, time has 400"):
        load_recording(bad)


# ---- NI TDMS --------------------------------------------------------------------------------
def test_a_tdms_file_written_by_nptdms_is_read_in_si_with_its_units(tmp_path):
    """Waveform timing (wf_start_offset, wf_increment) gives the time base, each channel's
    unit_string its unit; a group sampled at another rate is interpolated onto it."""
    nptdms = pytest.importorskip("nptdms")
    t, ch = channels()
    t_slow = np.arange(0, 101) * 4e-3                    # 250 Hz, over the same 0.4 s
    p = tmp_path / "rig.tdms"
    wf = {"wf_start_offset": 0.0, "wf_increment": 1e-3}
    with nptdms.TdmsWriter(str(p)) as w:
        w.write_segment([
            nptdms.GroupObject("fast"),
            nptdms.ChannelObject("fast", "x_piston", ch["x_piston"] * 1e3,
                                 properties={**wf, "unit_string": "mm"}),
            nptdms.ChannelObject("fast", "p_A", ch["p_A"] / 1e5,
                                 properties={**wf, "unit_string": "bar"}),
            nptdms.ChannelObject("slow", "F_loadcell", 2.0 * t_slow,
                                 properties={"wf_start_offset": 0.0, "wf_increment": 4e-3,
                                             "unit_string": "kN"})])
    with pytest.warns(UserWarning, match=r"channel 'F_loadcell' \(101 samples .* interpolated"):
        rec = load_recording(p, model=model())
    np.testing.assert_allclose(rec.time, t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rec["x_piston"], ch["x_piston"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rec["p_A"], ch["p_A"], rtol=1e-12)
    np.testing.assert_allclose(rec["F_loadcell"], 2e3 * t, rtol=1e-9, atol=1e-9)  # linear
    assert rec.units == {"x_piston": "mm", "p_A": "bar", "F_loadcell": "kN"}
    with pytest.raises(RecordingError, match=r"'x_piston' is recorded in 'mm' .* in 'Pa'"), \
            pytest.warns(UserWarning, match="interpolated"):
        load_recording(p, model={"x_piston": "Pa"})


# ---- ASAM MDF4 ------------------------------------------------------------------------------
def test_an_mdf4_file_written_by_asammdf_is_read_in_si_with_its_units(tmp_path):
    asammdf = pytest.importorskip("asammdf")
    t, ch = channels()
    t_slow = np.arange(0, 41) * 1e-2                     # 100 Hz
    mdf = asammdf.MDF(version="4.10")
    mdf.append([asammdf.Signal(ch["x_piston"] * 1e3, t, name="x_piston", unit="mm"),
                asammdf.Signal(ch["p_A"] / 1e6, t, name="p_A", unit="MPa")])
    mdf.append([asammdf.Signal(-3.0 * t_slow, t_slow, name="F_loadcell", unit="kN")])
    p = tmp_path / "rig.mf4"
    mdf.save(str(p), overwrite=True)
    mdf.close()
    with pytest.warns(UserWarning, match=r"channel 'F_loadcell' .* interpolated"):
        rec = load_recording(p, model=model())
    np.testing.assert_allclose(rec.time, t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rec["x_piston"], ch["x_piston"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rec["p_A"], ch["p_A"], rtol=1e-12)
    np.testing.assert_allclose(rec["F_loadcell"], -3e3 * t, rtol=1e-9, atol=1e-9)
    assert rec.units == {"x_piston": "mm", "p_A": "MPa", "F_loadcell": "kN"}


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_an_unreadable_daq_file_names_itself(tmp_path):
    """(asammdf's half-built reader of a refused file complains when it is collected.)"""
    import gc
    for name in ("cut.tdms", "cut.mf4", "cut.mat", "cut.h5"):
        p = tmp_path / name
        p.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 40 if name.endswith((".mat", ".h5"))
                      else b"TDSm" + b"\x00" * 10 if name.endswith(".tdms")
                      else b"MDF     4.10    " + b"\x00" * 10)
        with pytest.raises(RecordingError, match=name):
            load_recording(p)
    gc.collect()


def test_diagnose_refuses_a_channel_of_another_quantity_before_any_run(tmp_path):
    """The Python API checks units as the CLI does: a pressure channel recorded in mm is
    refused, naming both units, before anything is compiled."""
    import hydromech
    t, ch = channels()
    p = tmp_path / "r.csv"
    Recording(t, {"x_piston": ch["x_piston"], "p_A": ch["p_A"]}).to_csv(p)
    rec = load_recording(p, units={"p_A": "mm"})
    with pytest.raises(RecordingError, match=r"'p_A' is recorded in 'mm' .* in 'Pa'"):
        hydromech.diagnose(model(), rec, outputs=["p_A"], workdir=tmp_path / "w")
    assert not (tmp_path / "w").exists() or not any((tmp_path / "w").glob("*.fmu"))
