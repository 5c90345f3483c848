"""Unit strings -> FMI 2.0 BaseUnit (exponents of kg, m, s, A, K, mol, cd, rad and a factor).

The one unit table of hydromech: the FMU exporter writes modelDescription units from it, and
recordings (hydromech.diagnose.recording) convert channels to SI and check their dimension
against the model variable with it.

Accepted syntax, as hydromech writes units: unit symbols with an optional SI prefix and an
optional integer exponent (``m3``, ``s-1``, ``m^2``), multiplied by spaces, ``*`` or ``.``
(``N s``, ``N.m``), divided by ``/`` with products binding tighter (``N s/m`` = N s per m,
``a/b/c`` = a/(b c)), parentheses (``m3/(s Pa)``), and ``1`` as a numerator (``1/s``).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class BaseUnit:
    """A unit as ``factor * kg^kg * m^m * ...``: value_in_SI = factor * value_in_unit."""
    exponents: tuple[int, ...]   # over BASE_UNITS
    factor: float = 1.0

    def __mul__(self, other: BaseUnit) -> BaseUnit:
        return BaseUnit(tuple(a + b for a, b in zip(self.exponents, other.exponents)),
                        self.factor * other.factor)

    def __truediv__(self, other: BaseUnit) -> BaseUnit:
        return BaseUnit(tuple(a - b for a, b in zip(self.exponents, other.exponents)),
                        self.factor / other.factor)

    def __pow__(self, n: int) -> BaseUnit:
        return BaseUnit(tuple(a * n for a in self.exponents), self.factor ** n)

    def as_dict(self) -> dict[str, int]:
        """Non-zero exponents by base unit name, for the BaseUnit element."""
        return {name: e for name, e in zip(BASE_UNITS, self.exponents) if e != 0}


def _u(factor: float = 1.0, **exps: int) -> BaseUnit:
    return BaseUnit(tuple(exps.get(b, 0) for b in BASE_UNITS), factor)


ONE = _u()
_N = _u(kg=1, m=1, s=-2)
_J = _N * _u(m=1)
_W = _J / _u(s=1)
_V = _W / _u(A=1)
_C = _u(A=1, s=1)

# Symbols without prefix.  'rad' is an FMI base unit of its own, so rad/s stays distinct from Hz.
_SYMBOLS: dict[str, BaseUnit] = {
    "kg": _u(kg=1), "g": _u(1e-3, kg=1), "m": _u(m=1), "s": _u(s=1), "A": _u(A=1), "K": _u(K=1),
    "mol": _u(mol=1), "cd": _u(cd=1), "rad": _u(rad=1),
    "min": _u(60.0, s=1), "h": _u(3600.0, s=1),
    "Hz": _u(s=-1), "N": _N, "Pa": _N / _u(m=2), "bar": _u(1e5) * _N / _u(m=2),
    "J": _J, "W": _W, "V": _V, "C": _C, "Ohm": _V / _u(A=1), "F": _C / _V,
    "L": _u(1e-3, m=3), "l": _u(1e-3, m=3),
    "psi": _u(6894.757293168361) * _N / _u(m=2),    # pound-force per square inch
    "deg": _u(math.pi / 180.0, rad=1), "rev": _u(2.0 * math.pi, rad=1),
    "rpm": _u(2.0 * math.pi / 60.0, rad=1, s=-1),
}
_PREFIXES = {"p": 1e-12, "n": 1e-9, "u": 1e-6, "µ": 1e-6, "m": 1e-3, "c": 1e-2, "d": 1e-1,
             "k": 1e3, "M": 1e6, "G": 1e9}
_PREFIXABLE = {"m", "g", "s", "A", "K", "mol", "N", "Pa", "bar", "J", "W", "V", "C", "Ohm", "F",
               "Hz", "L", "l", "rad"}

_TOKEN = re.compile(r"\s*(?:(?P<open>\()|(?P<close>\))(?P<gexp>\^?[+-]?\d+)?|(?P<div>/)"
                    r"|(?P<mul>[*.·])|(?P<one>1)(?![0-9])"
                    r"|(?P<name>[A-Za-zµ]+)(?P<exp>\^?[+-]?\d+)?)")


def _symbol(name: str) -> BaseUnit | None:
    if name in _SYMBOLS:
        return _SYMBOLS[name]
    if len(name) > 1 and name[0] in _PREFIXES and name[1:] in _PREFIXABLE:
        return _u(_PREFIXES[name[0]]) * _SYMBOLS[name[1:]]
    if len(name) > 2 and name[:2] == "da" and name[2:] in _PREFIXABLE:
        return _u(10.0) * _SYMBOLS[name[2:]]
    return None


def _exponent(text: str | None) -> int:
    return int(text.lstrip("^")) if text else 1


def parse_unit(unit: str, variable: str = "?") -> BaseUnit:
    """Parse a unit string into its BaseUnit.

    Raises ValueError naming the unit and the variable for an unknown symbol or bad syntax.
    """
    def fail(why: str) -> ValueError:
        return ValueError(f"unit '{unit}' of variable '{variable}': {why}")

    tokens: list[tuple[str, str | None, str | None]] = []
    pos = 0
    text = unit.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise fail(f"cannot read '{text[pos:].strip()}' (a non-integer exponent?)")
        pos = m.end()
        kind = m.lastgroup if m.lastgroup not in ("gexp", "exp") else ("close" if m["close"] else "name")
        tokens.append((kind, m["name"], m["exp"] or m["gexp"]))
    if not tokens:
        return ONE
    i = 0

    def peek() -> str | None:
        return tokens[i][0] if i < len(tokens) else None

    def expr() -> BaseUnit:
        nonlocal i
        value = product()
        while peek() == "div":
            i += 1
            value = value / product()
        return value

    def product() -> BaseUnit:
        nonlocal i
        value = factor()
        while peek() in ("mul", "open", "name", "one"):
            if peek() == "mul":
                i += 1
            value = value * factor()
        return value

    def factor() -> BaseUnit:
        nonlocal i
        if i >= len(tokens):
            raise fail("ends too early")
        kind, name, exp = tokens[i]
        i += 1
        if kind == "open":
            value = expr()
            if peek() != "close":
                raise fail("'(' without ')'")
            value = value ** _exponent(tokens[i][2])
            i += 1
            return value
        if kind == "one":
            return ONE
        if kind == "name":
            base = _symbol(name)
            if base is None:
                raise fail(f"unknown unit symbol '{name}'")
            return base ** _exponent(exp)
        raise fail(f"unexpected '{ {'close': ')', 'div': '/', 'mul': '*'}.get(kind, kind) }'")

    result = expr()
    if i != len(tokens):
        raise fail("unexpected ')'")
    return result


def is_dimensionless_spelling(unit: str | None) -> bool:
    """'' / None / '1' / '-': dimensionless, written without a unit attribute."""
    return unit is None or unit.strip() in ("", "1", "-")


#: Display units offered to importers (FMI 2.0, section 2.2.2: DisplayUnit), by name: a unit
#: whose dimension is the display unit's gets it as a DisplayUnit of its Unit definition, and
#: its variables name it as their displayUnit, so a tool shows pressures in bar, positions in
#: mm and flows in l/min while the FMU computes in SI.
DISPLAY_UNITS = ("bar", "mm", "l/min")


def display_units(unit: BaseUnit) -> list[tuple[str, float]]:
    """(name, factor) of the display units for a unit: value_display = factor * value_unit
    (FMI 2.0's DisplayUnit, offset 0).  Empty when none has the unit's dimension, or when the
    unit is that display unit already."""
    out = []
    for name in DISPLAY_UNITS:
        d = parse_unit(name)
        if d.exponents == unit.exponents and not math.isclose(d.factor, unit.factor,
                                                              rel_tol=1e-12):
            out.append((name, unit.factor / d.factor))
    return out


def si_factor(unit: str | None, variable: str = "?") -> BaseUnit:
    """The BaseUnit of a unit string, dimensionless spellings ('', '1', '-') included:
    value_in_SI = result.factor * value_in_unit.  Raises ValueError like parse_unit."""
    return ONE if is_dimensionless_spelling(unit) else parse_unit(unit, variable)


def same_dimension(a: BaseUnit, b: BaseUnit) -> bool:
    """True when a and b measure the same quantity (equal exponents; factors may differ)."""
    return a.exponents == b.exponents


def dimension_text(u: BaseUnit) -> str:
    """The SI dimension of u as a product of base units, e.g. 'kg m-1 s-2'; '1' when none."""
    return " ".join(f"{n}{e if e != 1 else ''}" for n, e in u.as_dict().items()) or "1"


def known_symbols() -> list[str]:
    """The unit symbols parse_unit knows (each may take an SI prefix if it is a metric unit)."""
    return list(_SYMBOLS)
