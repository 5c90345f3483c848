"""examples/ is importable through pytest's pythonpath (pyproject.toml)."""
import os

SHARED = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared")
