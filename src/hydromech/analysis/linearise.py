"""Linearisation of an FMU at an operating point, from its analytic Jacobian.

    lin = linearise("rig.fmu", inputs=["u"], outputs=["x_piston"], start_values={"m.m": 11.086})
    f_hz, zeta = lin.eig()
    H = lin.freqresp(np.logspace(0, 3, 400), "u", "x_piston")

The FMU is run through its FMI 2.0 Model Exchange interface (fmpy): instantiate, set up the
experiment, set start values, initialise, optionally move to another time and state, then read
A, B, C, D column by column with fmi2GetDirectionalDerivative.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import SimulationError
from .frequency import freqresp as _freqresp

__all__ = ["LinearModel", "linearise"]


@dataclass
class LinearModel:
    """x' = A x + B u, y = C x + D u: deviations from an operating point.

    A [n x n] (1/s), B [n x m], C [p x n], D [p x m], in the units of the named states, inputs
    and outputs (e.g. B of a pressure state per valve volt: Pa/(s V)).
    x0, u0, y0: the operating point (state, input and output values) it was taken at; t0 [s]
    its time.  ``methods`` says, per output, how its rows were obtained ('jacobian': the FMU's
    directional derivatives, 'fd': central finite differences, 'state'/'input'/'constant':
    trivial rows)."""
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: list
    input_names: list
    output_names: list
    x0: np.ndarray = None
    u0: np.ndarray = None
    y0: np.ndarray = None
    t0: float = 0.0
    methods: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        n, m, p = len(self.state_names), len(self.input_names), len(self.output_names)
        self.A = np.asarray(self.A, dtype=float).reshape(n, n)
        self.B = np.asarray(self.B, dtype=float).reshape(n, m)
        self.C = np.asarray(self.C, dtype=float).reshape(p, n)
        self.D = np.asarray(self.D, dtype=float).reshape(p, m)
        self.state_names, self.input_names = list(self.state_names), list(self.input_names)
        self.output_names = list(self.output_names)
        self.x0 = np.zeros(n) if self.x0 is None else np.asarray(self.x0, float).reshape(n)
        self.u0 = np.zeros(m) if self.u0 is None else np.asarray(self.u0, float).reshape(m)
        self.y0 = np.zeros(p) if self.y0 is None else np.asarray(self.y0, float).reshape(p)

    # ---- selecting channels ---------------------------------------------------------------
    def _index(self, which, names, kind):
        if isinstance(which, (int, np.integer)):
            if not -len(names) <= which < len(names):
                raise ValueError(f"LinearModel: {kind} index {which} out of range; it has "
                                 f"{len(names)} {kind}s")
            return int(which) % len(names)
        try:
            return names.index(which)
        except ValueError:
            raise ValueError(f"LinearModel has no {kind} {which!r}; its {kind}s are "
                             f"{', '.join(names) or 'none'}") from None

    def _one(self, which, names, kind):
        if which is None:
            if len(names) != 1:
                raise ValueError(f"LinearModel has {len(names)} {kind}s "
                                 f"({', '.join(names)}); name the {kind}")
            return 0
        return self._index(which, names, kind)

    def select(self, inputs=None, outputs=None) -> "LinearModel":
        """The subsystem from the given inputs to the given outputs (lists of names or indices,
        None: all), same states."""
        iu = (list(range(len(self.input_names))) if inputs is None else
              [self._index(v, self.input_names, "input") for v in _as_list(inputs)])
        iy = (list(range(len(self.output_names))) if outputs is None else
              [self._index(v, self.output_names, "output") for v in _as_list(outputs)])
        return LinearModel(self.A, self.B[:, iu], self.C[iy], self.D[np.ix_(iy, iu)],
                           self.state_names, [self.input_names[i] for i in iu],
                           [self.output_names[i] for i in iy], self.x0, self.u0[iu],
                           self.y0[iy], self.t0,
                           {self.output_names[i]: self.methods.get(self.output_names[i])
                            for i in iy if self.output_names[i] in self.methods})

    # ---- analysis -------------------------------------------------------------------------
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A [1/s], sorted by magnitude."""
        if self.A.size == 0:
            return np.zeros(0, dtype=complex)
        lam = np.linalg.eigvals(self.A)
        return lam[np.argsort(np.abs(lam), kind="stable")]

    def eig(self, oscillatory_only: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Modes of A as (natural frequencies [Hz], damping ratios [-]), by increasing
        frequency: one entry per complex-conjugate pair lambda = -zeta w0 +- j w0 sqrt(1 -
        zeta^2), f = w0 / (2 pi) = |lambda| / (2 pi), zeta = -Re(lambda) / |lambda| (negative:
        unstable), and one per real eigenvalue (f = |lambda| / (2 pi), zeta = 1 stable, -1
        unstable; f = 0, zeta = nan for an eigenvalue within 1e-11 of the largest magnitude of
        zero, e.g. a free position).  oscillatory_only: drop the real eigenvalues."""
        lam = self.eigenvalues()
        # eigenvalues within rounding of 0 (free positions, conserved quantities) are zero
        tiny = 1e-11 * (np.max(np.abs(lam)) if lam.size else 0.0)
        f, z = [], []
        for v in lam:
            mag = abs(v)
            if mag <= tiny or abs(v.imag) <= 1e-9 * mag:
                if oscillatory_only:
                    continue
                f.append(0.0 if mag <= tiny else mag / (2 * np.pi))
                z.append(np.nan if mag <= tiny else -np.sign(v.real))
            elif v.imag > 0:
                f.append(mag / (2 * np.pi))
                z.append(-v.real / mag)
        f, z = np.array(f), np.array(z)
        order = np.argsort(f, kind="stable")
        return f[order], z[order]

    def is_stable(self, marginal: bool = True) -> bool:
        """True when no mode grows: every eigenvalue of A has a negative real part or, with
        marginal=True, a real part within rounding of zero (1e-11 of the largest |lambda|).
        Exact zeros are common and harmless in hydraulic loops: the sum of two chamber
        pressures behind a closed, critically centred valve is conserved, and no feedback moves
        that eigenvalue.  marginal=False: asymptotic stability (every Re(lambda) < 0)."""
        lam = self.eigenvalues()
        if lam.size == 0:
            return True
        if not marginal:
            return bool(np.all(lam.real < 0))
        return bool(np.all(lam.real <= 1e-11 * np.max(np.abs(lam))))

    def freqresp(self, f_hz, input=None, output=None) -> np.ndarray:
        """Frequency response of channel input -> output at f_hz [Hz] (complex, units of the
        output per unit of the input), a 1-D array like f_hz.  input/output: names or indices;
        may be omitted when the model has only one."""
        iu = self._one(input, self.input_names, "input")
        iy = self._one(output, self.output_names, "output")
        H = _freqresp(self.A, self.B[:, [iu]], self.C[[iy]], self.D[[iy]][:, [iu]], f_hz)
        return H[:, 0, 0]

    def dcgain(self, input=None, output=None) -> float:
        """Static gain -C A^-1 B + D of channel input -> output (inf when A is singular)."""
        iu = self._one(input, self.input_names, "input")
        iy = self._one(output, self.output_names, "output")
        if self.A.size == 0:
            return float(self.D[iy, iu])
        try:
            x = np.linalg.solve(self.A, self.B[:, iu])
        except np.linalg.LinAlgError:
            return np.inf
        return float(-self.C[iy] @ x + self.D[iy, iu])

    def to_scipy(self):
        """The model as a scipy.signal.StateSpace (continuous time)."""
        from scipy.signal import StateSpace
        return StateSpace(self.A, self.B, self.C, self.D)

    def to_control(self):
        """The model as a python-control StateSpace (continuous time; ``pip install control``)
        with the states, inputs and outputs named as here; time in s, frequencies of its
        methods in rad/s (python-control's convention, not Hz)."""
        try:
            import control
        except ImportError:
            raise ImportError("LinearModel.to_control needs the package 'control' (python-"
                              "control): pip install control") from None
        names = dict(states=[str(n) for n in self.state_names],
                     inputs=[str(n) for n in self.input_names],
                     outputs=[str(n) for n in self.output_names])
        if not self.state_names:            # a static gain: no states
            names.pop("states")
            return control.ss([], np.zeros((0, self.D.shape[1])),
                              np.zeros((self.D.shape[0], 0)), self.D, dt=0, **names)
        return control.ss(self.A, self.B, self.C, self.D, dt=0, **names)

    def __str__(self):
        return (f"LinearModel: {len(self.state_names)} states, inputs "
                f"{self.input_names}, outputs {self.output_names}")


def _as_list(v):
    return [v] if isinstance(v, (str, int, np.integer)) else list(v)


# ---- FMU linearisation ---------------------------------------------------------------------

def linearise(fmu, inputs=None, outputs=None, *, start_values=None, t: float = 0.0,
              states=None, method: str = "jacobian", fd_step: float = 6e-6) -> LinearModel:
    """Linearise an FMU (or a hydromech System) at an operating point.

    fmu: path of an FMI 2.0 FMU with Model Exchange, or a hydromech System (exported to a
    temporary FMU first).  inputs: names of causality-input variables (default: all inputs).
    outputs: names of any real variables (default: all outputs); outputs, derivatives and
    states come from the Jacobian, parameters and constants give zero rows.  start_values:
    {name: value} set before initialisation (parameters, inputs, initial states), in the
    variables' units.  t [s]: the start time of the experiment, i.e. the operating point's
    time.  states: continuous state values {name: value} or an array in the FMU's state order,
    set after initialisation (followed by an event iteration so that the frozen modes of
    switching functions match the new state).

    A = d der(x)/dx [1/s], B = d der(x)/du, C = dy/dx, D = dy/du: one column per state or input,
    each read with one fmi2GetDirectionalDerivative call (method='jacobian').  An output that
    is neither an output nor a derivative in the model description (a local variable) is tried
    the same way on a separate instance; if the FMU refuses, its rows are central finite
    differences through fmi2SetContinuousStates / fmi2SetReal and fmi2GetReal, with the step
    fd_step times max(|value|, nominal).  method='fd' uses finite differences for every row
    (a check of the analytic Jacobian).  Which way each output's rows were obtained is recorded
    in LinearModel.methods.  Returns the LinearModel with x0, u0, y0 at the operating point."""
    if method not in ("jacobian", "fd"):
        raise ValueError(f"linearise: method must be 'jacobian' or 'fd', got {method!r}")
    tmp = None
    try:
        if hasattr(fmu, "export_fmu") and not isinstance(fmu, (str, os.PathLike)):
            tmp = tempfile.mkdtemp(prefix="hm_lin_")
            fmu = fmu.export_fmu(os.path.join(tmp, f"{fmu.name}.fmu"))
        return _linearise_file(os.fspath(fmu), inputs, outputs, start_values or {}, float(t),
                               states, method, float(fd_step))
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


class _Session:
    """One Model Exchange instance of the FMU (an FmuHost), initialised at the operating point.
    The FMU's log messages are collected (not printed) so that a failure can quote them."""

    def __init__(self, md, path, start_values, t, states, state_vrs):
        from ..host import FmuHost

        self.md = md
        self.nx = len(state_vrs)
        self.host = FmuHost(path, "ModelExchange", name="linearise", model_description=md)
        self.host.open()
        self.fmu = self.host.fmu
        self._messages = self.host.messages
        self.alive, self.failed = True, False
        try:
            self.fmu.setupExperiment(startTime=t)
            _set_values(self.fmu, md, start_values)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
            self.host.event_iteration()
            self.fmu.enterContinuousTimeMode()
            self.fmu.setTime(t)
            if states is not None:
                self.set_states(_state_vector(states, md, state_vrs, self.get_states()))
                if md.numberOfEventIndicators:
                    self.fmu.enterEventMode()
                    self.host.event_iteration()
                    self.fmu.enterContinuousTimeMode()
        except Exception as exc:
            err = self.error(exc, f"initialisation at t = {t} s") if _is_fmi_error(exc) else None
            self.close()
            if err is not None:
                raise err from exc
            raise

    def error(self, exc, doing):
        """A SimulationError saying what failed, with the FMU's own messages."""
        self.failed = True                  # an instance in the error state is only freed
        log = "; ".join(text for status, _, text in self._messages[-5:] if status > 0)
        return SimulationError(f"linearise: {self.md.modelName}: {doing} failed: {exc}"
                               + (f"; the FMU says: {log}" if log else ""))

    def get_states(self):
        x = np.zeros(self.nx)
        if self.nx:
            self.fmu.getContinuousStates(_ptr(x), self.nx)
        return x

    def set_states(self, x):
        x = np.ascontiguousarray(x, dtype=float)
        if self.nx:
            self.fmu.setContinuousStates(_ptr(x), self.nx)

    def nominals(self):
        x = np.ones(self.nx)
        if self.nx:
            try:
                self.fmu.getNominalsOfContinuousStates(_ptr(x), self.nx)
            except Exception:
                x[:] = 1.0
        return x

    def close(self):
        """Terminate (unless failed), free the instance, remove its extraction folder."""
        if self.alive:
            self.alive = False
            self.host.failed = self.host.failed or self.failed
            self.host.terminate(quiet=True)
            self.host.close()


def _is_fmi_error(exc):
    from fmpy.fmi1 import FMICallException
    return isinstance(exc, FMICallException)


def _ptr(a):
    from ctypes import POINTER, c_double
    return a.ctypes.data_as(POINTER(c_double))


def _linearise_file(path, inputs, outputs, start_values, t, states, method, fd_step):
    from fmpy import read_model_description

    if not os.path.isfile(path):
        raise FileNotFoundError(f"linearise: FMU file {path} does not exist")
    md = read_model_description(path)
    if md.modelExchange is None:
        raise ValueError(f"linearise: {os.path.basename(path)} has no Model Exchange interface; "
                         "linearisation needs fmi2SetContinuousStates and the derivatives")
    if method == "jacobian" and not md.modelExchange.providesDirectionalDerivative:
        warnings.warn(f"linearise: {os.path.basename(path)} does not provide directional "
                      "derivatives; using finite differences", stacklevel=3)
        method = "fd"
    by_name = {v.name: v for v in md.modelVariables}

    ders = [u.variable for u in md.derivatives]
    state_vars = [d.derivative for d in ders]
    x_vrs = [v.valueReference for v in state_vars]
    dx_vrs = [v.valueReference for v in ders]
    state_names = [v.name for v in state_vars]

    if inputs is None:
        in_vars = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    else:
        in_vars = []
        for name in _as_list(inputs):
            v = _lookup(by_name, name, "input")
            if v.causality != "input" or v.type != "Real":
                raise ValueError(f"linearise: {name!r} is not a real input of the FMU "
                                 f"(causality {v.causality}); inputs are "
                                 f"{', '.join(_names(md, 'input')) or 'none'}")
            in_vars.append(v)
    if outputs is None:
        out_vars = [u.variable for u in md.outputs]
    else:
        out_vars = [_lookup(by_name, name, "output") for name in _as_list(outputs)]
        for v in out_vars:
            if v.type != "Real":
                raise ValueError(f"linearise: output {v.name!r} is a {v.type}, not a Real")
    u_vrs = [v.valueReference for v in in_vars]

    declared = {u.variable.valueReference for u in md.outputs} | set(dx_vrs)
    kinds = {}          # output name -> 'state', 'input', 'constant', 'declared', 'local'
    for v in out_vars:
        vr = v.valueReference
        if vr in x_vrs:
            kinds[v.name] = "state"
        elif vr in u_vrs:
            kinds[v.name] = "input"
        elif v.causality in ("parameter", "calculatedParameter") or \
                v.variability in ("constant", "fixed", "tunable"):
            kinds[v.name] = "constant"
        elif vr in declared:
            kinds[v.name] = "declared"
        else:
            kinds[v.name] = "local"

    local_method = method
    ses = _Session(md, path, start_values, t, states, x_vrs)
    try:
        x0 = ses.get_states()
        u0 = np.array(ses.fmu.getReal(u_vrs)) if u_vrs else np.zeros(0)
        y0 = np.array(ses.fmu.getReal([v.valueReference for v in out_vars])) \
            if out_vars else np.zeros(0)
        nominal_x = ses.nominals()
        nominal_u = np.array([_nominal(v) for v in in_vars])
        jac_rows = [v for v in out_vars if kinds[v.name] == "declared"]
        local_rows = [v for v in out_vars if kinds[v.name] == "local"]
        if method == "jacobian":
            AB_C = _jacobian(ses, dx_vrs + [v.valueReference for v in jac_rows],
                             x_vrs + u_vrs)
        else:
            AB_C = _finite_differences(ses, dx_vrs + [v.valueReference for v in jac_rows],
                                       x0, nominal_x, u_vrs, u0, nominal_u, fd_step)
    except Exception as exc:
        if _is_fmi_error(exc):
            raise ses.error(exc, f"the {method} linearisation") from exc
        raise
    finally:
        ses.close()
    local = np.zeros((len(local_rows), len(x_vrs) + len(u_vrs)))
    if local_rows:
        if method == "jacobian":
            local, local_method = _local_rows(md, path, start_values, t, states, x_vrs,
                                              local_rows, u_vrs, x0, nominal_x, u0,
                                              nominal_u, fd_step)
        else:
            local = _local_differences(md, path, start_values, t, states, x_vrs,
                                       [v.valueReference for v in local_rows], x0, nominal_x,
                                       u_vrs, u0, nominal_u, fd_step)

    nx, nu = len(x_vrs), len(u_vrs)
    A, B = AB_C[:nx, :nx], AB_C[:nx, nx:]
    rows_decl = {v.name: AB_C[nx + i] for i, v in enumerate(jac_rows)}
    rows_local = {v.name: local[i] for i, v in enumerate(local_rows)}
    C = np.zeros((len(out_vars), nx))
    D = np.zeros((len(out_vars), nu))
    methods = {}
    for i, v in enumerate(out_vars):
        k = kinds[v.name]
        if k == "state":
            C[i, x_vrs.index(v.valueReference)] = 1.0
            methods[v.name] = "state"
        elif k == "input":
            D[i, u_vrs.index(v.valueReference)] = 1.0
            methods[v.name] = "input"
        elif k == "constant":
            methods[v.name] = "constant"
        else:
            row = rows_decl[v.name] if k == "declared" else rows_local[v.name]
            C[i], D[i] = row[:nx], row[nx:]
            methods[v.name] = method if k == "declared" else local_method
    return LinearModel(A, B, C, D, state_names, [v.name for v in in_vars],
                       [v.name for v in out_vars], x0, u0, y0, t, methods)


def _jacobian(ses, unknowns, knowns):
    """Columns d unknowns / d known_j by fmi2GetDirectionalDerivative."""
    J = np.zeros((len(unknowns), len(knowns)))
    if not unknowns:
        return J
    for j, vr in enumerate(knowns):
        J[:, j] = ses.fmu.getDirectionalDerivative(unknowns, [vr], [1.0])
    return J


def _finite_differences(ses, unknowns, x0, nominal_x, u_vrs, u0, nominal_u, rel):
    """Central differences of the reals ``unknowns`` w.r.t. the states and the inputs."""
    nx = x0.size
    J = np.zeros((len(unknowns), nx + len(u_vrs)))
    if not unknowns:
        return J

    def read():
        return np.array(ses.fmu.getReal(list(unknowns)))

    for j in range(nx):
        h = rel * max(abs(x0[j]), abs(nominal_x[j]))
        x = x0.copy()
        x[j] = x0[j] + h
        ses.set_states(x)
        yp = read()
        x[j] = x0[j] - h
        ses.set_states(x)
        ym = read()
        J[:, j] = (yp - ym) / (2 * h)
    ses.set_states(x0)
    for j, vr in enumerate(u_vrs):
        h = rel * max(abs(u0[j]), abs(nominal_u[j]))
        ses.fmu.setReal([vr], [u0[j] + h])
        yp = read()
        ses.fmu.setReal([vr], [u0[j] - h])
        ym = read()
        ses.fmu.setReal([vr], [u0[j]])
        J[:, nx + j] = (yp - ym) / (2 * h)
    return J


def _local_rows(md, path, start_values, t, states, x_vrs, rows, u_vrs, x0, nominal_x, u0,
                nominal_u, fd_step):
    """Rows of local variables: directional derivatives if this FMU accepts them (tried on a
    throw-away instance: a refusal may leave an instance in the error state), else central
    differences."""
    unknowns = [v.valueReference for v in rows]
    ses = _Session(md, path, start_values, t, states, x_vrs)
    try:
        J = _jacobian(ses, unknowns, x_vrs + u_vrs)
        if np.all(np.isfinite(J)):
            return J, "jacobian"
    except Exception:
        ses.failed = True                   # refused: the instance may be in the error state
    finally:
        ses.close()
    return _local_differences(md, path, start_values, t, states, x_vrs, unknowns, x0,
                              nominal_x, u_vrs, u0, nominal_u, fd_step), "fd"


def _local_differences(md, path, start_values, t, states, x_vrs, unknowns, x0, nominal_x,
                       u_vrs, u0, nominal_u, fd_step):
    """Finite differences of the variables ``unknowns`` (value references) on a session of
    their own, an FMI error named as such."""
    ses = _Session(md, path, start_values, t, states, x_vrs)
    try:
        return _finite_differences(ses, unknowns, x0, nominal_x, u_vrs, u0, nominal_u,
                                   fd_step)
    except Exception as exc:
        if _is_fmi_error(exc):
            raise ses.error(exc, "finite differences of local variables") from exc
        raise
    finally:
        ses.close()


# ---- helpers -------------------------------------------------------------------------------

def _names(md, causality):
    return [v.name for v in md.modelVariables if v.causality == causality]


def _lookup(by_name, name, kind):
    try:
        return by_name[name]
    except KeyError:
        close = [n for n in by_name if n.lower().endswith(str(name).lower().split(".")[-1])]
        hint = f"; similar: {', '.join(close[:8])}" if close else ""
        raise ValueError(f"linearise: the FMU has no variable {name!r} (asked for as "
                         f"{kind}){hint}") from None


def _nominal(v):
    try:
        nom = float(v.nominal) if v.nominal is not None else 1.0
    except (TypeError, ValueError):
        nom = 1.0
    return nom if nom != 0 else 1.0


def _set_values(fmu, md, values):
    by_name = {v.name: v for v in md.modelVariables}
    for name, value in values.items():
        v = _lookup(by_name, name, "start value")
        vr = [v.valueReference]
        if v.type == "Real":
            fmu.setReal(vr, [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            fmu.setInteger(vr, [int(value)])
        elif v.type == "Boolean":
            fmu.setBoolean(vr, [bool(value)])
        elif v.type == "String":
            fmu.setString(vr, [str(value)])
        else:
            raise ValueError(f"linearise: cannot set {name!r} of type {v.type}")


def _state_vector(states, md, state_vrs, current):
    """States given as {name: value} (others keep their value) or as a full array."""
    if isinstance(states, dict):
        x = current.copy()
        by_vr = {vr: i for i, vr in enumerate(state_vrs)}
        by_name = {v.name: v for v in md.modelVariables}
        for name, value in states.items():
            v = _lookup(by_name, name, "state")
            if v.valueReference not in by_vr:
                raise ValueError(f"linearise: {name!r} is not a continuous state; the states "
                                 "are " + ", ".join(_state_names_of(md, state_vrs)))
            x[by_vr[v.valueReference]] = float(value)
        return x
    x = np.asarray(states, dtype=float).reshape(-1)
    if x.size != len(state_vrs):
        raise ValueError(f"linearise: states has {x.size} values, the FMU has "
                         f"{len(state_vrs)} states ({', '.join(_state_names_of(md, state_vrs))})")
    return x


def _state_names_of(md, vrs):
    names = {}
    for v in md.modelVariables:          # an alias shares its variable's vr and comes after it
        names.setdefault(v.valueReference, v.name)
    return [names[vr] for vr in vrs]
