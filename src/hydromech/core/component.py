"""Component: the base of every model part (Modelica's partial models, MTK's components).

A component declares parameters as class attributes (:class:`Param`), its connectors and
internal variables in :meth:`setup`, and its physics in :meth:`equations` as sympy expressions.
A bare expression ``e`` in the list means ``e = 0``.
"""
from __future__ import annotations

import re

import sympy as sp

from .connectors import Connector, RealInput, RealOutput
from .errors import ModelError
from .variables import Param, ParamInfo, VarInfo, der, time

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


class Component:
    """Base class.  ``Component(name, **parameter_values)``.

    Subclasses: declare ``Param`` class attributes, override :meth:`setup` to create connectors
    (:meth:`add_port`, :meth:`input`, :meth:`output`) and variables (:meth:`variable`), and
    :meth:`equations` to return the component's equations.
    """

    def __init__(self, name: str, **params):
        if not isinstance(name, str) or not _NAME.match(name):
            raise ModelError(f"component name {name!r} must be an identifier (letters, digits, _)")
        self.name = name
        self.ports: dict[str, Connector] = {}
        self.vars: dict[str, VarInfo] = {}
        self.params: dict[str, ParamInfo] = {}
        declared = self.param_declarations()
        unknown = set(params) - set(declared)
        if unknown:
            raise ModelError(f"{type(self).__name__} '{name}': unknown parameter(s) "
                             f"{', '.join(sorted(unknown))}; it has {', '.join(declared) or 'none'}")
        for pname, decl in declared.items():
            info = ParamInfo(sp.Symbol(f"{name}.{pname}", real=True), decl.default, decl.unit,
                             decl.description, decl.min, decl.max, decl.min_inclusive,
                             decl.max_inclusive, owner=name, fit=decl.fit,
                             tunable=decl.tunable)
            value = params.get(pname, decl.default)
            info.check(value)
            info.value = float(value)
            self.params[pname] = info
            setattr(self, pname, info.symbol)
        self.setup()

    # ---- declarations -------------------------------------------------------------------
    @classmethod
    def param_declarations(cls) -> dict[str, Param]:
        """All Param declarations of this class and its bases, in declaration order."""
        out: dict[str, Param] = {}
        for klass in reversed(cls.__mro__):
            for key, val in vars(klass).items():
                if isinstance(val, Param):
                    out[key] = val
        return out

    def setup(self) -> None:
        """Create connectors and variables.  Override in subclasses."""

    def equations(self) -> list:
        """The component's equations (sympy Eq or expressions meaning expr = 0)."""
        return []

    def add_port(self, cls, name: str, **kwargs) -> Connector:
        """Declare a connector of class ``cls`` called ``name`` and return it."""
        if name in self.ports:
            raise ModelError(f"component '{self.name}': port {name} declared twice")
        c = cls(self, name, **kwargs)
        self.ports[name] = c
        return c

    def input(self, name, unit="", description="", nominal=1.0) -> RealInput:
        """Declare a causal real input [unit]."""
        return self.add_port(RealInput, name, unit=unit, description=description, nominal=nominal)

    def output(self, name, unit="", description="", nominal=1.0) -> RealOutput:
        """Declare a causal real output [unit]."""
        return self.add_port(RealOutput, name, unit=unit, description=description, nominal=nominal)

    def variable(self, name, unit="", description="", start=0.0, nominal=1.0,
                 state_select="default", min=None, max=None) -> sp.Symbol:
        """Declare an internal time-varying variable and return its symbol ``<comp>.<name>``."""
        if name in self.vars:
            raise ModelError(f"component '{self.name}': variable {name} declared twice")
        sym = sp.Symbol(f"{self.name}.{name}", real=True)
        self.vars[name] = VarInfo(sym, unit, description, float(start), float(nominal),
                                  min, max, state_select, owner=self.name)
        return sym

    def set_start(self, name: str, value: float) -> None:
        """Set the start value of internal variable ``name``."""
        if name not in self.vars:
            raise ModelError(f"component '{self.name}' has no variable {name}")
        self.vars[name].start = float(value)

    # ---- helpers usable inside equations ------------------------------------------------
    der = staticmethod(der)
    time = time

    def all_vars(self) -> list[VarInfo]:
        """Internal and connector variables of this component."""
        out = list(self.vars.values())
        for p in self.ports.values():
            out.extend(p.vars.values())
        return out

    def __repr__(self):
        return f"<{type(self).__name__} '{self.name}'>"
