"""Moved to hydromech.host.fmi_log (the FMU host layer); this name stays the same module."""
import sys as _sys

from .host import fmi_log as _fmi_log

_sys.modules[__name__] = _fmi_log
