"""Candidate physics: transformations that add a missing effect to a System as real components.

Each :class:`Candidate` knows the effect it stands for (the report vocabulary, :data:`EFFECTS`),
where in the model it acts, the FMU parameters to fit with a search range, a starting guess
and physical limits, how to turn fitted FMU parameters into the effect's parameters, and a
signature: the operating conditions and channel units where its mismatch should concentrate.

Candidates come from the model's STRUCTURE and the DATA, never from names:

* the structure: the mechanical connection sets (nodes of the connection graph) with inertia
  or a drive, both sides of every force sensor, the signal paths from each recorded input to
  the plant, the recorded outputs, the parameters a component declares uncertain
  (``Param(..., fit=(lo, hi))``), the hydraulic components present;
* the data (:class:`Context`): the spread of each recorded channel and its unit, the record's
  length and sample interval; every range is a multiple of a scale derived from them or from
  the component's own values.

The library is a registry: a maker ``maker(system, ctx) -> list[Candidate]`` decorated with
``@effect("name", ...)`` is run by :func:`candidates_for`; its effect names join
:data:`EFFECTS`.  A user adds an effect by writing one decorated function.

Effects and where they are placed (see each maker's docstring):

=====================  ========================================================================
play                   a tr.Play (ro.Backlash) between each force (torque) sensor flange
                       and the rest of its connection set (either side; a body is given to
                       a side left without inertia, see PLAY_SIDE_MASS); every IdealGear
                       made a GearWithBacklash; an existing gap: refitted
friction               Coulomb + viscous friction to ground at every mechanical place (a
                       translational or rotational connection set with a body, a drive, or
                       a force / torque sensor flange, not rigidly fixed); an existing
                       Stribeck friction there: refitted
friction_asymmetric    the same with its own level per sliding direction; an existing
                       StribeckFriction: replaced by AsymmetricStribeckFriction
dead_time              a sg.TransportDelay in each signal connection on a path from a recorded
                       input to the plant (a physical component's signal input) or, in a
                       model without one, into a dynamic signal block; and on each path
                       from a sensor's signal into a block of such a path (the feedback)
gain                   a sg.Gain in such a connection; at a ServoValve4Way its own K_v
sensor_offset          a constant added to each recorded output
entrained_air          a DoubleActingCylinder replaced by an EntrainedAirCylinder, a Volume
                       (a chamber, a hose) by an EntrainedAirVolume, and all Volumes at once
                       with one air fraction
leakage                the cross-piston leakage C_leak of each cylinder, the internal one of
                       each hydraulic motor; a hy.LaminarResistance
                       across each Piston (from its port_A node to its port_B node)
valve_underlap         the null-position land area A_leak of each servo valve, the land
                       clearance leakage G_leak of each directional valve
supply_sag             a line resistance and a volume between a PressureSource and a 4-way
                       valve
structural_mode        a tr.Resonator on each flange of a ModalStructure; the domain's
                       Resonator (tr / ro) at every other mechanical place with inertia; in a
                       model without mechanical places a sg.SecondOrder after the signal
                       block driving each recorded output
parameter              every parameter declared uncertain (``Param(fit=...)``; an offset
                       declared ``Param(fit="offset")`` within +- its channel's
                       spread), and the coefficients of every TransferFunction (see
                       FittableTransferFunction)
sensor_gain            each recorded output multiplied by a fitted factor (a calibration
                       error; a separate effect from ``gain``, which acts on a command)
=====================  ========================================================================

Parameters that are zero in the model (a PID's K_i = 0, a zero numerator coefficient) cannot
be scaled relative to their value and are skipped by the ``parameter`` maker: a zero there
is a choice of structure, and the dedicated effects (leakage, underlap) carry their own
scales.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Callable

import networkx as nx
import numpy as np
import sympy as sp

from ..compiler.connections import connection_graph
from ..components import hydraulic as hy
from ..components import rotational as ro
from ..components import signal as sg
from ..components import structure as st
from ..components import translational as tr
from ..components import valves as va
from ..core.connectors import RealInput, RealOutput
from ..core.system import System
from ..core.variables import ParamInfo
from ..core.variables import der as _der

INF = math.inf


# ---- what a fit needs -------------------------------------------------------------------------
@dataclass
class FitParam:
    """One fitted FMU parameter: full name, search range [lower, upper] and start in SI
    units; ``log`` fits the logarithm (positive scale parameters), otherwise the value
    itself; ``limit`` = (lo, hi) the physical bounds the range may be widened to when a fit
    ends at a bound (None: the range already is the physical limit; for a log parameter a
    lower limit of 0 means any positive value)."""
    name: str
    lower: float
    upper: float
    initial: float
    log: bool = True
    limit: tuple[float, float] | None = None

    def to_unit(self, value):
        """Physical value [SI] -> the optimiser's coordinate."""
        return np.log(value) if self.log else value / self.scale

    def from_unit(self, x):
        """The optimiser's coordinate -> physical value [SI]."""
        return float(np.exp(x)) if self.log else float(x * self.scale)

    @property
    def scale(self):
        """Scale [SI] of a linearly fitted parameter: the larger magnitude of its range."""
        return max(abs(self.lower), abs(self.upper), 1e-300)


@dataclass
class Candidate:
    """A missing effect, as a transformation of the model plus what to fit."""
    effect: str
    component: str                      # where: component or connection, in the model's names
    description: str                    # in an engineer's words
    params: list[FitParam]
    build: Callable[[System], System] | None   # None: only parameters change
    translate: Callable[[dict], dict]   # fitted FMU parameters -> effect parameters (SI)
    conditions: tuple = ()              # operating conditions the mismatch should follow
    units: tuple = ()                   # units of the channels it should show in
    fixed: dict = field(default_factory=dict)   # FMU parameters set but not fitted
    complexity: int = 1                 # 0: a parameter of the model, 1: new physics
    tie: dict = field(default_factory=dict)     # parameter -> the fitted one it equals
    adds: str = ""                      # name of the component it adds (one of each at most)
    rough: bool = False                 # residual has many local minima (impacts): screen densely
    #: two fitted parameters whose agreement within their uncertainty makes this candidate
    #: the simpler effect in disguise (e.g. the friction levels of the two directions)
    equal_when_simpler: tuple = ()
    #: the principal parameter's value at which a built candidate changes nothing (an
    #: inserted gain's 1); None: none in its range, or a refit (its model's own value)
    neutral: float | None = None

    @property
    def key(self) -> str:
        """Unique name of the candidate: ``effect:component``."""
        return f"{self.effect}:{self.component}"

    def spec(self) -> "FitSpec":
        """What a fit needs, without the (unpicklable) transformation functions."""
        return FitSpec(self.key, self.params, self.fixed, self.tie, self.rough)


@dataclass
class FitSpec:
    """The fitted parameters of a candidate, picklable for worker processes."""
    key: str
    params: list[FitParam]
    fixed: dict
    tie: dict
    rough: bool = False


@dataclass
class Context:
    """What the data say, passed to every maker.

    outputs: recorded output channels (model outputs of the same name); inputs: recorded
    input channels (model inputs of the same name, or already played back inside the model
    by a component ``<name>_recorded``); scale: channel -> recorded spread (std) [SI];
    units: channel -> unit string of the model output ('m', 'N', 'Pa', 'V', '', ...);
    duration: record length [s]; dt: fit-grid sample interval [s]."""
    outputs: list[str]
    inputs: list[str]
    scale: dict[str, float]
    units: dict[str, str]
    duration: float
    dt: float

    @classmethod
    def legacy(cls, system: System, outputs, channel_scale: dict) -> "Context":
        """A Context from the former call ``candidates_for(system, outputs, channel_scale)``:
        units from the model's outputs, record length and interval from the recorded tables
        played back inside the model (10 s at 1 ms when there are none)."""
        outputs = list(outputs)
        units = {ch: system.outputs[ch][0].unit for ch in outputs if ch in system.outputs}
        duration, dt, inputs = 10.0, 1e-3, []
        for comp in system.components.values():
            if isinstance(comp, sg.TablePlayback):
                t = comp.times
                if t.size > 1:
                    duration, dt = float(t[-1] - t[0]), float(np.median(np.diff(t)))
                if comp.name.endswith("_recorded"):
                    inputs.append(comp.name[:-len("_recorded")])
        return cls(outputs, inputs, dict(channel_scale), units, duration, max(dt, 1e-300))


# ---- the registry -----------------------------------------------------------------------------
_MAKERS: list[tuple[tuple[str, ...], Callable]] = []
_NAMES: list[str] = ["none"]


def effect(*names: str):
    """Decorator registering ``maker(system, ctx) -> list[Candidate]`` as the source of the
    effects ``names`` (new names are appended to :data:`EFFECTS`).  A candidate a maker
    returns must name one of its effects."""
    if not names or not all(isinstance(n, str) and n.isidentifier() for n in names):
        raise ValueError(f"effect(): give effect names (identifiers), got {names!r}")
    if "none" in names:
        raise ValueError("effect(): 'none' is the report's answer when nothing is missing")

    def register(maker):
        for n in names:
            if n not in _NAMES:
                _NAMES.append(n)
        _MAKERS.append((tuple(names), maker))
        return maker
    return register


class _EffectNames(Sequence):
    """The report vocabulary: 'none', then every registered effect in order of
    registration.  A live view of the registry (an effect registered later is in it)."""

    def __getitem__(self, i):
        return tuple(_NAMES)[i]

    def __len__(self):
        return len(_NAMES)

    def __contains__(self, name):
        return name in _NAMES

    def __eq__(self, other):
        return tuple(self) == tuple(other) if isinstance(other, Sequence) else NotImplemented

    def __hash__(self):
        return hash(tuple(_NAMES))

    def __repr__(self):
        return repr(tuple(_NAMES))


#: the report vocabulary (see the module docstring)
EFFECTS = _EffectNames()


def candidates_for(system: System, ctx, channel_scale: dict | None = None) -> list[Candidate]:
    """Every candidate effect that applies to ``system`` given the data ``ctx`` (a
    :class:`Context`), from every registered maker; candidates whose ``adds`` component
    already exists are dropped (an effect added before is refitted through its parameters).

    The former call ``candidates_for(system, outputs, channel_scale)`` still works (see
    :meth:`Context.legacy`)."""
    if not isinstance(ctx, Context):
        ctx = Context.legacy(system, ctx, channel_scale or {})
    out: list[Candidate] = []
    for names, maker in _MAKERS:
        for c in maker(system, ctx):
            if c.effect not in names:
                raise ValueError(f"candidate maker {maker.__name__} registered for "
                                 f"{', '.join(names)} returned a '{c.effect}' candidate")
            out.append(c)
    return [c for c in out if not (c.adds and c.adds in system.components)]


# ---- scales from the data (and, where the data are silent, the model) -------------------------
def _channels(ctx: Context, unit: str) -> list[float]:
    return [float(ctx.scale[ch]) for ch in ctx.outputs
            if ctx.units.get(ch) == unit and ctx.scale.get(ch, 0) > 0]


def frequency_scale(ctx: Context) -> tuple[float, float, float]:
    """(slowest, middle, fastest) frequency [Hz] the record resolves: 1/duration, their
    geometric mean and 1/dt."""
    f0, f1 = 1.0 / max(ctx.duration, 1e-300), 1.0 / max(ctx.dt, 1e-300)
    return f0, math.sqrt(f0 * f1), f1


def displacement_scale(system: System, ctx: Context) -> float:
    """Typical displacement [m]: the largest spread of a recorded position channel; else a
    velocity channel's over the middle frequency; else the force scale over the largest
    spring stiffness; else 1 % of the shortest cylinder half stroke; else 1 mm."""
    x = _channels(ctx, "m")
    if x:
        return max(x)
    _, fm, _ = frequency_scale(ctx)
    v = _channels(ctx, "m/s")
    if v:
        return max(v) / (2 * math.pi * fm)
    F = _force_from_data(system, ctx)
    springs = [c.params["c"].value for c in system.components.values()
               if isinstance(c, (tr.Spring, tr.SpringDamper)) and c.params["c"].value > 0]
    if F and springs:
        return F / max(springs)
    strokes = [c.params["S"].value for c in _of_type(system, hy.DoubleActingCylinder)]
    return 0.01 * min(strokes) if strokes else 1e-3


def velocity_scale(system: System, ctx: Context) -> tuple[float, float]:
    """(slow, typical) sliding speed [m/s]: the displacement scale moved once over the record,
    and at the record's middle frequency (or a recorded velocity channel's spread)."""
    x = displacement_scale(system, ctx)
    f0, fm, _ = frequency_scale(ctx)
    v = _channels(ctx, "m/s")
    typical = max(v) if v else 2 * math.pi * fm * x
    return min(2 * math.pi * f0 * x, typical), typical


def _recorded_symbol_scale(system: System, ctx: Context) -> dict:
    """{sympy symbol: recorded spread}: the signal each recorded output channel is, and each
    recorded input's source."""
    out = {}
    for ch in ctx.outputs:
        if ch in system.outputs and isinstance(system.outputs[ch][1], sp.Symbol):
            out[system.outputs[ch][1]] = float(ctx.scale.get(ch, 0.0))
    for ch in ctx.inputs:
        src = _input_source(system, ch)
        if src is not None and ch in ctx.scale:
            out[src.v] = float(ctx.scale[ch])
    return out


def _force_from_data(system: System, ctx: Context) -> float | None:
    """Force scale [N] the data imply, or None: the largest spread of a force channel; else
    a pressure channel's spread times the largest piston area; else the recorded signal that
    commands a Force source through gains, times those gains."""
    f = _channels(ctx, "N")
    if f:
        return max(f)
    p = _channels(ctx, "Pa")
    areas = [c.params["A_p"].value for c in _of_type(system, hy.DoubleActingCylinder)]
    areas += [c.params["A"].value for c in _of_type(system, hy.Piston)]
    if p and areas:
        return max(p) * max(areas)
    return _commanded(system, ctx, [f.f for f in _of_type(system, tr.Force)])


def _commanded(system: System, ctx: Context, ports) -> float | None:
    """The largest recorded spread that reaches one of the signal inputs ``ports`` (a
    source's command) through Gain blocks, times those gains; None when none does."""
    known = _recorded_symbol_scale(system, ctx)
    drivers = _signal_drivers(system)
    est = []
    for port in ports:
        factor, seen = 1.0, set()
        while port is not None and port not in seen:
            seen.add(port)
            src = drivers.get(port)
            if src is None:
                break
            if src.v in known and known[src.v] > 0:
                est.append(abs(factor) * known[src.v])
                break
            if isinstance(src.owner, sg.Gain):
                factor *= src.owner.params["k"].value
                port = src.owner.u
            else:
                break
    return max(est) if est else None


def force_scale(system: System, ctx: Context) -> float:
    """Typical force [N] in the mechanics (see _force_from_data); where the data are silent,
    the largest mass times the displacement scale accelerated at the record's middle
    frequency; 1 N when the model has no mass either."""
    F = _force_from_data(system, ctx)
    if F:
        return F
    _, fm, _ = frequency_scale(ctx)
    masses = [c.params["m"].value for c in _of_type(system, tr.Mass)]
    masses += [_apparent_mass(c, p) for c in _of_type(system, st.ModalStructure)
               for p in c.flanges.values()]
    if masses:
        return max(masses) * displacement_scale(system, ctx) * (2 * math.pi * fm) ** 2
    return 1.0


def angle_scale(system: System, ctx: Context) -> float:
    """Typical rotation [rad]: the largest spread of a recorded angle channel; else an angular
    speed channel's over the middle frequency, or an angular acceleration channel's over its
    square; else 1 rad."""
    x = _channels(ctx, "rad")
    if x:
        return max(x)
    w = 2 * math.pi * frequency_scale(ctx)[1]
    v = _channels(ctx, "rad/s")
    if v:
        return max(v) / w
    a = _channels(ctx, "rad/s2")
    return max(a) / w**2 if a else 1.0


def _restoring_stiffness(system: System) -> list[float]:
    """Restoring torques per radian [N m/rad] of the model: a pendulum's m g l (small
    swings), a torsion spring's c."""
    k = [c.params["m"].value * c.params["g"].value * c.params["l"].value
         for c in _of_type(system, ro.Pendulum)]
    return k + [c.params["c"].value for c in system.components.values()
                if isinstance(c, (ro.RotationalSpring, ro.RotationalSpringDamper))
                and c.params["c"].value > 0]


def rotational_frequency(system: System, ctx: Context) -> float:
    """Typical angular frequency [rad/s] of the rotational motion: the model's own natural
    frequency sqrt(k / J) of its stiffest restoring torque on its total inertia, within the
    record's resolved band (2 pi / duration .. 2 pi / dt); else the middle frequency."""
    f0, fm, f1 = frequency_scale(ctx)
    k = _restoring_stiffness(system)
    J = sum(c.params["J"].value for c in _of_type(system, ro.Inertia))
    if k and J > 0:
        return float(np.clip(math.sqrt(max(k) / J), 2 * math.pi * f0, 2 * math.pi * f1))
    return 2 * math.pi * fm


def angular_speed_scale(system: System, ctx: Context) -> tuple[float, float]:
    """(slow, typical) angular speed [rad/s] (the rotational velocity_scale): the angle scale
    turned once over the record, and at the typical frequency (rotational_frequency: the
    model's natural frequency where it has a restoring torque; or a recorded angular speed
    channel's spread)."""
    x = angle_scale(system, ctx)
    f0, _, _ = frequency_scale(ctx)
    v = _channels(ctx, "rad/s")
    typical = max(v) if v else rotational_frequency(system, ctx) * x
    return min(2 * math.pi * f0 * x, typical), typical


def torque_scale(system: System, ctx: Context) -> float:
    """Typical torque [N m] in the rotational mechanics (the rotational force_scale): the
    largest spread of a torque channel ('N m'); else the recorded signal that commands a
    Torque source through gains, times those gains; else the model's restoring torques at the
    angle scale (a pendulum's m g l, a torsion spring's c times the angle); else the largest
    inertia times the angle scale accelerated at the middle frequency; 1 N m without any."""
    T = _channels(ctx, "N m")
    if T:
        return max(T)
    T = _commanded(system, ctx, [c.tau for c in _of_type(system, ro.Torque)])
    if T:
        return T
    x = angle_scale(system, ctx)
    restoring = [c.params["m"].value * c.params["g"].value * c.params["l"].value
                 for c in _of_type(system, ro.Pendulum)]
    restoring += [c.params["c"].value * x for c in system.components.values()
                  if isinstance(c, (ro.RotationalSpring, ro.RotationalSpringDamper))
                  and c.params["c"].value > 0]
    if restoring:
        return max(restoring)
    _, fm, _ = frequency_scale(ctx)
    inertias = [c.params["J"].value for c in _of_type(system, ro.Inertia)]
    if inertias:
        return max(inertias) * x * (2 * math.pi * fm) ** 2
    return 1.0


def _levels(F: float, value: float | None = None) -> tuple[float, float, float]:
    """(lower, upper, initial) of a force level [N] on the force scale F: 1e-4 F .. 10 F from
    0.1 F, widened to hold a model's own value."""
    lo, hi, x0 = 1e-4 * F, 10.0 * F, 0.1 * F
    if value is not None and value > 0:
        lo, hi, x0 = min(lo, 0.1 * value), max(hi, 10.0 * value), value
    return lo, hi, x0


def _relative(full: str, value: float, lo_f: float, hi_f: float, limit=(0.0, INF),
              clip=(None, None)) -> FitParam:
    """A FitParam of ``value`` within [lo_f, hi_f] times it, clipped to ``clip``, with the
    physical ``limit`` (give one on the value's side of zero); a negative value is fitted
    linearly, a positive one in log."""
    lo, hi = sorted((lo_f * value, hi_f * value))
    cmin, cmax = clip
    if cmin is not None:
        lo = max(lo, cmin)
    if cmax is not None:
        hi = min(hi, cmax)
    return FitParam(full, lo, hi, value, value > 0, limit)


# ---- finding things in a system ---------------------------------------------------------------
def _of_type(system, cls):
    return [c for c in system.components.values() if isinstance(c, cls)]


def _graph(system):
    return connection_graph(system)


def _connection_set(system, connector, g=None):
    g = g if g is not None else _graph(system)
    return nx.node_connected_component(g, connector)


def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in text).strip("_")


def _apparent_mass(structure: st.ModalStructure, flange) -> float:
    """Driving-point mass [kg] of a modal structure at an attachment flange: 1 / sum_r
    phi_r(a)^2 of its mass-normalised modes."""
    dof = structure.attachments[flange.name]
    return float(1.0 / max(np.sum(structure.Phi[dof] ** 2), 1e-300))


#: bodies with inertia (or whose motion is their own): a place for friction, and what keeps a
#: node on either side of an inserted play well posed
def _is_body(connector) -> bool:
    o = connector.owner
    return isinstance(o, (tr.Mass, st.ModalStructure, tr.Resonator, hy.DoubleActingCylinder,
                          hy.Piston, ro.Inertia, ro.Resonator))


def _has_inertia(connector) -> bool:
    o = connector.owner
    return isinstance(o, (tr.Mass, st.ModalStructure, tr.Resonator, tr.PositionSource,
                          tr.Fixed, ro.Inertia, ro.Resonator, ro.Fixed))


def _inertia(connector) -> float:
    """Mass [kg] or moment of inertia [kg m2] the owner of ``connector`` puts there."""
    o = connector.owner
    if isinstance(o, (tr.Mass, tr.Resonator)):
        return o.params["m"].value
    if isinstance(o, (ro.Inertia, ro.Resonator)):
        return o.params["J"].value
    if isinstance(o, st.ModalStructure):
        return _apparent_mass(o, connector)
    return 0.0


@dataclass(frozen=True)
class Domain:
    """What the library uses in one mechanical domain: the ground, the friction and the
    resonator it adds, the drives and sensors it recognises, the components that tie two
    flanges rigidly, and the units its effects show in."""
    fixed: type
    friction: type
    resonator: type
    drives: tuple
    force_sensors: tuple
    motion_sensors: tuple
    rigid: tuple
    frictions: tuple
    units: tuple
    inertia_param: str
    inertia_unit: str
    body: type                  # what _give_inertia adds (a Mass, an Inertia)
    play: type                  # the gap element a play candidate inserts
    gap: str                    # its gap parameter
    motion: str                 # the unit of its motion (the gap's)
    sensor_word: str            # how a report names its force sensors
    effort: str                 # the unit of its force (a gap's contact force or torque)
    motion_scale: Callable      # (system, ctx) -> typical motion [motion]


#: the mechanical domains by connector domain name
DOMAINS = {
    "translational": Domain(tr.Fixed, tr.CoulombFriction, tr.Resonator,
                            (tr.Force, tr.PositionSource), (tr.ForceSensor,),
                            (tr.PositionSensor, tr.VelocitySensor, tr.RelativePositionSensor),
                            (tr.ForceSensor, tr.Lever),
                            (tr.StribeckFriction, tr.AsymmetricStribeckFriction,
                             tr.CoulombFriction), ("m", "N", "Pa"), "m", "kg",
                            tr.Mass, tr.Play, "g", "m", "force sensor", "N",
                            displacement_scale),
    "rotational": Domain(ro.Fixed, ro.CoulombFriction, ro.Resonator, (ro.Torque,),
                         (ro.TorqueSensor,), (ro.AngleSensor, ro.SpeedSensor),
                         (ro.TorqueSensor,), (ro.CoulombFriction,),
                         ("rad", "rad/s", "rad/s2", "N m"), "J", "kg m2",
                         ro.Inertia, ro.Backlash, "b", "rad", "torque sensor", "N m",
                         angle_scale),
}


def _rigid_group(system, connector, g=None) -> set:
    """The connectors rigidly tied to ``connector``: its connection set and, through every
    ForceSensor and Lever (which tie the positions of their two flanges), the sets beyond."""
    g = g if g is not None else _graph(system)
    dom = connector.domain
    rigid = DOMAINS[dom].rigid if dom in DOMAINS else ()
    group, todo = set(), [connector]
    while todo:
        c = todo.pop()
        if c in group:
            continue
        cset = nx.node_connected_component(g, c)
        group |= cset
        for m in cset:
            if isinstance(m.owner, rigid):
                todo += [p for p in m.owner.ports.values()
                         if p.domain == dom and p not in group]
    return group


def _frictions_in(cset):
    """The friction elements with a flange in connection set ``cset``."""
    frictions = tuple(f for d in DOMAINS.values() for f in d.frictions)
    return [c.owner for c in cset if isinstance(c.owner, frictions)]


@dataclass
class Place:
    """A mechanical place where friction may act: a connection set, named after its most
    telling member ``rep`` (a body, else a drive, else a force-sensor flange)."""
    rep: object
    members: set
    name: str
    domain: str = "translational"
    group: set = field(default_factory=set)    # its rigid group (see _rigid_group)

    @property
    def kind(self) -> Domain:
        return DOMAINS[self.domain]

    @property
    def inertia(self) -> float:
        """Mass [kg] / moment of inertia [kg m2] of the rigid group (0: none stated)."""
        return float(sum(_inertia(c) for c in self.group))


def mechanical_places(system: System) -> list[Place]:
    """Every translational or rotational connection set that holds a body with inertia
    (Mass, structure, cylinder rod, piston; Inertia), or a drive (Force/PositionSource;
    Torque), or a force/torque sensor flange (both sides of every sensor), whose rigid group
    (see _rigid_group) has inertia or a prescribed motion and no Fixed of its domain (a
    rigidly fixed set cannot move)."""
    g = _graph(system)
    seen, out = set(), []
    for comp in system.components.values():
        for port in comp.ports.values():
            if port.domain not in DOMAINS or port in seen:
                continue
            dom = DOMAINS[port.domain]
            cset = nx.node_connected_component(g, port)
            seen |= cset

            def rank(c, dom=dom):
                if _is_body(c):      # an added mode names no place a real body can name
                    return 0.5 if isinstance(c.owner, dom.resonator) else 0
                if isinstance(c.owner, dom.drives):
                    return 1
                if isinstance(c.owner, dom.force_sensors):
                    return 2
                return 9
            ranked = sorted(cset, key=lambda c: (rank(c), c.full_name))
            if rank(ranked[0]) == 9:
                continue
            group = _rigid_group(system, port, g)
            if any(isinstance(c.owner, dom.fixed) for c in group):
                continue
            if not any(_has_inertia(c) for c in group):
                continue
            rep = ranked[0]
            flanges = [p for p in rep.owner.ports.values() if p.domain == port.domain]
            name = rep.owner.name if len(flanges) == 1 else rep.full_name
            out.append(Place(rep, cset, name, port.domain, group))
    return out


def _signal_drivers(system) -> dict:
    """{signal input connector: the output (or top-level input) that drives it}."""
    g = _graph(system)
    out = {}
    for cset in nx.connected_components(g):
        first = next(iter(cset))
        if first.domain != "signal":
            continue
        drivers = [c for c in cset if isinstance(c, RealOutput)]
        if len(drivers) != 1:
            continue
        for c in cset:
            if c is not drivers[0]:
                out[c] = drivers[0]
    return out


def _is_signal_block(comp) -> bool:
    ports = getattr(comp, "ports", None)      # a System's own inputs and outputs have none
    return bool(ports) and all(p.domain == "signal" for p in ports.values())


def _is_dynamic_block(comp) -> bool:
    """A signal block with internal variables (states: a transfer function, a controller,
    a delay)."""
    return _is_signal_block(comp) and bool(comp.vars)


def _input_source(system, channel):
    """The connector that carries recorded input ``channel``: the top-level input of that
    name, or the output of the component ``<channel>_recorded`` that plays it back."""
    if channel in system.inputs:
        return system.inputs[channel]
    comp = system.components.get(f"{channel}_recorded")
    if comp is not None and "y" in comp.ports:
        return comp.ports["y"]
    return None


def command_paths(system: System, ctx: Context) -> list[tuple]:
    """Signal connections (driver, input) on a path from a recorded input through signal
    blocks to the plant: the signal input of a physical component (a valve spool, a force
    or position source) or, where a recorded input reaches none, the input of a dynamic
    signal block.  Only direct connections are returned (they can be cut by an insert)."""
    direct = set()
    for a, b in system.connections:
        if a.domain == "signal":
            direct.add((a, b))
            direct.add((b, a))
    fans: dict = {}
    for inp, drv in _signal_drivers(system).items():
        if isinstance(inp, RealInput) and not isinstance(inp, RealOutput):
            fans.setdefault(drv, []).append(inp)
    out = []
    for ch in ctx.inputs:
        src = _input_source(system, ch)
        if src is None:
            continue
        edges, frontier, seen = [], [src], set()
        while frontier:
            o = frontier.pop()
            if o in seen:
                continue
            seen.add(o)
            for inp in sorted(fans.get(o, []), key=lambda c: c.full_name):
                edges.append((o, inp))
                if _is_signal_block(inp.owner):
                    frontier += [p for p in inp.owner.ports.values()
                                 if isinstance(p, RealOutput)]
        physical = [e for e in edges if not _is_signal_block(e[1].owner)]

        def is_sink(inp):
            return (not _is_signal_block(inp.owner)) if physical else _is_dynamic_block(inp.owner)
        memo: dict = {}

        def leads(edge, stack=()):
            if edge in memo:
                return memo[edge]
            if edge in stack:
                return False
            inp = edge[1]
            ok = is_sink(inp)
            if not ok and _is_signal_block(inp.owner):
                outs = [p for p in inp.owner.ports.values() if isinstance(p, RealOutput)]
                ok = any(leads(e, stack + (edge,)) for e in edges if e[0] in outs)
            memo[edge] = ok
            return ok
        for e in edges:
            if leads(e) and e in direct and e not in out:
                out.append(e)
    return out


def feedback_paths(system: System, ctx: Context, command=None) -> list[tuple]:
    """Signal connections (driver, input) on a path from a physical component's signal output
    (a sensor) through signal blocks into a block of a command path (command_paths: the
    controller a recorded input drives): the measurement side of a closed loop, where a
    sampling, filtering or transmission latency sits.  A sensor whose signal reaches no
    command path (a recorded output only) has none.  Only direct connections are returned.
    command: command_paths(system, ctx) where the caller has it already."""
    command = command_paths(system, ctx) if command is None else command
    loop_blocks = {c.owner for e in command for c in e if _is_signal_block(c.owner)}
    if not loop_blocks:
        return []
    direct = {(a, b) for a, b in system.connections if a.domain == "signal"}
    direct |= {(b, a) for a, b in direct}
    fans: dict = {}
    for inp, drv in _signal_drivers(system).items():
        if isinstance(inp, RealInput) and not isinstance(inp, RealOutput):
            fans.setdefault(drv, []).append(inp)
    sensors = sorted((p for c in system.components.values() if not _is_signal_block(c)
                      for p in getattr(c, "ports", {}).values() if isinstance(p, RealOutput)),
                     key=lambda c: c.full_name)
    memo: dict = {}

    def reaches_loop(o, stack=()) -> bool:
        """Whether output ``o`` feeds a command-path block (through signal blocks)."""
        if o in memo:
            return memo[o]
        if o in stack:
            return False
        ok = False
        for inp in fans.get(o, []):
            if inp.owner in loop_blocks:
                ok = True
            elif _is_signal_block(inp.owner):
                ok |= any(reaches_loop(q, stack + (o,)) for q in inp.owner.ports.values()
                          if isinstance(q, RealOutput))
        memo[o] = ok
        return ok

    out, frontier, seen = [], list(sensors), set()
    while frontier:
        o = frontier.pop(0)
        if o in seen or not reaches_loop(o):
            continue
        seen.add(o)
        for inp in sorted(fans.get(o, []), key=lambda c: c.full_name):
            e = (o, inp)
            if inp.owner in loop_blocks:
                if e in direct and e not in command and e not in out:
                    out.append(e)
            elif _is_signal_block(inp.owner):
                outs = [q for q in inp.owner.ports.values() if isinstance(q, RealOutput)]
                if any(reaches_loop(q) for q in outs):
                    if e in direct and e not in out:
                        out.append(e)
                    frontier += outs
    return out


def slowest_time_constant(system: System) -> float:
    """The slowest time constant [s] the model's components state cheaply (0 when none):
    transfer-function poles, time constants (Params in s) of dynamic signal blocks, and
    1/(2 pi f) of the frequencies (Params in Hz, modal frequencies) of the plant."""
    taus = []
    for c in system.components.values():
        if isinstance(c, sg.TransferFunction) and c.a:
            poles = np.roots(np.r_[1.0, c.a])
            taus += [1.0 / abs(p) for p in poles if abs(p) > 0]
        if _is_dynamic_block(c):
            taus += [p.value for p in c.params.values() if p.unit == "s" and p.value > 0]
        source = _is_signal_block(c) and not any(isinstance(p, RealInput) and not
                                                 isinstance(p, RealOutput)
                                                 for p in c.ports.values())
        if not source:
            taus += [1 / (2 * math.pi * p.value) for p in c.params.values()
                     if p.unit == "Hz" and p.value > 0]
        if isinstance(c, st.ModalStructure):
            w = c.omega[c.omega > 0] * c.params["f_scale"].value
            taus += [1.0 / float(np.min(w))] if w.size else []
    return max(taus) if taus else 0.0


def _ref(connector) -> str:
    """The name System._resolve takes for ``connector`` (a top-level input: its name)."""
    return connector.full_name if connector.owner.name else connector.name


# ---- the library ------------------------------------------------------------------------------
#: mass added on a side of an inserted play that has no inertia of its own, as a fraction of
#: the inertia across the play: the moving part between play and actuator is light against
#: the structure (a model that lumped it into the structure has none there; with none the
#: node inside the gap would be force-free and undetermined)
PLAY_SIDE_MASS = 0.05


#: damping ratio of the flank contact of an inserted rotational backlash (see _contact)
CONTACT_ZETA = 0.7


@effect("play")
def play(system: System, ctx: Context) -> list[Candidate]:
    """Play (backlash) at the joints of a drive train where one part pushes another:

    * between each force or torque sensor flange and the rest of its connection set (what
      the sensor pushes, on either side): the flange is cut from the set and the domain's
      gap element joins it back (a tr.Play with its default contact, or a ro.Backlash with
      the contact of _contact);
    * in the mesh of every IdealGear: replaced by a GearWithBacklash of the same ratio (the
      backlash at its output flange, the contact of _contact);

    the gap from 1e-4 to 0.5 times the scale of motion (displacement_scale, angle_scale; from
    2 %).  An existing Play or Backlash at a sensor flange and every existing
    GearWithBacklash is refitted instead (complexity 0)."""
    g = _graph(system)
    out, refitted = [], set()
    for dom in (DOMAINS["translational"], DOMAINS["rotational"]):
        x = dom.motion_scale(system, ctx)
        lo, hi, x0 = 1e-4 * x, 0.5 * x, 0.02 * x
        units = (dom.effort, dom.motion)
        for lc in _of_type(system, dom.force_sensors):
            for side in ("flange_a", "flange_b"):
                own = lc.ports[side]
                rest = _connection_set(system, own, g) - {own}
                plays = sorted({c.owner for c in rest if isinstance(c.owner, dom.play)},
                               key=lambda o: o.name)
                for body in plays:
                    if body.name in refitted:
                        continue
                    refitted.add(body.name)
                    out.append(_play_refit(body, dom.gap, lo, hi, units))
                pushed = sorted({c.owner.name for c in rest
                                 if not isinstance(c.owner, dom.motion_sensors)})
                if plays or not pushed:
                    continue      # a sensor flange touching only other sensors pushes nothing
                name = f"play_{_slug(own.full_name)}"

                def build(s, own=own.full_name, name=name, x0=x0, dom=dom):
                    s = s.copy()
                    c = s._resolve(own)
                    partners = s.connections_of(c)
                    for other in partners:
                        s.disconnect(c, other)
                    p = s.add(dom.play(name, **{dom.gap: x0}))
                    s.connect(c, p.flange_a)
                    for other in partners:
                        s.connect(p.flange_b, other)
                    if dom.play is not tr.Play:     # Play keeps its own (the thesis') contact
                        _set_contact(s, p, _reduced_inertia(s, p), ctx)
                    _give_inertia(s, p, dom)
                    _detach_bases(s)
                    return s
                out.append(Candidate(
                    "play", own.full_name, f"play (backlash) between {dom.sensor_word} "
                    f"'{lc.name}' and {', '.join(repr(n) for n in pushed)}",
                    [FitParam(f"{name}.{dom.gap}", lo, hi, x0, limit=(0.0, INF))],
                    build, _gap_translate(f"{name}.{dom.gap}"),
                    ("force zero crossing", "velocity reversal"), units, adds=name,
                    rough=True))
    return out + _gear_backlash(system, ctx)


def _gap_translate(key: str):
    """The report's translation of a fitted gap: {"gap": value}."""
    return lambda v, key=key: {"gap": v[key]}


def _play_refit(body, gap: str, lo: float, hi: float, units) -> Candidate:
    """The refit of the gap ``gap`` of a play element (Play, Backlash, GearWithBacklash) the
    model has, over lo .. hi widened to hold half and twice its value."""
    g0 = body.params[gap].value
    key = f"{body.name}.{gap}"
    return Candidate(
        "play", body.name, f"play (backlash) in '{body.name}': the gap differs from {g0:g} "
        f"{units[1]}",
        [FitParam(key, min(lo, 0.5 * g0), max(hi, 2 * g0), max(g0, lo), limit=(0.0, INF))],
        None, _gap_translate(key), ("force zero crossing", "velocity reversal"), units,
        complexity=0, rough=True)


def _gear_backlash(system: System, ctx: Context) -> list[Candidate]:
    """The play candidates of the gears (see play): a GearWithBacklash's backlash b [rad]
    refitted; an IdealGear replaced by a GearWithBacklash of its ratio, b from 1e-4 to 0.5
    times angle_scale (from 2 %).  A gear whose ratio is bound to a composite's parameter
    is left out (its replacement could not keep the binding)."""
    x = angle_scale(system, ctx)
    lo, hi, x0 = 1e-4 * x, 0.5 * x, 0.02 * x
    units = ("N m", "rad")
    out = [_play_refit(gear, "b", lo, hi, units)
           for gear in _of_type(system, ro.GearWithBacklash)]
    for gear in _of_type(system, ro.IdealGear):
        if gear.bindings:
            continue
        n = gear.name

        def build(s, n=n):
            s = s.copy()
            old = s[n]
            ratio = old.params["ratio"].value
            s.replace(n, ro.GearWithBacklash(n, ratio=ratio, b=x0))
            new = s[n]
            _set_contact(s, new, _reduced_inertia(s, new, ratio), ctx)
            _give_inertia(s, new, DOMAINS["rotational"], ratio)
            return s
        out.append(Candidate(
            "play", n, f"backlash in the mesh of gear '{n}'",
            [FitParam(f"{n}.b", lo, hi, x0, limit=(0.0, INF))], build,
            _gap_translate(f"{n}.b"), ("force zero crossing", "velocity reversal"), units))
    return out


def _reduced_inertia(s: System, elem, ratio: float = 1.0) -> float:
    """Inertia [kg m2 or kg] of the two sides of the gap element ``elem`` (a gear of
    ``ratio`` = phi_a / phi_b) against each other, seen at flange_b: J_a J_b / (J_a + J_b),
    each side's J its rigid group's inertia or, for a massless side (a cell, a gear's output
    flange, a shaft's end), the nearest inertia through the drive train (_inertia_beyond),
    flange_a's reflected by ratio^2.  The real inertias, not the light bodies _give_inertia
    adds later: the contact is to be stiff on the scale of the chain's own dynamics.  A side
    whose motion is prescribed (fixed, a position source), or that reaches no inertia,
    leaves the other side's alone; 1 when neither has any."""
    g = _graph(s)
    sides = []
    for port, r2 in ((elem.flange_a, ratio**2), (elem.flange_b, 1.0)):
        group = _rigid_group(s, port, g) - {port}
        if _prescribed(group):
            sides.append(INF)
            continue
        J = sum(_inertia(c) for c in group) or _inertia_beyond(s, group, g, elem)
        sides.append(r2 * J)
    J_a, J_b = sides
    if not (np.isfinite(J_a) and np.isfinite(J_b) and J_a > 0 and J_b > 0):
        finite = [J for J in sides if np.isfinite(J) and J > 0]
        return finite[0] if finite else 1.0
    return J_a * J_b / (J_a + J_b)


def _contact(J: float, ctx: Context) -> tuple[float, float]:
    """(c, d) of an inserted flank contact for the reduced inertia J: its natural frequency
    at the Nyquist frequency of the record, 1 / (2 dt) (as stiff as the record can tell from
    rigid, and no stiffer: a stiffer contact only costs solver steps), damped at
    CONTACT_ZETA."""
    w = 2 * math.pi / (2 * max(ctx.dt, 1e-300))
    return J * w**2, 2 * CONTACT_ZETA * J * w


def _set_contact(s: System, elem, J: float, ctx: Context) -> None:
    """Give the inserted gap element ``elem`` the contact of _contact for inertia J."""
    c, d = _contact(J, ctx)
    elem.params["c"].value, elem.params["d"].value = c, d


def _detach_bases(s: System) -> None:
    """A structure whose modes were computed with a body lumped at a flange (its declared
    ``basis_masses``) keeps that basis only while the body is rigidly attached there: when the
    flange's rigid group no longer holds that much inertia besides the structure (a joint was
    inserted), the structure is replaced by its ``detached`` self (modes without the body)."""
    for comp in list(s.components.values()):
        if not isinstance(comp, st.ModalStructure) or not comp.basis_masses:
            continue
        g = _graph(s)
        for port, m_b in list(comp.basis_masses.items()):
            group = _rigid_group(s, comp.ports[port], g)
            held = sum(_inertia(c) for c in group if c.owner is not comp)
            if held < 0.999 * m_b:
                s.replace(comp.name, s[comp.name].detached(port))


def _give_inertia(s: System, play_elem, dom: Domain, ratio: float = 1.0) -> None:
    """After inserting ``play_elem`` (a gear of ``ratio`` = phi_a / phi_b): a side whose
    rigid group has no inertia gets a body of the domain (a Mass, an Inertia) of
    PLAY_SIDE_MASS times the inertia nearest to it, seen from that side: the smaller of the
    inertia across the play and the one beyond its own side's compliant elements and gears
    (_inertia_beyond; a massless chain, a cell between a gear and a shaft, has none on
    either side of the play itself), 1 kg or 1 kg m2 when neither is known."""
    g = _graph(s)
    sides = [_rigid_group(s, play_elem.flange_a, g) - {play_elem.flange_a},
             _rigid_group(s, play_elem.flange_b, g) - {play_elem.flange_b}]
    seen_from = (1.0 / ratio**2, ratio**2)       # the other side's inertia reflected
    for k, port in enumerate((play_elem.flange_a, play_elem.flange_b)):
        if any(_has_inertia(c) for c in sides[k]):
            continue
        other = sides[1 - k]
        across = sum(_inertia(c) for c in other) or _inertia_beyond(s, other, g, play_elem)
        near = [J for J in (seen_from[k] * across, _inertia_beyond(s, sides[k], g, play_elem))
                if J > 0]
        m = s.add(dom.body(f"{play_elem.name}_{'ab'[k]}_mass", **{
            dom.inertia_param: PLAY_SIDE_MASS * (min(near) if near else 1.0 / PLAY_SIDE_MASS)}))
        s.connect(port, m.flange)


def _prescribed(group: set) -> bool:
    """Whether a rigid group's motion is prescribed (held by a Fixed or a PositionSource)."""
    return any(isinstance(c.owner, (tr.Fixed, ro.Fixed, tr.PositionSource)) for c in group)


def _inertia_beyond(s: System, group: set, g, exclude) -> float:
    """Inertia [kg or kg m2] of the nearest rigid groups that hold some, reached from the
    rigid ``group`` through two-flange elements (springs, dampers, gaps, gears; not
    ``exclude``), reflected into the group's frame through the gears' ratios; groups whose
    motion is prescribed are not entered; 0 when none is reached."""
    seen, frontier = {exclude}, [(group, 1.0)]
    while frontier:
        found, nxt = 0.0, []
        for grp, scale in frontier:
            for c in grp:
                o = c.owner
                if o in seen or not {"flange_a", "flange_b"} <= set(o.ports):
                    continue
                seen.add(o)
                far = o.ports["flange_b" if c is o.ports["flange_a"] else "flange_a"]
                r = (_value(o, "ratio") if isinstance(o, (ro.IdealGear, ro.GearWithBacklash))
                     else 1.0)
                # an inertia at flange_b seen at flange_a is J / r^2, the other way J r^2
                refl = scale / r**2 if far is o.ports["flange_b"] else scale * r**2
                beyond = _rigid_group(s, far, g) - {far}
                if _prescribed(beyond):
                    continue
                J = sum(_inertia(m) for m in beyond)
                if J > 0:
                    found += refl * J
                else:
                    nxt.append((beyond, refl))
        if found > 0:
            return found
        frontier = nxt
    return 0.0


@effect("friction", "friction_asymmetric")
def friction(system: System, ctx: Context) -> list[Candidate]:
    """Friction to ground at every mechanical place (see mechanical_places), translational
    or rotational: Coulomb levels on the force (torque) scale F (force_scale, torque_scale;
    1e-4 F .. 10 F from 0.1 F), viscous coefficient on F over the typical (angular) speed;
    an existing Stribeck-type friction there is refitted (complexity 0) and a symmetric one
    offered as asymmetric, and friction in parallel with it is offered as well (another seal:
    the model's friction may be right and incomplete).  Added friction is the domain's
    CoulombFriction (tr: F_c_pos, F_c_neg [N], F_v [N s/m]; ro: tau_c_pos, tau_c_neg [N m],
    d_v [N m s/rad]) between a new Fixed of the domain (flange_a) and the place (flange_b).  The Coulomb level spans five
    decades and trades off against the viscous term (stick-slip makes the residual rough):
    it is screened densely (``rough``)."""
    places = mechanical_places(system)
    scales = {}
    if any(p.domain == "translational" for p in places):
        scales["translational"] = (force_scale(system, ctx), velocity_scale(system, ctx),
                                   ("F_c_pos", "F_c_neg", "F_v"))
    if any(p.domain == "rotational" for p in places):
        scales["rotational"] = (torque_scale(system, ctx), angular_speed_scale(system, ctx),
                                ("tau_c_pos", "tau_c_neg", "d_v"))
    out = []
    sig = ("velocity reversal",)
    for place in places:
        F, (v_slow, v_typ), (kp, kn, kv) = scales[place.domain]
        dom = place.kind
        Fv_range = (1e-4 * F / v_typ, 10 * F / max(v_slow, 1e-300), 0.1 * F / v_typ)
        units = dom.units
        existing = _frictions_in(place.members)
        user = [f for f in existing if not isinstance(f, dom.friction)]
        if user:
            out += _refit_friction(user[0], F, Fv_range, sig, units)
        if any(isinstance(f, dom.friction) for f in existing):
            continue       # the diagnosis' own friction: refitted through 'adds' elsewhere
        # beside a model friction, friction may also be missing in parallel with it (another
        # seal, a guide): its own Coulomb levels and viscous term, not a change of the model's
        beyond = f" beyond the model's '{user[0].name}'" if user else ""
        name = f"friction_{_slug(place.name)}"
        rep = place.rep

        def build(s, rep=_ref(rep), name=name, dom=dom):
            s = s.copy()
            ground = s.add(dom.fixed(f"{name}_ground"))
            f = s.add(dom.friction(name))
            s.connect(ground.flange, f.flange_a)
            s.connect(f.flange_b, s._resolve(rep))
            return s
        lo, hi, x0 = _levels(F)
        fv = FitParam(f"{name}.{kv}", *Fv_range, limit=(0.0, INF))
        pos = FitParam(f"{name}.{kp}", lo, hi, x0, limit=(0.0, INF))
        neg = FitParam(f"{name}.{kn}", lo, hi, x0, limit=(0.0, INF))
        out.append(Candidate(
            "friction", place.name, f"friction on '{place.name}'{beyond} (seals, guides, "
            "bearings, contact) is missing", [pos, fv], build,
            lambda v, n=name, kp=kp, kv=kv: {"coulomb": v[f"{n}.{kp}"],
                                             "breakaway": v[f"{n}.{kp}"],
                                             "viscous": v[f"{n}.{kv}"]}, sig, units,
            tie={f"{name}.{kn}": f"{name}.{kp}"}, adds=name, rough=True))
        out.append(Candidate(
            "friction_asymmetric", place.name, f"friction on '{place.name}'{beyond}, "
            "different in the two directions of motion, is missing", [pos, neg, fv], build,
            lambda v, n=name, kp=kp, kn=kn, kv=kv: {"coulomb_pos": v[f"{n}.{kp}"],
                                                    "coulomb_neg": v[f"{n}.{kn}"],
                                                    "viscous": v[f"{n}.{kv}"]},
            sig, units, complexity=2, adds=name, rough=True,
            equal_when_simpler=(f"{name}.{kp}", f"{name}.{kn}")))
    return out


def _refit_friction(f, F, Fv_range, sig, units):
    n = f.name
    p = {k: v.value for k, v in f.params.items()}

    def level(key):
        return FitParam(f"{n}.{key}", *_levels(F, p[key]), limit=(0.0, INF))
    lo, hi, _ = Fv_range
    fv = FitParam(f"{n}.F_v", min(lo, 0.1 * p["F_v"] or lo), max(hi, 10 * p["F_v"]),
                  p["F_v"] or Fv_range[2], limit=(0.0, INF))
    if isinstance(f, tr.AsymmetricStribeckFriction):
        return [Candidate(
            "friction_asymmetric", n, f"friction of '{n}' differs from its model values",
            [level("F_c_pos"), level("F_c_neg"), level("F_s_pos"), level("F_s_neg"), fv],
            None, lambda v, n=n: {"coulomb_pos": v[f"{n}.F_c_pos"],
                                  "coulomb_neg": v[f"{n}.F_c_neg"], "viscous": v[f"{n}.F_v"]},
            sig, units, complexity=0, equal_when_simpler=(f"{n}.F_c_pos", f"{n}.F_c_neg"))]
    out = [Candidate(
        "friction", n, f"friction of '{n}' differs from its model values",
        [level("F_c"), level("F_s"), fv], None,
        lambda v, n=n: {"coulomb": v[f"{n}.F_c"], "breakaway": v[f"{n}.F_s"],
                        "viscous": v[f"{n}.F_v"]}, sig, units, complexity=0)]

    def build_asym(s, n=n):
        s = s.copy()
        old = s[n]
        q = {k: v.value for k, v in old.params.items()}
        s.replace(n, tr.AsymmetricStribeckFriction(
            n, F_s_pos=q["F_s"], F_s_neg=q["F_s"], F_c_pos=q["F_c"], F_c_neg=q["F_c"],
            F_v=q["F_v"], c_v=q["c_v"], v_th=q["v_th"]))
        return s
    Fs = max(p["F_s"], p["F_c"])
    # every level of each direction and the viscous term are free: a friction that differs
    # between the directions differs in its breakaway too, and held at the model's
    # breakaway or viscous term the asymmetric friction cannot reach the truth it stands for
    out.append(Candidate(
        "friction_asymmetric", n, f"friction of '{n}' differs between the two sliding "
        "directions",
        [FitParam(f"{n}.F_c_pos", *_levels(F, p["F_c"]), limit=(0.0, INF)),
         FitParam(f"{n}.F_c_neg", *_levels(F, p["F_c"]), limit=(0.0, INF)),
         FitParam(f"{n}.F_s_pos", *_levels(F, Fs), limit=(0.0, INF)),
         FitParam(f"{n}.F_s_neg", *_levels(F, Fs), limit=(0.0, INF)), fv], build_asym,
        lambda v, n=n: {"coulomb_pos": v[f"{n}.F_c_pos"], "coulomb_neg": v[f"{n}.F_c_neg"],
                        "breakaway_pos": v[f"{n}.F_s_pos"],
                        "breakaway_neg": v[f"{n}.F_s_neg"], "viscous": v[f"{n}.F_v"]},
        sig, units, equal_when_simpler=(f"{n}.F_c_pos", f"{n}.F_c_neg")))
    return out


def dead_time_range(system: System, ctx: Context) -> tuple[float, float, float]:
    """(lower, upper, initial) of a dead time [s]: from dt/10 to the smaller of a quarter of
    the record and ten times the slowest time constant of the model, from 3 dt."""
    tau = slowest_time_constant(system)
    upper = ctx.duration / 4
    if tau > 0:
        upper = min(upper, 10 * tau)
    lower = 0.1 * ctx.dt
    upper = max(upper, 10 * lower)
    return lower, upper, float(np.clip(3 * ctx.dt, lower, 0.5 * upper))


@effect("dead_time", "gain")
def command_path(system: System, ctx: Context) -> list[Candidate]:
    """A dead time (sg.TransportDelay, Padé order 4) and a gain (sg.Gain, 0.05 .. 20) in
    every signal connection of command_paths, and a dead time in every one of
    feedback_paths (the latency of a measurement that closes a loop); where the path ends at a ServoValve4Way its
    own K_v is the gain candidate (complexity 0).  A delay right after a Gain equals one
    before it and is offered once; an inserted gain next to a Gain block whose k is fitted
    as a parameter is not offered."""
    lower, upper, x0 = dead_time_range(system, ctx)
    paths = command_paths(system, ctx)
    feedback = feedback_paths(system, ctx, paths)
    on_path = {inp for _, inp in paths + feedback}
    units = tuple(sorted(set(ctx.units.values()))) or ("m", "N", "Pa", "")
    out = []
    valves = set()
    for src, tgt in paths + feedback:
        where = f"{_ref(src)} -> {tgt.full_name}"
        tag = _slug(f"{tgt.owner.name}_{tgt.name}")
        if not (isinstance(src.owner, sg.Gain) and src.owner.u in on_path):
            name = f"dead_time_{tag}"

            def build(s, src=_ref(src), tgt=tgt.full_name, name=name, x0=x0):
                s = s.copy()
                s.insert(sg.TransportDelay(name, order=4, T=x0), s._resolve(src),
                         s._resolve(tgt), port_a="u", port_b="y")
                return s
            out.append(Candidate(
                "dead_time", where, f"a dead time (transport delay) in the signal path "
                f"{where}", [FitParam(f"{name}.T", lower, upper, x0,
                                      limit=(0.0, ctx.duration / 2))], build,
                lambda v, n=name: {"delay": v[f"{n}.T"]}, (), units, adds=name))
        if (src, tgt) in feedback:      # a measurement's latency; its scale is sensor_gain's
            continue
        valve = tgt.owner
        if isinstance(valve, hy.ServoValve4Way):
            if valve.name in valves:
                continue
            valves.add(valve.name)
            n, K = valve.name, valve.params["K_v"].value
            if K == 0:
                continue
            p = _relative(f"{n}.K_v", K, 0.05, 20.0, limit=(1e-3 * abs(K), 1e3 * abs(K)))
            out.append(Candidate(
                "gain", n, f"the gain of the valve driver / valve '{n}' is off", [p], None,
                lambda v, n=n, K=K: {"factor": v[f"{n}.K_v"] / K}, (), units, complexity=0))
            continue
        if any(isinstance(o, sg.Gain) and o.params["k"].value != 0
               for o in (src.owner, tgt.owner)):
            continue
        name = f"gain_{tag}"

        def build_gain(s, src=_ref(src), tgt=tgt.full_name, name=name):
            s = s.copy()
            s.insert(sg.Gain(name, k=1.0), s._resolve(src), s._resolve(tgt),
                     port_a="u", port_b="y")
            return s
        out.append(Candidate(
            "gain", where, f"the gain of the signal path {where} is off",
            [FitParam(f"{name}.k", 0.05, 20.0, 1.0, limit=(1e-3, 1e3))], build_gain,
            lambda v, n=name: {"factor": v[f"{n}.k"]}, (), units, adds=name, neutral=1.0))
    return out


@effect("sensor_offset")
def sensor_offset(system: System, ctx: Context) -> list[Candidate]:
    """An offset on every recorded output: a sg.Constant added to the output, within +-2
    times the channel's recorded spread (limit +-20 times)."""
    out = []
    for ch in ctx.outputs:
        if ch not in system.outputs:
            continue
        mag = max(ctx.scale.get(ch, 1.0), 1e-12)
        name = f"offset_{_slug(ch)}"

        def build(s, ch=ch, name=name):
            s = s.copy()
            c = s.add(sg.Constant(name, k=0.0))
            info, expr = s.outputs[ch]
            s.outputs[ch] = (info, expr + c.y.v)
            return s
        out.append(Candidate(
            "sensor_offset", ch, f"the sensor of channel {ch} has an offset",
            [FitParam(f"{name}.k", -2 * mag, 2 * mag, 0.0, log=False,
                      limit=(-20 * mag, 20 * mag))], build,
            lambda v, ch=ch, n=f"{name}.k": {"offset": v[n], "channel": ch}, (),
            (ctx.units.get(ch, ""),), adds=name, neutral=0.0))
    return out


@effect("entrained_air")
def entrained_air(system: System, ctx: Context) -> list[Candidate]:
    """Entrained air in the oil of every cylinder and every Volume (air volume fraction at
    atmospheric pressure, 1e-5 .. 0.3, limit 0 .. 1): a DoubleActingCylinder becomes an
    EntrainedAirCylinder, a Volume an EntrainedAirVolume (a model built from Volumes and a
    Piston, a hose volume), and with two Volumes or more all of them with one fraction (the
    air comes with the oil); an existing one has its fraction refitted."""
    out = _volume_air(system)
    for cyl in _of_type(system, hy.DoubleActingCylinder):
        n = cyl.name
        if isinstance(cyl, hy.EntrainedAirCylinder):
            out.append(_air_refit(n, f"entrained air in the oil of '{n}'",
                                  cyl.params["air_fraction"].value))
            continue

        def build(s, n=n):
            s = s.copy()
            old = s[n]
            p = {k: v.value for k, v in old.params.items()}
            s.replace(n, hy.EntrainedAirCylinder(n, p_A0=old.vars["p_A"].start,
                                                 p_B0=old.vars["p_B"].start, **p))
            return s
        key = f"{n}.air_fraction"
        out.append(Candidate(
            "entrained_air", n, f"entrained air in the oil of cylinder '{n}' (pressure-"
            "dependent stiffness)", [_air_param(key, 0.0, 5e-3)], build, _air_translate(key),
            (), AIR_UNITS))
    return out


#: the channel units through which entrained air shows (pressure, force, position)
AIR_UNITS = ("Pa", "N", "m")


def _air_param(key: str, a0: float, start: float) -> FitParam:
    """The fitted air volume fraction [-] ``key``: range 1e-5 .. 0.3 (reaching down to a
    smaller present value a0), limit 0 .. 1, started at a0 or at ``start`` if a0 is less."""
    return FitParam(key, min(1e-5, a0 or 1e-5), 0.3, max(a0, start), limit=(0.0, 1.0))


def _air_translate(key: str):
    """The report's translation of a fitted air fraction: {"air_fraction": value}."""
    return lambda v, key=key: {"air_fraction": v[key]}


def _air_refit(where: str, what: str, a0: float) -> Candidate:
    """The refit of the air fraction [-] a0 a component of the model already has (an
    EntrainedAirVolume or EntrainedAirCylinder named ``where``): no structural change."""
    key = f"{where}.air_fraction"
    return Candidate("entrained_air", where, what, [_air_param(key, a0, 1e-3)], None,
                     _air_translate(key), (), AIR_UNITS, complexity=0)


def _volume_air(system: System) -> list[Candidate]:
    """The entrained_air candidates of the Volumes (see entrained_air).  A Volume whose V or
    E is bound to a composite's parameter is left out: its replacement could not keep the
    binding, and a copy of the value would silently stop following that parameter."""
    out, plain = [], []
    for vol in _of_type(system, hy.Volume):
        if vol.bindings:
            continue
        n = vol.name
        what = f"entrained air in the oil of volume '{n}' (pressure-dependent stiffness)"
        if isinstance(vol, hy.EntrainedAirVolume):
            out.append(_air_refit(n, what, vol.params["air_fraction"].value))
            continue
        plain.append(vol)
        a0 = vol.air_fraction            # a build-time fraction becomes the fitted one's start

        def build(s, n=n):
            s = s.copy()
            s.replace(n, _air_volume(s[n]))
            return s
        key = f"{n}.air_fraction"
        out.append(Candidate(
            "entrained_air", n, what, [_air_param(key, a0, 5e-3)], build, _air_translate(key),
            (), AIR_UNITS, complexity=0 if a0 > 0 else 1))
    if len(plain) > 1:
        # the air comes with the oil, so it is in every volume of the circuit at once: one
        # fraction for all of them (the chambers of a cylinder built from parts)
        names = [v.name for v in plain]
        first = f"{names[0]}.air_fraction"

        def build_all(s, names=tuple(names)):
            s = s.copy()
            for n in names:
                s.replace(n, _air_volume(s[n]))
            return s
        out.append(Candidate(
            "entrained_air", ", ".join(names), "entrained air in the oil of every volume ("
            + ", ".join(names) + "), one fraction",
            [_air_param(first, max(v.air_fraction for v in plain), 5e-3)], build_all,
            _air_translate(first), (), AIR_UNITS,
            tie={f"{n}.air_fraction": first for n in names[1:]}))
    return out


def _air_volume(old: hy.Volume) -> hy.EntrainedAirVolume:
    """The EntrainedAirVolume that takes Volume ``old``'s place: its V, E, start pressure
    and air law (a build-time fraction becomes the parameter's value)."""
    p = {k: v.value for k, v in old.params.items()}
    return hy.EntrainedAirVolume(old.name, p0=old.vars["p"].start, n_poly=old.n_poly,
                                 air_fraction=old.air_fraction, **p)


def _valve_of(system, ports):
    """The 4-way valve (a ServoValve4Way or a DirectionalValve43) whose port A or B feeds one
    of the hydraulic ``ports`` (a cylinder's, a piston's, a motor's) directly, or None."""
    g = _graph(system)
    for port in ports:
        for c in nx.node_connected_component(g, port):
            if isinstance(c.owner, FOUR_WAY_VALVES) and c in (c.owner.port_A, c.owner.port_B):
                return c.owner
    return None


def _supply_pressure(system, ctx) -> float:
    """Supply pressure [Pa]: the largest PressureSource, else the largest pressure channel's
    spread times 3, else 10 MPa."""
    p = [c.params["p"].value for c in _of_type(system, hy.PressureSource)
         if c.params["p"].value > 0]
    if p:
        return max(p)
    pc = _channels(ctx, "Pa")
    return 3 * max(pc) if pc else 1e7


#: the 4-way valves whose lands the hydraulic candidates know: a servo valve (its full land
#: area A_port) and a directional valve (area gradient w times the spool travel x_max)
FOUR_WAY_VALVES = (hy.ServoValve4Way, va.DirectionalValve43)


def _land_area(valve) -> float:
    """Area [m2] of one fully open land of a 4-way valve."""
    if isinstance(valve, va.DirectionalValve43):
        return valve.params["w"].value * valve.params["x_max"].value
    return valve.params["A_port"].value


def _rated_flow(valve, p_s) -> float:
    """Flow [m3/s] of one fully open land of ``valve`` at the supply pressure p_s [Pa]."""
    C, rho = (valve.params[k].value for k in ("C_d", "rho"))
    return C * _land_area(valve) * math.sqrt(2 * p_s / rho)


@effect("leakage")
def leakage(system: System, ctx: Context) -> list[Candidate]:
    """Cross-piston leakage C_leak [m3/(s Pa)] of every cylinder and the internal leakage of
    every hydraulic motor, on the scale C = Q / p_s of its valve's rated flow Q at the
    supply pressure p_s (or the piston area times the typical speed, the displacement times
    the typical angular speed): 1e-4 C .. C from 1e-2 C; an existing leakage is refitted.
    Across every Piston: see _piston_leakage."""
    out = []
    p_s = _supply_pressure(system, ctx)
    _, v_typ = velocity_scale(system, ctx)
    motors = _of_type(system, ro.RotaryHydraulicMotor)
    w_typ = angular_speed_scale(system, ctx)[1] if motors else 0.0
    # (component, the flow on which to scale C without a valve: the displaced volume per
    # second at the typical speed, the channels' units its mismatch shows in, what it is)
    own = [(c, c.params["A_p"].value * v_typ, ("Pa", "m"),
            f"cross-piston leakage in cylinder '{c.name}'")
           for c in _of_type(system, hy.DoubleActingCylinder)]
    own += [(c, c.params["D"].value * w_typ, ("Pa", "rad"),
             f"internal leakage in motor '{c.name}'")
            for c in motors if "C_leak" in c.params and "D" in c.params]
    for comp, q_typ, units, what in own:
        n = comp.name
        valve = _valve_of(system, (comp.port_A, comp.port_B))
        Q = _rated_flow(valve, p_s) if valve else q_typ
        C = Q / p_s
        c0 = comp.params["C_leak"].value
        lo, hi, x0 = 1e-4 * C, C, 1e-2 * C
        if c0 > 0:
            lo, hi, x0 = min(lo, 0.1 * c0), max(hi, 10 * c0), c0
        out.append(Candidate(
            "leakage", n, what, [FitParam(f"{n}.C_leak", lo, hi, x0, limit=(0.0, INF))], None,
            lambda v, n=n: {"coefficient": v[f"{n}.C_leak"]}, ("pressure peak",), units,
            complexity=1))
    return out + _piston_leakage(system, p_s, v_typ)


def _piston_leakage(system: System, p_s: float, v_typ: float) -> list[Candidate]:
    """The leakage candidates of the Pistons (see leakage): a hy.LaminarResistance from the
    node of port_A to the node of port_B (the other chamber, or the tank a single-acting
    piston vents to), fitted as its resistance R = 1 / C over the cylinder's range of C
    and reported as the coefficient C [m3/(s Pa)]; one added before is refitted."""
    out = []
    g = _graph(system)
    for piston in _of_type(system, hy.Piston):
        if piston.port_B in _connection_set(system, piston.port_A, g):
            continue                # both sides on one node: a leak there carries nothing
        n = piston.name
        name = f"leak_{_slug(n)}"
        valve = _valve_of(system, (piston.port_A, piston.port_B))
        area = _value(piston, "A")
        C = (_rated_flow(valve, p_s) if valve else area * v_typ) / p_s
        what = f"cross-piston leakage at piston '{n}'"
        translate = (lambda v, k=f"{name}.R": {"coefficient": 1.0 / v[k]})
        if name in system.components:
            R0 = system[name].params["R"].value
            out.append(Candidate(
                "leakage", n, what, [FitParam(f"{name}.R", min(1.0 / C, 0.1 * R0),
                                              max(1e4 / C, 10 * R0), R0, limit=(0.0, INF))],
                None, translate, ("pressure peak",), ("Pa", "m"), complexity=0))
            continue

        def build(s, n=n, name=name, R=100.0 / C):
            s = s.copy()
            leak = s.add(hy.LaminarResistance(name, R=R))
            s.connect(leak.port_a, f"{n}.port_A")
            s.connect(leak.port_b, f"{n}.port_B")
            return s
        out.append(Candidate(
            "leakage", n, what, [FitParam(f"{name}.R", 1.0 / C, 1e4 / C, 100.0 / C,
                                          limit=(0.0, INF))], build, translate,
            ("pressure peak",), ("Pa", "m"), complexity=1, adds=name))
    return out


@effect("valve_underlap")
def valve_underlap(system: System, ctx: Context) -> list[Candidate]:
    """Underlap / null leakage of every 4-way valve.  A servo valve: the land area A_leak at
    the null position, 1e-4 .. 0.2 times the full land area A_port (limit 0 .. A_port).  A
    DirectionalValve43 (whose lap is a build-time value): the laminar clearance leakage
    G_leak of its lands, 1e-4 .. 0.2 times the rated conductance Q / p_s (a land's flow
    fully open at the supply pressure, over that pressure), from 0.01 of it."""
    out = []
    p_s = _supply_pressure(system, ctx)
    for v in _of_type(system, va.DirectionalValve43):
        n, G = v.name, _rated_flow(v, p_s) / p_s
        g0 = v.params["G_leak"].value
        x0 = g0 if g0 > 0 else 0.01 * G
        out.append(Candidate(
            "valve_underlap", n, f"null leakage (land clearance) of directional valve '{n}'",
            [FitParam(f"{n}.G_leak", min(1e-4 * G, x0), max(0.2 * G, 10 * x0), x0,
                      limit=(0.0, INF))], None,
            lambda val, n=n: {"clearance_leakage": val[f"{n}.G_leak"]}, (), ("Pa", "m", "N"),
            complexity=0 if g0 > 0 else 1))
    for v in _of_type(system, hy.ServoValve4Way):
        n, Ap = v.name, v.params["A_port"].value
        a0 = v.params["A_leak"].value
        x0 = a0 if a0 > 0 else 0.01 * Ap
        out.append(Candidate(
            "valve_underlap", n, f"underlap / null leakage of servo valve '{n}'",
            [FitParam(f"{n}.A_leak", min(1e-4 * Ap, x0), max(0.2 * Ap, x0), x0,
                      limit=(0.0, Ap))], None,
            lambda val, n=n, Ap=Ap: {"underlap": val[f"{n}.A_leak"] / Ap}, (), ("Pa", "m", "N"),
            complexity=0 if a0 > 0 else 1))
    return out


@effect("supply_sag")
def supply_sag(system: System, ctx: Context) -> list[Candidate]:
    """The supply pressure sagging under flow, between a PressureSource and the valve it
    feeds directly (a servo or a directional 4-way valve): a LaminarResistance R [Pa s/m3] on
    the scale R0 = p_s / Q (the drop of the whole supply pressure at the valve's rated flow),
    1e-4 R0 .. 10 R0 from 0.1 R0, and a volume of twice the circuit's oil volume
    (_oil_volume; the Volume default in a circuit without one)."""
    out = []
    V = 2 * _oil_volume(system) or hy.Volume.param_declarations()["V"].default
    for v in _of_type(system, FOUR_WAY_VALVES):
        partners = system.connections_of(v.port_P)
        if len(partners) != 1 or not isinstance(partners[0].owner, hy.PressureSource):
            continue
        src = partners[0]
        p0 = src.owner.params["p"].value
        R0 = max(p0, 1.0) / _rated_flow(v, max(p0, 1.0))
        where = f"{src.full_name}--{v.port_P.full_name}"
        name = f"supply_line_{_slug(v.name)}"

        def build(s, src=src.full_name, tgt=v.port_P.full_name, name=name, R=0.1 * R0, p0=p0):
            s = s.copy()
            a, b = s._resolve(src), s._resolve(tgt)
            s.insert(hy.LaminarResistance(name, R=R), a, b, port_a="port_a", port_b="port_b")
            vol = s.add(hy.Volume(f"{name}_volume", V=V, p0=p0))
            s.connect(vol.port, b)
            return s
        out.append(Candidate(
            "supply_sag", where, f"the supply pressure sags under flow ({where}: line "
            "resistance)", [FitParam(f"{name}.R", 1e-4 * R0, 10 * R0, 0.1 * R0,
                                     limit=(0.0, INF))], build,
            lambda val, n=name: {"resistance": val[f"{n}.R"]}, ("pressure peak",), ("Pa",),
            adds=name))
    return out


def _value(comp, key: str) -> float:
    """Value of parameter ``key`` of ``comp``: its own, or that of the composite's parameter
    it is bound to."""
    return (comp.params.get(key) or comp.bindings[key]).value


def _oil_volume(system: System) -> float:
    """Oil volume [m3] of the circuit's chambers at the centre position: 2 V_0 of each
    cylinder, V of each Volume, V_0 of each PistonChamber (bound values included)."""
    return (sum(2 * _value(c, "V_0") for c in _of_type(system, hy.DoubleActingCylinder))
            + sum(_value(c, "V") for c in _of_type(system, hy.Volume))
            + sum(_value(c, "V_0") for c in _of_type(system, hy.PistonChamber)))


def _free_name(system: System, base: str) -> tuple[str, int]:
    """(name, k): ``base`` if no component of ``system`` has it (k = 1), else the first free
    ``base_k``, k = 2, 3, ... (a second mode at the same place in a later round)."""
    if base not in system.components:
        return base, 1
    k = 2
    while f"{base}_{k}" in system.components:
        k += 1
    return f"{base}_{k}", k


def mode_range(ctx: Context) -> tuple[float, float, float]:
    """(lower, upper, initial) frequency [Hz] of an unmodelled mode: from a few (4) cycles
    per record to 0.4 / dt (below the fit grid's Nyquist frequency), from their geometric
    mean."""
    lo, hi = 4.0 / ctx.duration, 0.4 / ctx.dt
    hi = max(hi, 10 * lo)
    return lo, hi, math.sqrt(lo * hi)


#: damping ratio of an added mode: (lower, upper, initial), and its physical limit
MODE_ZETA = (1e-3, 0.5, 0.05)
MODE_ZETA_LIMIT = (0.0, 2.0)


def _mode(where, description, name, k, f_rng, params_extra, build, units, extra_keys,
          host=0.0):
    """The structural_mode Candidate (the k-th mode added at ``where``).  ``host``: the
    inertia of the rigid place the resonator hangs on (0: none, or not rigid): then the
    reported ``frequency`` is the resonance the place shows, f sqrt(1 + m / host), and
    ``f_tuned`` the resonator's own (blocked, antiresonance) frequency f."""
    f_lo, f_hi, f0 = f_rng
    z_lo, z_hi, z0 = MODE_ZETA
    params = [FitParam(f"{name}.f", f_lo, f_hi, f0, limit=(0.0, INF)),
              FitParam(f"{name}.zeta", z_lo, z_hi, z0, limit=MODE_ZETA_LIMIT)] + params_extra

    def translate(val, n=name, extra=extra_keys, host=host):
        out = {"frequency": val[f"{n}.f"], "damping": val[f"{n}.zeta"]}
        out.update({label: val[f"{n}.{key}"] for key, label in extra})
        if host > 0 and extra:
            m = val[f"{n}.{extra[0][0]}"]
            out["f_tuned"] = out["frequency"]
            out["frequency"] = out["f_tuned"] * math.sqrt(1 + m / host)
        return out
    return Candidate(
        "structural_mode", where if k == 1 else f"{where} #{k}",
        description if k == 1 else f"{description} (mode {k} there)", params, build,
        translate, (), units, complexity=2, adds=name, rough=True)


@effect("structural_mode")
def structural_mode(system: System, ctx: Context) -> list[Candidate]:
    """An unmodelled mode wherever one can hide, frequency f [Hz] in mode_range (a few cycles
    per record .. 0.4 / dt, from their geometric mean), damping ratio 1e-3 .. 0.5 from 0.05
    (screened densely in f: ``rough``):

    * a tr.Resonator on every flange of a ModalStructure, modal mass 2e-3 .. 10 times the
      structure's driving-point mass there, from 0.2 times;
    * the domain's Resonator (tr.Resonator, mass m; ro.Resonator, inertia J) at every other
      mechanical place (see mechanical_places) whose rigid group has a stated inertia,
      modal mass / inertia 2e-3 .. 10 times that inertia, from 0.2 times;
    * on every recorded output a unit-gain second-order factor w^2 / (s^2 + 2 zeta w s +
      w^2): a sg.SecondOrder in series after the signal block that drives the output
      (everything that block fed, the output included, is fed through it), or, where the
      output reads a model variable (a motion), an OutputMode between it and the output
      (the sensor sees the motion through a mode).

    A mode already added at a place is refitted through its parameters; a further one there
    gets the next free name (mode_x, mode_x_2, ...) and the component ``place #k``."""
    out = []
    f_rng = mode_range(ctx)
    f0 = f_rng[2]
    in_structure = set()
    for structure in _of_type(system, st.ModalStructure):
        for port in structure.flanges.values():
            where = port.full_name
            in_structure |= _connection_set(system, port)
            m_app = _apparent_mass(structure, port)
            name, k = _free_name(system, f"mode_{_slug(where)}")

            def build(s, where=where, name=name, m=0.2 * m_app, f=f0):
                s = s.copy()
                r = s.add(tr.Resonator(name, m=m, f=f, zeta=MODE_ZETA[2]))
                s.connect(r.flange, s._resolve(where))
                return s
            out.append(_mode(where, f"an unmodelled structural mode at {where}", name, k,
                             f_rng, [FitParam(f"{name}.m", 2e-3 * m_app, 10 * m_app,
                                              0.2 * m_app, limit=(0.0, INF))],
                             build, ("N", "m"), (("m", "modal_mass"),)))
    places = mechanical_places(system)
    for place in places:
        if place.members & in_structure:
            continue
        own = [c for c in place.group if isinstance(c.owner, place.kind.resonator)]
        inertia = place.inertia - sum(_inertia(c) for c in own)
        if not inertia > 0:
            continue
        dom = place.kind
        key = dom.inertia_param
        name, k = _free_name(system, f"mode_{_slug(place.name)}")

        def build_place(s, rep=_ref(place.rep), name=name, m=0.2 * inertia, dom=dom, key=key):
            s = s.copy()
            r = s.add(dom.resonator(name, f=f0, zeta=MODE_ZETA[2], **{key: m}))
            s.connect(r.flange, s._resolve(rep))
            return s
        what = "mass" if place.domain == "translational" else "inertia"
        out.append(_mode(place.name, f"an unmodelled {place.domain} mode (a {what} on a "
                         f"spring-damper) at '{place.name}'", name, k, f_rng,
                         [FitParam(f"{name}.{key}", 2e-3 * inertia, 10 * inertia,
                                   0.2 * inertia, limit=(0.0, INF))],
                         build_place, dom.units, ((key, f"modal_{what}"),), host=inertia))
    for ch in ctx.outputs:
        if ch not in system.outputs:
            continue
        driver = _output_driver(system, ch)
        name, k = _free_name(system, f"mode_{_slug(ch)}")
        if driver is None:
            def build_output(s, ch=ch, name=name):
                s = s.copy()
                info, expr = s.outputs[ch]
                m = s.add(OutputMode(name, expr, f=f0, zeta=MODE_ZETA[2]))
                s.outputs[ch] = (info, m.y.v)
                return s
            out.append(_mode(ch, f"a lightly damped mode between the plant and the sensor "
                             f"of {ch} (the sensor sees the motion through a compliance)",
                             name, k, f_rng, [], build_output, (ctx.units.get(ch, ""),), ()))
            continue
        where = _ref(driver)

        def build_signal(s, ch=ch, drv=where, name=name):
            s = s.copy()
            d = s._resolve(drv)
            partners = s.connections_of(d)
            for other in partners:
                s.disconnect(d, other)
            m = s.add(sg.SecondOrder(name, f=f0, zeta=MODE_ZETA[2]))
            s.connect(d, m.u)
            for other in partners:
                s.connect(m.y, other)
            info, expr = s.outputs[ch]
            s.outputs[ch] = (info, expr.subs(d.v, m.y.v))
            return s
        out.append(_mode(where, f"an unmodelled lightly damped mode in the signal path "
                         f"after '{driver.owner.name}' (seen in {ch})", name, k, f_rng, [],
                         build_signal, (ctx.units.get(ch, ""),), ()))
    return out


class OutputMode(sg.SecondOrder):
    """sg.SecondOrder fed by an expression of model variables instead of an input (the
    motion a recorded output reads, seen by its sensor through a lightly damped mode):
    x_1' = w x_2, x_2' = w (source - x_1 - 2 zeta x_2), y = x_1.  Ports: y"""

    def __init__(self, name, source, **params):
        self._source = sp.sympify(source)
        super().__init__(name, **params)

    def setup(self):
        self.y = self.output("y")
        self.x = [self.variable(f"x_{k}", "", f"scaled state {k}") for k in (1, 2)]

    def equations(self):
        w = 2 * sp.pi * self.f
        x1, x2 = self.x
        return [sp.Eq(_der(x1), w * x2),
                sp.Eq(_der(x2), w * (self._source - x1 - 2 * self.zeta * x2)),
                sp.Eq(self.y.v, x1)]


def _output_driver(system: System, channel: str):
    """The signal output (RealOutput of a signal block) that recorded output ``channel``
    reads (its expression contains that output's variable), or None."""
    if channel not in system.outputs:
        return None
    free = system.outputs[channel][1].free_symbols
    for comp in system.components.values():
        if not _is_signal_block(comp) or not any(
                isinstance(p, RealInput) and not isinstance(p, RealOutput)
                for p in comp.ports.values()):
            continue                   # a source (an added offset's Constant) drives nothing
        for port in comp.ports.values():
            if isinstance(port, RealOutput) and port.v in free:
                return port
    return None


# ---- model parameters -------------------------------------------------------------------------
class FittableTransferFunction(sg.TransferFunction):
    """A TransferFunction whose coefficients are FMU parameters (so a fit can change them
    without recompiling): the monic denominator's a_1 .. a_n and the numerator's b_0 .. b_n
    of controllable_canonical, each declared uncertain (``ParamInfo.fit``: 0.2 .. 5 times its
    value).  The state scaling w0 stays the one of the coefficients it was built with.

    ``FittableTransferFunction.like(tf)`` makes the twin of a TransferFunction ``tf``: same
    name, ports and response.  Ports: u, y."""
    FACTORS = (0.2, 5.0)

    @classmethod
    def like(cls, tf: sg.TransferFunction) -> "FittableTransferFunction":
        """The fittable twin of ``tf`` (same name, coefficients and start)."""
        return cls(tf.name, num=list(tf.b), den=[1.0] + list(tf.a))

    def setup(self):
        super().setup()
        for key, value in [(f"a_{j}", c) for j, c in enumerate(self.a, 1)] + \
                          [(f"b_{j}", c) for j, c in enumerate(self.b)]:
            info = ParamInfo(sp.Symbol(f"{self.name}.{key}", real=True), float(value), "",
                             f"transfer-function coefficient {key}", owner=self.name,
                             fit=self.FACTORS)
            self.params[key] = info

    def equations(self):
        a = [self.params[f"a_{j}"].symbol for j in range(1, len(self.a) + 1)]
        b = [self.params[f"b_{j}"].symbol for j in range(len(self.b))]
        return sg.controllable_canonical(self.u.v, self.y.v, self.x, a, b, self.w0)


def uncertainty_of(comp, pname: str) -> tuple[float, float] | str | None:
    """The uncertainty component ``comp`` declares for its parameter ``pname``
    (``ParamInfo.fit``, from ``Param(fit=...)``): (lo_factor, hi_factor) [-], ``"offset"``
    (a zero point uncertain by an absolute amount, see OFFSET_RANGE) or None (known)."""
    info = comp.params.get(pname)
    return info.fit if info is not None else None


#: range of an offset parameter (uncertainty "offset"): its value +- this many times the
#: spread of the recorded channels of its unit (limit +- 10 times, within its min/max)
OFFSET_RANGE = 1.0


def _offset(full: str, info, ctx: Context) -> FitParam | None:
    """The linear FitParam of an offset parameter: value +- OFFSET_RANGE times the largest
    spread of a recorded output of the parameter's unit (None when none is recorded)."""
    spread = _channels(ctx, info.unit)
    if not spread:
        return None
    S, v0 = max(spread), info.value
    lo, hi = v0 - OFFSET_RANGE * S, v0 + OFFSET_RANGE * S
    llo, lhi = v0 - 10 * OFFSET_RANGE * S, v0 + 10 * OFFSET_RANGE * S
    if info.min is not None:
        lo, llo = max(lo, info.min), max(llo, info.min)
    if info.max is not None:
        hi, lhi = min(hi, info.max), min(lhi, info.max)
    if not lo < hi:
        return None
    return FitParam(full, lo, hi, float(np.clip(v0, lo, hi)), log=False, limit=(llo, lhi))


@effect("parameter")
def parameter(system: System, ctx: Context) -> list[Candidate]:
    """A refit (complexity 0) of every parameter a component declares uncertain
    (uncertainty_of), within its factor range clipped to the parameter's min/max, which are
    its limit; parameters at zero are skipped.  An offset parameter (uncertainty "offset",
    zero or not) is fitted linearly within +- the spread of the recorded channels of its
    unit (see _offset).  Every plain TransferFunction gets one candidate fitting its nonzero
    coefficients together, by becoming a FittableTransferFunction (whose coefficients are
    then ordinary uncertain parameters)."""
    out = []
    for comp in system.components.values():
        for pname, info in comp.params.items():
            fit = uncertainty_of(comp, pname)
            v0 = info.value
            full = f"{comp.name}.{pname}"
            if fit == "offset":
                p = _offset(full, info, ctx)
                if p is not None:
                    out.append(Candidate(
                        "parameter", full, f"offset {full} = {v0:g} {info.unit} is off".rstrip(),
                        [p], None, lambda v, full=full: {"name": full, "value": v[full]}, (),
                        (info.unit,), complexity=0))
                continue
            if fit is None or v0 == 0:
                continue
            lim = (info.min if info.min is not None else (0.0 if v0 > 0 else -INF),
                   info.max if info.max is not None else (INF if v0 > 0 else 0.0))
            p = _relative(full, v0, fit[0], fit[1], limit=lim, clip=(info.min, info.max))
            if not p.lower < p.upper:
                continue
            out.append(Candidate(
                "parameter", full, f"parameter {full} = {v0:g} {info.unit} is off".rstrip(),
                [p], None, lambda v, full=full: {"name": full, "value": v[full]}, (), (),
                complexity=0))
        if isinstance(comp, sg.TransferFunction) and \
                not isinstance(comp, FittableTransferFunction):
            out += _transfer_function(comp)
    return out


def _transfer_function(tf: sg.TransferFunction) -> list[Candidate]:
    coef = [(f"a_{j}", c) for j, c in enumerate(tf.a, 1)] + \
           [(f"b_{j}", c) for j, c in enumerate(tf.b)]
    lo, hi = FittableTransferFunction.FACTORS
    params = [_relative(f"{tf.name}.{k}", c, lo, hi, limit=(0.0, INF) if c > 0 else (-INF, 0.0))
              for k, c in coef if c != 0]
    if not params:
        return []
    n = tf.name

    def build(s, n=n):
        s = s.copy()
        s.replace(n, FittableTransferFunction.like(s[n]))
        return s

    def translate(v, n=n, na=len(tf.a), nb=len(tf.b), base=dict(coef)):
        get = {k: v.get(f"{n}.{k}", c) for k, c in base.items()}
        return {"name": n, "den": [1.0] + [get[f"a_{j}"] for j in range(1, na + 1)],
                "num": [get[f"b_{j}"] for j in range(nb)]}
    return [Candidate(
        "parameter", n, f"the coefficients of transfer function '{n}' are off", params, build,
        translate, (), (), complexity=0)]


@effect("sensor_gain")
def sensor_gain(system: System, ctx: Context) -> list[Candidate]:
    """A calibration (gain) error of every recorded output's sensor: the output multiplied
    by a fitted factor (a sg.Constant's output), 0.2 .. 5 from 1 (limit 1e-3 .. 1e3).
    Distinct from ``gain``, which scales a command on its way into the plant."""
    out = []
    for ch in ctx.outputs:
        if ch not in system.outputs:
            continue
        name = f"sensor_gain_{_slug(ch)}"

        def build(s, ch=ch, name=name):
            s = s.copy()
            c = s.add(sg.Constant(name, k=1.0))
            info, expr = s.outputs[ch]
            s.outputs[ch] = (info, c.y.v * expr)
            return s
        out.append(Candidate(
            "sensor_gain", ch, f"the sensor of channel {ch} is miscalibrated (gain)",
            [FitParam(f"{name}.k", 0.2, 5.0, 1.0, limit=(1e-3, 1e3))], build,
            lambda v, ch=ch, n=f"{name}.k": {"factor": v[n], "channel": ch}, (),
            (ctx.units.get(ch, ""),), adds=name, neutral=1.0))
    return out
