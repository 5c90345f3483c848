"""The sparse-vector hm_jacobian of large models (codegen/sparse_jacobian.py) is the same
Jacobian as the unrolled one: both are compared entry by entry, through Model Exchange's
fmi2GetDirectionalDerivative at one state, on models with explicit and implicit blocks."""
from __future__ import annotations

import ctypes
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model

from hydromech.codegen import sparse_jacobian as sj
from hydromech.codegen.c_model import generate
from hydromech.fmu_export.build import build_fmu

# examples/ and tests/pipeline are on pytest's pythonpath (pyproject.toml)
from demo_rig import build_rig
from multi_actuator_rig import build_multi_rig
from pipeline_models import rigid_masses


def jacobian(system, mode, tmp_path, inputs=None):
    """d(derivatives, outputs)/d(states, inputs) at start + 1 % of the nominal (seeded)."""
    info = generate(system.compile(), jacobian=mode)
    path = tmp_path / f"{system.name}_{mode}.fmu"
    build_fmu(info, path)
    md = read_model_description(path)
    d = extract(path)
    try:
        fmu = FMU2Model(guid=md.guid, unzipDirectory=d,
                        modelIdentifier=md.modelExchange.modelIdentifier, instanceName="j")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        vr = {v.name: v.valueReference for v in md.modelVariables}
        for name, value in (inputs or {}).items():
            fmu.setReal([vr[name]], [value])
        ders = [v for v in md.modelVariables if v.derivative is not None]
        states = [v.derivative for v in ders]
        x = np.array(fmu.getReal([s.valueReference for s in states]))
        nominal = np.array([float(s.nominal or 1.0) for s in states])
        x = x + 0.01 * nominal * np.random.default_rng(1).standard_normal(x.size)
        fmu.setContinuousStates(x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), x.size)
        unknowns = [v.valueReference for v in ders] + [
            v.valueReference for v in md.modelVariables if v.causality == "output"]
        knowns = [s.valueReference for s in states] + [
            v.valueReference for v in md.modelVariables if v.causality == "input"]
        J = np.array([fmu.getDirectionalDerivative(unknowns, knowns, list(e))
                      for e in np.eye(len(knowns))]).T
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return J


@pytest.mark.slow
@pytest.mark.parametrize("make, inputs", [
    (lambda: build_rig("updated", interface="play"), {"reference": 0.3}),
    (lambda: rigid_masses(lever=2.0), None),          # an implicit (algebraic) block
    (lambda: build_multi_rig(2), {"reference_1": 0.3, "reference_2": -0.2}),
])
def test_vector_jacobian_equals_the_unrolled_one(make, inputs, tmp_path):
    a = jacobian(make(), "unrolled", tmp_path, inputs)
    b = jacobian(make(), "vector", tmp_path, inputs)
    assert np.count_nonzero(a) > 0
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-300)


def test_large_models_get_the_vector_form_split_into_short_functions():
    """Modal coupling of 4 actuators through 8 modes: the unrolled form would expand the chain
    rule into more products than the limit, so generate() writes tables and split functions
    and asks for -O1 on model.c; the demonstration rig keeps the unrolled form."""
    big = build_multi_rig(4).compile()
    assert sj.unrolled_size(big) > sj.UNROLLED_LIMIT
    info = generate(big)
    assert "hm_jt_run" in info.model_c and "static int hm_eval_part1" in info.model_c
    assert info.model_cflags
    small = build_rig("updated").compile()
    assert sj.unrolled_size(small) < sj.UNROLLED_LIMIT
    assert "hm_jt_run" not in generate(small).model_c
