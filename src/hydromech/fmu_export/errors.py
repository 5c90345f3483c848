"""Errors of the FMU exporter.

BuildError is hydromech's own (hydromech.BuildError): the FMU could not be built — no C
compiler, the compiler failed (the message carries its stderr), or the compiled model.c does
not match the ModelInfo it was exported with."""
from ..core.errors import BuildError

__all__ = ["BuildError"]
