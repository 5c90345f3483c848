"""Model variables and parameters as sympy symbols with engineering metadata.

Every time-varying quantity and every parameter is a real sympy Symbol whose name is its full
dotted name (``"m.s"``, ``"valve.port_A.p"``).  The time derivative of a variable ``x`` is the
symbol ``der(x)``; sympy caches symbols by name, so ``der(x)`` is the same object wherever it is
built and the compiler can walk derivative chains by name alone.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from .errors import ModelError

#: model time [s]
time = sp.Symbol("time", real=True)

_DER_PREFIX = "der("


def der(x: sp.Symbol) -> sp.Symbol:
    """The time derivative of variable ``x`` as a symbol named ``der(x)``."""
    if not isinstance(x, sp.Symbol):
        raise ModelError(f"der() takes a variable symbol, got {x!r}")
    return sp.Symbol(f"{_DER_PREFIX}{x.name})", real=True)


def is_der(x: sp.Symbol) -> bool:
    """True if ``x`` is a derivative symbol made by :func:`der`."""
    return x.name.startswith(_DER_PREFIX)


def integral_of(dx: sp.Symbol) -> sp.Symbol:
    """Inverse of :func:`der`: the variable whose derivative ``dx`` is."""
    if not is_der(dx):
        raise ValueError(f"{dx} is not a derivative symbol")
    return sp.Symbol(dx.name[len(_DER_PREFIX):-1], real=True)


def der_order(x: sp.Symbol) -> tuple[sp.Symbol, int]:
    """(base variable, derivative order) of a possibly repeated derivative symbol."""
    n = 0
    while is_der(x):
        x = integral_of(x)
        n += 1
    return x, n


@dataclass
class VarInfo:
    """Metadata of a time-varying variable.

    start: initial value (used as the initial state when the variable becomes a state, and as
        the first guess of an iteration otherwise); nominal: typical magnitude, so a solver sees
        1e7 Pa and 1e-3 m on one scale; state_select: 'prefer', 'default' or 'avoid' guides the
        choice of states during index reduction.
    """
    symbol: sp.Symbol
    unit: str = ""
    description: str = ""
    start: float = 0.0
    nominal: float = 1.0
    min: float | None = None
    max: float | None = None
    state_select: str = "default"
    causality: str = "local"       # 'local', 'input' or 'output'
    owner: str = ""                # component name, for messages
    #: whether the user gave the start value (a start option given by keyword, or set_start)
    #: rather than a default; alias elimination keeps a given start (see compiler.alias)
    start_given: bool = False

    @property
    def name(self) -> str:
        return self.symbol.name


@dataclass
class ParamInfo:
    """Metadata and value of a parameter (an FMU parameter: changeable without recompiling)."""
    symbol: sp.Symbol
    value: float
    unit: str = ""
    description: str = ""
    min: float | None = None
    max: float | None = None
    min_inclusive: bool = True
    max_inclusive: bool = True
    owner: str = ""
    #: the uncertainty the declaration states (see Param.fit): None (known), a factor range
    #: (lo, hi), or "offset" (a zero point uncertain by an absolute amount)
    fit: tuple[float, float] | str | None = None
    #: whether the FMU may let it change during a simulation (see Param.tunable)
    tunable: bool = True
    #: the parameter of an enclosing composite this one is bound to (a Modelica modifier
    #: ``Volume chamber(V = V_0)``; see Component, Hierarchy), None for an FMU parameter of
    #: its own.  A bound ParamInfo is the sub-component's declaration (its ``symbol`` the
    #: name it would have had, for messages; its unit, min and max), kept in the component's
    #: ``bindings``, not in ``params``: the equations use the target's symbol, the value is
    #: the target's (:meth:`check_bound` checks it against this declaration's range)
    bound_to: "ParamInfo | None" = None

    @property
    def name(self) -> str:
        return self.symbol.name

    def check(self, value: float) -> None:
        """Raise ModelError unless ``value`` is finite and inside the valid range."""
        check_range(self.owner, self.name.split(".")[-1], value, self.unit, self.min, self.max,
                    self.min_inclusive, self.max_inclusive)

    def check_bound(self) -> None:
        """For a bound parameter: raise ModelError, naming this parameter and the one it is
        bound to, unless the target's current value [in this unit] is inside this
        declaration's range (the target's own range is the target's check)."""
        t = self.bound_to
        where = (f"component '{self.owner}': parameter {self.name.split('.')[-1]}, bound to "
                 f"{t.name} (a parameter of '{t.owner}')")
        try:
            value = float(t.value)
        except (TypeError, ValueError):
            raise ModelError(f"{where} = {t.value!r} is not a number") from None
        if not math.isfinite(value):
            raise ModelError(f"{where} = {value} must be finite")
        check_bounds(where, value, self.unit, self.min, self.max, self.min_inclusive,
                     self.max_inclusive)


def check_range(owner, name, value, unit, lo, hi, lo_incl=True, hi_incl=True) -> None:
    """Raise ModelError naming ``owner`` and ``name`` if value is not finite or out of range."""
    where = f"component '{owner}': parameter {name}" if owner else f"parameter {name}"
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{where} = {value!r} is not a number") from None
    if not math.isfinite(value):
        raise ModelError(f"{where} = {value} must be finite")
    check_bounds(where, value, unit, lo, hi, lo_incl, hi_incl)


def check_bounds(where, value, unit, lo, hi, lo_incl=True, hi_incl=True) -> None:
    """Raise ModelError '<where> = <value> <unit> must be >= lo' (or <=, >, <) when the
    finite number ``value`` is outside [lo, hi] (None: no bound on that side)."""
    u = f" {unit}" if unit else ""
    if lo is not None and (value < lo or (value == lo and not lo_incl)):
        raise ModelError(f"{where} = {value:g}{u} must be {'>=' if lo_incl else '>'} {lo:g}")
    if hi is not None and (value > hi or (value == hi and not hi_incl)):
        raise ModelError(f"{where} = {value:g}{u} must be {'<=' if hi_incl else '<'} {hi:g}")


@dataclass
class Param:
    """Declaration of a component parameter, written as a class attribute of a Component.

    Example: ``m = Param(1.0, "kg", "mass of the body", min=0, min_inclusive=False)``.
    On an instance the attribute becomes the parameter's sympy symbol (``"mass1.m"``).

    fit: ``(lo_factor, hi_factor)`` declares the parameter *uncertain*: a value people get
    wrong, which the diagnosis (hydromech.diagnose.candidates) may refit within
    [lo_factor, hi_factor] times the model's value, clipped to [min, max] (its hard limits);
    ``"offset"``: a zero point (an encoder zero, a mounting angle), uncertain by an absolute
    amount on the scale of the recorded channels of its unit, whatever its value.  None
    (default): the value is known (a geometry, a setting) or is the subject of a dedicated
    effect of the diagnosis.

    tunable: False for a parameter the FMU must keep from initialization on (variability
    "fixed"), because the component used its value when it was built (a check against other
    parameters, such as a cylinder's stroke against its dead volume, which the FMU cannot
    repeat); True (default): exported tunable, settable between communication steps, unless
    the compiled model shows it to be structural (codegen.c_model.tunable_parameters).
    """
    default: float
    unit: str = ""
    description: str = ""
    min: float | None = None
    max: float | None = None
    min_inclusive: bool = True
    max_inclusive: bool = True
    name: str = field(default="", repr=False)
    fit: tuple[float, float] | str | None = None
    tunable: bool = True

    def __post_init__(self):
        if self.fit == "offset":
            return
        if isinstance(self.fit, str):
            raise ModelError(f"Param fit {self.fit!r}: give (lo_factor, hi_factor) or 'offset'")
        if self.fit is not None:
            lo, hi = (float(f) for f in self.fit)
            if not (0 < lo < 1 < hi and math.isfinite(hi)):
                raise ModelError(f"Param fit factors {self.fit!r} must satisfy "
                                 "0 < lo_factor < 1 < hi_factor")
            self.fit = (lo, hi)

    def __set_name__(self, owner, name):
        self.name = name


class _Required:
    """The default of an Option that must be given (``Option(REQUIRED, ...)``)."""

    def __repr__(self):
        return "REQUIRED"

    def __reduce__(self):
        return "REQUIRED"


#: default of an Option without one: the constructor must be given it
REQUIRED = _Required()

_KINDS = {bool: "true or false", int: "a whole number", float: "a number", str: "a string"}


@dataclass
class Option:
    """Declaration of a build-time option of a component, written as a class attribute beside
    the :class:`Param` declarations.

    Examples::

        s0 = Option(0.0, "m", "initial position")
        exact = Option(False, description="follow the position signal exactly")
        law = Option("linear", description="flow law", choices=("linear", "quadratic"))
        loads = Option(REQUIRED, "", "condition loads", validate=as_vector)

    An option is fixed when the component is built: a start value, a choice of equations, a
    table of data.  Unlike a parameter it does not become an FMU variable; changing it means
    building (and compiling) again.  On an instance the attribute is the option's value (a
    plain Python value: ``self.exact``).  The constructor takes options as keywords beside the
    parameters (and, where the class lists them in ``positional_args``, positionally after the
    name).  Written into an equation an option is a bare number, which the compiler's unit
    check takes as dimensionless: a dimensional constant of the physics is a Param, while an
    option's unit documents a start value or a datum.

    default: the value when the keyword is not given; :data:`~hydromech.core.variables.REQUIRED` for an option without
    one.  unit, description: as for Param (documented in the component reference).
    kind: bool, int, float or str (inferred from the default when None, float for an option
    without a default but with a range; int accepts whole
    floats, float accepts any real number; None is accepted when the default is None, or with
    ``allow_none=True``); min/max (and their inclusiveness): the valid range of a number;
    choices: the allowed values; validate: a callable ``value -> stored value`` for data
    (arrays, tables, mappings) that converts the given value or raises ValueError/TypeError
    (or ModelError) explaining what is wrong.
    """
    default: object = REQUIRED
    unit: str = ""
    description: str = ""
    min: float | None = None
    max: float | None = None
    min_inclusive: bool = True
    max_inclusive: bool = True
    choices: tuple | None = None
    kind: type | None = None
    validate: object = field(default=None, repr=False)
    allow_none: bool = False
    #: the variable(s) whose start value this option sets (names, fnmatch patterns allowed:
    #: ``"p[0-9]*"``); when the option is given by keyword their start counts as given
    start_of: str | tuple[str, ...] = ()
    name: str = field(default="", repr=False)

    def __post_init__(self):
        if self.kind is None and self.validate is None:
            d = self.default
            self.kind = (bool if isinstance(d, bool) else int if isinstance(d, int) else
                         float if isinstance(d, float) else str if isinstance(d, str) else
                         float if (self.min, self.max) != (None, None) else None)
        if self.kind is not None and self.kind not in _KINDS:
            raise ModelError(f"Option kind {self.kind!r}: use bool, int, float or str "
                             "(or a validate callable for other data)")
        if self.default is None:
            self.allow_none = True
        if self.choices is not None:
            self.choices = tuple(self.choices)
        if isinstance(self.start_of, str):
            self.start_of = (self.start_of,)

    def __set_name__(self, owner, name):
        self.name = name

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def allowed(self) -> str:
        """The valid values in words (for the error messages and the documentation)."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        bounds = []
        if self.min is not None:
            bounds.append(f"{'>=' if self.min_inclusive else '>'} {self.min:g}")
        if self.max is not None:
            bounds.append(f"{'<=' if self.max_inclusive else '<'} {self.max:g}")
        parts = [_KINDS[self.kind]] if self.kind is not None else []
        if bounds:
            parts.append(" and ".join(bounds))
        if not parts and self.validate is not None and self.allow_none:
            return "see the description, or None"
        if self.allow_none:
            parts.append("or None")
        return " ".join(parts) if parts else ("see the description" if self.validate else "any")

    def convert(self, value, where: str):
        """The value to store for ``value`` given by keyword; ModelError (prefixed with
        ``where``, e.g. "Line 'l1': option n") if it is not allowed."""
        if value is None and self.allow_none:
            return None
        def bad():
            return ModelError(f"{where} = {value!r} must be {self.allowed()}")

        if self.choices is not None:
            try:
                if value in self.choices:
                    return value
            except (TypeError, ValueError):
                pass
            raise bad()
        if self.kind is bool:
            if isinstance(value, (bool, np.bool_)) or (isinstance(value, numbers.Integral)
                                                       and value in (0, 1)):
                value = bool(value)
            else:
                raise bad()
        elif self.kind is int:
            if isinstance(value, (bool, np.bool_)):
                raise bad()
            if isinstance(value, numbers.Integral):
                value = int(value)
            elif (isinstance(value, numbers.Real) and math.isfinite(float(value))
                  and float(value).is_integer()):
                value = int(value)
            else:
                raise bad()
        elif self.kind is float:
            if isinstance(value, (bool, np.bool_, str, bytes)):
                raise bad()
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise bad() from None
            if not math.isfinite(value):
                raise ModelError(f"{where} = {value} must be finite")
        elif self.kind is str and not isinstance(value, str):
            raise bad()
        if self.kind in (int, float):
            check_bounds(where, value, self.unit, self.min, self.max, self.min_inclusive,
                         self.max_inclusive)
        if self.validate is not None:
            try:
                value = self.validate(value)
            except ModelError as e:
                raise ModelError(f"{where}: {e}") from None
            except (TypeError, ValueError) as e:
                raise ModelError(f"{where} = {value!r}: {e}") from None
        return value
