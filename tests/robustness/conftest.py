"""Fixtures of the robustness tests: the fuzz rig's FMU (fuzz_rig.py), built and extracted
once per session."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from fuzz_rig import extract_binary, fmu_meta, fuzz_system


@pytest.fixture(scope="session")
def fuzz_fmu(tmp_path_factory) -> Path:
    return fuzz_system().export_fmu(tmp_path_factory.mktemp("fuzz") / "fuzz_rig.fmu")


@pytest.fixture(scope="session")
def fuzz_meta(fuzz_fmu) -> dict:
    meta = fmu_meta(fuzz_fmu)
    json.dumps(meta)      # it must cross a process boundary as it is
    return meta


@pytest.fixture(scope="session")
def fuzz_lib_path(fuzz_fmu, tmp_path_factory) -> Path:
    return extract_binary(fuzz_fmu, tmp_path_factory.mktemp("fuzz_x"))
