"""Candidate physics: transformations that add a missing effect to a System as real components.

Each :class:`Candidate` knows the effect it stands for (the report vocabulary), where in the
model it acts, the FMU parameters to fit with physical bounds and a starting guess, how to turn
fitted FMU parameters into the effect's parameters, and a signature: the operating conditions
and channels where its mismatch should concentrate, which the localisation scores.

Candidates are found by looking at what the model is made of (a cylinder, a servo valve, a
load cell on a structure, friction on the rod, ...), so the library applies to any system
built from hydromech components, not only to the demonstration rig.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import networkx as nx
import numpy as np

from ..compiler.connections import connection_graph
from ..components import hydraulic as hy
from ..components import signal as sg
from ..components import structure as st
from ..components import translational as tr
from ..core.system import System

EFFECTS = ("none", "play", "friction", "friction_asymmetric", "dead_time", "gain",
           "sensor_offset", "entrained_air", "leakage", "valve_underlap", "supply_sag",
           "structural_mode", "parameter")


@dataclass
class FitParam:
    """One fitted FMU parameter: full name, bounds and start in SI units; ``log`` fits the
    logarithm (positive scale parameters), otherwise the value itself."""
    name: str
    lower: float
    upper: float
    initial: float
    log: bool = True
    #: physical limits the search range may be widened to when a fit ends on a bound (None:
    #: the range is already the physical limit)
    limit: tuple[float, float] | None = None

    def to_unit(self, value):
        """Physical value -> the optimiser's coordinate."""
        return np.log(value) if self.log else value / self.scale

    def from_unit(self, x):
        return float(np.exp(x)) if self.log else float(x * self.scale)

    @property
    def scale(self):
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

    @property
    def key(self) -> str:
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
    """What a candidate maker may know of the problem besides the model."""
    outputs: list[str]          # recorded output channels (model outputs of the same name)
    inputs: list[str]           # recorded input channels (model inputs of the same name)
    scale: dict                 # channel -> recorded spread (std) [SI]
    units: dict                 # channel -> unit of the model output ('m', 'N', 'Pa', ...)
    duration: float             # record length [s]
    dt: float                   # fit-grid sample interval [s]


# ---- finding things in a system ---------------------------------------------------------------
def _of_type(system, cls):
    return [c for c in system.components.values() if isinstance(c, cls)]


def _connection_set(system, connector):
    g = connection_graph(system)
    return nx.node_connected_component(g, connector)


def _owners(system, connector):
    return {c.owner for c in _connection_set(system, connector) if c is not connector}


def _direct_partner(system, connector):
    """The one connector directly connected to ``connector`` (None when not exactly one)."""
    partners = system.connections_of(connector)
    return partners[0] if len(partners) == 1 else None


def _actuated_bodies(system):
    """Flanges driven by an actuator: cylinder rods, and masses pushed by a force source."""
    out = [c.flange for c in _of_type(system, hy.DoubleActingCylinder)]
    for f in _of_type(system, tr.Force):
        for c in _connection_set(system, f.flange):
            if isinstance(c.owner, tr.Mass):
                out.append(c.owner.flange)
    return out


def _frictions_on(system, flange):
    """The Stribeck-type frictions on ``flange`` (a CoulombFriction there is what the
    diagnosis adds itself, not a friction model of the user's)."""
    return [o for o in _owners(system, flange)
            if isinstance(o, (tr.StribeckFriction, tr.AsymmetricStribeckFriction))]


def _free_name(system, base):
    name, k = base, 1
    while name in system.components or name in system.inputs or name in system.outputs:
        k += 1
        name = f"{base}{k}"
    return name


def _value(system, full):
    comp, _, p = full.partition(".")
    return system[comp].params[p].value


# ---- the library ------------------------------------------------------------------------------
def candidates_for(system: System, ctx: Context) -> list[Candidate]:
    """Every candidate effect that applies to ``system`` for the problem ``ctx``."""
    outputs, channel_scale = ctx.outputs, ctx.scale
    out: list[Candidate] = []
    for maker in (_play, _friction, _dead_time_and_gain, _cylinder_effects, _valve_effects,
                  _supply_sag, _structural_mode, _parameters):
        out += maker(system)
    out += _sensor_offsets(system, outputs, channel_scale)
    # one component of each kind: an effect already added is refitted through its parameters
    return [c for c in out if not (c.adds and c.adds in system.components)]


def _play(system):
    out = []
    for lc in _of_type(system, tr.ForceSensor):
        partner = _direct_partner(system, lc.flange_b)
        if partner is None:
            continue
        body = partner.owner
        existing = [o for o in (body,) if isinstance(o, tr.Play)]
        if existing:                           # the model has play: is its gap right?
            p = existing[0]
            g0 = p.params["g"].value
            out.append(Candidate(
                "play", p.name, f"play (backlash) in '{p.name}': gap differs from {g0:g} m",
                [FitParam(f"{p.name}.g", 1e-6, 3e-3, max(g0, 5e-5))], None,
                lambda v, n=p.name: {"gap": v[f"{n}.g"]},
                ("force zero crossing", "velocity reversal"), ("N",), complexity=0, rough=True))
            continue
        if not isinstance(body, (st.ModalStructure, tr.Mass)):
            continue
        where = f"{lc.name}.flange_b--{partner.full_name}"

        def build(s, lc=lc.name, partner=partner.full_name, body=body.name):
            s = s.copy()
            a, b = s[lc].flange_b, s._resolve(partner)
            name = "play"
            lumped = getattr(s[body], "lumped_mass", 0.0)
            if lumped and isinstance(s[body], st.EulerBernoulliBeam):
                # the rigid model lumped the rod into the structure: give it back to the rod
                old = s[body]
                geo = dict(old.geometry)
                geo["m_tip"] = geo["m_tip"] - lumped
                new = st.EulerBernoulliBeam(old.name, n_modes=old.n_modes,
                                            **{k: v for k, v in geo.items()},
                                            **{k: p.value for k, p in old.params.items()})
                new.lumped_mass = 0.0
                s.replace(old.name, new)
                b = s._resolve(partner)
                # the rod moves with the piston, on the actuator's side of the load cell
                rod = s.add(tr.Mass("rod", m=lumped))
                s.connect(s[lc].flange_a, rod.flange)
                # outputs that removed the rod's inertia from the load-cell force no longer must
                for key, (info, expr) in list(s.outputs.items()):
                    if key == "F_loadcell":
                        s.outputs[key] = (info, s[lc].y.v)
                _rewire_force_feedback(s, lc)
            s.insert(tr.Play(name, g=1e-4), a, b)
            return s
        out.append(Candidate(
            "play", where, f"play (backlash) in the interface between load cell '{lc.name}' "
            f"and '{body.name}'", [FitParam("play.g", 1e-6, 3e-3, 1e-4)], build,
            lambda v: {"gap": v["play.g"]}, ("force zero crossing", "velocity reversal"),
            ("N",), adds="play", rough=True))
    return out


def _rewire_force_feedback(s, lc):
    """After un-lumping, a RealExpression that compensated the rod inertia is replaced by the
    load cell itself wherever it fed back."""
    for comp in list(s.components.values()):
        if type(comp).__name__ == "RealExpression" and "y" in comp.ports:
            for other in s.connections_of(comp.ports["y"]):
                s.disconnect(comp.ports["y"], other)
                s.connect(s[lc].y, other)
            s.remove(comp.name)


def _friction(system):
    out = []
    for flange in _actuated_bodies(system):
        owner = flange.owner.name
        fr = _frictions_on(system, flange)
        if fr and isinstance(fr[0], tr.StribeckFriction):
            f = fr[0]
            n = f.name
            Fc, Fs, Fv = (f.params[k].value for k in ("F_c", "F_s", "F_v"))
            out.append(Candidate(
                "friction", n, f"friction of '{n}' differs from its model values",
                [FitParam(f"{n}.F_c", 1.0, 2e4, max(Fc, 10.0)),
                 FitParam(f"{n}.F_s", 1.0, 4e4, max(Fs, 10.0)),
                 FitParam(f"{n}.F_v", 1.0, 2e5, max(Fv, 10.0))], None,
                lambda v, n=n: {"coulomb": v[f"{n}.F_c"], "breakaway": v[f"{n}.F_s"],
                                "viscous": v[f"{n}.F_v"]},
                ("velocity reversal",), ("m", "N", "Pa"), complexity=0))

            def build_asym(s, n=n):
                s = s.copy()
                old = s[n]
                p = {k: v.value for k, v in old.params.items()}
                new = tr.AsymmetricStribeckFriction(
                    n, F_s_pos=p["F_s"], F_s_neg=p["F_s"], F_c_pos=p["F_c"], F_c_neg=p["F_c"],
                    F_v=p["F_v"], c_v=p["c_v"], v_th=p["v_th"])
                s.replace(n, new)
                return s
            out.append(Candidate(
                "friction_asymmetric", n, f"friction of '{n}' differs between the two "
                "sliding directions",
                [FitParam(f"{n}.F_c_pos", 1.0, 2e4, max(Fc, 10.0)),
                 FitParam(f"{n}.F_c_neg", 1.0, 2e4, max(Fc, 10.0))], build_asym,
                lambda v, n=n: {"coulomb_pos": v[f"{n}.F_c_pos"],
                                "coulomb_neg": v[f"{n}.F_c_neg"]},
                ("velocity reversal",), ("m", "N", "Pa"),
                fixed={f"{n}.F_s_pos": max(Fs, Fc), f"{n}.F_s_neg": max(Fs, Fc)},
                equal_when_simpler=(f"{n}.F_c_pos", f"{n}.F_c_neg")))
            continue
        if fr:
            continue
        for asym in (False, True):
            def build(s, owner=owner):
                s = s.copy()
                ground = s.add(tr.Fixed("friction_ground"))
                f = s.add(tr.CoulombFriction("friction_added"))
                s.connect(ground.flange, f.flange_a)
                s.connect(f.flange_b, s[owner].ports["flange"])
                return s
            if asym:
                params = [FitParam("friction_added.F_c_pos", 1.0, 2e4, 100.0),
                          FitParam("friction_added.F_c_neg", 1.0, 2e4, 100.0)]
                words = f"friction on '{owner}', different in the two directions, is missing"
                translate = lambda v: {"coulomb_pos": v["friction_added.F_c_pos"],  # noqa: E731
                                       "coulomb_neg": v["friction_added.F_c_neg"],
                                       "viscous": v["friction_added.F_v"]}
            else:
                params = [FitParam("friction_added.F_c_pos", 1.0, 2e4, 100.0)]
                words = f"friction on '{owner}' (seals, guides) is missing"
                translate = lambda v: {"coulomb": v["friction_added.F_c_pos"],  # noqa: E731
                                       "breakaway": v["friction_added.F_c_pos"],
                                       "viscous": v["friction_added.F_v"]}
            params.append(FitParam("friction_added.F_v", 1.0, 2e5, 100.0))
            out.append(Candidate("friction_asymmetric" if asym else "friction", owner, words,
                                 params, build, translate, ("velocity reversal",),
                                 ("m", "N", "Pa"), complexity=2 if asym else 1,
                                 tie={"friction_added.F_c_neg": "friction_added.F_c_pos"}
                                 if not asym else {}, adds="friction_added",
                                 equal_when_simpler=("friction_added.F_c_pos",
                                                     "friction_added.F_c_neg") if asym else ()))
    return out


def _command_paths(system):
    """Signal connections into actuator commands: (source connector, valve/force input)."""
    out = []
    targets = [v.u for v in _of_type(system, hy.ServoValve4Way)]
    targets += [f.f for f in _of_type(system, tr.Force)]
    for tgt in targets:
        src = _direct_partner(system, tgt)
        if src is not None:
            out.append((src, tgt))
    return out


def _dead_time_and_gain(system):
    out = []
    for src, tgt in _command_paths(system):
        where = f"{src.full_name} -> {tgt.full_name}"

        def build(s, src=src.full_name if src.owner.name else src.name, tgt=tgt.full_name):
            s = s.copy()
            d = sg.TransportDelay("delay", order=4, T=2e-3)
            s.insert(d, s._resolve(src), s._resolve(tgt), port_a="u", port_b="y")
            return s
        out.append(Candidate(
            "dead_time", where, f"a dead time (transport delay) in the command path {where}",
            [FitParam("delay.T", 5e-5, 0.05, 2e-3)], build, lambda v: {"delay": v["delay.T"]},
            (), ("m", "N", "Pa", ""), adds="delay"))
        valve = tgt.owner
        if isinstance(valve, hy.ServoValve4Way):
            n, K = valve.name, valve.params["K_v"].value
            out.append(Candidate(
                "gain", n, f"the gain of the valve driver / valve '{n}' is off",
                [FitParam(f"{n}.K_v", 0.05 * abs(K), 20 * abs(K), K)], None,
                lambda v, n=n, K=K: {"factor": v[f"{n}.K_v"] / K}, (), ("m", "N", "Pa", ""),
                complexity=0))
        else:
            def build_gain(s, src=src.full_name if src.owner.name else src.name, tgt=tgt.full_name):
                s = s.copy()
                s.insert(sg.Gain("driver_gain", k=1.0), s._resolve(src),
                         s._resolve(tgt), port_a="u", port_b="y")
                return s
            out.append(Candidate(
                "gain", where, f"the actuator gain on {where} is off",
                [FitParam("driver_gain.k", 0.05, 20.0, 1.0)], build_gain,
                lambda v: {"factor": v["driver_gain.k"]}, (), ("m", "N", "Pa", ""),
                adds="driver_gain"))
    return out


def _cylinder_effects(system):
    out = []
    for cyl in _of_type(system, hy.DoubleActingCylinder):
        n = cyl.name
        out.append(Candidate(
            "leakage", n, f"cross-piston leakage in cylinder '{n}'",
            [FitParam(f"{n}.C_leak", 1e-15, 1e-9, 1e-12)], None,
            lambda v, n=n: {"coefficient": v[f"{n}.C_leak"]}, ("pressure peak",), ("Pa", "m"),
            complexity=1))
        if isinstance(cyl, hy.EntrainedAirCylinder):
            a0 = cyl.params["air_fraction"].value
            out.append(Candidate(
                "entrained_air", n, f"entrained air in the oil of '{n}'",
                [FitParam(f"{n}.air_fraction", 1e-5, 0.3, max(a0, 1e-3))], None,
                lambda v, n=n: {"air_fraction": v[f"{n}.air_fraction"]}, (), ("Pa", "N", "m"),
                complexity=0))
            continue

        def build(s, n=n):
            s = s.copy()
            old = s[n]
            p = {k: v.value for k, v in old.params.items()}
            new = hy.EntrainedAirCylinder(n, p_A0=old.vars["p_A"].start,
                                          p_B0=old.vars["p_B"].start, **p)
            s.replace(n, new)
            return s
        out.append(Candidate(
            "entrained_air", n, f"entrained air in the oil of cylinder '{n}' (pressure-"
            "dependent stiffness)", [FitParam(f"{n}.air_fraction", 1e-5, 0.3, 5e-3)], build,
            lambda v, n=n: {"air_fraction": v[f"{n}.air_fraction"]}, (), ("Pa", "N", "m")))
    return out


def _valve_effects(system):
    out = []
    for v in _of_type(system, hy.ServoValve4Way):
        n, Ap = v.name, v.params["A_port"].value
        out.append(Candidate(
            "valve_underlap", n, f"underlap / null leakage of servo valve '{n}'",
            [FitParam(f"{n}.A_leak", 1e-4 * Ap, 0.2 * Ap, 0.01 * Ap)], None,
            lambda val, n=n, Ap=Ap: {"underlap": val[f"{n}.A_leak"] / Ap}, (), ("Pa", "m", "N")))
    return out


def _supply_sag(system):
    out = []
    for v in _of_type(system, hy.ServoValve4Way):
        src = _direct_partner(system, v.port_P)
        if src is None or not isinstance(src.owner, hy.PressureSource):
            continue
        where = f"{src.full_name}--{v.port_P.full_name}"

        def build(s, src=src.full_name, tgt=v.port_P.full_name):
            s = s.copy()
            line = hy.LaminarResistance("supply_line", R=1e10)
            a, b = s._resolve(src), s._resolve(tgt)
            s.insert(line, a, b, port_a="port_a", port_b="port_b")
            p0 = a.owner.params["p"].value
            vol = s.add(hy.Volume("supply_volume", V=2e-4, p0=p0))
            s.connect(vol.port, b)
            return s
        out.append(Candidate(
            "supply_sag", where, f"the supply pressure sags under flow ({where}: line "
            "resistance)", [FitParam("supply_line.R", 1e7, 1e14, 1e10)], build,
            lambda val: {"resistance": val["supply_line.R"]}, ("pressure peak",), ("Pa",),
            adds="supply_line"))
    return out


def _structural_mode(system):
    out = []
    for structure in _of_type(system, st.ModalStructure):
        for port in structure.flanges.values():
            where = port.full_name

            def build(s, where=where):
                s = s.copy()
                r = s.add(tr.Resonator("mode", m=5.0, f=50.0, zeta=0.05))
                s.connect(r.flange, s._resolve(where))
                return s
            out.append(Candidate(
                "structural_mode", where, f"an unmodelled structural mode at {where}",
                [FitParam("mode.f", 2.0, 1000.0, 50.0), FitParam("mode.zeta", 1e-3, 0.5, 0.05),
                 FitParam("mode.m", 0.05, 200.0, 5.0)], build,
                lambda val: {"frequency": val["mode.f"], "damping": val["mode.zeta"],
                             "modal_mass": val["mode.m"]}, (), ("N", "m"), complexity=2,
                adds="mode"))
    return out


#: parameters people get wrong, by component type: (parameter, lower factor, upper factor)
UNCERTAIN = [(hy.DoubleActingCylinder, "V_0", 0.3, 3.0), (hy.DoubleActingCylinder, "E", 0.3, 2.0),
             (tr.Mass, "m", 0.3, 3.0), (st.ModalStructure, "f_scale", 0.6, 1.6),
             (st.ModalStructure, "zeta", 0.1, 10.0), (hy.ServoValve4Way, "f_v", 0.3, 3.0),
             (hy.PressureSource, "p", 0.5, 1.3), (tr.Damper, "d", 0.1, 10.0),
             (tr.Spring, "c", 0.3, 3.0)]


def _parameters(system):
    out = []
    for cls, pname, lo, hi in UNCERTAIN:
        for comp in _of_type(system, cls):
            if pname not in comp.params:
                continue
            v0 = comp.params[pname].value
            if v0 <= 0:
                continue
            full = f"{comp.name}.{pname}"
            out.append(Candidate(
                "parameter", full, f"parameter {full} = {v0:g} {comp.params[pname].unit} is off",
                [FitParam(full, lo * v0, hi * v0, v0)], None,
                lambda v, full=full: {"name": full, "value": v[full]}, (), (), complexity=0))
    return out


def _sensor_offsets(system, outputs, scale):
    out = []
    for ch in outputs:
        if ch not in system.outputs:
            continue
        mag = max(scale.get(ch, 1.0), 1e-12)

        def build(s, ch=ch):
            s = s.copy()
            c = s.add(sg.Constant(f"offset_{ch}", k=0.0))
            info, expr = s.outputs[ch]
            s.outputs[ch] = (info, expr + c.y.v)
            return s
        name = f"offset_{ch}.k"
        out.append(Candidate(
            "sensor_offset", ch, f"the sensor of channel {ch} has an offset",
            [FitParam(name, -2 * mag, 2 * mag, 0.0, log=False)], build,
            lambda v, ch=ch, name=name: {"offset": v[name], "channel": ch}, (), (),
            adds=f"offset_{ch}"))
    return out
