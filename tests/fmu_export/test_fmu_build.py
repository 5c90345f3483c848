"""build_fmu: packaging, overwrite protection, compiler failures and the model.c/ModelInfo check."""
from __future__ import annotations

import ctypes
import logging
import os
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy import simulate_fmu

import hm_fmu_models as models
from hydromech.fmu_export import BuildError, build_fmu


def source_files(fmu) -> list[str]:
    """The CoSimulation SourceFiles of the FMU's modelDescription.xml."""
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return [f.get("name") for f in root.findall("CoSimulation/SourceFiles/File")]


def test_fmu_holds_description_binary_and_rebuildable_sources(msd_fmu, tmp_path):
    with zipfile.ZipFile(msd_fmu) as z:
        names = set(z.namelist())
        z.extractall(tmp_path)
    assert {"modelDescription.xml", "binaries/linux64/MassSpringDamper.so",
            "sources/model.c", "sources/hm_model.h", "sources/fmi2Functions.h"} <= names
    # rebuild from sources/ alone, as an importer on another platform would, from SourceFiles
    files = [str(tmp_path / "sources" / f) for f in source_files(msd_fmu)]
    assert len(files) == 7
    lib = tmp_path / "rebuilt.so"
    subprocess.run(["cc", "-std=c99", "-shared", "-fPIC", "-o", str(lib), *files, "-lm"],
                   check=True, capture_output=True)
    assert ctypes.CDLL(str(lib)).fmi2GetVersion  # exports the FMI functions


def test_existing_file_is_kept_unless_overwrite(tmp_path):
    target = tmp_path / "rig.fmu"
    target.write_bytes(b"the user's file")
    with pytest.raises(FileExistsError, match="rig.fmu already exists"):
        build_fmu(models.zone_ball_info(), target)
    assert target.read_bytes() == b"the user's file"
    build_fmu(models.zone_ball_info(), target, overwrite=True)
    r = simulate_fmu(str(target), stop_time=0.5)
    assert r["h"][-1] == pytest.approx(3.0 - 9.81 * 0.5**2 / 2, rel=1e-9)
    assert sorted(os.listdir(tmp_path)) == ["rig.fmu"]   # no temporary files left behind


def test_compiler_failure_reports_its_stderr_and_touches_nothing(tmp_path):
    info = models.msd_info()
    info.model_c = info.model_c.replace("r[DER_S] = r[V];", "r[DER_S] = r[V] + undeclared_thing;")
    target = tmp_path / "msd.fmu"
    target.write_bytes(b"previous build")
    with pytest.raises(BuildError, match="undeclared_thing"):
        build_fmu(info, target, overwrite=True)
    assert target.read_bytes() == b"previous build"
    assert sorted(os.listdir(tmp_path)) == ["msd.fmu"]


def test_missing_compiler_is_a_build_error(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-hm")
    with pytest.raises(BuildError, match="no-such-compiler-hm"):
        build_fmu(models.msd_info(), tmp_path / "msd.fmu")
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(BuildError, match="no C compiler found"):
        build_fmu(models.msd_info(), tmp_path / "msd.fmu")
    assert not (tmp_path / "msd.fmu").exists()


def test_warnings_in_generated_code_are_logged_not_fatal(tmp_path, caplog):
    info = models.msd_info()
    info.model_c = info.model_c.replace("int i, j;", "int i, j, unused_counter;")
    with caplog.at_level(logging.WARNING, logger="hydromech.fmu_export.build"):
        build_fmu(info, tmp_path / "msd.fmu", cflags=["-Wall"])
    assert "unused_counter" in caplog.text
    assert simulate_fmu(str(tmp_path / "msd.fmu"), stop_time=0.1)["s"][0] == 0.1


@pytest.mark.parametrize("change, message", [
    (lambda i: setattr(i, "guid", "{other}"), "hm_guid is '{5f1d3a2e"),
    (lambda i: setattr(i.variables[0], "start", 2.0), "start of 'm' is 1.0 in model.c, 2.0"),
    (lambda i: setattr(i.variables[1], "max", 1e6), "range of parameter 'c'"),
    (lambda i: setattr(i.variables[8], "name", "force"), "vr 8 is 'F' in model.c, 'force'"),
])
def test_model_c_and_model_info_must_describe_the_same_model(tmp_path, change, message):
    info = models.msd_info()
    change(info)
    with pytest.raises(BuildError, match=message):
        build_fmu(info, tmp_path / "msd.fmu")
    assert not (tmp_path / "msd.fmu").exists()


def test_without_sources_only_the_binary_is_shipped(tmp_path):
    fmu = build_fmu(models.robertson_info(), tmp_path / "rob.fmu", keep_sources=False)
    with zipfile.ZipFile(fmu) as z:
        assert not any(n.startswith("sources/") for n in z.namelist())
    assert source_files(fmu) == []
    assert simulate_fmu(str(fmu), stop_time=1.0)["total"][-1] == pytest.approx(1.0, abs=1e-14)


def test_missing_directory_is_reported(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        build_fmu(models.msd_info(), tmp_path / "nowhere" / "msd.fmu")


def test_runtime_compiles_without_warnings_under_strict_flags(tmp_path):
    """The fixed runtime is C99 and warning-free with -Wall -Wextra -pedantic (generated code
    may warn, the runtime may not)."""
    from hydromech.fmu_export.build import RUNTIME_DIR, RUNTIME_SOURCES, variables_c
    (tmp_path / "hm_variables.c").write_text(variables_c(models.msd_info()))
    (tmp_path / "model.c").write_text(models.msd_info().model_c)
    sources = [str(RUNTIME_DIR / n) for n in RUNTIME_SOURCES]
    proc = subprocess.run(["cc", "-std=c99", "-pedantic", "-O2", "-fPIC", "-shared", "-Wall",
                           "-Wextra", "-Wshadow", "-Werror", "-I", str(RUNTIME_DIR), *sources,
                           str(tmp_path / "hm_variables.c"), str(tmp_path / "model.c"),
                           "-o", str(tmp_path / "m.so"), "-lm"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def _msd_final_position(fmu):
    res = simulate_fmu(str(fmu), stop_time=1.0, output=["s"], output_interval=0.01)
    return float(res["s"][-1])


def test_runtime_objects_are_compiled_once_and_reused(tmp_path, monkeypatch):
    """The runtime's objects are cached under the hash of compiler, flags and runtime text:
    a second build reuses them (same files, untouched), other flags make another entry, an
    unwritable cache compiles in the build folder; every FMU simulates the same."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("HYDROMECH_CACHE", str(cache))
    first = build_fmu(models.msd_info(), tmp_path / "a.fmu")
    entries = list((cache / "runtime").iterdir())
    assert len(entries) == 1
    objs = sorted(entries[0].glob("*.o"))
    assert len(objs) == 5
    stamps = [o.stat().st_mtime_ns for o in objs]
    second = build_fmu(models.msd_info(), tmp_path / "b.fmu")
    assert [o.stat().st_mtime_ns for o in objs] == stamps
    third = build_fmu(models.msd_info(), tmp_path / "c.fmu", cflags=["-O1"])
    assert len(list((cache / "runtime").iterdir())) == 2
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the cache folder would be")
    monkeypatch.setenv("HYDROMECH_CACHE", str(blocked))
    fourth = build_fmu(models.msd_info(), tmp_path / "d.fmu")
    x = [_msd_final_position(f) for f in (first, second, third, fourth)]
    assert max(x) - min(x) <= 1e-9 * max(abs(x[0]), 1e-12)
