"""Random networks of translational and hydraulic components (random_networks.py): valid ones
compile, export, pass fmpy's validation and run, and undamped mass-spring networks keep their
energy; invalid ones are a hydromech.ModelError naming a component, raised before any C is
written.

FMU builds cost seconds each, so the valid examples are few; the invalid ones stop in the
compiler and are cheap."""
from __future__ import annotations

import itertools
import re

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hydromech
from hydromech import ModelError, SimulationError
from random_networks import DEFECTS, build, build_defect, hydraulic, invalid_networks, mechanical

COUNTS = {"valid": 0, "energy": 0, "invalid": 0}
_names = itertools.count()
RELAXED = dict(deadline=None, suppress_health_check=list(HealthCheck), database=None)


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("networks")


def export(system, fmu_dir):
    path = system.export_fmu(fmu_dir / f"{system.name}_{next(_names)}.fmu")
    assert validate_fmu(str(path)) == []
    return path


def stored_energy(net, res) -> np.ndarray:
    """Kinetic plus spring energy [J] over time from the v_<mass> and e_<spring> outputs."""
    e = np.zeros(res.size)
    for i, (_, m, _, _) in enumerate(net.masses):
        e += 0.5 * m * res[f"v_m{i}"] ** 2
    for i, (_, _, _, c, _) in enumerate(net.links):
        e += 0.5 * c * res[f"e_k{i}"] ** 2
    return e


@pytest.mark.slow
@settings(max_examples=10, **RELAXED)
@given(net=mechanical(damped=False, forced=False))
def test_undamped_mass_spring_networks_keep_their_energy(net, fmu_dir):
    """Masses, springs, fixed points and rigid connections only: over 1 s (several periods of
    the slowest mode, 4.5..100 rad/s) the stored energy drifts by less than 1e-7 of itself."""
    fmu = export(build(net, name="undamped", energy_outputs=True), fmu_dir)
    res = hydromech.simulate(fmu, stop_time=1.0, output_interval=0.01, tolerance=1e-9)
    e = stored_energy(net, res)
    assert e[0] > 0 or not any(j not in {f[0] for f in net.fixed} for j, *_ in net.masses)
    assert np.max(np.abs(e - e[0])) <= 1e-7 * e[0] + 1e-15
    COUNTS["energy"] += 1


@pytest.mark.slow
@settings(max_examples=4, **RELAXED)
@given(net=mechanical())
def test_random_mechanical_networks_compile_export_and_run(net, fmu_dir):
    """With dampers, forces from inputs or constants, and massless spring-damper junctions."""
    res = hydromech.simulate(export(build(net, name="mech"), fmu_dir), stop_time=0.1,
                             output_interval=0.01)
    assert all(np.all(np.isfinite(res[f])) for f in res.dtype.names)
    COUNTS["valid"] += 1


@pytest.mark.slow
@settings(max_examples=5, **RELAXED)
@given(net=hydraulic())
def test_random_hydraulic_networks_compile_export_and_run(net, fmu_dir):
    """Volumes, sources, orifices, resistances, volume-less nodes (algebraic loops) and pistons
    driving a mass.  A piston can pull a volume below absolute vacuum, where the oil cavitates
    and the model no longer holds: then the run must end in a SimulationError naming that
    pressure (its declared range), never in NaN or a crash."""
    fmu = export(build(net, name="hyd"), fmu_dir)
    try:
        res = hydromech.simulate(fmu, stop_time=0.01, output_interval=1e-3)
    except SimulationError as e:
        assert re.search(r"vol\d+\.p = -[0-9.e+]+ left its valid range \[-101325,", str(e)), e
        COUNTS["cavitated"] = COUNTS.get("cavitated", 0) + 1
        return
    assert all(np.all(np.isfinite(res[f])) for f in res.dtype.names)
    COUNTS["valid"] += 1


@pytest.mark.parametrize("kind", DEFECTS)
@settings(max_examples=12, **RELAXED)
@given(data=st.data())
def test_invalid_networks_are_model_errors_naming_a_component(kind, data, fmu_dir):
    """export_fmu (not just compile: nothing may reach the C compiler) raises ModelError - not
    a sympy or networkx exception, not a BuildError - and names a culprit."""
    defect = data.draw(invalid_networks(kind), label="defect")
    with pytest.raises(ModelError) as e:
        build_defect(defect).export_fmu(fmu_dir / f"bad_{next(_names)}.fmu")
    msg = str(e.value)
    assert any(re.search(rf"(?<![\w.]){re.escape(n)}(?![\w])", msg) for n in defect.blame), \
        f"{kind}: the message names none of {defect.blame}: {msg}"
    assert "Traceback" not in msg and len(msg) < 3000
    COUNTS["invalid"] += 1


def test_a_mass_fixed_to_the_ground_names_its_second_derivative_as_fmi_allows(fmu_dir):
    """Found by the generator: a Mass on a Fixed junction needs index reduction, which makes
    der(der(m0.s)); FMI 2.0's structured naming only allows der(m0.s,2) (fmpy refused it)."""
    from fmpy import read_model_description
    from random_networks import Net
    fmu = export(build(Net(masses=[(0, 1.0, 0.0, 0.0)], fixed=[(0, 0.0)]), name="held"), fmu_dir)
    names = {v.name for v in read_model_description(str(fmu)).modelVariables}
    assert "der(m0.s,2)" in names and not any(n.startswith("der(der(") for n in names)


@pytest.fixture(scope="module", autouse=True)
def report_counts():
    yield
    print(f"\nrandom networks: {COUNTS['energy']} undamped (energy), {COUNTS['valid']} other "
          f"valid ones built and run, {COUNTS['invalid']} invalid ones refused")
