"""hydromech's benchmarks: scripts run as ``python benchmarks/<name>.py``; as a package
(``from benchmarks import run, baseline``) for the tests of their own code."""

import os as _os
import platform as _platform


def machine() -> str:
    """'<CPU model>, <n> cores, Python <version>': the machine a benchmark table was measured
    on (the CPU's model name from /proc/cpuinfo where there is one)."""
    cpu = _platform.processor() or _platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if "model name" in line)
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {_os.cpu_count()} cores, Python {_platform.python_version()}"
