"""Component library: hydraulic (with power_unit, valves and line), translational, rotational,
structure and signal components."""
from . import hydraulic, line, power_unit, rotational, signal, structure, translational, valves

__all__ = ["hydraulic", "line", "power_unit", "rotational", "signal", "structure",
           "translational", "valves"]
