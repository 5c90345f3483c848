"""Component library: hydraulic (with power_unit, valves and line), translational, rotational,
structure and signal components, and the adaptors that cut a connection into FMU signals."""
from . import adaptors, hydraulic, line, power_unit, rotational, signal, structure, translational, valves

__all__ = ["adaptors", "hydraulic", "line", "power_unit", "rotational", "signal", "structure",
           "translational", "valves"]
