"""Shared fixtures: FMUs are built into pytest's tmp dirs, never into the working tree, and
every FMU a test builds through ``export`` must pass fmpy's validation."""
import pytest


@pytest.fixture
def export(tmp_path):
    """export(system) -> path of the FMU built from it in a fresh tmp dir (validated)."""
    from fmpy.validation import validate_fmu

    def _export(system, **kw):
        path = system.export_fmu(tmp_path / f"{system.name}.fmu", **kw)
        problems = validate_fmu(str(path))
        assert not problems, f"{path.name}: {problems}"
        return path
    return _export
