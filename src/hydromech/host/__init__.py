"""FMU sessions: the one place where hydromech hosts an FMU through fmpy -- for simulate (the
fmpy loop and the one-call ``hm_run_table`` path), the steady state, linearisation, the
diagnosis runner and, through simulate, the studies -- and fmpy's logging.

``FmuHost`` is a context manager that extracts the FMU to a temporary folder, reads its
model description, instantiates it (Co-Simulation or Model Exchange) with hydromech's
permanent fmpy logger under a name unique in the process, collects the FMU's messages,
bounds the event iteration, resets, and at the end terminates, frees the instance and removes
the extraction folder (also after an exception).  ``fmi_log`` is that permanent logger.
"""
from .session import FmuHost, unique_name

__all__ = ["FmuHost", "unique_name"]
