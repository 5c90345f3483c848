"""Exports are atomic: whatever fails - the C compiler, the layout check, the disk while the zip
is written, the final rename, a Ctrl-C - no partial .fmu and no temporary file is left behind,
a file the user has is replaced only with overwrite=True, and it is never half-replaced."""
from __future__ import annotations

import os
import shutil
import stat
import tempfile
import zipfile
from pathlib import Path

import pytest
from fmpy.validation import validate_fmu

import hydromech
from hydromech import BuildError, System
from hydromech.codegen.c_model import generate
from hydromech.components import translational as tr
from hydromech.fmu_export import build

OLD = b"the user's previous FMU"


def msd():
    s = System("atomic")
    m = s.add(tr.Mass("m", m=1.0, s0=0.01))
    k = s.add(tr.Spring("k", c=100.0))
    fx = s.add(tr.Fixed("fx"))
    s.connect(m.flange, k.flange_b)
    s.connect(fx.flange, k.flange_a)
    s.add_output("x", m.s, unit="m")
    return s


@pytest.fixture(scope="module")
def info():
    return generate(msd().compile())


@pytest.fixture(scope="module")
def binary(info, tmp_path_factory):
    """The compiled library of ``info``, built once: most tests fail later than the compiler."""
    d = tmp_path_factory.mktemp("bin")
    fmu = build.build_fmu(info, d / "atomic.fmu")
    with zipfile.ZipFile(fmu) as z:
        (name,) = [n for n in z.namelist() if n.startswith("binaries/")]
        return z.read(name)


@pytest.fixture
def fast(monkeypatch, binary):
    """build_fmu with the compiler replaced by a copy of the prebuilt binary."""
    monkeypatch.setattr(build, "_compile",
                        lambda cc, src, library, cflags, *more: Path(library).write_bytes(binary))


@pytest.fixture
def private_tmp(monkeypatch, tmp_path):
    """A private temporary directory for build_fmu's work dir, so leftovers can be counted."""
    d = tmp_path / "systmp"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    return d


def leftovers(folder: Path, private: Path) -> list[str]:
    return sorted(os.listdir(folder)) + sorted(f"tmp/{n}" for n in os.listdir(private))


@pytest.mark.parametrize("exc", [OSError(28, "No space left on device"), KeyboardInterrupt()])
@pytest.mark.parametrize("existing", [False, True])
def test_failure_while_writing_the_zip_leaves_nothing_half_written(
        info, fast, private_tmp, tmp_path, monkeypatch, exc, existing):
    out = tmp_path / "out"
    out.mkdir()
    target = out / "atomic.fmu"
    if existing:
        target.write_bytes(OLD)
    real = zipfile.ZipFile.writestr

    def failing(self, zinfo, data, *a, **k):
        name = zinfo.filename if isinstance(zinfo, zipfile.ZipInfo) else zinfo
        if name.startswith("binaries/"):          # the second entry: the zip is half written
            raise exc
        return real(self, zinfo, data, *a, **k)

    monkeypatch.setattr(zipfile.ZipFile, "writestr", failing)
    with pytest.raises(type(exc)):
        build.build_fmu(info, target, overwrite=True)
    assert leftovers(out, private_tmp) == (["atomic.fmu"] if existing else [])
    if existing:
        assert target.read_bytes() == OLD


@pytest.mark.parametrize("overwrite", [False, True])
def test_a_failed_rename_removes_the_temporary_file(info, fast, private_tmp, tmp_path, monkeypatch,
                                                     overwrite):
    out = tmp_path / "out"
    out.mkdir()

    def refuse(*a, **k):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "replace", refuse)
    monkeypatch.setattr(os, "link", refuse)
    with pytest.raises(OSError, match="Input/output error"):
        build.build_fmu(info, out / "atomic.fmu", overwrite=overwrite)
    assert leftovers(out, private_tmp) == []


def test_a_compiler_that_fails_after_writing_half_a_binary(info, private_tmp, tmp_path,
                                                           monkeypatch):
    """A C compiler that writes part of its output and then fails: a BuildError with its
    stderr, and neither its half binary nor anything else survives."""
    cc = tmp_path / "bad-cc"
    cc.write_text("#!/bin/sh\nwhile [ $# -gt 0 ]; do [ \"$1\" = -o ] && printf 'ELF' > \"$2\"; "
                  "shift; done\necho 'cc1: internal compiler error: Segmentation fault' >&2\n"
                  "exit 4\n")
    cc.chmod(cc.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("CC", str(cc))
    out = tmp_path / "out"
    out.mkdir()
    (out / "atomic.fmu").write_bytes(OLD)
    with pytest.raises(BuildError, match="internal compiler error"):
        build.build_fmu(info, out / "atomic.fmu", overwrite=True)
    assert leftovers(out, private_tmp) == ["atomic.fmu"]
    assert (out / "atomic.fmu").read_bytes() == OLD


def test_a_layout_mismatch_found_after_compiling_touches_nothing(info, fast, private_tmp, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    wrong = generate(msd().compile())
    wrong.guid = "{00000000-0000-0000-0000-000000000000}"   # model.c says otherwise
    with pytest.raises(BuildError, match="disagree: hm_guid"):
        build.build_fmu(wrong, out / "atomic.fmu")
    assert leftovers(out, private_tmp) == []


def test_a_file_appearing_during_the_build_is_not_replaced(info, binary, private_tmp, tmp_path,
                                                            monkeypatch):
    """Without overwrite, a file that another process writes at the target while we compile
    wins: FileExistsError, its content kept, our temporary file gone."""
    out = tmp_path / "out"
    out.mkdir()
    target = out / "atomic.fmu"

    def compile_while_someone_writes(cc, src, library, cflags, *more):
        target.write_bytes(b"someone else's")
        Path(library).write_bytes(binary)

    monkeypatch.setattr(build, "_compile", compile_while_someone_writes)
    with pytest.raises(FileExistsError, match="already exists"):
        build.build_fmu(info, target)
    assert target.read_bytes() == b"someone else's"
    assert leftovers(out, private_tmp) == ["atomic.fmu"]


def test_export_refuses_an_existing_file_before_any_work(tmp_path, monkeypatch):
    target = tmp_path / "atomic.fmu"
    target.write_bytes(OLD)
    s = msd()
    monkeypatch.setattr(System, "compile", lambda self, **kw: pytest.fail("compiled anyway"))
    with pytest.raises(FileExistsError, match="overwrite=True"):
        s.export_fmu(target)
    assert target.read_bytes() == OLD


def test_export_with_overwrite_replaces_the_file_by_a_valid_fmu(tmp_path, private_tmp):
    target = tmp_path / "atomic.fmu"
    target.write_bytes(OLD)
    msd().export_fmu(target, overwrite=True)
    assert validate_fmu(str(target)) == []
    assert hydromech.simulate(target, stop_time=0.1)["x"][0] == pytest.approx(0.01)
    assert sorted(os.listdir(tmp_path)) == ["atomic.fmu", "systmp"] and not os.listdir(private_tmp)
    mode = stat.S_IMODE(target.stat().st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask            # an ordinary file, not mkstemp's private 0600


def test_a_model_error_leaves_no_file(tmp_path, private_tmp):
    s = System("broken")
    s.add(tr.Force("f"))                     # its input is connected to nothing
    with pytest.raises(hydromech.ModelError, match=r"f\.f"):
        s.export_fmu(tmp_path / "broken.fmu")
    assert leftovers(tmp_path, private_tmp) == ["systmp"]


def test_a_recording_written_with_to_csv_is_never_half_written(tmp_path, monkeypatch):
    """Recording.to_csv writes a temporary file and renames it: a failure while writing keeps
    the previous file and removes the temporary one."""
    import numpy as np

    from hydromech.diagnose import recording as rec_mod
    t = np.arange(100) * 1e-3
    rec = rec_mod.Recording(t, {"x_piston": t})
    target = tmp_path / "rec.csv"
    target.write_text("previous")

    def disk_full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savetxt", disk_full)
    with pytest.raises(OSError, match="No space"):
        rec.to_csv(target)
    assert target.read_text() == "previous" and sorted(os.listdir(tmp_path)) == ["rec.csv"]


def test_the_fixture_compiler_is_the_real_one():
    """The tests above stub the compiler where it is not under test; it exists for the rest."""
    assert shutil.which(build.find_compiler()[0])
