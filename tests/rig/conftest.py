"""examples/ is importable through pytest's pythonpath (pyproject.toml)."""
