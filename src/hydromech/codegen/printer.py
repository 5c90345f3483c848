"""sympy -> C99 expression printing with the model's storage names (r[vr], modes[k], t)."""
from __future__ import annotations

import sympy as sp
from sympy.printing.c import C99CodePrinter

from ..core.errors import BuildError
from ..core.functions import table_name


class ModelPrinter(C99CodePrinter):
    """Prints symbols through a name map; any symbol without storage is a compiler bug.
    ``tables``: {table id: its number in the C} (see codegen/tables.py)."""

    def __init__(self, names: dict, tables: dict | None = None):
        super().__init__()
        self.names = names
        self.tables = tables if tables is not None else {}

    def _table(self, k) -> int:
        try:
            return self.tables[int(k)]
        except KeyError:
            raise BuildError(f"code generation: {table_name(k)} (table id {int(k)}) is not "
                             "among the tables emitted for this model") from None

    def _print_Symbol(self, expr):
        try:
            return self.names[expr]
        except KeyError:
            raise BuildError(f"code generation: symbol '{expr}' has no storage "
                             "(not a variable, parameter, mode or temporary)") from None

    def _print_Pow(self, expr):
        # small integer powers as products: exact and fast without relying on -ffast-math
        b, e = expr.as_base_exp()
        if e.is_Integer and 2 <= e <= 4:
            base = self.parenthesize(b, 100)
            return "(" + "*".join([base] * int(e)) + ")"
        if e == -1:
            return f"(1.0/{self.parenthesize(b, 100)})"
        if e.is_Integer and -4 <= e <= -2:
            base = self.parenthesize(b, 100)
            return "(1.0/(" + "*".join([base] * int(-e)) + "))"
        if e.is_Rational and e.q in (2, 4) and abs(e) < 3 and e != sp.S.Half:
            # quarter and half powers (a regularised orifice's (dp^2 + dp_lam^2)^(-1/4) and
            # its derivatives) through sqrt, several times faster than pow, within an ulp
            base = self._print(b)
            n, rest = int(abs(e)), abs(e) - int(abs(e))
            factors = [f"({base})"] * n
            if rest == sp.Rational(1, 4):
                factors.append(f"sqrt(sqrt({base}))")
            elif rest == sp.Rational(1, 2):
                factors.append(f"sqrt({base})")
            elif rest == sp.Rational(3, 4):
                factors += [f"sqrt({base})", f"sqrt(sqrt({base}))"]
            value = "*".join(factors)
            return f"({value})" if e > 0 else f"(1.0/({value}))"
        return super()._print_Pow(expr)

    def _print_Table(self, expr):
        return f"hm_table_{self._table(expr.args[0])}({self._print(expr.args[1])})"

    def _print_TableDerivative(self, expr):
        k, n, x = expr.args
        return f"hm_table_d_{self._table(k)}({int(n)}, {self._print(x)})"

    def doprint_expr(self, expr) -> str:
        return self.doprint(sp.sympify(expr))
