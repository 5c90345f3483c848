"""MODEL.py for ``hydromech diagnose``: the demonstration rig (updated parameters) as modelled
without rod friction."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_rig import build_rig as _build_rig  # noqa: E402


def build_rig():
    """The updated rig, rigid interface, position control, no friction model."""
    return _build_rig("updated", friction=False)
