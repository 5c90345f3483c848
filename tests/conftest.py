"""Shared fixtures: FMUs are built into pytest's tmp dirs, never into the working tree, and
every FMU a test builds through ``export`` must pass fmpy's validation.

Randomised tests (hypothesis, in tests/robustness) draw the same examples on every run: the
profile "ci", loaded unless HYPOTHESIS_PROFILE (or pytest's --hypothesis-profile) names
another, derives each test's seed from the test itself and keeps no example database, so a
run passes or fails by the code, never by the draw.  HYPOTHESIS_PROFILE=explore draws fresh
examples (and remembers failing ones in .hypothesis/) to hunt for new failures."""
import os

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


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
