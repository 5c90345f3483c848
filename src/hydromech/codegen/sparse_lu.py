"""A sparse LU of the integrator's iteration matrix, planned at build time.

Every Rodas4 step (fmu_export/runtime/solver.c) factors E = I/(gamma h) - df/dx and solves six
systems with it.  The runtime's dense LU costs about n^3/3 + 6 n^2 multiply-adds, which for a
model of many loosely coupled parts (N actuators on one modal structure: n = 10 N states)
dwarfs everything else in the step.  The structure of df/dx is known when the C is generated
(the Jacobian's dependencies), so the elimination can be planned once here:

1. a fill-reducing symmetric ordering, minimum degree on the graph of A + A^T
   (:func:`minimum_degree`; measured on the multi-actuator rig with :func:`fill_report`, at
   N = 16 it leaves 32 fill entries where reverse Cuthill-McKee, a bandwidth-reducing order,
   leaves 4768 and the natural order 4080);
2. the symbolic LU without pivoting in that order (:func:`plan`): static diagonal pivots,
   since the diagonal of E is always present (I/(gamma h) is added to it);
3. the multiply-add counts of the sparse and the dense factor + six solves, from which
   :func:`use_sparse` decides, per model;
4. C tables and two small loops that run the numeric factorisation and the solves
   (:func:`c_source`), emitted into model.c by c_model.generate.

Static pivots can be bad where E is not dominated by its diagonal (large h against a strong
coupling): the generated factorisation tests every pivot (threshold test, see ``TAU``) and
reports failure, and the runtime then factors that step's matrix with its dense partial
pivoting instead.
"""
from __future__ import annotations

from dataclasses import dataclass, field

#: Threshold of the pivot test: the pivot u_kk is accepted when
#:     |u_kk| > TAU * max( max_i>k |a_ik| w_k/w_i ,  max_j>k |a_kj| w_j/w_k )
#: over the active (updated) column and row k, in the units of the states scaled by their
#: nominals w (1/w_i E_ij w_j is the iteration matrix of the nondimensional states, a
#: similarity transform that leaves the pivots unchanged and makes the entries of one row or
#: column comparable: without it a pressure's row [Pa/s per m/s] dwarfs every velocity's).
#: This is threshold partial pivoting (Duff, Erisman & Reid, Direct Methods for Sparse
#: Matrices) applied to the static choice, with the usual threshold 0.1 (UMFPACK's default
#: pivot tolerance): every
#: scaled multiplier of L and every scaled ratio u_kj / u_kk of U is at most 1/TAU = 10 in
#: magnitude, so an entry grows by at most a factor 1 + 1/TAU per elimination step it takes
#: part in, against 2 for partial pivoting.  A zero, non-finite or rejected pivot fails the
#: factorisation; the runtime then uses the dense partial-pivoting LU for that step.
TAU = 0.1

#: The sparse LU is chosen when its multiply-adds are below this fraction of the dense ones:
#: each of its multiply-adds goes through an index table (an indirect load and store), where
#: the dense LU runs along contiguous columns the compiler vectorises; 1/2 is a conservative
#: charge for that difference.
SPARSE_FRACTION = 0.5


def minimum_degree(n: int, pattern) -> list[int]:
    """A minimum-degree elimination order of the symmetric graph of ``pattern`` + its
    transpose (``pattern``: (i, j) pairs, 0 <= i, j < n; the diagonal is ignored).

    Eliminates at each step the vertex of least degree in the current elimination graph (its
    neighbours become a clique: the fill), ties broken by the lowest index, so the order is
    deterministic.  Exact degrees, no quotient graph: the graphs here have at most a few
    thousand vertices and low fill, for which this is fast enough in Python."""
    adj = [set() for _ in range(n)]
    for i, j in pattern:
        if i != j:
            adj[i].add(j)
            adj[j].add(i)
    alive = set(range(n))
    order = []
    # buckets by degree would be faster; a linear scan is O(n^2), at most ~1 s for n = 2000
    while alive:
        v = min(alive, key=lambda u: (len(adj[u]), u))
        nb = adj[v]
        for a in nb:
            adj[a].discard(v)
            adj[a] |= nb - {a}
        alive.discard(v)
        adj[v] = set()
        order.append(v)
    return order


def reverse_cuthill_mckee(n: int, pattern) -> list[int]:
    """scipy's reverse Cuthill-McKee order of the same symmetric graph (for comparison in
    fill_report only: a bandwidth-reducing order, not a fill-reducing one)."""
    import numpy as np
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import reverse_cuthill_mckee as rcm
    rows = [i for i, j in pattern] + [j for i, j in pattern] + list(range(n))
    cols = [j for i, j in pattern] + [i for i, j in pattern] + list(range(n))
    a = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    return [int(k) for k in rcm(a, symmetric_mode=True)]


@dataclass
class Plan:
    """The symbolic LU of E = fac I - J with pivots in ``order`` (state indices).

    LU values live in one array of ``nnz`` doubles; ``pos[(i, j)]`` is the slot of entry
    (i, j) (state indices, i.e. the original numbering: the permutation is implicit in the
    tables, so no vector is ever permuted).  Per pivot step k (pivot state p = order[k]):
    ``lcol[k]`` = [(i, slot)] of L below the pivot, ``urow[k]`` = [(j, slot)] of U right of it,
    ``ucol[k]`` = [(i, slot)] of U above it (for the backward solve by columns)."""
    n: int
    order: list[int]
    jac_entries: list[tuple[int, int]]          # structural nonzeros of J (i, j), i != j or not
    pos: dict = field(default_factory=dict)
    lcol: list = field(default_factory=list)
    urow: list = field(default_factory=list)
    ucol: list = field(default_factory=list)

    @property
    def nnz(self) -> int:
        return len(self.pos)

    @property
    def fill(self) -> int:
        """Entries of L + U that are not entries of E (E: J's pattern plus the diagonal)."""
        e = set(self.jac_entries) | {(i, i) for i in range(self.n)}
        return self.nnz - len(e)

    def factor_madds(self) -> int:
        """Multiply-adds of the numeric factorisation: the scaling of L's columns and the
        rank-one updates (one per pair of an L entry and a U entry of the same pivot)."""
        return sum(len(l) * (1 + len(u)) for l, u in zip(self.lcol, self.urow)) + self.n

    def solve_madds(self) -> int:
        """Multiply-adds of one forward and backward substitution."""
        return sum(len(l) + len(u) for l, u in zip(self.lcol, self.ucol)) + self.n

    def sparse_cost(self) -> int:
        """Multiply-adds of one Rodas4 step's linear algebra, sparse: building E (one per
        entry), the factorisation and six solves."""
        return len(self.jac_entries) + self.n + self.factor_madds() + 6 * self.solve_madds()

    def dense_cost(self) -> int:
        """The same for the runtime's dense LU: n^2 to build E, n^3/3 to factor, n^2 per
        solve (multiply-adds, lower-order terms dropped)."""
        n = self.n
        return n * n + n ** 3 // 3 + 6 * n * n


def plan(n: int, jac_entries, order: list[int] | None = None) -> Plan:
    """The symbolic LU of E = fac I - J for the structural nonzeros ``jac_entries`` ((i, j)
    pairs of state indices) of J, pivots on the diagonal in ``order`` (default: minimum
    degree).  Exact unsymmetric fill: eliminating pivot p adds (i, j) for every i below p in
    its column and j right of it in its row."""
    jac_entries = sorted(set(jac_entries))
    if order is None:
        order = minimum_degree(n, jac_entries)
    if sorted(order) != list(range(n)):
        raise ValueError("order must be a permutation of range(n)")
    rank = {p: k for k, p in enumerate(order)}
    # active structure, by rows and columns, of the not yet eliminated part
    rows = [set() for _ in range(n)]
    cols = [set() for _ in range(n)]
    for i, j in jac_entries:
        rows[i].add(j)
        cols[j].add(i)
    for i in range(n):
        rows[i].add(i)
        cols[i].add(i)
    P = Plan(n=n, order=list(order), jac_entries=jac_entries)
    below_of, right_of = [], []
    for k, p in enumerate(order):
        below = sorted((i for i in cols[p] if rank[i] > k), key=rank.__getitem__)
        right = sorted((j for j in rows[p] if rank[j] > k), key=rank.__getitem__)
        below_of.append(below)
        right_of.append(right)
        for i in below:                       # the fill of this pivot's rank-one update
            for j in right:
                rows[i].add(j)
                cols[j].add(i)
    # slots by columns in pivot order, each column's rows in pivot order: the L part of a
    # column (below its diagonal) and its U part (above) are contiguous, and so is, in the
    # dense trailing part of a factorisation, the column an update writes (runs, c_source)
    col_rows = [[] for _ in range(n)]
    for k, p in enumerate(order):
        col_rows[k].append(p)
        for i in below_of[k]:
            col_rows[k].append(i)
        for j in right_of[k]:
            col_rows[rank[j]].append(p)
    slot = P.pos
    for k in range(n):
        for i in sorted(col_rows[k], key=rank.__getitem__):
            slot[(i, order[k])] = len(slot)
    P.lcol = [[(i, slot[(i, p)]) for i in below_of[k]] for k, p in enumerate(order)]
    P.urow = [[(j, slot[(p, j)]) for j in right_of[k]] for k, p in enumerate(order)]
    # U by columns, for the backward substitution: u_ij with rank i < rank j
    P.ucol = [[(i, slot[(i, p)]) for i in sorted(col_rows[k], key=rank.__getitem__)
               if rank[i] < k] for k, p in enumerate(order)]
    return P


def update_runs(P: Plan, k: int, j: int) -> list[tuple[int, int, int]]:
    """The rank-one update of column j by pivot k as runs (a, slot, length): for a' < length,
    entry ``slot + a'`` -= L[k][a + a'] * u_kj, where L[k][a] is the a-th entry of lcol[k]
    (contiguous slots).  One run where column j holds every row of lcol[k] with nothing
    between them, as in a dense trailing block."""
    runs = []
    for a, (i, _) in enumerate(P.lcol[k]):
        d = P.pos[(i, j)]
        if runs and runs[-1][1] + runs[-1][2] == d:
            runs[-1][2] += 1
        else:
            runs.append([a, d, 1])
    return [tuple(r) for r in runs]


def _ops(expr) -> int:
    """Arithmetic operations of an expression tree, shared subtrees counted each time: a node
    of k arguments is k - 1 operations (a sum, a product), a function of one is one.  Cheaper
    than sympy's count_ops by far, and as good a measure for comparing with a matrix's
    multiply-adds."""
    n, stack = 0, [expr]
    while stack:
        a = stack.pop().args
        if a:
            n += max(1, len(a) - 1)
            stack.extend(a)
    return n


def model_work(model, limit: float = float("inf")) -> int:
    """The model's own arithmetic in one Rodas4 step, in operations: six hm_eval (the
    operations of every block's equations, :func:`_ops`, a Newton block's counted once) and
    one hm_jacobian (its chain-rule products, sparse_jacobian.unrolled_size).  The count stops
    once it exceeds ``limit`` (all use_sparse needs to know)."""
    from .sparse_jacobian import unrolled_size
    work = unrolled_size(model)
    for b in model.blocks:
        if work > limit:
            break
        for r in ([b.solution] if b.explicit else b.residuals):
            work += 6 * _ops(r)
    return work


def use_sparse(P: Plan, work: int | None = None) -> bool:
    """Whether the model gets the sparse LU, from the multiply-add counts of one Rodas4 step
    (Plan.sparse_cost, Plan.dense_cost), both conditions model-derived:

    - the sparse LU costs less than SPARSE_FRACTION of the dense one (its indirect addressing
      charged), and
    - the multiply-adds it saves exceed ``work``, the model's own operations per step
      (:func:`model_work`; None: not tested).  Below that the linear algebra is not what a
      step costs, and the dense LU with partial pivoting, the reference path that needs no
      pivot test and no fallback, is kept: the demonstration rig (14 states: 798 against 2286
      multiply-adds, a saving of 1488 against 2828 operations of its evaluations) stays
      dense and its results bit-identical to the dense runtime's, while the multi-actuator
      rig is sparse from N = 2 (a saving of 4222 against 3978)."""
    sparse, dense = P.sparse_cost(), P.dense_cost()
    if not sparse < SPARSE_FRACTION * dense:
        return False
    return work is None or dense - sparse > work


def state_pattern(states_vr, ders_vr, dependencies) -> list[tuple[int, int]]:
    """The structural nonzeros (i, j) of df/dx over the states, from the ModelInfo's
    dependencies {derivative vr: [state and input vrs]} (exactly the entries hm_jacobian
    writes; a derivative without a key depends on every state)."""
    col = {vr: j for j, vr in enumerate(states_vr)}
    out = []
    for i, dvr in enumerate(ders_vr):
        if dvr not in dependencies:
            out += [(i, j) for j in range(len(states_vr))]
            continue
        out += [(i, col[v]) for v in dependencies[dvr] if v in col]
    return sorted(set(out))


def fill_report(n: int, jac_entries) -> dict:
    """Entries of L + U and multiply-adds of the factorisation under minimum degree, reverse
    Cuthill-McKee and the natural order (the measurement behind the choice of ordering)."""
    out = {}
    for name, order in (("minimum degree", minimum_degree(n, jac_entries)),
                        ("reverse Cuthill-McKee", reverse_cuthill_mckee(n, jac_entries)),
                        ("natural", list(range(n)))):
        P = plan(n, jac_entries, order)
        out[name] = dict(nnz=P.nnz, fill=P.fill, factor=P.factor_madds(),
                         step=P.sparse_cost())
    out["dense"] = dict(nnz=n * n, step=plan(n, jac_entries, list(range(n))).dense_cost())
    return out


def _c_double(x) -> str:
    return repr(float(x))


def _arr(ctype, name, vals, fmt=str):
    vals = [fmt(v) for v in vals] or ["0"]
    rows = [", ".join(vals[i:i + 16]) for i in range(0, len(vals), 16)]
    return [f"static const {ctype} {name}[{len(vals)}] = {{", *[f"    {r}," for r in rows], "};"]


def c_source(P: Plan, ncol: int, nominal) -> str:
    """C of the numeric factorisation and solve for plan ``P``: tables and two loops, and the
    hm_sparse_lu descriptor ``hm_slu`` the runtime looks for (hm_model.h).

    ``ncol``: the row stride of the dense Jacobian hm_jacobian fills (states + inputs + 1);
    ``nominal``: the states' nominal magnitudes w (the scaling of the pivot test, TAU).
    Slots are by columns (plan): the L part of pivot k's column follows its diagonal, the U
    part precedes it, so only rows, U rows and the updates' runs need tables."""
    n = P.n
    jsrc = [i * ncol + j for i, j in P.jac_entries]
    jdst = [P.pos[(i, j)] for i, j in P.jac_entries]
    diag = [P.pos[(p, p)] for p in P.order]
    lp, li, lw = [0], [], []
    up, uv, uw, rp = [0], [], [], [0]
    ra, rd, rn = [], [], []
    cp, ci = [0], []
    for k, p in enumerate(P.order):
        for a, (i, s) in enumerate(P.lcol[k]):
            assert s == diag[k] + 1 + a
            li.append(i), lw.append(nominal[p] / nominal[i])
        lp.append(len(li))
        for j, s in P.urow[k]:
            uv.append(s), uw.append(nominal[j] / nominal[p])
            for a, d, m in update_runs(P, k, j):
                ra.append(a), rd.append(d), rn.append(m)
            rp.append(len(ra))
        up.append(len(uv))
        m = len(P.ucol[k])
        for a, (i, s) in enumerate(P.ucol[k]):
            assert s == diag[k] - m + a
            ci.append(i)
        cp.append(len(ci))
    L = [f"/* Sparse LU of the iteration matrix E = fac I - df/dx (codegen/sparse_lu.py): "
         f"{n} states, {P.nnz} entries of L + U ({P.fill} fill), {P.factor_madds()} "
         f"multiply-adds to factor in {len(ra)} runs, {P.solve_madds()} per solve; pivots on "
         f"the diagonal in a minimum-degree order. */",
         f"#define HM_SLU_TAU {TAU!r}",
         *_arr("int", "hm_slu_jsrc", jsrc), *_arr("int", "hm_slu_jdst", jdst),
         *_arr("int", "hm_slu_piv", P.order), *_arr("int", "hm_slu_diag", diag),
         *_arr("int", "hm_slu_lp", lp), *_arr("int", "hm_slu_li", li),
         *_arr("double", "hm_slu_lw", lw, _c_double),
         *_arr("int", "hm_slu_up", up), *_arr("int", "hm_slu_uv", uv),
         *_arr("double", "hm_slu_uw", uw, _c_double), *_arr("int", "hm_slu_rp", rp),
         *_arr("int", "hm_slu_ra", ra), *_arr("int", "hm_slu_rd", rd),
         *_arr("int", "hm_slu_rn", rn),
         *_arr("int", "hm_slu_cp", cp), *_arr("int", "hm_slu_ci", ci), "",
         "/* LU = the factors of fac I - J (J: the dense Jacobian, row stride as generated), the",
         " * reciprocal pivots on the diagonal.  Returns 0, or 1 when a pivot fails the threshold",
         " * test of sparse_lu.TAU: pivot k is accepted when |u_kk| > TAU max(|a_ik| w_k/w_i,",
         " * |a_kj| w_j/w_k) over its active column and row (w: the states' nominals, so that the",
         " * entries compared have one unit, 1/s), which bounds every scaled multiplier by 1/TAU",
         " * (threshold partial pivoting); a zero or non-finite pivot, or a NaN in its row or",
         " * column, fails too.  The caller then factors E densely with partial pivoting. */",
         "static int hm_slu_factor(const double *J, double fac, double *LU)",
         "{",
         "    int e, k, a, b, r, q;",
         f"    memset(LU, 0, sizeof(double) * {max(P.nnz, 1)});",
         f"    for (e = 0; e < {len(jsrc)}; ++e) LU[hm_slu_jdst[e]] = -J[hm_slu_jsrc[e]];",
         f"    for (k = 0; k < {n}; ++k) {{",
         "        double *Lk = LU + hm_slu_diag[k] + 1;     /* column k below the pivot */",
         "        const int nl = hm_slu_lp[k + 1] - hm_slu_lp[k];",
         "        const double *lw = hm_slu_lw + hm_slu_lp[k];",
         "        double p = LU[hm_slu_diag[k]] + fac, amax = 0.0, d;",
         "        for (a = 0; a < nl; ++a) { const double v = fabs(Lk[a]) * lw[a];"
         " if (!(v <= amax)) amax = v; }",
         "        for (b = hm_slu_up[k]; b < hm_slu_up[k + 1]; ++b) {",
         "            const double v = fabs(LU[hm_slu_uv[b]]) * hm_slu_uw[b];",
         "            if (!(v <= amax)) amax = v;",
         "        }",
         "        /* NaN in amax or p fails the comparison; p = 0 fails it too */",
         "        if (!(fabs(p) > HM_SLU_TAU * amax) || !isfinite(p)) return 1;",
         "        d = 1.0 / p;",
         "        LU[hm_slu_diag[k]] = d;",
         "        for (a = 0; a < nl; ++a) Lk[a] *= d;",
         "        for (b = hm_slu_up[k]; b < hm_slu_up[k + 1]; ++b) {",
         "            const double u = LU[hm_slu_uv[b]];",
         "            if (u == 0.0) continue;",
         "            for (r = hm_slu_rp[b]; r < hm_slu_rp[b + 1]; ++r) {",
         "                double *dst = LU + hm_slu_rd[r];",
         "                const double *src = Lk + hm_slu_ra[r];",
         "                for (q = 0; q < hm_slu_rn[r]; ++q) dst[q] -= src[q] * u;",
         "            }",
         "        }",
         "    }",
         "    return 0;",
         "}",
         "",
         "/* b := E^-1 b with the factors of hm_slu_factor, in the states' own numbering */",
         "static void hm_slu_solve(const double *LU, double *b)",
         "{",
         "    int k, a;",
         f"    for (k = 0; k < {n}; ++k) {{          /* L y = b, L unit lower */",
         "        const double x = b[hm_slu_piv[k]], *Lk = LU + hm_slu_diag[k] + 1;",
         "        const int *li = hm_slu_li + hm_slu_lp[k], nl = hm_slu_lp[k + 1] - hm_slu_lp[k];",
         "        if (x != 0.0)",
         "            for (a = 0; a < nl; ++a) b[li[a]] -= Lk[a] * x;",
         "    }",
         f"    for (k = {n - 1}; k >= 0; --k) {{     /* U x = y, 1/U_kk on the diagonal */",
         "        const double x = (b[hm_slu_piv[k]] *= LU[hm_slu_diag[k]]);",
         "        const int nu = hm_slu_cp[k + 1] - hm_slu_cp[k], *ci = hm_slu_ci + hm_slu_cp[k];",
         "        const double *Uk = LU + hm_slu_diag[k] - nu;   /* column k above the pivot */",
         "        if (x != 0.0)",
         "            for (a = 0; a < nu; ++a) b[ci[a]] -= Uk[a] * x;",
         "    }",
         "}",
         "",
         f"static const hm_sparse_lu hm_slu_ops = {{{P.nnz}, {len(jsrc)}, hm_slu_jsrc, "
         "hm_slu_factor, hm_slu_solve};",
         "const hm_sparse_lu *const hm_slu = &hm_slu_ops;",
         ""]
    return "\n".join(L)
