"""The generated model.c and the fixed runtime under AddressSanitizer, UndefinedBehaviorSanitizer
and LeakSanitizer: a C importer (sanitizer_driver.c) and the Python fuzzer (fmi_driver.py with
the sanitizer runtimes preloaded) drive an FMU built with -fsanitize=address,undefined, and no
sanitizer may report anything.  Sanitized builds are slow, so there is one build and few runs."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from fuzz_rig import extract_binary, fmu_meta, fuzz_system
from fmi_fuzz import Oracle, sequences

HERE = Path(__file__).parent
RUNTIME = Path(__file__).parents[2] / "src" / "hydromech" / "fmu_export" / "runtime"
# float-cast-overflow is not part of gcc's "undefined" set: (long)NaN is undefined behaviour too
SAN_FLAGS = ["-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all",
             "-fno-omit-frame-pointer", "-g", "-O1"]
# halt on the first report of any kind, and say so on stderr where the test looks
SAN_ENV = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0:exitcode=99",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=98"}
REPORT_MARKS = ("AddressSanitizer", "LeakSanitizer", "runtime error:", "UndefinedBehaviorSanitizer")
RUNS = {"c_driver": 0, "fuzz_batches": 0, "fuzz_sequences": 0}


def _runtime_library(name: str) -> str:
    out = subprocess.run(["gcc", f"-print-file-name={name}"], capture_output=True, text=True)
    path = out.stdout.strip()
    return path if os.path.isabs(path) and os.path.exists(path) else ""


@pytest.fixture(scope="module")
def sanitized(tmp_path_factory):
    """(binary path, meta) of the fuzz rig built with the sanitizers."""
    if shutil.which("gcc") is None or not _runtime_library("libasan.so"):
        pytest.skip("gcc with AddressSanitizer is not installed")
    from hydromech.fmu_export import build
    d = tmp_path_factory.mktemp("san")
    with pytest.MonkeyPatch.context() as mp:
        # build_fmu loads the binary into this process to compare its layout with the
        # ModelInfo; an ASan binary cannot be loaded into an uninstrumented interpreter.  The
        # layout of this very model.c is checked by the unsanitized build of the same rig.
        mp.setattr(build, "check_layout", lambda library, info: None)
        fmu = fuzz_system().export_fmu(d / "fuzz_rig.fmu", cflags=SAN_FLAGS)
    return extract_binary(fmu, d / "x"), fmu_meta(fmu)


def no_reports(proc) -> None:
    text = proc.stderr
    found = [m for m in REPORT_MARKS if m in text]
    assert not found and proc.returncode == 0, \
        f"exit {proc.returncode}, sanitizer report:\n{text[-6000:]}"


def test_c_importer_finds_no_memory_error_leak_or_undefined_behaviour(sanitized, tmp_path):
    lib, meta = sanitized
    exe = tmp_path / "driver"
    subprocess.run(["gcc", "-std=c99", *SAN_FLAGS, "-I", str(RUNTIME),
                    str(HERE / "sanitizer_driver.c"), "-o", str(exe), "-ldl", "-lm"],
                   check=True, capture_output=True, text=True)
    proc = subprocess.run([str(exe), str(lib), meta["guid"], str(meta["n_reals"]),
                           str(meta["inputs"][0]), str(meta["n_states"]), str(meta["n_events"])],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, **SAN_ENV})
    no_reports(proc)
    assert "0 checks failed" in proc.stdout, proc.stdout + proc.stderr[-3000:]
    RUNS["c_driver"] += 1


# no shrinking: each example is a batch in a sanitized interpreter (seconds), and the oracle's
# message already names the failing call
@settings(max_examples=3, deadline=None, suppress_health_check=list(HealthCheck),
          database=None, phases=(Phase.explicit, Phase.generate))
@given(data=st.data())
def test_fuzzed_call_sequences_under_sanitizers(sanitized, data):
    """Batches of fuzzer sequences, freed instances included, in one preloaded interpreter
    each (its start costs more than the sequences)."""
    lib, meta = sanitized
    seqs = data.draw(st.lists(sequences(meta), min_size=12, max_size=12), label="batch")
    preload = ":".join(p for p in (_runtime_library("libasan.so"), _runtime_library("libubsan.so"))
                       if p)
    # the interpreter itself is not instrumented and never frees everything: no leak check here
    env = {**os.environ, **SAN_ENV, "LD_PRELOAD": preload,
           "ASAN_OPTIONS": SAN_ENV["ASAN_OPTIONS"].replace("detect_leaks=1", "detect_leaks=0")}
    proc = subprocess.run([sys.executable, str(HERE / "fmi_driver.py"), str(lib)],
                          input=json.dumps({"meta": meta, "sequences": seqs}),
                          capture_output=True, text=True, timeout=300, env=env)
    no_reports(proc)
    for trace in json.loads(proc.stdout):
        Oracle(meta).check(trace)
    RUNS["fuzz_batches"] += 1
    RUNS["fuzz_sequences"] += len(seqs)


@pytest.fixture(scope="module", autouse=True)
def report_runs():
    yield
    print(f"\nsanitizer runs: {RUNS['c_driver']} C importer, {RUNS['fuzz_batches']} fuzz batches "
          f"({RUNS['fuzz_sequences']} sequences)")
