"""Component library: hydraulic, translational, structure and signal components."""
from . import hydraulic, signal, structure, translational

__all__ = ["hydraulic", "signal", "structure", "translational"]
