"""FMU export: the fixed C runtime (runtime/), modelDescription.xml and the build.

    from hydromech.fmu_export import export_fmu, build_fmu
    export_fmu(system, "rig.fmu")       # a System: compile, generate C, build
    build_fmu(info, "rig.fmu")          # info: ModelInfo from the code generator
"""
from .build import build_fmu, find_compiler
from .errors import BuildError
from .export import export_fmu
from .model_description import model_description_xml, model_identifier
from .model_info import ModelInfo, ScalarVariable
from .units import BaseUnit, parse_unit

__all__ = ["export_fmu", "build_fmu", "find_compiler", "BuildError", "model_description_xml",
           "model_identifier", "ModelInfo", "ScalarVariable", "BaseUnit", "parse_unit"]
