"""1-D translational mechanics.

Flanges carry position s [m] (across) and force f [N] (through, positive into the component),
as in [@MSL Modelica.Mechanics.Translational].
"""
from __future__ import annotations

from sympy import Eq, Max, Min, Piecewise, exp, pi

from ..core import Component, Flange, ModelError, Option, Param
from ..core.functions import Latch


class Mass(Component):
    """Rigid body moving along one axis.

    Parameters:
        m [kg]    mass (> 0)
    Variables: s [m] position, v [m/s] velocity (start values via ``s0``/``v0`` or set_start)
    Ports: flange (translational)
    """
    m = Param(1.0, "kg", "mass", min=0.0, min_inclusive=False, fit=(0.3, 3.0))
    s0 = Option(0.0, "m", "initial position (start value of s)", start_of="s")
    v0 = Option(0.0, "m/s", "initial velocity (start value of v)", start_of="v")
    positional_args = ("s0", "v0")

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.s = self.variable("s", "m", "position", start=self.s0, nominal=1e-3,
                               state_select="prefer")
        self.v = self.variable("v", "m/s", "velocity", start=self.v0, nominal=1e-2,
                               state_select="prefer")
        self.a = self.variable("a", "m/s2", "acceleration", nominal=1.0)

    def equations(self):
        return [Eq(self.flange.s, self.s),
                Eq(self.der(self.s), self.v),
                Eq(self.a, self.der(self.v)),
                Eq(self.m * self.a, self.flange.f)]


class TwoFlange(Component):
    """Partial model of a compliant element between flange_a and flange_b
    [@MSL Modelica.Mechanics.Translational.Interfaces.PartialCompliant]:
    s_rel = flange_b.s - flange_a.s [m], f [N] the force it transmits (flange_b.f = f,
    flange_a.f = -f)."""

    def setup(self):
        self.flange_a = self.add_port(Flange, "flange_a")
        self.flange_b = self.add_port(Flange, "flange_b")
        self.s_rel = self.variable("s_rel", "m", "relative displacement", nominal=1e-3)
        self.f = self.variable("f", "N", "transmitted force", nominal=1e3)

    def equations(self):
        return [Eq(self.s_rel, self.flange_b.s - self.flange_a.s),
                Eq(self.flange_b.f, self.f),
                Eq(self.flange_a.f, -self.f)]


class Spring(TwoFlange):
    """Linear spring.

    Parameters:
        c [N/m]       stiffness (>= 0)
        s_rel0 [m]    unstretched length
    Ports: flange_a, flange_b
    """
    c = Param(1.0, "N/m", "spring stiffness", min=0.0, fit=(0.3, 3.0))
    s_rel0 = Param(0.0, "m", "unstretched length")

    def equations(self):
        return super().equations() + [Eq(self.f, self.c * (self.s_rel - self.s_rel0))]


class Damper(TwoFlange):
    """Linear viscous damper.

    Parameters:
        d [N s/m]     damping coefficient (>= 0)
    Ports: flange_a, flange_b
    """
    d = Param(0.0, "N s/m", "damping coefficient", min=0.0, fit=(0.1, 10.0))

    def equations(self):
        return super().equations() + [Eq(self.f, self.d * self.der(self.s_rel))]


class SpringDamper(TwoFlange):
    """Spring and damper in parallel.

    Parameters: c [N/m] stiffness, d [N s/m] damping, s_rel0 [m] unstretched length
    Ports: flange_a, flange_b
    """
    c = Param(1.0, "N/m", "spring stiffness", min=0.0, fit=(0.3, 3.0))
    d = Param(0.0, "N s/m", "damping coefficient", min=0.0, fit=(0.1, 10.0))
    s_rel0 = Param(0.0, "m", "unstretched length")

    def equations(self):
        return super().equations() + [
            Eq(self.f, self.c * (self.s_rel - self.s_rel0) + self.d * self.der(self.s_rel))]


class Fixed(Component):
    """Flange fixed in the housing at position s0 [m].  Ports: flange"""
    s0 = Param(0.0, "m", "fixed position")

    def setup(self):
        self.flange = self.add_port(Flange, "flange")

    def equations(self):
        return [Eq(self.flange.s, self.s0)]


class Lever(Component):
    """Ideal, massless lever [@MSL Modelica.Mechanics.Translational.Components.IdealLever]:
    flange_b moves n times as far as flange_a,
    s_b = n s_a [m], and no power is stored, f_a + n f_b = 0 [N].  Coupling two masses through
    it makes their positions dependent: a higher-index system that index reduction resolves.

    Parameters: n [-] ratio.  Ports: flange_a, flange_b"""
    n = Param(2.0, "", "lever ratio s_b / s_a")

    def setup(self):
        self.flange_a = self.add_port(Flange, "flange_a")
        self.flange_b = self.add_port(Flange, "flange_b")

    def equations(self):
        return [Eq(self.flange_b.s, self.n * self.flange_a.s),
                Eq(self.flange_a.f + self.n * self.flange_b.f, 0)]


class Force(Component):
    """Ideal force source: pushes flange with the input signal f [N] (positive in +s).

    Ports: flange, f (signal input, N)"""

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.f = self.input("f", "N", "applied force", nominal=1e3)

    def equations(self):
        return [Eq(self.flange.f, -self.f.v)]


class PositionSensor(Component):
    """Ideal position sensor: y = flange.s [m].  Ports: flange, y (signal output, m)"""

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.y = self.output("y", "m", "measured position", nominal=1e-3)

    def equations(self):
        return [Eq(self.y.v, self.flange.s), Eq(self.flange.f, 0)]


class VelocitySensor(Component):
    """Ideal velocity sensor: y = d(flange.s)/dt [m/s].  Ports: flange, y (signal output)"""

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.y = self.output("y", "m/s", "measured velocity", nominal=1e-2)

    def equations(self):
        return [Eq(self.y.v, self.der(self.flange.s)), Eq(self.flange.f, 0)]


class ForceSensor(Component):
    """Ideal force sensor (load cell) between flange_a and flange_b: y [N] is the force that
    flange_a transmits to flange_b (positive pushing flange_b in +s).

    Ports: flange_a, flange_b, y (signal output, N)"""

    def setup(self):
        self.flange_a = self.add_port(Flange, "flange_a")
        self.flange_b = self.add_port(Flange, "flange_b")
        self.y = self.output("y", "N", "measured force", nominal=1e3)

    def equations(self):
        return [Eq(self.flange_a.s, self.flange_b.s),
                Eq(self.flange_a.f + self.flange_b.f, 0),
                Eq(self.y.v, -self.flange_b.f)]


def stribeck_branch(v, F_s, F_c, F_v, c_v):
    """Friction [N] of the Stribeck curve at a positive sliding speed v [m/s]:
    F_v v + F_c + (F_s - F_c) exp(-c_v v)."""
    return F_v * v + F_c + (F_s - F_c) * exp(-c_v * v)


def stribeck_friction(v, F_s, F_c, F_v, c_v, v_th):
    """The friction law of the rig [@RIG_SPEC §3] (a Stribeck curve with a linear region):

        F(v) = F_v v + sign(v) (F_c + (F_s - F_c) exp(-c_v |v|))   for |v| >= v_th
        F(v) = v / v_th F(v_th)                                     for |v| <  v_th

    written as one Piecewise whose two conditions are the event indicators v - v_th and
    v + v_th."""
    return Piecewise((stribeck_branch(v, F_s, F_c, F_v, c_v), v >= v_th),
                     (-stribeck_branch(-v, F_s, F_c, F_v, c_v), v <= -v_th),
                     (v / v_th * stribeck_branch(v_th, F_s, F_c, F_v, c_v), True))


class _SlidingFriction(TwoFlange):
    """Partial model of friction between flange_a (housing) and flange_b (sliding part):
    v_rel = d(s_rel)/dt, and the transmitted force f = law(v_rel) acts on flange_b against its
    motion relative to flange_a.  Subclasses give ``law``."""
    F_v = Param(218.75, "N s/m", "viscous friction coefficient", min=0.0)
    v_th = Param(1e-4, "m/s", "velocity threshold of the linear region", min=0.0,
                 min_inclusive=False)

    def setup(self):
        super().setup()
        self.v_rel = self.variable("v_rel", "m/s", "sliding speed flange_b - flange_a",
                                   nominal=1e-2)

    def law(self, v):
        raise NotImplementedError

    def equations(self):
        return super().equations() + [Eq(self.v_rel, self.der(self.s_rel)),
                                      Eq(self.f, self.law(self.v_rel))]


class StribeckFriction(_SlidingFriction):
    """Stribeck friction between flange_a (the housing: connect a Fixed for friction against
    the ground) and flange_b (the sliding part) [@RIG_SPEC §3; @thesis eqs. 4.14-4.16].

    With v_rel = d(s_rel)/dt the speed of flange_b relative to flange_a, the transmitted force is
    f = F_fric(v_rel): it acts on flange_b against its motion relative to flange_a.

        F_fric(v) = F_v v + sign(v) (F_c + (F_s - F_c) exp(-c_v |v|))   for |v| >= v_th
        F_fric(v) = v / v_th F_fric(v_th)                                for |v| <  v_th

    The linear region (as in the Translational Friction block of the SimHydraulics era
    [@Simscape Translational Friction]) replaces sticking:
    a body at rest creeps at |v| < v_th under any force below breakaway, and the two corners at
    +-v_th are located as events.

    Parameters:
        F_s [N]        breakaway (static) friction, at |v| -> 0 (>= 0)
        F_c [N]        Coulomb friction (>= 0)
        F_v [N s/m]    viscous friction coefficient (>= 0)
        c_v [s/m]      Stribeck transition coefficient: decay rate of F_s - F_c with speed (>= 0)
        v_th [m/s]     half width of the linear region around v = 0 (> 0)
    Variables: v_rel [m/s] sliding speed, f [N] friction force, s_rel [m]
    Ports: flange_a (housing), flange_b (sliding part)
    """
    F_s = Param(600.0, "N", "breakaway (static) friction force", min=0.0)
    F_c = Param(260.0, "N", "Coulomb friction force", min=0.0)
    c_v = Param(25.0, "s/m", "Stribeck transition coefficient", min=0.0)

    def law(self, v):
        """Friction force [N] at sliding speed v."""
        return stribeck_friction(v, self.F_s, self.F_c, self.F_v, self.c_v, self.v_th)


class AsymmetricStribeckFriction(_SlidingFriction):
    """Stribeck friction with its own breakaway and Coulomb levels for each sliding direction
    (worn or differently loaded seals: the two sides of a cylinder rarely rub alike).

    For v_rel >= v_th the curve is that of StribeckFriction with F_s_pos, F_c_pos; for
    v_rel <= -v_th with F_s_neg, F_c_neg (all four are magnitudes).  Inside the linear region
    each half joins its own corner to zero, F = v / v_th F(+-v_th), so the force is continuous;
    v_rel = 0 is a third event indicator (the slope changes there).  With equal levels it is
    StribeckFriction.

    Parameters:
        F_s_pos, F_s_neg [N]   breakaway friction, positive / negative sliding (>= 0)
        F_c_pos, F_c_neg [N]   Coulomb friction, positive / negative sliding (>= 0)
        F_v [N s/m], c_v [s/m], v_th [m/s]   as in StribeckFriction (shared by both directions)
    Variables: v_rel [m/s], f [N], s_rel [m]
    Ports: flange_a (housing), flange_b (sliding part)
    """
    F_s_pos = Param(600.0, "N", "breakaway friction, positive sliding", min=0.0)
    F_s_neg = Param(600.0, "N", "breakaway friction, negative sliding", min=0.0)
    F_c_pos = Param(260.0, "N", "Coulomb friction, positive sliding", min=0.0)
    F_c_neg = Param(260.0, "N", "Coulomb friction, negative sliding", min=0.0)
    c_v = Param(25.0, "s/m", "Stribeck transition coefficient", min=0.0)

    def law(self, v):
        """Friction force [N] at sliding speed v."""
        def pos(w):
            return stribeck_branch(w, self.F_s_pos, self.F_c_pos, self.F_v, self.c_v)

        def neg(w):
            return stribeck_branch(w, self.F_s_neg, self.F_c_neg, self.F_v, self.c_v)

        return Piecewise((pos(v), v >= self.v_th),
                         (-neg(-v), v <= -self.v_th),
                         (v / self.v_th * pos(self.v_th), v >= 0),
                         (v / self.v_th * neg(self.v_th), True))


class CoulombFriction(_SlidingFriction):
    """Coulomb plus viscous friction between flange_a (housing) and flange_b (sliding part),
    with its own Coulomb level in each direction and a linear region around v = 0:

        f = F_v v + F_c_pos   for v >= v_th,       f = F_v v - F_c_neg   for v <= -v_th,
        f = v / v_th f(+-v_th) inside,

    v = d(s_rel)/dt.  With F_c_pos = F_c_neg it is the symmetric law (the default values).
    The diagnosis inserts it when a model lacks friction: the parameters are exactly those a
    recording can pin down.

    Parameters: F_c_pos, F_c_neg [N] Coulomb friction for positive / negative sliding (>= 0),
        F_v [N s/m] viscous coefficient (>= 0), v_th [m/s] linear region (> 0)
    Variables: v_rel [m/s], f [N], s_rel [m]
    Ports: flange_a (housing), flange_b (sliding part)
    """
    F_c_pos = Param(100.0, "N", "Coulomb friction, positive sliding", min=0.0)
    F_c_neg = Param(100.0, "N", "Coulomb friction, negative sliding", min=0.0)
    F_v = Param(0.0, "N s/m", "viscous friction coefficient", min=0.0)

    def law(self, v):
        """Friction force [N] at sliding speed v."""
        th = self.v_th
        up, down = self.F_v * th + self.F_c_pos, self.F_v * th + self.F_c_neg
        return Piecewise((self.F_v * v + self.F_c_pos, v >= th),
                         (self.F_v * v - self.F_c_neg, v <= -th),
                         (v / th * up, v >= 0), (v / th * down, True))


class MassWithStickFriction(Component):
    """A mass sliding on the housing with Stribeck friction whose sticking is a discrete mode,
    as [@MSL Modelica.Mechanics.Translational.Components.MassWithStopAndFriction] (without
    its stops and length): flange_a and flange_b both sit on the mass, at s [m], and
    F = flange_a.f + flange_b.f [N] is the force applied to it by what is connected.

    Three modes (``mode`` = +1 sliding forward, 0 stuck, -1 sliding backward):

        stuck:    a = 0, v = 0 exactly, friction f = F (whatever holds the mass)
                  released when |F| > F_s, in the direction of F
        sliding:  m a = F - f,  f = d (F_c + (F_s - F_c) exp(-c_v d v)) + F_v v,
                  d = +1 / -1 the sliding direction, frozen while sliding
                  sticks again when v crosses zero (to -d v_small) with |F| <= F_s;
                  otherwise it reverses and slides on in the direction of F

    with v = ds/dt [m/s], a = dv/dt [m/s2].  The direction comes from the force at breakaway,
    where v = 0, never from the sign of v.  Each sliding direction is a Latch (core.functions):
    forward latches when F - F_s >= 0 and holds while u + v_small >= 0 (u the velocity state),
    backward mirrored, each blocked while the other holds; at an event the modes settle in two
    or three passes (three at a reversal).  The margin v_small makes the hold true at breakaway
    (u = 0) and right after a reversal (u = -d v_small), so a stop is detected a little past
    v = 0, at d u = -v_small (the stop time late by v_small / |a|).  While stuck, u, left at
    about -d v_small by the stop, relaxes to 0 with the time constant tau_stick (unseen: v = 0
    exactly), so that a later breakaway in the same direction starts with its hold true.
    Compared with the regularised StribeckFriction it has no creep at rest and an exact
    breakaway, at the price of events at every stop and breakaway.

    Parameters:
        m [kg]            mass (> 0)
        F_s [N]           breakaway (static) friction (> 0)
        F_c [N]           Coulomb friction (>= 0)
        F_v [N s/m]       viscous friction coefficient (>= 0)
        c_v [s/m]         Stribeck transition coefficient (>= 0)
        v_small [m/s]     velocity past zero at which a sliding mass is taken as stopped (> 0)
        tau_stick [s]     relaxation time of the hidden velocity state while stuck (> 0)
    Variables: s [m], v [m/s] (0 while stuck), a [m/s2], u [m/s] velocity state, F [N]
        applied force, f [N] friction force on the mass (against +s), mode [1]
        (+1 / 0 / -1), fwd, bwd [1] the two latches (+1 while sliding that way)
    Ports: flange_a, flange_b (both on the mass)
    """
    m = Param(1.0, "kg", "mass", min=0.0, min_inclusive=False, fit=(0.3, 3.0))
    F_s = Param(600.0, "N", "breakaway (static) friction force", min=0.0, min_inclusive=False)
    F_c = Param(260.0, "N", "Coulomb friction force", min=0.0)
    F_v = Param(218.75, "N s/m", "viscous friction coefficient", min=0.0)
    c_v = Param(25.0, "s/m", "Stribeck transition coefficient", min=0.0)
    v_small = Param(1e-6, "m/s", "velocity past zero at which a sliding mass is stopped",
                    min=0.0, min_inclusive=False)
    tau_stick = Param(1e-3, "s", "relaxation time of the velocity state while stuck", min=0.0,
                      min_inclusive=False)
    s0 = Option(0.0, "m", "initial position (start value of s)", start_of="s")
    v0 = Option(0.0, "m/s", "initial velocity (start value of u; |v0| > v_small slides)",
                start_of="u")
    positional_args = ("s0", "v0")

    def setup(self):
        self.flange_a = self.add_port(Flange, "flange_a")
        self.flange_b = self.add_port(Flange, "flange_b")
        self.s = self.variable("s", "m", "position", start=self.s0, nominal=1e-3,
                               state_select="prefer")
        self.u = self.variable("u", "m/s", "velocity state (the velocity while sliding)",
                               start=self.v0, nominal=1e-2, state_select="prefer")
        self.v = self.variable("v", "m/s", "velocity (exactly 0 while stuck)", nominal=1e-2)
        self.a = self.variable("a", "m/s2", "acceleration", nominal=1.0)
        self.F = self.variable("F", "N", "force applied through the flanges", nominal=1e3)
        self.f = self.variable("f", "N", "friction force on the mass (against +s)",
                               nominal=1e3)
        self.fwd = self.variable("fwd", "1", "+1 while sliding forward, else -1")
        self.bwd = self.variable("bwd", "1", "+1 while sliding backward, else -1")
        self.mode = self.variable("mode", "1", "+1 sliding forward, 0 stuck, -1 backward")

    def equations(self):
        F, u, F_s = self.F, self.u, self.F_s
        fwd_on, bwd_on = (1 + self.fwd) / 2, (1 + self.bwd) / 2       # 0 or 1
        sliding, d = fwd_on + bwd_on, fwd_on - bwd_on
        f_slide = d * (self.F_c + (F_s - self.F_c) * exp(-self.c_v * d * u)) + self.F_v * u
        return [
            Eq(self.flange_a.s, self.s), Eq(self.flange_b.s, self.s),
            Eq(F, self.flange_a.f + self.flange_b.f),
            Eq(self.fwd, Latch((1 - bwd_on) * (F - F_s) - bwd_on * F_s,
                               u - self.bwd * self.v_small)),
            Eq(self.bwd, Latch((1 - fwd_on) * (-F - F_s) - fwd_on * F_s,
                               -u - self.fwd * self.v_small)),
            Eq(self.mode, d),
            Eq(self.f, sliding * f_slide + (1 - sliding) * F),
            Eq(self.m * self.a, F - self.f),
            Eq(self.v, sliding * u),
            Eq(self.der(self.s), self.v),
            Eq(self.der(u), self.a - (1 - sliding) * u / self.tau_stick)]


class Play(TwoFlange):
    """Play (backlash) with stiff, damped contact: the thesis' interface-structure hard stop
    [@thesis §4.1.3, eq. 4.10; @RIG_SPEC §3].  Total free travel g, i.e. a gap of g/2 on
    either side of the centred position s_rel = 0.

        f = K (s_rel - g/2) + D s_rel'   for s_rel >=  g/2
        f = K (s_rel + g/2) + D s_rel'   for s_rel <= -g/2
        f = 0                            otherwise

    As in the thesis' Simscape block the damping term may pull while the parts separate (the
    origin of the force spikes at reversals).  ``damping_pulls=False`` (a constructor switch)
    gives instead the choice of [@MSL Modelica.Mechanics.Translational.Components.ElastoGap]:
    the contact force is limited so that it never
    pulls, f >= 0 in the stretched contact and f <= 0 in the compressed one.

    With flange_a on the actuator rod and flange_b on the structure, the thesis' relative
    displacement is delta = -s_rel and its interaction force F_IS = -f.

    Parameters:
        g [m]        total play, free travel between the two contacts (>= 0)
        K [N/m]      contact stiffness (>= 0)
        D [N s/m]    contact damping (>= 0)
    Variables: s_rel [m], v_rel [m/s], f [N] contact force
    Ports: flange_a, flange_b
    """
    g = Param(0.17e-3, "m", "total play (free travel)", min=0.0)
    K = Param(100e6, "N/m", "contact stiffness", min=0.0, fit=(0.1, 10.0))
    D = Param(10e4, "N s/m", "contact damping", min=0.0, fit=(0.1, 10.0))
    damping_pulls = Option(True, description="the damping term may pull while the parts "
                           "separate (the thesis' Simscape block); False: Modelica's ElastoGap, "
                           "a contact force that never pulls")
    positional_args = ("damping_pulls",)

    def setup(self):
        super().setup()
        self.v_rel = self.variable("v_rel", "m/s", "relative velocity", nominal=1e-2)

    def equations(self):
        return super().equations() + [
            Eq(self.v_rel, self.der(self.s_rel)),
            Eq(self.f, gap_force(self.s_rel, self.v_rel, self.g / 2, self.K, self.D,
                                 self.damping_pulls))]


def gap_force(s, v, half, K, D, damping_pulls=True):
    """Contact force of a gap of half width ``half`` (the law of Play, also used for the
    rotational backlash): K (s - half) + D v for s >= half, K (s + half) + D v for
    s <= -half, 0 in between; with damping_pulls=False each contact force is limited to its
    pushing sign [@MSL Modelica.Mechanics.Translational.Components.ElastoGap]."""
    stretched = K * (s - half) + D * v
    compressed = K * (s + half) + D * v
    if not damping_pulls:
        stretched, compressed = Max(stretched, 0), Min(compressed, 0)
    return Piecewise((stretched, s >= half), (compressed, s <= -half), (0, True))


def stop_force(s, v, s_min, s_max, K, D):
    """Force [N] of two hard stops at s_min < s_max on a body at s [m] moving at v [m/s]: zero
    between them, -K (s - s_max) - D v beyond s_max and -K (s - s_min) - D v below s_min (the
    conditions s > s_max, s < s_min are the two event indicators)."""
    return Piecewise((-K * (s - s_max) - D * v, s > s_max),
                     (-K * (s - s_min) - D * v, s < s_min),
                     (0, True))


class Resonator(Component):
    """A single structural mode hung on a flange: modal mass m on a spring-damper tuned to
    frequency f [Hz] with damping ratio zeta (an unmodelled mode of a test article or fixture,
    as seen from the attachment point).

        m x'' = c (s - x) + d (s' - x'),   c = m (2 pi f)^2,   d = 2 zeta m (2 pi f)

    with s = flange.s; the flange carries the spring-damper force.

    Parameters: m [kg] modal mass (> 0), f [Hz] natural frequency (> 0), zeta [-] damping ratio
    Variables: x [m], v [m/s] position and velocity of the modal mass
    Ports: flange
    """
    m = Param(1.0, "kg", "modal mass", min=0.0, min_inclusive=False, fit=(0.3, 3.0))
    f = Param(50.0, "Hz", "natural frequency", min=0.0, min_inclusive=False, fit=(0.5, 2.0))
    zeta = Param(0.02, "", "damping ratio", min=0.0, fit=(0.1, 10.0))

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.x = self.variable("x", "m", "position of the modal mass", nominal=1e-3)
        self.v = self.variable("v", "m/s", "velocity of the modal mass", nominal=1e-2)

    def equations(self):
        w = 2 * pi * self.f
        s, ds = self.flange.s, self.der(self.flange.s)
        force = self.m * w**2 * (s - self.x) + 2 * self.zeta * self.m * w * (ds - self.v)
        return [Eq(self.der(self.x), self.v),
                Eq(self.m * self.der(self.v), force),
                Eq(self.flange.f, force)]


class HardStop(Component):
    """Two hard end stops, fixed in the housing at s = s_min and s = s_max, acting on flange
    (a Translational Hard Stop against the ground [@Simscape Translational Hard Stop]): zero
    force between the stops, beyond them a stiff damped contact pushing the flange back,

        F = -K (s - s_max) - D s'   for s > s_max,    F = -K (s - s_min) - D s'   for s < s_min.

    Parameters:
        s_min [m], s_max [m]   stop positions (s_min < s_max)
        K [N/m]                contact stiffness (>= 0)
        D [N s/m]              contact damping (>= 0)
    Variables: F [N] force of the stops on the flange
    Ports: flange
    """
    # checked against each other when built (s_min < s_max): not tunable in the FMU
    s_min = Param(-0.1, "m", "lower stop position", tunable=False)
    s_max = Param(0.1, "m", "upper stop position", tunable=False)
    K = Param(1e9, "N/m", "contact stiffness", min=0.0)
    D = Param(1e5, "N s/m", "contact damping", min=0.0)

    def check_parameters(self):
        name = self.name
        lo, hi = self.params["s_min"].value, self.params["s_max"].value
        if lo >= hi:
            raise ModelError(f"hard stop '{name}': s_min = {lo:g} m must be below "
                             f"s_max = {hi:g} m")

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.F = self.variable("F", "N", "force of the stops on the flange", nominal=1e3)

    def equations(self):
        s, v = self.flange.s, self.der(self.flange.s)
        return [Eq(self.F, stop_force(s, v, self.s_min, self.s_max, self.K, self.D)),
                Eq(self.flange.f, -self.F)]


class EndStops(Component):
    """The two end stops of a stroke, at s = -S and s = +S in the housing (the stops of a
    cylinder), acting on flange as HardStop does with s_min = -S, s_max = S; unlike HardStop's
    stop positions, the half stroke S is a tunable parameter, so a composite can bind it to
    its own (``EndStops("stops", S=self.S)``).

        F = -K (s - S) - D s'   for s > S,    F = -K (s + S) - D s'   for s < -S,   else 0

    Parameters:
        S [m]       half stroke (> 0)
        K [N/m]     contact stiffness (>= 0)
        D [N s/m]   contact damping (>= 0)
    Variables: F [N] force of the stops on the flange
    Ports: flange
    """
    S = Param(0.125, "m", "half stroke (stops at -S and +S)", min=0.0, min_inclusive=False)
    K = Param(1e9, "N/m", "contact stiffness", min=0.0)
    D = Param(1e5, "N s/m", "contact damping", min=0.0)

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.F = self.variable("F", "N", "force of the stops on the flange", nominal=1e3)

    def equations(self):
        s, v = self.flange.s, self.der(self.flange.s)
        return [Eq(self.F, stop_force(s, v, -self.S, self.S, self.K, self.D)),
                Eq(self.flange.f, -self.F)]


class PositionSource(Component):
    """Flange driven to the position of the signal s_ref [m].

    By default the flange follows s_ref through a critically damped second-order filter with
    cut-off f_crit, s'' = w^2 (s_ref - s) - 2 w s' with w = 2 pi f_crit (exact = false in
    [@MSL Modelica.Mechanics.Translational.Sources.Position]), so no derivative of the signal is
    needed.  With ``exact=True`` (constructor switch) flange.s = s_ref exactly; then the
    compiler differentiates s_ref where inertia is attached, which needs a signal it can
    differentiate (a Sine, not a top-level input or a table).

    Parameters: f_crit [Hz] filter cut-off (> 0; unused when exact)
    Variables: s [m], v [m/s] flange position and velocity
    Ports: flange; s_ref (signal input, m)
    """
    f_crit = Param(50.0, "Hz", "cut-off frequency of the position filter", min=0.0,
                   min_inclusive=False, fit=(0.3, 3.0))
    exact = Option(False, description="flange.s = s_ref exactly (the compiler differentiates "
                   "s_ref); False: through the second-order filter of cut-off f_crit")
    positional_args = ("exact",)

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.s_ref = self.input("s_ref", "m", "position reference", nominal=1e-3)
        self.s = self.variable("s", "m", "flange position", nominal=1e-3)
        self.v = self.variable("v", "m/s", "flange velocity", nominal=1e-2)

    def equations(self):
        eqs = [Eq(self.flange.s, self.s)]
        if self.exact:
            return eqs + [Eq(self.s, self.s_ref.v), Eq(self.v, self.der(self.s))]
        w = 2 * pi * self.f_crit
        return eqs + [Eq(self.der(self.s), self.v),
                      Eq(self.der(self.v), w**2 * (self.s_ref.v - self.s) - 2 * w * self.v)]


class RelativePositionSensor(Component):
    """Ideal relative position sensor: y = flange_b.s - flange_a.s [m].

    Ports: flange_a, flange_b, y (signal output, m)"""

    def setup(self):
        self.flange_a = self.add_port(Flange, "flange_a")
        self.flange_b = self.add_port(Flange, "flange_b")
        self.y = self.output("y", "m", "measured relative position", nominal=1e-3)

    def equations(self):
        return [Eq(self.y.v, self.flange_b.s - self.flange_a.s),
                Eq(self.flange_a.f, 0), Eq(self.flange_b.f, 0)]
