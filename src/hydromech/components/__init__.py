"""Component library: hydraulic, translational, rotational, structure and signal components."""
from . import hydraulic, rotational, signal, structure, translational

__all__ = ["hydraulic", "rotational", "signal", "structure", "translational"]
