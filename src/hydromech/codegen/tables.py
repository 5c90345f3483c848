"""C for the interpolation tables used by a model (see hydromech.core.functions.table).

A table's id is a content hash; the C names the tables a model uses hm_table_0, hm_table_1, ...
in the order of tables_used (first appearance in the model's equations, which are in a
deterministic order), so the C does not depend on which other tables the process made."""
from __future__ import annotations

from ..core.functions import Table, TableDerivative, table_data


def tables_used(exprs) -> list[int]:
    """Ids of the tables referenced in ``exprs``, in order of first appearance (several new
    in one expression: by id); the index in this list is the table's number in the C."""
    ids: dict[int, None] = {}
    for e in exprs:
        for k in sorted({int(f.args[0]) for f in e.atoms(Table, TableDerivative)}):
            ids.setdefault(k)
    return list(ids)


def _arr(name, vals):
    return f"static const double {name}[] = {{{', '.join(repr(float(v)) for v in vals)}}};"


def table_c(table_id: int, k: int) -> str:
    """Static data and lookup/slope functions of the table with id ``table_id``, numbered k in
    the C (the law of evaluate_table)."""
    xs, ys, kind = table_data(table_id)
    n = len(xs)
    lines = [_arr(f"hm_tx_{k}", xs), _arr(f"hm_ty_{k}", ys),
             f"static inline int hm_tseg_{k}(double x) {{ /* segment i with x[i] <= x < x[i+1], clamped */",
             f"    int lo = 0, hi = {n - 1};",
             f"    if ({n} < 2 || x <= hm_tx_{k}[0]) return 0;",
             f"    if (x >= hm_tx_{k}[{n - 1}]) return {max(n - 2, 0)};",
             "    while (hi - lo > 1) { int mid = (lo + hi) / 2; "
             f"if (hm_tx_{k}[mid] <= x) lo = mid; else hi = mid; }}",
             "    return lo;", "}"]
    if n == 1:
        lines += [f"static inline double hm_table_{k}(double x) {{ (void)x; return hm_ty_{k}[0]; }}",
                  f"static inline double hm_table_d_{k}(int n, double x) {{ (void)n; (void)x; return 0.0; }}"]
        return "\n".join(lines)
    seg = (f"    int i = hm_tseg_{k}(x); double x0 = hm_tx_{k}[i], x1 = hm_tx_{k}[i + 1], "
           f"y0 = hm_ty_{k}[i], y1 = hm_ty_{k}[i + 1];\n"
           "    double s = (x - x0) / (x1 - x0); s = s < 0 ? 0 : (s > 1 ? 1 : s);\n"
           f"    int inside = x >= hm_tx_{k}[0] && x <= hm_tx_{k}[{n - 1}]; (void)inside;")
    # n-th derivative; only the cosine table has orders above 1 (see TableDerivative.fdiff)
    if kind == "linear":
        val, deriv = "y0 + (y1 - y0) * s", "inside && n == 1 ? (y1 - y0) / (x1 - x0) : 0.0"
    elif kind == "cosine":
        val = "0.5 * (y1 + y0) - 0.5 * (y1 - y0) * cos(M_PI * s)"
        deriv = ("inside ? -0.5 * (y1 - y0) * pow(M_PI / (x1 - x0), n) "
                 "* cos(M_PI * s + 0.5 * M_PI * n) : 0.0")
    else:
        val, deriv = f"x >= hm_tx_{k}[{n - 1}] ? hm_ty_{k}[{n - 1}] : y0", "0.0"
    lines += [f"static inline double hm_table_{k}(double x) {{\n{seg}\n    return {val};\n}}",
              f"static inline double hm_table_d_{k}(int n, double x) {{\n{seg}\n"
              f"    (void)n; (void)s; (void)y0; (void)y1; return {deriv};\n}}"]
    return "\n".join(lines)
