"""Fixtures for the FMU exporter tests: the hand-written test models, built once per session."""
from __future__ import annotations

import ctypes
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

import hm_fmu_models as models
from hydromech.fmu_export import build_fmu


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fmus")


def _builder(name, make_info):
    @pytest.fixture(scope="session")
    def fixture(fmu_dir) -> Path:
        return build_fmu(make_info(), fmu_dir / f"{name}.fmu")
    return fixture


msd_fmu = _builder("msd", models.msd_info)
zone_ball_fmu = _builder("zone_ball", models.zone_ball_info)
vdp_fmu = _builder("vdp", models.vdp_info)
robertson_fmu = _builder("robertson", models.robertson_info)
stiff_stop_fmu = _builder("stiff_stop", models.stiff_stop_info)
blowup_fmu = _builder("blowup", models.blowup_info)
chatter_fmu = _builder("chatter", models.chatter_info)


class Instance:
    """A low-level fmpy instance of an extracted FMU with its log messages captured."""

    def __init__(self, fmu: Path, kind: str, unzip_dir: Path, logging_on: bool = False):
        self.md = read_model_description(str(fmu))
        cls = FMU2Slave if kind == "CS" else FMU2Model
        ident = (self.md.coSimulation if kind == "CS" else self.md.modelExchange).modelIdentifier
        self.fmu = cls(guid=self.md.guid, unzipDirectory=str(unzip_dir), modelIdentifier=ident,
                       instanceName="test")
        self.messages: list[tuple[int, str, str]] = []

        def logger(env, name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self._logger = fmi2CallbackLoggerTYPE(logger)   # kept alive for the instance's life
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = self._logger
        self.fmu.instantiate(callbacks=callbacks, loggingOn=logging_on)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}

    def log(self) -> str:
        """All messages so far, one a line (messages arrive printf-escaped: '%%' is '%')."""
        return "\n".join(m.replace("%%", "%") for _, _, m in self.messages)

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def set(self, **values: float) -> None:
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def stats(self) -> tuple[int, int, int]:
        """(steps, rejected, events) from the runtime's hm_get_stats."""
        steps, rejected, events = ctypes.c_long(), ctypes.c_long(), ctypes.c_long()
        f = self.fmu.dll.hm_get_stats
        f.argtypes = [ctypes.c_void_p] + [ctypes.POINTER(ctypes.c_long)] * 3
        f.restype = ctypes.c_int
        assert f(self.fmu.component, ctypes.byref(steps), ctypes.byref(rejected),
                 ctypes.byref(events)) == 0
        return steps.value, rejected.value, events.value

    def free(self) -> None:
        self.fmu.freeInstance()


@pytest.fixture
def instance(tmp_path):
    """instance(fmu, 'CS'|'ME', logging_on=False) -> Instance; freed after the test."""
    made: list[Instance] = []

    def make(fmu: Path, kind: str = "CS", logging_on: bool = False) -> Instance:
        unzip = Path(extract(str(fmu), unzipdir=str(tmp_path / f"x{len(made)}")))
        inst = Instance(fmu, kind, unzip, logging_on)
        made.append(inst)
        return inst

    yield make
    for inst in made:
        inst.free()
