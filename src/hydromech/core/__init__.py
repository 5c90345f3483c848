"""Model objects: variables, connectors, components and systems."""
from .component import Component
from .connectors import (Connector, Flange, HydraulicPort, RealInput, RealOutput,
                         RotationalFlange)
from .errors import BuildError, HydromechError, ModelError, SimulationError
from .system import System
from .variables import REQUIRED, Option, Param, der, time

__all__ = ["Component", "Connector", "Flange", "HydraulicPort", "RealInput", "RealOutput",
           "RotationalFlange", "BuildError", "HydromechError", "ModelError", "SimulationError",
           "System", "Param", "Option", "REQUIRED", "der", "time"]
