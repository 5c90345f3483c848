"""Errors hydromech raises.  Each message names the component, variable, file or channel at fault."""


class HydromechError(Exception):
    """Base of every error hydromech raises on purpose."""


class ModelError(HydromechError):
    """The model is wrong: a bad parameter, connection, or an ill-posed system of equations."""


class BuildError(HydromechError):
    """The generated C could not be compiled or the FMU could not be packaged."""


class SimulationError(HydromechError):
    """A simulation failed (solver failure, FMU error)."""
