"""Shared fixtures: FMUs are built into pytest's tmp dirs, never into the working tree."""
import pytest


@pytest.fixture
def export(tmp_path):
    """export(system) -> path of the FMU built from it in a fresh tmp dir."""
    def _export(system, **kw):
        return system.export_fmu(tmp_path / f"{system.name}.fmu", **kw)
    return _export
