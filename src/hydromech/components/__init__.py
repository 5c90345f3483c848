"""Component library: hydraulic (with power_unit and line), translational, rotational,
structure and signal components."""
from . import hydraulic, line, power_unit, rotational, signal, structure, translational

__all__ = ["hydraulic", "line", "power_unit", "rotational", "signal", "structure",
           "translational"]
