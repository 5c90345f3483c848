"""hydromech's benchmarks: scripts run as ``python benchmarks/<name>.py``; as a package
(``from benchmarks import run, baseline``) for the tests of their own code."""
