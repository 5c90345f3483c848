"""Steady-state start: the states at which every state derivative vanishes.

``steady_state(fmu, start_values)`` solves der(x) = 0 for the continuous states by a damped
Gauss-Newton iteration on the FMU's own Model Exchange interface, with the Jacobian from
fmi2GetDirectionalDerivative (the generated analytic one).  Free integrators make that
Jacobian singular; the least-squares step then leaves those states where they start.  The
result is a dict of state start values to pass to ``hydromech.simulate(start_values=...)``.
"""
from __future__ import annotations

import os

import numpy as np

from .core.errors import SimulationError


def steady_state(fmu, start_values: dict | None = None, *, time: float = 0.0,
                 tol: float = 1e-9, max_iter: int = 50) -> dict:
    """States {name: value} with all derivatives zero (|der(x_i)| <= tol * nominal_i per s),
    starting from the FMU's start values updated by ``start_values`` (parameters and inputs
    included).  Raises SimulationError naming the derivative that does not vanish."""
    from fmpy import read_model_description

    from .host import FmuHost

    path = os.fspath(fmu)
    if not os.path.isfile(path):
        raise SimulationError(f"FMU file {path} does not exist")
    md = read_model_description(path)
    by_name = {v.name: v for v in md.modelVariables}
    # by the variables ModelStructure names: aliases share their value references
    ders = [d.variable for d in md.derivatives]
    der_vrs = [d.valueReference for d in ders]
    states = [d.variable.derivative for d in md.derivatives]
    x_vrs = [s.valueReference for s in states]
    nominal = np.array([float(s.nominal) if s.nominal is not None else 1.0 for s in states])
    host = FmuHost(path, "ModelExchange", name="steady", model_description=md)
    try:
        host.open()
        m = host.fmu
        m.setupExperiment(startTime=time)
        for name, value in (start_values or {}).items():
            if name not in by_name:
                raise SimulationError(f"{os.path.basename(path)} has no variable '{name}'")
            m.setReal([by_name[name].valueReference], [float(value)])
        m.enterInitializationMode()
        m.exitInitializationMode()
        m.enterContinuousTimeMode()
        x = np.array(m.getReal(x_vrs))

        from ctypes import c_double
        n = len(x_vrs)

        def derivatives(x):
            m.setContinuousStates((c_double * n)(*x), n)
            # the modes follow the state (an iterate may cross a friction corner)
            m.enterEventMode()
            host.event_iteration()
            m.enterContinuousTimeMode()
            return np.array(m.getReal(der_vrs))

        f = derivatives(x)
        for _ in range(max_iter):
            if np.all(np.abs(f) <= tol * nominal):
                return {s.name: float(v) for s, v in zip(states, x)}
            J = np.column_stack([m.getDirectionalDerivative(der_vrs, [vr], [1.0])
                                 for vr in x_vrs])
            # scaled least squares: states of 1e7 Pa and 1e-3 m on one footing
            dx = np.linalg.lstsq(J * nominal, -f, rcond=1e-12)[0] * nominal
            step, f_norm = 1.0, np.linalg.norm(f / nominal)
            while step > 1e-4:
                x_new = x + step * dx
                f_new = derivatives(x_new)
                # sufficient decrease: a square-root law (an orifice) makes plain Newton
                # reflect about the root forever
                if np.linalg.norm(f_new / nominal) <= (1 - 1e-2 * step) * f_norm:
                    break
                step /= 2
            x, f = x_new, f_new
        worst = int(np.argmax(np.abs(f) / nominal))
        raise SimulationError(
            f"steady state of {os.path.basename(path)} not found after {max_iter} iterations: "
            f"{ders[worst].name} = {f[worst]:.3g} does not vanish "
            f"(state {states[worst].name} = {x[worst]:.6g})")
    except SimulationError:
        raise
    except Exception as exc:
        host.failed = True
        said = host.said(2)
        raise SimulationError(f"steady state of {os.path.basename(path)}: {exc}"
                              + (f"; the FMU says: {said}" if said else "")) from None
    finally:
        host.terminate(quiet=True)
        host.close()
