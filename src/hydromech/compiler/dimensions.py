"""Dimensional consistency of equations, checked from the declared units of their symbols.

Every unit string is read with the project's one unit table (hydromech.fmu_export.units), as
a vector of exponents over kg, m, s, A, K, mol, cd and rad (:class:`Dim`); a
:class:`DimensionWalker` walks a sympy expression and returns its dimension, raising
:class:`DimensionMismatch` where two quantities that must agree do not.  flatten()
(compiler/connections.py) runs :func:`check_equation` on every component equation, system
output and signal connection, so ``m*der(v) = x`` is a ModelError naming the component, the
equation and both sides' units.  :func:`check_component` checks one component on its own.

Rules:

* A symbol has the dimension of its declared unit; ``der(x)`` that of x per second (per s^n
  for the n-th derivative); ``time`` is in s.  Numbers are dimensionless, except zero, which
  matches anything (``Eq(f, 0)``, a ``(0, True)`` branch): a threshold such as ``x > 0.01``
  with x in m is an error; make 0.01 a parameter with the unit m.
* Sums, differences, the two sides of an equation, the arguments of Min/Max/atan2, the
  branches of a Piecewise and the two sides of every relation in its conditions must agree.
  Products add exponents; a power with a numerical exponent multiplies them (sqrt is a power
  1/2, so fractional exponents arise and cancel: ``sqrt(2/rho) dp^(1/2)`` is a speed); a
  power with a symbolic exponent needs a dimensionless base and exponent.
* sin, cos, tan, exp, log, sinh, cosh, tanh (and their kin) take a dimensionless argument and
  return a dimensionless value; asin, acos, atan, atan2 return an angle (rad).  Abs, floor,
  ceiling keep the dimension; sign, Heaviside and a Latch (core.functions) return 1.  A
  table (core.functions.Table) has an undeclared value; its argument is checked inside.
* **rad.**  rad stays a base unit of its own in the unit table (FMI 2.0's BaseUnit keeps
  rad/s apart from Hz, a recording in deg converts to rad), and the check carries its
  exponent, so messages show rad/s where an angular speed is meant.  But, as in the unit check
  of Modelica [@MSL] and in SI itself (rad = m/m), rad has dimension 1 when two dimensions are
  compared: J [kg m2] a [rad/s2] = tau [N m], w [rad/s] = 2 pi f [Hz], phi [rad] = x / r and
  sin(phi [rad]) all pass, while phi [rad] = x [m] and sin(x [m]) fail.  The mistakes this
  lets through (a missing 2 pi between Hz and rad/s, a torque per radian taken as a torque)
  are those a dimension cannot catch at all, since 2 pi carries no unit.
* **Undeclared units.**  A variable (or signal port) declared with the unit ``""`` has an
  undeclared dimension: the generic signal blocks (Gain, Add, TransferFunction, ...) carry
  whatever is connected to them, and a modal coordinate's m kg^(1/2) has no FMI spelling.
  An undeclared quantity matches anything, and so does every product, quotient and power it
  enters, so an equation that equates it with something is not checked; the sums and
  function arguments inside it still are (the known terms of a sum must agree among
  themselves).  Write ``"1"`` (or ``"-"``) to declare a variable dimensionless.  A
  *parameter* declared with ``""`` is dimensionless (a coefficient, ratio, efficiency or gain:
  the library's parameters documented as [-]).
* A function the rules do not know (a user's sympy Function) has an undeclared value; its
  arguments are checked inside.

The check costs one walk over each equation (a few ms for the demonstration rig).
``flatten(system, check_units=False)`` skips it (for a pass tested on its own); nothing in
the library or the examples needs that.
"""
from __future__ import annotations

import operator
from fractions import Fraction
from functools import lru_cache

import sympy as sp
from sympy.core.relational import Relational
from sympy.logic.boolalg import Boolean, BooleanAtom

from ..core.errors import ModelError
from ..core.functions import Latch, Table, TableDerivative
from ..core.variables import der_order, is_der, time
from ..fmu_export.units import BASE_UNITS, si_factor

_RAD = BASE_UNITS.index("rad")
_S = BASE_UNITS.index("s")


class Dim(tuple):
    """Exponents over BASE_UNITS: ints, or Fractions after a fractional power (sqrt).
    Equality for the check ignores rad (see the module docstring): use :func:`agree`."""
    __slots__ = ()

    def __mul__(self, other: "Dim") -> "Dim":
        return Dim(map(operator.add, self, other))

    def __truediv__(self, other: "Dim") -> "Dim":
        return Dim(map(operator.sub, self, other))

    def __pow__(self, n) -> "Dim":
        if n == 1:
            return self
        return Dim(_tidy(a * n) for a in self)

    def key(self) -> tuple:
        """The exponents the check compares (every base but rad)."""
        return self[:_RAD] + self[_RAD + 1:]

    def is_one(self) -> bool:
        return not any(self.key())

    def __str__(self) -> str:
        return dim_text(self)

    def __repr__(self) -> str:
        return f"Dim({dim_text(self)!r})"


ONE = Dim([0] * len(BASE_UNITS))
SECOND = Dim([1 if i == _S else 0 for i in range(len(BASE_UNITS))])
RADIAN = Dim([1 if i == _RAD else 0 for i in range(len(BASE_UNITS))])

#: the dimension of a quantity whose unit is undeclared, or of zero: it matches anything
FREE = None


def agree(a: Dim | None, b: Dim | None) -> bool:
    """True when a and b may stand on the two sides of an equation (rad counts as 1; an
    undeclared dimension matches anything)."""
    return a is FREE or b is FREE or a.key() == b.key()


def dim_text(d: Dim | None) -> str:
    """'kg m-1 s-2', 'm3 s-1', 'kg^(1/2)', '1' (dimensionless) or 'undeclared'."""
    if d is FREE:
        return "undeclared"
    parts = []
    for name, e in zip(BASE_UNITS, d):
        if e == 0:
            continue
        if e == 1:
            parts.append(name)
        elif e.denominator == 1:
            parts.append(f"{name}{e.numerator}")
        else:
            parts.append(f"{name}^({e})")
    return " ".join(parts) or "1"


@lru_cache(maxsize=None)
def _parse(unit: str) -> Dim:
    d = Dim(si_factor(unit).exponents)
    return ONE if d == ONE else d


def unit_dimension(unit: str | None, variable: str = "?", *, parameter: bool = False):
    """The Dim of a declared unit string: '1' / '-' are dimensionless, '' (or None) is
    undeclared (FREE) for a variable and dimensionless for a parameter.  Raises ModelError
    naming the variable for a unit the unit table cannot read."""
    text = (unit or "").strip()
    if not text:
        return ONE if parameter else FREE
    try:
        return _parse(text)
    except ValueError:
        try:
            si_factor(text, variable)           # the same error, naming the variable
        except ValueError as exc:
            raise ModelError(f"{exc}; the unit check cannot read it") from None
        raise


class DimensionMismatch(Exception):
    """Two quantities that must have one dimension do not: ``a`` and ``b`` (sympy
    expressions) with dimensions ``da`` and ``db``; ``what`` says where (a sum, a branch)."""

    def __init__(self, what: str, a, da, b=None, db=None):
        self.what, self.a, self.da, self.b, self.db = what, a, da, b, db
        super().__init__(self.detail())

    def detail(self) -> str:
        """'<what>: <a> has the unit [..], <b> has [..]' (b None: a alone is at fault)."""
        out = f"{self.what}: {_short(self.a)} has the unit [{dim_text(self.da)}]"
        return out if self.b is None else f"{out}, {_short(self.b)} has [{dim_text(self.db)}]"


def _short(expr, limit: int = 160) -> str:
    text = sp.sstr(expr)
    return text if len(text) <= limit else text[:limit - 3] + "..."


#: functions of a dimensionless argument with a dimensionless value
_TRANSCENDENTAL = (sp.sin, sp.cos, sp.tan, sp.cot, sp.sec, sp.csc, sp.sinh, sp.cosh, sp.tanh,
                   sp.coth, sp.sech, sp.csch, sp.asinh, sp.acosh, sp.atanh, sp.exp, sp.log,
                   sp.erf, sp.erfc, sp.LambertW, sp.gamma, sp.loggamma)
#: functions of a dimensionless argument whose value is an angle
_INVERSE_TRIG = (sp.asin, sp.acos, sp.atan, sp.acot, sp.asec, sp.acsc)
#: functions whose value has the dimension of their (first) argument
_SAME = (sp.Abs, sp.floor, sp.ceiling, sp.re, sp.im, sp.conjugate)
#: functions with a dimensionless value whatever their argument's dimension
_INDICATOR = (sp.sign, sp.Heaviside, Latch)


class DimensionWalker:
    """dimension_of for one model: ``dims`` maps each variable and parameter symbol to its Dim
    (or FREE); subexpressions shared between equations are walked once."""

    def __init__(self, dims: dict):
        self.dims = dims
        self._cache: dict = {}

    def symbol(self, s: sp.Symbol):
        if s is time or s == time:
            return SECOND
        d = self.dims.get(s, FREE)
        if d is FREE and is_der(s):
            base, n = der_order(s)
            d = self.dims.get(base, FREE)
            return FREE if d is FREE else d / SECOND ** n
        return d

    def __call__(self, expr):
        try:
            return self._cache[expr]
        except (KeyError, TypeError):
            pass
        d = self._walk(expr)
        try:
            self._cache[expr] = d
        except TypeError:
            pass
        return d

    def same(self, what: str, node, items):
        """The common dimension of ``items`` (expressions), FREE if all are free; raises
        DimensionMismatch for the first pair that disagrees, saying ``what`` of ``node`` (the
        text is only formed then: printing every sum would cost more than the check)."""
        first, first_dim = None, FREE
        for item in items:
            d = self(item)
            if d is FREE:
                continue
            if first_dim is FREE:
                first, first_dim = item, d
            elif not agree(first_dim, d):
                raise DimensionMismatch(f"{what} {_short(node)} disagree", first, first_dim,
                                        item, d)
        return first_dim

    def dimensionless(self, what: str, arg):
        d = self(arg)
        if d is not FREE and not d.is_one():
            raise DimensionMismatch(f"{what} must be dimensionless", arg, d)

    def _walk(self, e):
        if isinstance(e, sp.Symbol):
            return self.symbol(e)
        if isinstance(e, (BooleanAtom, bool)):
            return ONE
        if e.is_Number:
            return FREE if e.is_zero else ONE
        if e.is_NumberSymbol or e is sp.I:
            return ONE
        if isinstance(e, sp.Add):
            return self.same("the terms of the sum", e, e.args)
        if isinstance(e, sp.Mul):
            out = ONE
            for f in e.args:                 # every factor walked: its sums are checked
                d = self(f)
                if out is FREE or d is FREE:
                    out = FREE
                elif d is not ONE:
                    out = d if out is ONE else out * d
            return out
        if isinstance(e, sp.Pow):
            return self._pow(e)
        if isinstance(e, sp.Piecewise):
            for _, cond in e.args:
                self(cond)
            return self.same("the branches of", e, [b for b, _ in e.args])
        if isinstance(e, Relational):
            self.same("the two sides of the condition", e, (e.lhs, e.rhs))
            return ONE
        if isinstance(e, Boolean):           # And, Or, Not, ...
            for a in e.args:
                self(a)
            return ONE
        if isinstance(e, (sp.Min, sp.Max)):
            return self.same("the arguments of", e, e.args)
        if isinstance(e, _TRANSCENDENTAL):
            for a in e.args:
                self.dimensionless(f"the argument of {type(e).__name__}", a)
            return ONE
        if isinstance(e, _INVERSE_TRIG):
            self.dimensionless(f"the argument of {type(e).__name__}", e.args[0])
            return RADIAN
        if isinstance(e, sp.atan2):
            self.same("the arguments of", e, e.args)
            return RADIAN
        if isinstance(e, _SAME):
            return self(e.args[0])
        if isinstance(e, _INDICATOR):
            for a in e.args:
                self(a)
            return ONE
        if isinstance(e, sp.Derivative):
            d = self(e.expr)
            for v, n in e.variable_count:
                dv = self(v)
                d = FREE if (d is FREE or dv is FREE) else d / dv ** int(n)
            return d
        if isinstance(e, (Table, TableDerivative)):
            self(e.args[-1])
            return FREE
        for a in e.args:                     # an unknown function: check inside, value free
            if isinstance(a, sp.Basic):
                self(a)
        return FREE

    def _pow(self, e):
        base, exp = e.args
        db = self(base)
        if exp.is_Number:
            if db is FREE:
                return FREE
            return db ** _fraction(exp)
        de = self(exp)
        if de is not FREE and not de.is_one():
            raise DimensionMismatch(f"the exponent of {_short(e)} must be dimensionless", exp, de)
        if db is not FREE and not db.is_one():
            raise DimensionMismatch(f"the base of {_short(e)}, raised to a symbolic power, must "
                                    "be dimensionless", base, db)
        return ONE if db is not FREE else FREE


def _tidy(x):
    """A Fraction with denominator 1 as an int (the exponents stay ints where they can)."""
    return int(x) if isinstance(x, Fraction) and x.denominator == 1 else x


def _fraction(exp) -> Fraction:
    if exp.is_Rational:
        return Fraction(int(exp.p), int(exp.q))
    return Fraction(float(exp)).limit_denominator(1000)


def dimensions_of(variables: dict, params: dict) -> dict:
    """{symbol: Dim or FREE} from the VarInfo and ParamInfo maps of a flat model (names in
    messages are the symbols'; a parameter with unit '' is dimensionless)."""
    dims = {}
    for s, info in variables.items():
        dims[s] = unit_dimension(info.unit, s.name)
    for s, info in params.items():
        dims[s] = unit_dimension(info.unit, s.name, parameter=True)
    return dims


def equation_sides(eq, residual):
    """(lhs, rhs) of an equation as the component wrote it: an Eq's two sides, or
    (residual, 0) for a bare expression."""
    if isinstance(eq, sp.Equality):
        return eq.lhs, eq.rhs
    return residual, sp.Integer(0)


def check_equation(walker: DimensionWalker, lhs, rhs, where: str, negated=False) -> None:
    """Raise ModelError unless ``lhs = rhs`` is dimensionally consistent.  ``where`` names the
    equation's origin (component and equation number, a system output, a connection).
    negated: the equation is lhs + rhs = 0 (a residual's two terms; the message shows
    lhs = -rhs)."""
    try:
        dl, dr = walker(lhs), walker(rhs)
        if not agree(dl, dr):
            raise DimensionMismatch("the two sides", lhs, dl, rhs, dr)
    except DimensionMismatch as exc:
        text = f"{_short(lhs, 300)} = {_short(-rhs if negated else rhs, 300)}"
        if exc.what == "the two sides":
            detail = (f"the left side has the unit [{dim_text(exc.da)}], the right side "
                      f"[{dim_text(exc.db)}]")
        else:
            detail = exc.detail()
        raise ModelError(f"{where}: equation {text} is dimensionally inconsistent: {detail}"
                         ) from None



def check_component(comp) -> None:
    """Check every equation of one component on its own (its variables, ports and parameters),
    as flatten does inside a system.  Raises ModelError at the first inconsistent one."""
    from .connections import _as_residual, structural_equalities
    variables = {v.symbol: v for v in comp.all_vars()}
    params = {p.symbol: p for p in comp.params.values()}
    params.update({p.bound_to.symbol: p.bound_to for p in comp.bindings.values()})
    walker = DimensionWalker(dimensions_of(variables, params))
    origin = f"component '{comp.name}' ({type(comp).__name__})"
    with structural_equalities():
        eqs = comp.equations()
    for i, eq in enumerate(eqs):
        res = _as_residual(eq, origin)
        check_equation(walker, *equation_sides(eq, res), f"{origin}, equation {i + 1}")
