"""FMUs for the study tests, built once per session into pytest's tmp dirs."""
import pytest

from study_models import mass_spring_damper, servo     # beside this conftest (pytest's path)


@pytest.fixture(scope="session")
def msd_fmu(tmp_path_factory):
    """Mass-spring-damper FMU (parameters m.m, k.c, d.d; input F [N]; output x [m])."""
    return mass_spring_damper().export_fmu(tmp_path_factory.mktemp("study") / "msd.fmu")


@pytest.fixture(scope="session")
def servo_fmu(tmp_path_factory):
    """A mass-spring-damper under the thesis controller (input reference, outputs x, u_valve)."""
    return servo().export_fmu(tmp_path_factory.mktemp("study") / "servo.fmu")
