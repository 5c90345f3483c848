"""CompiledModel -> model.c (the contract of fmu_export/runtime/hm_model.h) and ModelInfo.

The generated file holds plain functions over the value array r[]: hm_eval (the blocks in
order, explicit ones as common-subexpression-eliminated assignments, implicit ones as Newton
loops), hm_event_indicators, and hm_jacobian (forward-mode differentiation along the same block
sequence, so its cost grows with the model's size, never with the depth of substitution).
No simplify() is called: the expressions are printed as the compiler left them.
"""
from __future__ import annotations

import functools
import hashlib
import math
import uuid
from dataclasses import dataclass, field

import sympy as sp
from sympy.simplify.cse_main import tree_cse

from ..compiler.model import CompiledModel
from ..core.errors import ModelError
from ..core.functions import Table, TableDerivative, table_data
from ..core.variables import ParamInfo, VarInfo, der, is_der, time
from ..fmu_export.model_info import ModelInfo, ScalarVariable
from .printer import ModelPrinter
from .tables import table_c, tables_used

RTOL = sp.Symbol("solver.rtol", real=True)
DEFAULT_RTOL = 1e-6
#: the Co-Simulation solver's real-time settings (runtime/solver.c), found by name at run time
MAX_STEP = sp.Symbol("solver.max_step", real=True)
FIXED_STEP = sp.Symbol("solver.fixed_step", real=True)
#: the solver's own parameters, in layout order: symbol -> (start, min, max, unit, description)
SOLVER_PARAMS = {
    RTOL: (DEFAULT_RTOL, 1e-14, 1e-1, "", "relative tolerance of the embedded Co-Simulation "
           "solver"),
    MAX_STEP: (0.0, 0.0, None, "s", "largest step of the embedded Co-Simulation solver's "
               "adaptive steps (0: unlimited)"),
    FIXED_STEP: (0.0, 0.0, None, "s", "real-time mode of the embedded Co-Simulation solver: "
                 "each fmi2DoStep takes ceil(h / fixed_step) equal Rodas4 steps without error "
                 "control, so its cost is bounded (0: off, adaptive steps)"),
}
NEWTON_MAX_ITER = 50


# sympy prints constants as the POSIX M_ macros, which strict C99 headers do not define
_MATH_CONSTANTS = [f"#ifndef {n}\n#define {n} {v!r}\n#endif" for n, v in {
    "M_E": math.e, "M_LOG2E": math.log2(math.e), "M_LOG10E": math.log10(math.e),
    "M_LN2": math.log(2), "M_LN10": math.log(10), "M_PI": math.pi, "M_PI_2": math.pi / 2,
    "M_PI_4": math.pi / 4, "M_1_PI": 1 / math.pi, "M_2_PI": 2 / math.pi,
    "M_2_SQRTPI": 2 / math.sqrt(math.pi), "M_SQRT2": math.sqrt(2),
    "M_SQRT1_2": math.sqrt(0.5)}.items()]


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_double(x: float) -> str:
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    return repr(float(x))


def fmi_name(name: str) -> str:
    """The FMI 2.0 structured name of a variable: a repeated derivative der(der(x)), which index
    reduction makes, is written der(x,2) - the only form the naming convention allows."""
    base, n = name, 0
    while base.startswith("der(") and base.endswith(")"):
        base, n = base[4:-1], n + 1
    return name if n < 2 else f"der({base},{n})"


@dataclass
class Layout:
    """Where every real lives in r[]; a positive alias (a = b) has no slot of its own but
    b's: alias_of[a] = b, and vr[a] = vr[b] (FMI 2.0 alias variables share a value
    reference, section 2.2.7)."""
    order: list[sp.Symbol] = field(default_factory=list)
    kind: dict[sp.Symbol, str] = field(default_factory=dict)
    vr: dict[sp.Symbol, int] = field(default_factory=dict)
    alias_of: dict[sp.Symbol, sp.Symbol] = field(default_factory=dict)

    def add(self, sym, kind):
        if sym in self.vr:
            return
        self.vr[sym] = len(self.order)
        self.order.append(sym)
        self.kind[sym] = kind


def layout(model: CompiledModel) -> Layout:
    lay = Layout()
    for p in model.params:
        lay.add(p, "parameter")
    for sym in SOLVER_PARAMS:
        lay.add(sym, "parameter")
    for x in model.states:
        lay.add(x, "state")
    for x in model.states:
        lay.add(der(x), "derivative")
    for u in model.inputs:
        lay.add(u, "input")
    for y in model.outputs:
        lay.add(y, "output")
    for b in model.blocks:
        for v in b.unknowns:
            lay.add(v, "local")
    shared = positive_aliases(model, lay)
    for a in model.aliases:
        if a in shared:
            lay.alias_of[a] = shared[a]
            lay.vr[a] = lay.vr[shared[a]]
            lay.kind[a] = "alias"
        else:
            lay.add(a, "local")
    return lay


def positive_aliases(model: CompiledModel, lay: Layout) -> dict[sp.Symbol, sp.Symbol]:
    """alias -> the variable whose value reference it shares: every alias a = b (b itself
    resolved through such aliases) of a state, derivative, input, output or algebraic of the
    same unit.  Not shared, as FMI 2.0 aliases need one variability and at most one settable
    member: outputs (each keeps its own variable, listed in ModelStructure), aliases of a
    parameter or of time, negated aliases (a = -b) and any other expression."""
    out: dict[sp.Symbol, sp.Symbol] = {}

    def unit(sym):
        vi = model.var_info.get(sym)
        return vi.unit if vi else ""

    outputs = set(model.outputs)
    for a, e in model.aliases.items():
        if a in outputs or a in lay.vr or not isinstance(e, sp.Symbol):
            continue
        target = out.get(e, e)          # aliases are in dependency order: e resolved already
        if target not in lay.vr or lay.kind[target] == "parameter":
            continue
        if (unit(a) or "") != (unit(target) or ""):
            continue
        out[a] = target
    return out


class _Emitter:
    """Accumulates C lines, with a printer whose name map grows with the temporaries."""

    def __init__(self, names, large=False, tables=None):
        self.names = dict(names)
        self.printer = ModelPrinter(self.names, tables)
        self.large = large
        self.cuts: list[int] = []   # line counts after which no temporary is live
        if large:                   # print sums in sympy's internal order: 3x faster
            self.printer._settings["order"] = "none"
        self.lines: list[str] = []
        self._n = 0

    def tmp(self, prefix="t"):
        self._n += 1
        s = sp.Symbol(f"_{prefix}{self._n}", real=True)
        self.names[s] = s.name
        return s

    def c(self, expr) -> str:
        return self.printer.doprint_expr(expr)

    #: longest list given to one sympy cse(): its search for common sums and products is
    #: quadratic in the list, and a large model's dependency level holds independent
    #: expressions of many components that share nothing worth finding
    CSE_BATCH = 200

    def assign(self, pairs, declare=False, indent="    "):
        """Emit ``target = expr`` for (target C string, expr) pairs, with one joint CSE (per
        batch of CSE_BATCH pairs)."""
        if not self.large:
            for k in range(0, len(pairs), self.CSE_BATCH):
                self._assign(pairs[k:k + self.CSE_BATCH], declare, indent)
            return
        # large models: smaller batches (by number of symbols too), so that hm_eval can be
        # split between them into functions a compiler digests quickly
        batch, weight = [], 0
        for tgt, e in pairs:
            batch.append((tgt, e))
            weight += 1 + len(getattr(e, "free_symbols", ()))
            if len(batch) >= self.CSE_BATCH // 4 or weight > 400:
                self._assign(batch, declare, indent)
                batch, weight = [], 0
                if not declare:
                    self.cuts.append(len(self.lines))
        self._assign(batch, declare, indent)
        if not declare:
            self.cuts.append(len(self.lines))

    def _assign(self, pairs, declare, indent):
        if not pairs:
            return
        exprs = [sp.sympify(e) for _, e in pairs]
        symbols = iter(self.tmp() for _ in iter(int, 1))
        if self.large:
            # repeated subtrees only: sympy's further search for sums and products sharing
            # some of their terms (opt_cse) costs more than the rest of code generation
            repl, reduced = tree_cse(exprs, symbols, {}, "none")
        else:
            repl, reduced = sp.cse(exprs, symbols=symbols, optimizations=None, order="none")
        for s, e in repl:
            self.lines.append(f"{indent}const double {s.name} = {self.c(e)};")
        for (tgt, _), e in zip(pairs, reduced):
            self.lines.append(f"{indent}{'const double ' if declare else ''}{tgt} = {self.c(e)};")


def _partial(expr, s):
    """d expr / d s for the Jacobian.  The slope of a linear or hold table is piecewise
    constant, so its own derivative is zero almost everywhere (exact between the points)."""
    try:
        return sp.diff(expr, s)
    except ModelError:
        # in a stable order (atoms() is a set): the Dummies are numbered as they are made
        frozen = {f: sp.Dummy() for f in sorted(expr.atoms(TableDerivative), key=str)
                  if table_data(int(f.args[0]))[2] != "cosine"}
        back = {d: f for f, d in frozen.items()}
        return sp.diff(expr.xreplace(frozen), s).xreplace(back)


class _DotTables:
    """Long constant-coefficient sums (a modal structure's coordinates, forces and their
    combinations) as tables: ``c_1 x_1 + ... + c_n x_n + rest`` becomes ``hm_dot(n, c, i, r) +
    rest`` with static arrays c (coefficients) and i (value references).  In large models
    these sums are most of hm_eval, and a table costs the C compiler nothing."""
    MIN_TERMS = 16

    def __init__(self, names, vr):
        self.names, self.vr = names, vr
        self.lines = ["/* sum of c[j] r[i[j]] over j < n */",
                      "static double hm_dot(int n, const double *c, const int *i, const double *r)",
                      "{", "    double s = 0.0;", "    int j;",
                      "    for (j = 0; j < n; ++j) s += c[j] * r[i[j]];", "    return s;", "}",
                      ""]
        self.n = 0

    def split(self, expr, em):
        if not isinstance(expr, sp.Add) or len(expr.args) < self.MIN_TERMS:
            return expr
        lin, rest = [], []
        for a in expr.args:
            c, x = a.as_coeff_Mul()
            if c.is_Number and x in self.vr:
                lin.append((float(c), self.vr[x]))
            else:
                rest.append(a)
        if len(lin) < self.MIN_TERMS:
            return expr
        k = self.n
        self.n += 1
        self.lines += [f"static const double hm_dc_{k}[] = {{{', '.join(repr(c) for c, _ in lin)}}};",
                       f"static const int hm_di_{k}[] = {{{', '.join(str(i) for _, i in lin)}}};"]
        sym = sp.Symbol(f"_dot{k}", real=True)
        em.names[sym] = f"hm_dot({len(lin)}, hm_dc_{k}, hm_di_{k}, r)"
        return sp.Add(sym, *rest)


def _levels(model, known):
    """Block index -> level such that a block depends only on blocks of lower level."""
    level = {s: 0 for s in known}
    out = []
    for b in model.blocks:
        own = set(b.unknowns)
        deps = set().union(*(r.free_symbols for r in b.residuals)) - own
        lvl = 1 + max((level.get(s, 0) for s in deps), default=0)
        for v in b.unknowns:
            level[v] = lvl
        out.append(lvl)
    return out


def _newton_block(em: _Emitter, b, lay, model, k):
    n = len(b.unknowns)
    vrs = [lay.vr[v] for v in b.unknowns]
    noms = [model.var_info[v].nominal if v in model.var_info else 1.0 for v in b.unknowns]
    what = ", ".join(str(v) for v in b.unknowns)
    origins = ", ".join(sorted(set(b.origins)))
    L = em.lines
    L.append(f"    {{ /* block {k}: {'linear' if b.linear else 'nonlinear'} in {what[:200]} */")
    L.append(f"        double *J = ctx->work, *F = ctx->work + {n * n}; int *piv = ctx->iwork;")
    L.append("        int it, done = 0;")
    L.append(f"        for (it = 0; it < {1 if b.linear else NEWTON_MAX_ITER}; ++it) {{")
    pairs = [(f"F[{i}]", r) for i, r in enumerate(b.residuals)]
    for i, r in enumerate(b.residuals):
        for j, v in enumerate(b.unknowns):
            pairs.append((f"J[{i * n + j}]", _partial(r, v)))
    em.assign(pairs, indent="            ")
    L.append(f"            if (hm_lu_factor({n}, J, piv)) {{")
    L.append(f'                snprintf(ctx->msg, sizeof ctx->msg, "t = %g: singular Jacobian solving '
             f'{_esc(what[:120])} from equations of {_esc(origins[:150])}", t);')
    L.append("                return HM_FAIL;")
    L.append("            }")
    L.append(f"            hm_lu_solve({n}, J, piv, F);")
    L.append("            done = 1;")
    for i, (vr, nom) in enumerate(zip(vrs, noms)):
        L.append(f"            r[{vr}] -= F[{i}];")
        L.append(f"            if (!(fabs(F[{i}]) <= 1e-10 * (fabs(r[{vr}]) + {_c_double(nom)}))) done = 0;")
    if b.linear:
        L.append("            done = 1;")
    L.append("            if (done) break;")
    L.append("        }")
    L.append("        if (!done) {")
    L.append(f'            snprintf(ctx->msg, sizeof ctx->msg, "t = %g: Newton iteration for '
             f'{_esc(what[:120])} did not converge (equations of {_esc(origins[:150])})", t);')
    L.append("            return HM_FAIL;")
    L.append("        }")
    for vr, v in zip(vrs, b.unknowns):
        L.append(f"        if (!isfinite(r[{vr}])) {{ snprintf(ctx->msg, sizeof ctx->msg, "
                 f'"t = %g: {_esc(str(v))} is not finite", t); return HM_FAIL; }}')
    L.append("    }")


def _esc(s):
    return s.replace("\\", "\\\\").replace('"', "'").replace("%", "%%")


def generate(model: CompiledModel, jacobian: str = "auto", sparse_lu="auto") -> ModelInfo:
    """Generate model.c and the FMU variable table for ``model``.

    jacobian: 'unrolled', 'vector' (sparse tangent vectors, for large models) or 'auto'
    (vector when the unrolled form would exceed sparse_jacobian.UNROLLED_LIMIT products).
    sparse_lu: the integrator's iteration matrix factored by a generated sparse LU
    (codegen/sparse_lu.py): 'auto' (when sparse_lu.use_sparse finds it cheaper), True
    (always, for a model with states) or False (never: the runtime's dense LU)."""
    if jacobian not in ("auto", "unrolled", "vector"):
        raise ValueError(f"jacobian must be 'auto', 'unrolled' or 'vector', not {jacobian!r}")
    if sparse_lu not in ("auto", True, False):
        raise ValueError(f"sparse_lu must be 'auto', True or False, not {sparse_lu!r}")
    lay = layout(model)
    names = {s: f"r[{lay.vr[s]}]" for s in (*lay.order, *lay.alias_of)}
    names[time] = "t"
    for k in range(len(model.indicators)):
        names[sp.Symbol(f"__mode_{k}", real=True)] = f"((double)modes[{k}])"
    known = set(model.params) | set(model.states) | set(model.inputs) | set(SOLVER_PARAMS)
    levels = _levels(model, known)
    # hm_jacobian: unrolled forward mode (one expression per nonzero entry) unless that
    # expansion would be huge; then sparse tangent vectors (codegen/sparse_jacobian.py), the
    # same derivatives as partials and a table.  Such large models also print faster.
    from . import sparse_jacobian as sj
    vector = jacobian == "vector" or (jacobian == "auto"
                                      and sj.unrolled_size(model) > sj.UNROLLED_LIMIT)
    # the tables the model uses, numbered in the C by first appearance (codegen/tables.py)
    table_nums = {k: i for i, k in enumerate(tables_used(
        [r for b in model.blocks for r in b.residuals]
        + list(model.aliases.values()) + list(model.indicators)))}
    emitter = functools.partial(_Emitter, large=vector, tables=table_nums)

    # ---- hm_eval -------------------------------------------------------------------------
    dots = _DotTables(names, lay.vr) if vector else None
    em = emitter(names)
    max_work = 1
    eval_cuts = []             # places where hm_eval may be split (no temporary crosses them)
    for lvl in sorted(set(levels)):
        idx = [i for i, l in enumerate(levels) if l == lvl]
        em.assign([(names[model.blocks[i].unknowns[0]],
                    dots.split(model.blocks[i].solution, em) if dots else model.blocks[i].solution)
                   for i in idx if model.blocks[i].explicit])
        eval_cuts.append(len(em.lines))
        for i in idx:
            b = model.blocks[i]
            if not b.explicit:
                _newton_block(em, b, lay, model, i)
                eval_cuts.append(len(em.lines))
                max_work = max(max_work, len(b.unknowns) ** 2 + 2 * len(b.unknowns))
    em.assign([(names[a], e) for a, e in model.aliases.items() if a not in lay.alias_of])
    limit = MAX_FUNCTION_CHARS if vector else None
    helpers, eval_body = _split_function(
        "hm_eval", "hm_ctx *ctx, double t, double *r, const int *modes", "ctx, t, r, modes",
        em.lines, eval_cuts + em.cuts, limit=limit)
    if dots and dots.n:
        helpers = dots.lines + helpers

    # ---- hm_event_indicators ------------------------------------------------------------
    em_z = emitter(names)
    em_z.assign([(f"z[{k}]", z) for k, z in enumerate(model.indicators)])

    # ---- hm_next_time_event -------------------------------------------------------------
    te_body = _time_events(model, emitter(names), table_nums)

    # ---- hm_jacobian: forward mode along the blocks ---------------------------------------
    if vector:
        tables, prologue, jac_lines, jac_cuts, deps, work_j = sj.vector_jacobian(
            model, lay, names, levels, emitter, _partial)
        # partials and tangents live in ctx->work, so the body splits at any dependency level
        more, jac_body = _split_function(
            "hm_jacobian", "hm_ctx *ctx, double t, const double *r, const int *modes, double *J",
            "ctx, t, r, modes, J", jac_lines, jac_cuts, prologue=[prologue], limit=limit)
        helpers += tables + more
    else:
        jac_body, deps, work_j = _jacobian(model, lay, names, levels, table_nums)
    max_work = max(max_work, work_j)

    info = _model_info(model, lay, deps)
    if vector:
        info.model_cflags = LARGE_MODEL_CFLAGS
    src = _render(model, lay, info, eval_body, em_z.lines, jac_body, max_work, table_nums, helpers,
                  te_body)
    slu = _sparse_lu(model, info, sparse_lu)
    if slu:
        # appended, so that a model keeping the dense LU has exactly the model.c it had
        src += "\n" + slu
        info.sparse_lu = True
    info.model_c = src
    digest = hashlib.sha1(src.encode()).hexdigest()
    info.guid = "{" + str(uuid.UUID(digest[:32])) + "}"
    info.model_c = src.replace("@GUID@", info.guid)
    return info


def _sparse_lu(model, info, mode) -> str:
    """The C of the iteration matrix's sparse LU (codegen/sparse_lu.py), or "" for the
    runtime's dense one: by sparse_lu.use_sparse when ``mode`` is 'auto'."""
    from . import sparse_lu as slu
    n = len(model.states)
    if mode is False or n == 0:
        return ""
    plan = slu.plan(n, slu.state_pattern(info.states, info.derivatives, info.dependencies))
    if mode == "auto":
        saving = plan.dense_cost() - plan.sparse_cost()
        if not slu.use_sparse(plan, slu.model_work(model, limit=saving)):
            return ""
    nominal = [model.var_info[x].nominal if x in model.var_info else 1.0 for x in model.states]
    return slu.c_source(plan, n + len(model.inputs) + 1, nominal)


def _time_events(model, em, tables) -> list[str]:
    """The body of hm_next_time_event: the events whose time is known in advance, as
    functions of the parameters (FMI 2.0 time events, nextEventTime): the zeros of event
    indicators a t + c(p) (a Step's t0: t - t0), and the breakpoints of linear and hold tables
    read at a t + b(p), a > 0 (TablePlayback: t - t0), where a value or a slope jumps.  Cosine
    tables are smooth and give none."""
    params = set(model.params) | set(SOLVER_PARAMS)
    lines, seen = [], set()

    def time_affine(x):
        """(a, b) with x = a t + b, a a nonzero number and b of parameters only, or None."""
        if time not in x.free_symbols or x.atoms(Table, TableDerivative) or x.has(sp.Piecewise):
            return None
        a = sp.diff(x, time)
        if not a.is_number or a == 0:
            return None
        b = sp.expand(x - a * time)
        return (a, b) if b.free_symbols <= params else None

    for z in model.indicators:
        ab = time_affine(sp.sympify(z))
        if ab is None:
            continue
        a, b = ab
        line = f"    te = {em.c(-b / a)}; if (te > t && te < best) best = te;"
        if line not in seen:
            seen.add(line)
            lines.append(line)
    exprs = [r for b in model.blocks for r in ([b.solution] if b.explicit else b.residuals)]
    exprs += [*model.aliases.values(), *model.indicators]
    uses = {}
    for e in exprs:
        for f in sorted(sp.sympify(e).atoms(Table), key=str):
            uses.setdefault(str(f), f)
    for f in uses.values():
        k, x = int(f.args[0]), f.args[1]
        xs, _, kind = table_data(k)
        ab = time_affine(x)
        if kind == "cosine" or len(xs) < 2 or ab is None or not ab[0] > 0 or k not in tables:
            continue
        a, b = ab
        n = tables[k]
        line = (f"    {{ const double b = {em.c(b)}; int i = hm_tseg_{n}({_c_double(float(a))} * t + b);"
                f" for (; i < {len(xs)}; ++i) {{ te = (hm_tx_{n}[i] - b) / {_c_double(float(a))};"
                " if (te > t) { if (te < best) best = te; break; } } }")
        if line not in seen:
            seen.add(line)
            lines.append(line)
    return lines


def _jacobian(model, lay, names, levels, tables):
    nx, nu = len(model.states), len(model.inputs)
    col = {x: i for i, x in enumerate(model.states)}
    col.update({u: nx + j for j, u in enumerate(model.inputs)})
    tcol = nx + nu
    D: dict = {s: {c: sp.Integer(1)} for s, c in col.items()}
    em = _Emitter(names, tables=tables)
    max_work = 1

    def chain(expr, own=()):
        """{column: d expr / d known} through the dependencies already in D."""
        out = {}
        # by name: the columns' order numbers the temporaries, and the order of the sums can
        # round differently; free_symbols is a set, ordered by PYTHONHASHSEED
        for s in sorted(expr.free_symbols, key=str):
            if s in own:
                continue
            if s is time:
                p = _partial(expr, time)
                if p != 0:
                    out[tcol] = out.get(tcol, 0) + p
                continue
            ds = D.get(s)
            if not ds:
                continue
            p = _partial(expr, s)
            if p == 0:
                continue
            for c, dv in ds.items():
                out[c] = out.get(c, 0) + p * dv
        return out

    def bind(v, entries, pairs):
        dv = {}
        for c, e in entries.items():
            if e == 0:
                continue
            if e.is_number or (isinstance(e, sp.Symbol)):
                dv[c] = e
            else:
                s = em.tmp("d")
                dv[c] = s
                pairs.append((s.name, e))
        D[v] = dv

    # only blocks that feed a row of the Jacobian (a derivative or an output) are differentiated
    from .sparse_jacobian import used_blocks
    used = used_blocks(model)
    for lvl in sorted(set(levels)):
        idx = [i for i, l in enumerate(levels) if l == lvl and used[i]]
        pairs = []
        for i in idx:
            b = model.blocks[i]
            if b.explicit:
                bind(b.unknowns[0], chain(b.solution), pairs)
        em.assign(pairs, declare=True)
        for i in idx:
            b = model.blocks[i]
            if b.explicit:
                continue
            n = len(b.unknowns)
            own = set(b.unknowns)
            rows = [chain(r, own) for r in b.residuals]
            cols = sorted(set().union(*rows)) if rows else []
            if not cols:
                for v in b.unknowns:
                    D[v] = {}
                continue
            m = len(cols)
            max_work = max(max_work, n * n + n * m + n)
            outs = {v: {c: em.tmp("d") for c in cols} for v in b.unknowns}
            em.lines.append("    double " + ", ".join(s.name for v in b.unknowns
                                                      for s in outs[v].values()) + ";")
            em.lines.append(f"    {{ /* implicit function theorem for block {i} */")
            em.lines.append(f"        double *A = ctx->work, *B = ctx->work + {n * n}; "
                            "int *piv = ctx->iwork;")
            p2 = [(f"A[{a * n + j}]", _partial(r, v)) for a, r in enumerate(b.residuals)
                  for j, v in enumerate(b.unknowns)]
            p2 += [(f"B[{ci * n + a}]", -rows[a].get(c, 0)) for ci, c in enumerate(cols)
                   for a in range(n)]
            em.assign(p2, indent="        ")
            em.lines.append(f'        if (hm_lu_factor({n}, A, piv)) {{ snprintf(ctx->msg, '
                            f'sizeof ctx->msg, "t = %g: singular block Jacobian in hm_jacobian '
                            f'(block {i})", t); return HM_FAIL; }}')
            em.lines.append(f"        for (int c = 0; c < {m}; ++c) hm_lu_solve({n}, A, piv, B + c * {n});")
            for j, v in enumerate(b.unknowns):
                for ci, c in enumerate(cols):
                    em.lines.append(f"        {outs[v][c].name} = B[{ci * n + j}];")
            em.lines.append("    }")
            # not every unknown of a block feeds a row; silence -Wunused for those
            em.lines.append("    " + " ".join(f"(void){s.name};" for v in b.unknowns
                                              for s in outs[v].values()))
            for v in b.unknowns:
                D[v] = dict(outs[v])
    pairs = []
    outset = set(model.outputs)
    for a, e in model.aliases.items():
        if a in outset:       # other aliases are never rows of the Jacobian
            bind(a, chain(e), pairs)
    em.assign(pairs, declare=True)

    ncols = nx + nu + 1
    rows = [der(x) for x in model.states] + list(model.outputs)
    final = []
    deps = {}
    for ri, v in enumerate(rows):
        for c, e in D.get(v, {}).items():
            final.append((f"J[{ri * ncols + c}]", e))
        deps[lay.vr[v]] = sorted(lay.vr[_known(model, c)] for c in D.get(v, {}) if c != tcol)
    em.lines.append(f"    memset(J, 0, sizeof(double) * {len(rows) * ncols});")
    em.assign(final)
    return em.lines, deps, max_work


def _known(model, c):
    nx = len(model.states)
    return model.states[c] if c < nx else model.inputs[c - nx]


def tunable_parameters(model: CompiledModel) -> set[sp.Symbol]:
    """The parameters exported tunable (FMI 2.0 variability="tunable": settable in Model
    Exchange's event mode and between Co-Simulation steps).  The generated code keeps every
    parameter symbolic and hm_eval evaluates all that depends on them (there are no
    calculated parameters to refresh), the runtime re-evaluates and iterates the event modes at
    the start of each step, so a parameter is tunable unless
      - its declaration says not (Param(tunable=False): the component used its value when it
        was built, e.g. to check it against another parameter),
      - index reduction differentiated an equation it appears in (CompiledModel.
        constraint_params: a lever ratio, a fixed position), where a jump would need an
        impulsive change of the states the FMU does not make,
      - or it appears in no equation of the compiled model (changing it would do nothing)."""
    used = set()
    for b in model.blocks:
        for r in ([b.solution] if b.explicit else b.residuals):
            used |= r.free_symbols
    for e in (*model.aliases.values(), *model.indicators):
        used |= sp.sympify(e).free_symbols
    return {p for p, info in model.params.items()
            if getattr(info, "tunable", True) and p in used
            and p not in model.constraint_params}


def _nominal(info: VarInfo) -> float | None:
    """A declared nominal of a calculated variable (an output's ``add_output(..., nominal=)``,
    a component variable's), or None for FMI's default 1.0, which need not be written, and
    for a derivative, whose metadata carries the nominal of its variable, not its own."""
    nom = info.nominal
    if nom is None or float(nom) == 1.0 or is_der(info.symbol):
        return None
    return float(nom)


def _model_info(model, lay, deps) -> ModelInfo:
    svars = []
    tunable = tunable_parameters(model)
    state_vr = {x: lay.vr[x] for x in model.states}
    for sym in lay.order:
        kind = lay.kind[sym]
        if sym in model.params:
            p: ParamInfo = model.params[sym]
            svars.append(ScalarVariable(sym.name, lay.vr[sym], "parameter",
                                        "tunable" if sym in tunable else "fixed", "exact",
                                        p.value, p.unit, p.description, p.min, p.max))
            continue
        if sym in SOLVER_PARAMS:
            # read by the embedded solver at the start of every fmi2DoStep
            start, lo, hi, unit, text = SOLVER_PARAMS[sym]
            svars.append(ScalarVariable(sym.name, lay.vr[sym], "parameter", "tunable", "exact",
                                        start, unit, text, lo, hi))
            continue
        info: VarInfo = model.var_info.get(sym) or VarInfo(sym)
        if kind == "state":
            sv = ScalarVariable(sym.name, lay.vr[sym], "local", "continuous", "exact",
                                info.start, info.unit, info.description, nominal=info.nominal)
        elif kind == "derivative":
            base = sym.name[4:-1]
            sv = ScalarVariable(sym.name, lay.vr[sym], "local", "continuous", "calculated",
                                None, info.unit, info.description or f"derivative of {base}",
                                derivative=state_vr[model.states[[str(s) for s in model.states].index(base)]])
        elif kind == "input":
            sv = ScalarVariable(sym.name, lay.vr[sym], "input", "continuous", None,
                                info.start, info.unit, info.description, nominal=info.nominal)
        elif kind == "output":
            sv = ScalarVariable(sym.name, lay.vr[sym], "output", "continuous", "calculated",
                                None, info.unit, info.description, nominal=_nominal(info))
        else:
            sv = ScalarVariable(sym.name, lay.vr[sym], "local", "continuous", "calculated",
                                None, info.unit, info.description, nominal=_nominal(info))
        if kind != "input":
            # a declared range (a chamber volume > 0, a pressure above vacuum) is checked by the
            # runtime at every accepted step: leaving it is a failed step, not a result
            sv.min, sv.max = info.min, info.max
        svars.append(sv)
    for a, target in lay.alias_of.items():
        info = model.var_info.get(a) or VarInfo(a)
        sv = ScalarVariable(a.name, lay.vr[a], "local", "continuous", "calculated", None,
                            info.unit, info.description, nominal=_nominal(info), alias=True)
        sv.min, sv.max = info.min, info.max
        svars.append(sv)
    for sv in svars:
        sv.name = fmi_name(sv.name)
    return ModelInfo(model_name=model.name, guid="", description=model.description,
                     variables=svars, states=[lay.vr[x] for x in model.states],
                     derivatives=[lay.vr[der(x)] for x in model.states],
                     inputs=[lay.vr[u] for u in model.inputs],
                     outputs=[lay.vr[y] for y in model.outputs],
                     n_event_indicators=len(model.indicators), model_c="",
                     dependencies=deps)


#: compiler flags for the model.c of a large model: gcc -O2 spends twice -O1's time on its
#: straight-line code (which -O1 already schedules and allocates well)
LARGE_MODEL_CFLAGS = ("-O1",)

#: characters per function above which hm_eval and a vector-mode hm_jacobian of a large model
#: are split into static helpers: optimising compilers take time superlinear in the length of
#: a function (their alias analysis of the stores and loads through r[])
MAX_FUNCTION_CHARS = 8000


def _split_function(name, params, args, lines, cuts, prologue=(), limit=None):
    """(helper function lines, body lines): ``lines`` as they are when ``limit`` is None or
    they are shorter, else cut at the given line indices (where no temporary is live) into
    static ``<name>_part<k>(params)`` functions of about ``limit`` characters, each starting
    with ``prologue``, called in order from the body."""
    if limit is None or sum(len(x) for x in lines) <= limit:
        return [], list(prologue) + list(lines)
    chunks, start, size = [], 0, 0
    ends = sorted({c for c in cuts if 0 < c < len(lines)}) + [len(lines)]
    prev = 0
    for c in ends:
        seg = sum(len(x) for x in lines[prev:c])
        if size and size + seg > limit:
            chunks.append(lines[start:prev])
            start, size = prev, 0
        size += seg
        prev = c
    chunks.append(lines[start:])
    helpers, body = [], []
    void = " ".join(f"(void){a.strip()};" for a in args.split(","))
    for k, chunk in enumerate(c for c in chunks if c):
        helpers += [f"static int {name}_part{k}({params})", "{", f"    {void}", *prologue, *chunk,
                    "    return HM_OK;", "}", ""]
        body.append(f"    if ({name}_part{k}({args}) != HM_OK) return HM_FAIL;")
    return helpers, body


def _render(model, lay, info, eval_body, z_body, jac_body, max_work, tables,
            helpers=(), te_body=()) -> str:
    nr = len(lay.order)
    params = [s for s in lay.order if lay.kind[s] == "parameter"]
    start = []
    for s in lay.order:
        if s in model.params:
            start.append(model.params[s].value)
        elif s in SOLVER_PARAMS:
            start.append(SOLVER_PARAMS[s][0])
        elif lay.kind[s] == "derivative":
            start.append(0.0)
        else:
            vi = model.var_info.get(s)
            start.append(vi.start if vi else 0.0)

    def arr(ctype, name, vals, fmt=str):
        body = ", ".join(fmt(v) for v in vals) if vals else "0"
        return f"const {ctype} {name}[] = {{{body}}};"

    pmin, pmax = [], []
    for s in params:
        p = model.params.get(s)
        if p is None:    # solver.rtol, solver.max_step, solver.fixed_step
            lo, hi = SOLVER_PARAMS[s][1:3]
            pmin.append(lo), pmax.append(math.inf if hi is None else hi)
            continue
        # the FMU checks the closed range of modelDescription.xml; an excluded bound itself
        # (a zero mass) is refused at build time in Python and gives a non-finite derivative
        # at run time, which the runtime reports
        lo = -math.inf if p.min is None else p.min
        hi = math.inf if p.max is None else p.max
        pmin.append(lo), pmax.append(hi)
    nominal = [model.var_info[x].nominal if x in model.var_info else 1.0 for x in model.states]
    out = [
        f"/* model.c for '{model.name}', generated by hydromech: do not edit. */",
        "#include <math.h>", "#include <stdio.h>", "#include <string.h>",
        '#include "hm_model.h"',
        *_MATH_CONSTANTS, "",
        *[table_c(k, i) for k, i in tables.items()],
        "",
        f"const char hm_model_name[] = {_c_string(model.name)};",
        'const char hm_guid[] = "@GUID@";',
        f"const int hm_n_reals = {nr};",
        f"const int hm_n_states = {len(model.states)};",
        f"const int hm_n_inputs = {len(model.inputs)};",
        f"const int hm_n_outputs = {len(model.outputs)};",
        f"const int hm_n_params = {len(params)};",
        f"const int hm_n_events = {len(model.indicators)};",
        f"const int hm_n_work = {max_work};",
        f"const int hm_vr_rtol = {lay.vr[RTOL]};",
        arr("double", "hm_start", start, _c_double),
        "const char *const hm_names[] = {" + ", ".join(_c_string(fmi_name(s.name))
                                                       for s in lay.order) + "};",
        arr("int", "hm_states", info.states),
        arr("int", "hm_ders", info.derivatives),
        arr("double", "hm_nominal", nominal, _c_double),
        arr("int", "hm_inputs", info.inputs),
        arr("int", "hm_outputs", info.outputs),
        arr("int", "hm_params", [lay.vr[s] for s in params]),
        arr("double", "hm_param_min", pmin, _c_double),
        arr("double", "hm_param_max", pmax, _c_double),
        "",
        *helpers,
        "int hm_eval(hm_ctx *ctx, double t, double *r, const int *modes)",
        "{",
        "    (void)ctx; (void)t; (void)r; (void)modes;",
        *eval_body,
        "    for (int i = 0; i < hm_n_states; ++i)",
        "        if (!isfinite(r[hm_ders[i]])) {",
        '            snprintf(ctx->msg, sizeof ctx->msg, "t = %g: %s is not finite", t, hm_names[hm_ders[i]]);',
        "            return HM_FAIL;",
        "        }",
        "    return HM_OK;",
        "}", "",
        "void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z)",
        "{",
        "    (void)ctx; (void)t; (void)r; (void)modes; (void)z;",
        *z_body,
        "}", "",
        "double hm_next_time_event(const double *r, double t)",
        "{",
        "    double best = INFINITY, te;",
        "    (void)r; (void)t; (void)te;",
        *te_body,
        "    return best;",
        "}", "",
        "int hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J)",
        "{",
        "    (void)ctx; (void)t; (void)r; (void)modes;",
        *jac_body,
        "    return HM_OK;",
        "}", "",
    ]
    return "\n".join(out)
