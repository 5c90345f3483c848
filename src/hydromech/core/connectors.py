"""Connectors (ports): the points where components meet.

A physical connector carries *across* variables, equal on every connector of a connection set,
and *through* variables, which sum to zero over the set (positive into the component, the
Modelica sign convention).  A signal connector carries one causal value: an output drives the
inputs connected to it.
"""
from __future__ import annotations

import sympy as sp

from .errors import ModelError
from .variables import VarInfo


class Connector:
    """Base of all connectors.  Subclasses list ``across`` and ``through`` as
    (attribute name, unit, description, nominal) tuples and name their ``domain``."""
    domain = "abstract"
    across: tuple = ()
    through: tuple = ()

    def __init__(self, owner, name: str):
        self.owner = owner               # the Component
        self.name = name
        self.vars: dict[str, VarInfo] = {}
        for attr, unit, desc, nominal in self.across + self.through:
            sym = sp.Symbol(f"{owner.name}.{name}.{attr}", real=True)
            self.vars[attr] = VarInfo(sym, unit=unit, description=f"{desc} at {name}",
                                      nominal=nominal, owner=owner.name)
            setattr(self, attr, sym)

    @property
    def full_name(self) -> str:
        return f"{self.owner.name}.{self.name}"

    def across_symbols(self):
        return [getattr(self, a[0]) for a in self.across]

    def through_symbols(self):
        return [getattr(self, t[0]) for t in self.through]

    def __repr__(self):
        return f"<{type(self).__name__} {self.full_name}>"


def check_connectable(where: str, first: Connector, other: Connector) -> None:
    """Raise ModelError, naming ``where`` (the system or composite that connects), when
    ``first`` and ``other`` cannot be connected: a connector to itself, or two domains."""
    if other is first:
        raise ModelError(f"{where}: cannot connect {first.full_name} to itself")
    if first.domain != other.domain:
        raise ModelError(f"{where}: cannot connect {first.full_name} ({first.domain}) to "
                         f"{other.full_name} ({other.domain}): incompatible domains")


class Flange(Connector):
    """Translational flange: position s [m] (across), force f [N] into the component (through)."""
    domain = "translational"
    across = (("s", "m", "position", 1e-3),)
    through = (("f", "N", "force into the component", 1e3),)


class RotationalFlange(Connector):
    """Rotational flange: angle phi [rad] (across), torque tau [N m] into the component
    (through) [@MSL Modelica.Mechanics.Rotational]."""
    domain = "rotational"
    across = (("phi", "rad", "angle", 1.0),)
    through = (("tau", "N m", "torque into the component", 1.0),)


class HydraulicPort(Connector):
    """Hydraulic port: gauge pressure p [Pa] (across), volume flow q [m3/s] into the component."""
    domain = "hydraulic"
    across = (("p", "Pa", "pressure", 1e7),)
    through = (("q", "m3/s", "volume flow into the component", 1e-4),)


class RealInput(Connector):
    """Causal real signal input; its value is the symbol ``self.v`` (unit as declared)."""
    domain = "signal"
    direction = "input"

    def __init__(self, owner, name, unit="", description="", nominal=1.0):
        self.across = (("v", unit, description or "signal", nominal),)
        super().__init__(owner, name)
        # The variable is named after the port itself ("gain.u"), as a Modelica RealInput is.
        sym = sp.Symbol(f"{owner.name}.{name}", real=True)
        self.vars["v"].symbol = sym
        self.v = sym


class RealOutput(RealInput):
    """Causal real signal output; its value is the symbol ``self.v``."""
    direction = "output"
