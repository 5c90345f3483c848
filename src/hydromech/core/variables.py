"""Model variables and parameters as sympy symbols with engineering metadata.

Every time-varying quantity and every parameter is a real sympy Symbol whose name is its full
dotted name (``"m.s"``, ``"valve.port_A.p"``).  The time derivative of a variable ``x`` is the
symbol ``der(x)``; sympy caches symbols by name, so ``der(x)`` is the same object wherever it is
built and the compiler can walk derivative chains by name alone.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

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

    @property
    def name(self) -> str:
        return self.symbol.name

    def check(self, value: float) -> None:
        """Raise ModelError unless ``value`` is finite and inside the valid range."""
        check_range(self.owner, self.name.split(".")[-1], value, self.unit, self.min, self.max,
                    self.min_inclusive, self.max_inclusive)


def check_range(owner, name, value, unit, lo, hi, lo_incl=True, hi_incl=True) -> None:
    """Raise ModelError naming ``owner`` and ``name`` if value is not finite or out of range."""
    where = f"component '{owner}': parameter {name}" if owner else f"parameter {name}"
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{where} = {value!r} is not a number") from None
    if not math.isfinite(value):
        raise ModelError(f"{where} = {value} must be finite")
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
