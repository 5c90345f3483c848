"""Component library: hydraulic (with power_unit, valves and line), translational, rotational,
structure and signal components, assemblies made of them (a servo-hydraulic actuator), and
the adaptors that cut a connection into FMU signals."""
from . import (adaptors, assemblies, hydraulic, line, power_unit, rotational, signal, structure,
               translational, valves)

__all__ = ["adaptors", "assemblies", "hydraulic", "line", "power_unit", "rotational", "signal",
           "structure", "translational", "valves"]
