"""hm_jacobian for large models: forward mode with sparse tangent vectors and a table.

c_model's unrolled forward mode writes one C expression per (variable, column) pair, the chain
rule expanded symbolically.  Where many variables depend on many states, as in a modal
structure that couples N actuators through 2N modes, that expansion grows with the cube of the
model (every mode's force balance sums N attachment forces, each depending on all 4N modal
states), and sympy and the C compiler drown in it.

Here each variable v with a nonzero derivative gets a tangent vector T_v over the columns S_v it
structurally depends on (a sorted list known at build time), stored contiguously in the
workspace W.  For ``v := f(s_1, ..., s_k)`` the generated code evaluates the partials
p_i = df/ds_i into P[] (plain expressions with common subexpressions shared, as in hm_eval),
and then a fixed table of accumulations

    T_v[pos_v(c)] += p_i * T_s_i[j]   for every column c = S_s_i[j]

one entry per run of columns contiguous in both vectors, is run by a ten-line loop.  The code
grows with the number of nonconstant partials, the table with the number of dependency edges
(times the runs of each), the run time with the number of nonzero products (the same products
the unrolled form multiplies).  Implicit blocks use the implicit function theorem on all their
columns at once, as the unrolled form does.
"""
from __future__ import annotations


from ..compiler.flat import partials as _term_partials
from ..core.errors import ModelError
from ..core.variables import der, time

#: first lines of hm_jacobian and of each of its parts: tangents, then partials, in ctx->work
PROLOGUE = "    double *W = ctx->work, *P = ctx->work + @TANGENTS@; (void)W; (void)P;"

#: unrolled-product count above which generate() switches to this form
UNROLLED_LIMIT = 1000


def _partials(expr, symbols, partial):
    """{s: d expr/d s} for the symbols of ``symbols`` in expr, dropping exact zeros."""
    try:
        out = _term_partials(expr, symbols)
    except ModelError:          # a table slope that c_model's _partial knows how to freeze
        # by name, as partials() does: the order numbers the P[] entries of the table
        out = {s: partial(expr, s) for s in sorted(expr.free_symbols & set(symbols), key=str)}
    return {s: p for s, p in out.items() if p != 0}


def used_blocks(model) -> list[bool]:
    """Which blocks feed a row of the Jacobian (a derivative or an output): only those are
    differentiated, by either form of hm_jacobian."""
    needed = {der(x) for x in model.states} | set(model.outputs)
    for a, e in model.aliases.items():
        if a in needed:
            needed |= e.free_symbols
    used = [False] * len(model.blocks)
    for i in range(len(model.blocks) - 1, -1, -1):
        b = model.blocks[i]
        if needed & set(b.unknowns):
            used[i] = True
            for r in b.residuals:
                needed |= r.free_symbols
    return used


def unrolled_size(model) -> int:
    """Number of chain-rule products c_model's unrolled hm_jacobian would build: for each
    dependency s of each differentiated variable, the columns s depends on (bit sets, no
    sympy), so generate() can choose the form before doing any symbolic work."""
    nx, nu = len(model.states), len(model.inputs)
    cols = {x: 1 << i for i, x in enumerate(model.states)}
    cols.update({u: 1 << (nx + j) for j, u in enumerate(model.inputs)})
    tbit = 1 << (nx + nu)
    used = used_blocks(model)
    size = 0
    for i, b in enumerate(model.blocks):
        if not used[i]:
            continue
        own = set(b.unknowns)
        mask = 0
        for r in ([b.solution] if b.explicit else b.residuals):
            for s in r.free_symbols - own:
                m = tbit if s is time else cols.get(s, 0)
                size += m.bit_count()
                mask |= m
        for v in b.unknowns:
            cols[v] = mask
        if not b.explicit:
            size += len(b.unknowns) * mask.bit_count()
    for a, e in model.aliases.items():
        if a in set(model.outputs):
            size += sum(cols.get(s, 0).bit_count() for s in e.free_symbols)
    return size


def _runs(src_cols, dst_pos):
    """(j_src, j_dst, length) runs in which the columns src_cols[j] sit contiguously in both
    the source vector and the destination (positions dst_pos[c])."""
    runs = []
    for j, c in enumerate(src_cols):
        d = dst_pos[c]
        if runs and runs[-1][0] + runs[-1][2] == j and runs[-1][1] + runs[-1][2] == d:
            runs[-1][2] += 1
        else:
            runs.append([j, d, 1])
    return runs


_SCRATCH = 1 << 40       # provisional base of an implicit block's B in the table


class _Tape:
    """The accumulations as data: entry e adds coef_e * W[src_e + j] to W[dst_e + j * stride_e]
    for j < n_e (or coef_e to W[dst_e] when src_e < 0).  coef_e >= 0 indexes the partials P[]
    computed at run time, coef_e < 0 the constants K[-1 - coef_e].  A table compiles in no time
    where the same accumulations as statements keep an optimising compiler busy for minutes."""

    def __init__(self):
        self.src, self.dst, self.n, self.stride, self.coef = [], [], [], [], []
        self.consts, self._const_index = [], {}

    def __len__(self):
        return len(self.src)

    def coefficient(self, p):
        """Table index of a coefficient: ('P', k) -> k, a number -> -1 - its index in K."""
        if isinstance(p, tuple):
            return p[1]
        x = float(p)
        if x not in self._const_index:
            self._const_index[x] = len(self.consts)
            self.consts.append(x)
        return -1 - self._const_index[x]

    def add(self, coef, src, dst, n=1, stride=1):
        self.coef.append(self.coefficient(coef))
        self.src.append(src)
        self.dst.append(dst)
        self.n.append(n)
        self.stride.append(stride)


def _c_array(ctype, name, values, fmt=str):
    vals = [fmt(v) for v in values] or ["0"]
    rows = [", ".join(vals[i:i + 16]) for i in range(0, len(vals), 16)]
    return [f"static const {ctype} {name}[{len(vals)}] = {{", *[f"    {r}," for r in rows], "};"]


def vector_jacobian(model, lay, names, levels, emitter, partial):
    """hm_jacobian as partials + an accumulation table (see the module docstring).

    Returns (file-scope helper lines, body lines after PROLOGUE, the line indices after which
    the body may be split into functions, dependencies {row vr: [column vrs]}, work doubles).
    ``emitter``: c_model._Emitter (CSE'd assignments with the model's storage names);
    ``partial``: c_model._partial (d expr/d s, tables included)."""
    nx, nu = len(model.states), len(model.inputs)
    col = {x: i for i, x in enumerate(model.states)}
    col.update({u: nx + j for j, u in enumerate(model.inputs)})
    tcol = nx + nu
    ncols = nx + nu + 1
    em = emitter(names)
    tape = _Tape()
    # tangent of each differentiated variable: ('seed', column) or ('vec', offset, columns)
    T: dict = {s: ("seed", c) for s, c in col.items()}
    top = [0]                    # doubles of W used by tangent vectors
    n_p = [0]                    # partials P[] computed at run time
    cuts = []                    # the partials' code may be split after any level
    steps = []                   # after the partials: ('run', from, to) or ('implicit', ...)
    scratch = 1

    def cols_of(s):
        t = T.get(s)
        if t is None:
            return ()
        return (t[1],) if t[0] == "seed" else t[2]

    def new_vec(v, cols):
        T[v] = ("vec", top[0], tuple(cols))
        top[0] += len(cols)
        return T[v][1]

    def value(pairs, p):
        """A partial as a table coefficient: a number as it is, else P[k] computed at run time."""
        if p.is_number:
            return p
        k = n_p[0]
        n_p[0] += 1
        pairs.append((f"P[{k}]", p))
        return ("P", k)

    def accumulate(dst_off, dst_cols, terms, stride=1):
        """T_dst (at W[dst_off], columns dst_cols, positions scaled by stride) += p * T_s."""
        pos = {c: k for k, c in enumerate(dst_cols)}
        for s, p in terms:
            if s is time or T[s][0] == "seed":
                c = tcol if s is time else T[s][1]
                tape.add(p, -1, dst_off + pos[c] * stride)
                continue
            _, off, scols = T[s]
            for j0, d0, n in _runs(scols, pos):
                tape.add(p, off + j0, dst_off + d0 * stride, n, stride)

    def explicit(v, expr, pairs, pending):
        cand = {s for s in expr.free_symbols if s is time or s in T}
        parts = _partials(expr, cand, partial)
        if parts:
            cols = sorted({c for s in parts for c in ((tcol,) if s is time else cols_of(s))})
            pending.append((v, cols, [(s, value(pairs, p)) for s, p in parts.items()]))

    def flush(pending):
        for v, cols, terms in pending:
            accumulate(new_vec(v, cols), cols, terms)

    used = used_blocks(model)
    run_from = 0
    for lvl in sorted(set(levels)):
        idx = [i for i, l in enumerate(levels) if l == lvl and used[i]]
        pairs, pending, implicit = [], [], []
        for i in idx:
            b = model.blocks[i]
            if b.explicit:
                explicit(b.unknowns[0], b.solution, pairs, pending)
                continue
            own = set(b.unknowns)
            n = len(b.unknowns)
            parts = []
            for r in b.residuals:
                cand = {s for s in r.free_symbols - own if s is time or s in T}
                parts.append(_partials(r, cand, partial))
            cols = sorted({c for ps in parts for s in ps
                           for c in ((tcol,) if s is time else cols_of(s))})
            if not cols:
                continue
            a0 = n_p[0]            # dR/dU, row-major, as P[a0 ...]
            n_p[0] += n * n
            pairs += [(f"P[{a0 + a * n + j}]", partial(r, v))
                      for a, r in enumerate(b.residuals) for j, v in enumerate(b.unknowns)]
            terms = [[(s, value(pairs, p)) for s, p in ps.items()] for ps in parts]
            implicit.append((i, b, cols, a0, terms))
        em.assign(pairs)
        cuts.append(len(em.lines))
        flush(pending)
        for i, b, cols, a0, terms in implicit:
            n, m = len(b.unknowns), len(cols)
            scratch = max(scratch, n * n + n * m)
            steps.append(("run", run_from, len(tape)))
            b_from = len(tape)
            for a, row in enumerate(terms):    # B = dR/d(known), column-major, at the scratch
                accumulate(_SCRATCH + a, cols, row, stride=n)
            run_from = len(tape)
            offs = [new_vec(v, cols) for v in b.unknowns]
            steps.append(("implicit", i, n, m, a0, b_from, run_from, offs))
    pairs, pending = [], []
    outset = set(model.outputs)
    for a, e in model.aliases.items():     # outputs that are aliases are rows too
        if a in outset:
            explicit(a, e, pairs, pending)
    em.assign(pairs)
    cuts.append(len(em.lines))
    flush(pending)
    steps.append(("run", run_from, len(tape)))

    # the scratch (A, then B) sits after tangents and partials; B's table entries were
    # written relative to _SCRATCH: move them there
    scr = top[0] + n_p[0]
    for st in steps:
        if st[0] == "implicit":
            for e in range(st[5], st[6]):
                tape.dst[e] += scr + st[2] * st[2] - _SCRATCH

    rows = [der(x) for x in model.states] + list(model.outputs)
    deps, out_src, out_dst, out_n = {}, [], [], []
    for ri, v in enumerate(rows):
        t = T.get(v)
        deps[lay.vr[v]] = sorted(lay.vr[_known(model, c)] for c in cols_of(v) if c != tcol)
        if t is None:
            continue
        if t[0] == "seed":          # a derivative or output that is itself a state or input
            out_src.append(-1), out_dst.append(ri * ncols + t[1]), out_n.append(1)
            continue
        _, off, cols = t
        for j0, c0, n in _runs(cols, {c: c for c in range(ncols)}):
            out_src.append(off + j0), out_dst.append(ri * ncols + c0), out_n.append(n)

    helpers = [*_c_array("int", "hm_jt_src", tape.src), *_c_array("int", "hm_jt_dst", tape.dst),
               *_c_array("int", "hm_jt_n", tape.n), *_c_array("int", "hm_jt_stride", tape.stride),
               *_c_array("int", "hm_jt_coef", tape.coef),
               *_c_array("double", "hm_jt_k", tape.consts, repr),
               *_c_array("int", "hm_jo_src", out_src), *_c_array("int", "hm_jo_dst", out_dst),
               *_c_array("int", "hm_jo_n", out_n), "",
               "/* W[dst + j stride] += coef W[src + j] for the table entries from .. to */",
               "static void hm_jt_run(double *W, const double *P, int from, int to)", "{",
               "    int e, j;",
               "    for (e = from; e < to; ++e) {",
               "        const int c = hm_jt_coef[e], s = hm_jt_src[e], d = hm_jt_dst[e];",
               "        const double a = c >= 0 ? P[c] : hm_jt_k[-1 - c];",
               "        if (s < 0) { W[d] += a; continue; }",
               "        for (j = 0; j < hm_jt_n[e]; ++j) W[d + j * hm_jt_stride[e]] += a * W[s + j];",
               "    }", "}", ""]
    L = list(em.lines)
    L.append(f"    memset(W, 0, sizeof(double) * {max(top[0], 1)});")
    for st in steps:
        if st[0] == "run":
            if st[2] > st[1]:
                L.append(f"    hm_jt_run(W, P, {st[1]}, {st[2]});")
            continue
        _, i, n, m, a0, b_from, b_to, offs = st
        L += [f"    {{ /* implicit function theorem for block {i}: A dU = -B */",
              f"        double *A = W + {scr}, *B = A + {n * n}; int *piv = ctx->iwork, c;",
              f"        memset(B, 0, sizeof(double) * {n * m});",
              f"        hm_jt_run(W, P, {b_from}, {b_to});",
              f"        memcpy(A, P + {a0}, sizeof(double) * {n * n});",
              f'        if (hm_lu_factor({n}, A, piv)) {{ snprintf(ctx->msg, sizeof ctx->msg, '
              f'"t = %g: singular block Jacobian in hm_jacobian (block {i})", t); return HM_FAIL; }}',
              f"        for (c = 0; c < {m}; ++c) hm_lu_solve({n}, A, piv, B + c * {n});"]
        for j, off in enumerate(offs):
            L.append(f"        for (c = 0; c < {m}; ++c) W[{off} + c] = -B[c * {n} + {j}];")
        L.append("    }")
    L += [f"    memset(J, 0, sizeof(double) * {len(rows) * ncols});",
          f"    for (int e = 0; e < {len(out_src)}; ++e) {{",
          "        if (hm_jo_src[e] < 0) J[hm_jo_dst[e]] = 1.0;",
          "        else memcpy(J + hm_jo_dst[e], W + hm_jo_src[e], sizeof(double) * hm_jo_n[e]);",
          "    }"]
    prologue = PROLOGUE.replace("@TANGENTS@", str(top[0]))
    return helpers, prologue, L, cuts + em.cuts, deps, max(1, scr + scratch)


def _known(model, c):
    nx = len(model.states)
    return model.states[c] if c < nx else model.inputs[c - nx]
