"""codegen/sparse_lu.py: the ordering and fill on hand-checkable patterns, the generated C
factorisation and solve against numpy, its pivot test and the runtime's dense fallback, the
choice between sparse and dense, and the multi-actuator rig simulated both ways."""
from __future__ import annotations

import ctypes
import subprocess

import numpy as np
import pytest

import hydromech
from hydromech.codegen import sparse_lu as sl
from hydromech.codegen.c_model import generate
from hydromech.fmu_export.build import RUNTIME_DIR, find_compiler
from hydromech.host import FmuHost

# examples/ and tests/pipeline are on pytest's pythonpath (pyproject.toml)
from demo_rig import build_rig
from multi_actuator_rig import build_multi_rig
from pipeline_models import mass_spring_damper


# ---- ordering and symbolic fill --------------------------------------------------------------
def test_minimum_degree_puts_the_hub_of_an_arrow_last_and_nothing_fills():
    n = 7      # state 0 couples to every other one both ways: natural order fills all of L + U
    arrow = [(0, j) for j in range(1, n)] + [(j, 0) for j in range(1, n)]
    order = sl.minimum_degree(n, arrow)
    # the spokes first (degree 1), lowest index first; the hub only when it is down to one
    # neighbour, where it ties with the last spoke and wins by its lower index
    assert order == [*range(1, n - 1), 0, n - 1]
    P = sl.plan(n, arrow)
    assert P.fill == 0 and P.nnz == n + len(arrow)
    natural = sl.plan(n, arrow, list(range(n)))
    assert natural.fill == (n - 1) * (n - 2) and natural.nnz == n * n


def test_a_tridiagonal_pattern_has_no_fill_and_linear_cost():
    n = 10
    tri = [(i, i + 1) for i in range(n - 1)] + [(i + 1, i) for i in range(n - 1)]
    P = sl.plan(n, tri)
    assert P.fill == 0 and P.nnz == 3 * n - 2
    # one division scale and one update per off-diagonal pair: linear in n
    assert P.factor_madds() == 2 * (n - 1) + n
    assert P.solve_madds() == 2 * (n - 1) + n


def test_the_lists_of_the_plan_are_an_lu_of_the_permuted_pattern():
    """Every update target exists (no fill is missed), in the states' own numbering."""
    rng = np.random.default_rng(3)
    n = 25
    pat = sorted({(int(i), int(j)) for i, j in rng.integers(0, n, size=(60, 2))})
    P = sl.plan(n, pat)
    rank = {p: k for k, p in enumerate(P.order)}
    for k, p in enumerate(P.order):
        assert all(rank[i] > k for i, _ in P.lcol[k])
        assert all(rank[j] > k for j, _ in P.urow[k])
        for i, _ in P.lcol[k]:
            for j, _ in P.urow[k]:
                assert (i, j) in P.pos
    assert set(pat) <= set(P.pos)


# ---- the generated C ---------------------------------------------------------------------------
def _compile(tmp_path, P, ncol, nominal):
    src = tmp_path / "slu.c"
    src.write_text("#include <math.h>\n#include <string.h>\n#include \"hm_model.h\"\n"
                   + sl.c_source(P, ncol, nominal)
                   + "\nint slu_factor(const double *J, double fac, double *LU)"
                     " { return hm_slu->factor(J, fac, LU); }\n"
                     "void slu_solve(const double *LU, double *b) { hm_slu->solve(LU, b); }\n")
    lib = tmp_path / "slu.so"
    subprocess.run([*find_compiler(), "-std=c99", "-O2", "-fPIC", "-shared", "-I",
                    str(RUNTIME_DIR), str(src), "-o", str(lib), "-lm"], check=True)
    dll = ctypes.CDLL(str(lib))
    dbl = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    dll.slu_factor.argtypes, dll.slu_factor.restype = [dbl, ctypes.c_double, dbl], ctypes.c_int
    dll.slu_solve.argtypes, dll.slu_solve.restype = [dbl, dbl], None
    return dll


@pytest.fixture(scope="module")
def rig4():
    """The 4-actuator rig compiled, and its ModelInfo with the sparse LU chosen by the rule."""
    model = build_multi_rig(4).compile()
    return model, generate(model)


def _rig_pattern(model, info):
    return sl.state_pattern(info.states, info.derivatives, info.dependencies)


@pytest.mark.parametrize("which", ["rig", "random"])
def test_generated_factor_and_solve_agree_with_numpy(tmp_path, rig4, which):
    """Random values on the rig's pattern of df/dx (and on a random pattern), E = fac I - J
    with fac of the size 1/(gamma h) takes at h ~ 1e-5 s against J of that size: the generated
    LU solves E x = b as numpy does, to round-off."""
    rng = np.random.default_rng(17)
    if which == "rig":
        model, info = rig4
        n, pat = len(model.states), _rig_pattern(*rig4)
    else:
        n = 30
        pat = sorted({(int(i), int(j)) for i, j in rng.integers(0, n, size=(120, 2))})
    P = sl.plan(n, pat)
    ncol = n + 3                    # a row stride as hm_jacobian's (inputs and time after)
    nominal = 10.0 ** rng.uniform(-3, 3, n)
    dll = _compile(tmp_path, P, ncol, nominal)
    for trial in range(5):
        J = np.zeros((n, ncol))
        for i, j in pat:            # scaled as the states: J_ij ~ w_i / w_j
            J[i, j] = rng.normal() * 1e4 * nominal[i] / nominal[j]
        fac = 4e5
        E = fac * np.eye(n) - J[:, :n]
        LU = np.zeros(max(P.nnz, 1))
        assert dll.slu_factor(np.ascontiguousarray(J.ravel()), fac, LU) == 0
        for _ in range(3):
            b = rng.normal(size=n) * nominal
            x = b.copy()
            dll.slu_solve(LU, x)
            ref = np.linalg.solve(E, b)
            np.testing.assert_allclose(x, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


def test_a_zero_or_small_pivot_or_nan_fails_the_factorisation(tmp_path):
    """E = fac I - J with E_00 = 0 exactly (J_00 = fac), with a pivot far below TAU times its
    row, and with a NaN: the factorisation reports failure (the runtime then factors densely),
    where a pivot just above the threshold is accepted."""
    n = 3
    pat = [(0, 0), (0, 1), (1, 0), (1, 2), (2, 1)]
    P = sl.plan(n, pat, order=[0, 1, 2])
    dll = _compile(tmp_path, P, n, [1.0] * n)
    LU = np.zeros(P.nnz)
    fac = 2.0

    def J(j00, j01=1.0):
        m = np.zeros((n, n))
        m[0, 0], m[0, 1], m[1, 0], m[1, 2], m[2, 1] = j00, j01, 0.5, 0.3, 0.2
        return np.ascontiguousarray(m.ravel())

    assert dll.slu_factor(J(fac), fac, LU) == 1                 # zero pivot
    # |E_00| = 1e-3 against |E_01| = 1: below TAU = 0.1
    assert dll.slu_factor(J(fac - 1e-3), fac, LU) == 1
    assert dll.slu_factor(J(fac - 0.2), fac, LU) == 0           # 0.2 > TAU * 1
    assert dll.slu_factor(J(fac - 0.2, np.nan), fac, LU) == 1   # NaN in the row
    assert dll.slu_factor(J(np.inf), fac, LU) == 1              # non-finite pivot


# ---- the choice ----------------------------------------------------------------------------
@pytest.mark.parametrize("friction", [True, False])
def test_the_demonstration_rig_keeps_the_dense_lu_and_its_model_c(friction):
    """By the rule of use_sparse (the saving is smaller than the model's own work per step):
    model.c is the one generated with sparse_lu=False, byte for byte, so the FMU's results are
    those of the dense runtime."""
    model = build_rig("updated", friction=friction).compile()
    info = generate(model)
    assert not info.sparse_lu
    assert "hm_slu" not in info.model_c
    assert info.model_c == generate(model, sparse_lu=False).model_c
    P = sl.plan(len(model.states), sl.state_pattern(info.states, info.derivatives,
                                                   info.dependencies))
    assert sl.use_sparse(P) and not sl.use_sparse(P, sl.model_work(model))


def test_the_multi_actuator_rig_chooses_the_sparse_lu(rig4):
    model, info = rig4
    assert info.sparse_lu and "const hm_sparse_lu *const hm_slu = &hm_slu_ops;" in info.model_c
    P = sl.plan(len(model.states), _rig_pattern(*rig4))
    assert P.sparse_cost() < 0.2 * P.dense_cost()
    # minimum degree against the alternatives, measured (the module docstring's claim)
    rep = sl.fill_report(len(model.states), _rig_pattern(*rig4))
    assert rep["minimum degree"]["fill"] < rep["reverse Cuthill-McKee"]["fill"] / 4
    assert rep["minimum degree"]["fill"] < rep["natural"]["fill"] / 4


def test_bad_sparse_lu_option():
    with pytest.raises(ValueError, match="sparse_lu"):
        hydromech.System("x").export_fmu("x.fmu", sparse_lu="yes")


# ---- through the FMU -----------------------------------------------------------------------
def _lu_stats(fmu, **kw):
    """simulate() on one host, and the instance's (sparse, fallback) factorisation counts."""
    with FmuHost(fmu, "CoSimulation", name="slu") as host:
        res = hydromech.simulate(fmu, host=host, **kw)
        inst = host.fmu
        out = [ctypes.c_long() for _ in range(2)]
        inst.dll.hm_get_lu_stats.argtypes = [ctypes.c_void_p] + [ctypes.POINTER(ctypes.c_long)] * 2
        inst.dll.hm_get_lu_stats(inst.component, *[ctypes.byref(x) for x in out])
    return res, out[0].value, out[1].value


def test_the_rig_with_the_sparse_lu_agrees_with_the_dense_one(tmp_path, rig4):
    """Same model, same steps: only the rounding of the linear solves differs, far below the
    integrator's tolerance rtol * |x|."""
    model, _ = rig4
    system = build_multi_rig(4)
    sparse = system.export_fmu(tmp_path / "sparse.fmu", compiled=model)
    dense = system.export_fmu(tmp_path / "dense.fmu", compiled=model, sparse_lu=False)
    t = np.arange(0.0, 0.3005, 1e-3)
    signals = {f"reference_{k}": (t, 0.5 * np.sin(2 * np.pi * (1 + 0.3 * k) * t))
               for k in range(1, 5)}
    names = [f"x_piston_{k}" for k in range(1, 5)] + [f"F_loadcell_{k}" for k in range(1, 5)]
    kw = dict(stop_time=0.3, input=signals, output_interval=1e-3, output=names)
    a, n_sparse, n_fallback = _lu_stats(sparse, **kw)
    b, n_sparse_d, n_fallback_d = _lu_stats(dense, **kw)
    assert n_sparse > 0 and n_fallback < n_sparse
    assert n_sparse_d == n_fallback_d == 0
    rtol = 1e-6                                    # solver.rtol, the default
    for name in names:
        np.testing.assert_allclose(a[name], b[name], rtol=0,
                                   atol=rtol * np.abs(b[name]).max(), err_msg=name)


def test_the_runtime_falls_back_to_the_dense_lu_when_a_pivot_fails(tmp_path):
    """A stiff spring (45 kHz) forced onto the sparse LU: the column of the position's pivot
    holds c/m = 8e10 1/s^2 (times w_s/w_v in the test's scaling) against 1/(gamma h) ~ 1e6 1/s
    on the diagonal, so the pivot test fails and the step is factored densely; the result
    agrees with the dense FMU's."""
    system = mass_spring_damper(m=1.0, c=8e10, d=4.0, x0=1e-3)
    model = system.compile()
    sparse = system.export_fmu(tmp_path / "sparse.fmu", compiled=model, sparse_lu=True)
    dense = system.export_fmu(tmp_path / "dense.fmu", compiled=model, sparse_lu=False)
    kw = dict(stop_time=2e-4, output_interval=1e-5)
    a, n_sparse, n_fallback = _lu_stats(sparse, **kw)
    b, _, _ = _lu_stats(dense, **kw)
    assert n_fallback > 0
    np.testing.assert_allclose(a["x"], b["x"], rtol=0, atol=1e-6 * np.abs(b["x"]).max())
