"""hydromech: virtual servo-hydraulic test rigs, compiled to FMI 2.0 FMUs.

    from hydromech import System
    from hydromech.components import translational as tr
    sys = System("msd"); ...
    fmu = sys.export_fmu("msd.fmu")
    res = hydromech.simulate(fmu, stop_time=2.0, output=["m.s"])

Library messages go to the ``hydromech`` logger (``logging.getLogger("hydromech")``), silent
unless the application configures logging (the command line's -v/-q do).
"""
import logging as _logging

from .core import (REQUIRED, BuildError, Component, HydromechError, ModelError, Option, Param,
                   SimulationError, System, der, time)
from .simulation import simulate
from .initialise import steady_state
from . import diagnose  # noqa: E402  (callable: hydromech.diagnose(system, recording, ...))
from . import study  # noqa: E402,F401  (hydromech.study.run, grid, sample, tune_controller)

__all__ = ["System", "Component", "Param", "Option", "REQUIRED", "der", "time", "simulate", "steady_state", "diagnose",
           "HydromechError",
           "ModelError", "BuildError", "SimulationError"]
__version__ = "0.1.0"          # the one version: pyproject.toml reads it from here

_logging.getLogger("hydromech").addHandler(_logging.NullHandler())
