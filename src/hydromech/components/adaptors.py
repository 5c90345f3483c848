"""FMU adaptors: components that cut a physical connection into causal signals, so that an
acausal sub-model exports as an FMU another tool (or another hydromech FMU) can couple to.

A physical connection carries an across and a through variable (flange: s [m], f [N];
hydraulic port: p [Pa], q [m3/s]).  Cut in two, one side must receive the through variable and
return the across variable (and its derivatives), the other the reverse:

    translational:  FlangeForceInput   force f in,  position s, velocity v, acceleration a out
                                       (the side that owns the inertia: a Mass on the flange)
                    FlangeMotionInput  position s in, reaction force f out
                                       (the side that computes the force from a compliance)
                    DamperToMotionInput  the viscous part of that compliance: velocity v in
    hydraulic:      PortFlowInput      flow q in,   pressure p out   (the side with a volume)
                    PortPressureInput  pressure p in, flow q out     (the side with a resistance)

Which side gets which is fixed by what each sub-model can compute from a sampled input without
differentiating it.  A co-simulation master holds every input constant over a communication
step, so an input has no usable time derivative: the receiving side must be algebraic in it.
On a flange the motion-receiving side therefore holds the compliant element (the load cell or
interface spring): its force c (s_in - s) + d (v_in - s') [N] is algebraic in the position and
velocity inputs, and s, s' are the states of the local mass.  A Mass, or a Damper written with
der(flange.s), attached directly to a FlangeMotionInput would need the derivative of the input
and the compiler refuses it; the damping goes through DamperToMotionInput.
Likewise a PortPressureInput must face a resistance (an orifice: q algebraic in p_in), a
PortFlowInput a capacitance (a volume: p' = E/V q).

Sign conventions: the force output f of FlangeMotionInput is the force the local network puts on
the remote body, positive in +s; feed it to the remote FlangeForceInput's f, which pushes its
flange with f in +s.  The flow output q of PortPressureInput is the flow leaving the local
network towards the remote side; feed it to the remote PortFlowInput's q, which delivers it into
its network.
"""
from __future__ import annotations

from sympy import Eq

from ..core import Component, Flange, HydraulicPort, Param


class FlangeForceInput(Component):
    """Flange driven by an input force; its motion is the output (the inertia side of a cut).

        flange pushed with f [N] in +s,   s = flange.s [m],   v = s' [m/s],   a = s'' [m/s2]

    Connect the body that owns the inertia (a Mass, a beam tip) to ``flange``; the outputs are
    then states or algebraic in states, and the input enters as an applied force.

    Ports: flange; f (signal input, N); s (output, m), v (output, m/s), a (output, m/s2)
    Variables: v_flange [m/s], a_flange [m/s2] velocity and acceleration of the flange
    """

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.f = self.input("f", "N", "force applied to the flange in +s", nominal=1e3)
        self.s = self.output("s", "m", "flange position", nominal=1e-3)
        self.v = self.output("v", "m/s", "flange velocity", nominal=1e-2)
        self.a = self.output("a", "m/s2", "flange acceleration", nominal=1.0)
        self.v_flange = self.variable("v_flange", "m/s", "flange velocity", nominal=1e-2)
        self.a_flange = self.variable("a_flange", "m/s2", "flange acceleration", nominal=1.0)

    def equations(self):
        return [Eq(self.flange.f, -self.f.v),
                Eq(self.v_flange, self.der(self.flange.s)),
                Eq(self.a_flange, self.der(self.v_flange)),
                Eq(self.s.v, self.flange.s),
                Eq(self.v.v, self.v_flange),
                Eq(self.a.v, self.a_flange)]


class FlangeMotionInput(Component):
    """Flange whose position is prescribed by an input signal; the reaction force is the
    output (the compliance side of a cut).

        flange.s = s [m],   f = flange.f [N]

    f is the force the network attached to ``flange`` exerts on the prescribed (remote) body,
    positive in +s: a Spring between a fixed point at 0 and ``flange`` gives
    f = -c (s - s_rel0).  Only elements algebraic in the flange position may be attached (a
    Spring): the flange's velocity would be the derivative of an input, which a sampled input
    does not have, and the compiler refuses a Mass here.  The remote velocity, for
    the viscous part of the compliance, enters through a DamperToMotionInput beside it; no
    element needs the remote acceleration, so none is taken (FlangeForceInput still offers it,
    for a master that extrapolates).

    Ports: flange; s (signal input, m); f (signal output, N)
    """

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.s = self.input("s", "m", "prescribed flange position", nominal=1e-3)
        self.f = self.output("f", "N", "force on the prescribed body in +s", nominal=1e3)

    def equations(self):
        return [Eq(self.flange.s, self.s.v),
                Eq(self.f.v, self.flange.f)]


class DamperToMotionInput(Component):
    """Linear damper between ``flange`` and a remote point whose velocity is an input: the
    viscous part of a compliance cut by FlangeMotionInput.

        f = d (v - flange.s') [N]  pushes flange in +s,   y = -f [N] is the force on the remote
        point in +s

    (a Damper from flange_a = ``flange`` to flange_b = the remote point, written with the
    remote velocity as the input v [m/s] so that no input is differentiated; flange.s' is the
    velocity of the local body, a state).

    Parameters: d [N s/m] damping coefficient (>= 0)
    Ports: flange; v (signal input, m/s); y (signal output, N)
    """
    d = Param(0.0, "N s/m", "damping coefficient", min=0.0, fit=(0.1, 10.0))

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.v = self.input("v", "m/s", "velocity of the remote point", nominal=1e-2)
        self.y = self.output("y", "N", "damper force on the remote point in +s", nominal=1e3)

    def equations(self):
        f = self.d * (self.v.v - self.der(self.flange.s))
        return [Eq(self.flange.f, -f), Eq(self.y.v, -f)]


class PortFlowInput(Component):
    """Hydraulic port fed by an input flow; its pressure is the output (the capacitance side
    of a cut: connect a Volume or a cylinder chamber).

        q [m3/s] delivered into the attached network (port.q = -q),   p = port.p [Pa]

    Ports: port; q (signal input, m3/s); p (signal output, Pa)
    """

    def setup(self):
        self.port = self.add_port(HydraulicPort, "port")
        self.q = self.input("q", "m3/s", "flow delivered into the port's network", nominal=1e-4)
        self.p = self.output("p", "Pa", "pressure at the port", nominal=1e7)

    def equations(self):
        return [Eq(self.port.q, -self.q.v), Eq(self.p.v, self.port.p)]


class PortPressureInput(Component):
    """Hydraulic port held at an input pressure; the flow it takes is the output (the
    resistance side of a cut: connect an orifice, a valve, a laminar resistance).

        port.p = p [Pa],   q = port.q [m3/s], the flow leaving the attached network towards
        the remote side

    A Volume on this port would need p' of the input: put it on the remote side.

    Ports: port; p (signal input, Pa); q (signal output, m3/s)
    """

    def setup(self):
        self.port = self.add_port(HydraulicPort, "port")
        self.p = self.input("p", "Pa", "prescribed port pressure", nominal=1e7)
        self.q = self.output("q", "m3/s", "flow from the network to the remote side",
                             nominal=1e-4)

    def equations(self):
        return [Eq(self.port.p, self.p.v), Eq(self.q.v, self.port.q)]
