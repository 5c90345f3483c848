"""1-D rotational mechanics, the counterpart of ``translational``.

Flanges carry the angle phi [rad] (across) and the torque tau [N m] (through, positive into
the component), as in Modelica.Mechanics.Rotational.  A component that exerts the torque T on
the body connected to its flange therefore has flange.tau = -T.
"""
from __future__ import annotations

from sympy import Eq, Piecewise, pi, sin

from ..core import Component, Param, RotationalFlange


class Inertia(Component):
    """Rigid body rotating about one axis.

        phi' = w,   a = w',   J a = flange.tau

    Parameters:
        J [kg m2]    moment of inertia (> 0)
    Variables: phi [rad] angle, w [rad/s] angular velocity, a [rad/s2] angular acceleration
        (start values via ``phi0``/``w0`` or set_start)
    Ports: flange (rotational)
    """
    J = Param(1.0, "kg m2", "moment of inertia", min=0.0, min_inclusive=False,
              fit=(0.3, 3.0))

    def __init__(self, name, phi0=0.0, w0=0.0, **params):
        self._phi0, self._w0 = phi0, w0
        super().__init__(name, **params)

    def setup(self):
        self.flange = self.add_port(RotationalFlange, "flange")
        self.phi = self.variable("phi", "rad", "angle", start=self._phi0, nominal=1.0,
                                 state_select="prefer")
        self.w = self.variable("w", "rad/s", "angular velocity", start=self._w0, nominal=1.0,
                               state_select="prefer")
        self.a = self.variable("a", "rad/s2", "angular acceleration", nominal=1.0)

    def equations(self):
        return [Eq(self.flange.phi, self.phi),
                Eq(self.der(self.phi), self.w),
                Eq(self.a, self.der(self.w)),
                Eq(self.J * self.a, self.flange.tau)]


class TwoFlange(Component):
    """Partial model of a compliant element between flange_a and flange_b:
    phi_rel = flange_b.phi - flange_a.phi [rad], tau [N m] the torque it transmits
    (flange_b.tau = tau, flange_a.tau = -tau)."""

    def setup(self):
        self.flange_a = self.add_port(RotationalFlange, "flange_a")
        self.flange_b = self.add_port(RotationalFlange, "flange_b")
        self.phi_rel = self.variable("phi_rel", "rad", "relative angle", nominal=1.0)
        self.tau = self.variable("tau", "N m", "transmitted torque", nominal=1.0)

    def equations(self):
        return [Eq(self.phi_rel, self.flange_b.phi - self.flange_a.phi),
                Eq(self.flange_b.tau, self.tau),
                Eq(self.flange_a.tau, -self.tau)]


class RotationalSpring(TwoFlange):
    """Linear torsion spring, tau = c (phi_rel - phi_rel0).

    Parameters:
        c [N m/rad]     torsional stiffness (>= 0)
        phi_rel0 [rad]  unstretched relative angle
    Ports: flange_a, flange_b
    """
    c = Param(1.0, "N m/rad", "torsional stiffness", min=0.0, fit=(0.3, 3.0))
    phi_rel0 = Param(0.0, "rad", "unstretched relative angle")

    def equations(self):
        return super().equations() + [Eq(self.tau, self.c * (self.phi_rel - self.phi_rel0))]


class RotationalDamper(TwoFlange):
    """Linear rotational damper, tau = d phi_rel'.

    Parameters:
        d [N m s/rad]   damping coefficient (>= 0)
    Ports: flange_a, flange_b
    """
    d = Param(0.0, "N m s/rad", "rotational damping coefficient", min=0.0,
              fit=(0.1, 10.0))

    def equations(self):
        return super().equations() + [Eq(self.tau, self.d * self.der(self.phi_rel))]


class RotationalSpringDamper(TwoFlange):
    """Torsion spring and damper in parallel, tau = c (phi_rel - phi_rel0) + d phi_rel'.

    Parameters: c [N m/rad] stiffness, d [N m s/rad] damping, phi_rel0 [rad]
    Ports: flange_a, flange_b
    """
    c = Param(1.0, "N m/rad", "torsional stiffness", min=0.0, fit=(0.3, 3.0))
    d = Param(0.0, "N m s/rad", "rotational damping coefficient", min=0.0,
              fit=(0.1, 10.0))
    phi_rel0 = Param(0.0, "rad", "unstretched relative angle")

    def equations(self):
        return super().equations() + [
            Eq(self.tau, self.c * (self.phi_rel - self.phi_rel0)
               + self.d * self.der(self.phi_rel))]


class Fixed(Component):
    """Flange fixed in the housing at the angle phi0 [rad].  Ports: flange"""
    phi0 = Param(0.0, "rad", "fixed angle")

    def setup(self):
        self.flange = self.add_port(RotationalFlange, "flange")

    def equations(self):
        return [Eq(self.flange.phi, self.phi0)]


class Torque(Component):
    """Ideal torque source: drives flange with the input signal tau [N m] (positive in +phi),
    flange.tau = -tau.

    Ports: flange, tau (signal input, N m)"""

    def setup(self):
        self.flange = self.add_port(RotationalFlange, "flange")
        self.tau = self.input("tau", "N m", "applied torque", nominal=1.0)

    def equations(self):
        return [Eq(self.flange.tau, -self.tau.v)]


class AngleSensor(Component):
    """Ideal angle sensor (encoder): y = flange.phi [rad].  Ports: flange, y (signal output)"""

    def setup(self):
        self.flange = self.add_port(RotationalFlange, "flange")
        self.y = self.output("y", "rad", "measured angle", nominal=1.0)

    def equations(self):
        return [Eq(self.y.v, self.flange.phi), Eq(self.flange.tau, 0)]


class SpeedSensor(Component):
    """Ideal angular speed sensor: y = d(flange.phi)/dt [rad/s].  Ports: flange, y (signal)"""

    def setup(self):
        self.flange = self.add_port(RotationalFlange, "flange")
        self.y = self.output("y", "rad/s", "measured angular speed", nominal=1.0)

    def equations(self):
        return [Eq(self.y.v, self.der(self.flange.phi)), Eq(self.flange.tau, 0)]


class TorqueSensor(Component):
    """Ideal torque sensor between flange_a and flange_b: y [N m] is the torque that flange_a
    transmits to flange_b (positive driving flange_b in +phi).

    Ports: flange_a, flange_b, y (signal output, N m)"""

    def setup(self):
        self.flange_a = self.add_port(RotationalFlange, "flange_a")
        self.flange_b = self.add_port(RotationalFlange, "flange_b")
        self.y = self.output("y", "N m", "measured torque", nominal=1.0)

    def equations(self):
        return [Eq(self.flange_a.phi, self.flange_b.phi),
                Eq(self.flange_a.tau + self.flange_b.tau, 0),
                Eq(self.y.v, -self.flange_b.tau)]


class CoulombFriction(TwoFlange):
    """Coulomb plus viscous friction between flange_a (housing: connect a Fixed for friction
    against the ground) and flange_b (the rotating part), the law of
    ``translational.CoulombFriction`` with torques: with w = d(phi_rel)/dt [rad/s]

        tau = d_v w + tau_c_pos   for w >= w_th,      tau = d_v w - tau_c_neg   for w <= -w_th,
        tau = w / w_th tau(+-w_th)   inside the linear region,

    the transmitted torque tau acts on flange_b against its rotation relative to flange_a.
    The linear region (half width w_th) replaces sticking: a body held by a torque below the
    Coulomb level creeps at |w| < w_th; its corners at +-w_th and w = 0 are events.  With
    tau_c_pos = tau_c_neg it is the symmetric law (the defaults).

    Parameters:
        tau_c_pos, tau_c_neg [N m]   Coulomb friction torque, positive / negative rotation (>= 0)
        d_v [N m s/rad]              viscous friction coefficient (>= 0)
        w_th [rad/s]                 half width of the linear region (> 0)
    Variables: w_rel [rad/s] sliding speed, tau [N m] friction torque, phi_rel [rad]
    Ports: flange_a (housing), flange_b (rotating part)
    """
    tau_c_pos = Param(0.01, "N m", "Coulomb friction torque, positive rotation", min=0.0)
    tau_c_neg = Param(0.01, "N m", "Coulomb friction torque, negative rotation", min=0.0)
    d_v = Param(0.0, "N m s/rad", "viscous friction coefficient", min=0.0)
    w_th = Param(1e-3, "rad/s", "angular speed threshold of the linear region", min=0.0,
                 min_inclusive=False)

    def setup(self):
        super().setup()
        self.w_rel = self.variable("w_rel", "rad/s", "speed of flange_b relative to flange_a",
                                   nominal=1.0)

    def law(self, w):
        """Friction torque [N m] at the relative angular speed w [rad/s]."""
        th = self.w_th
        up, down = self.d_v * th + self.tau_c_pos, self.d_v * th + self.tau_c_neg
        return Piecewise((self.d_v * w + self.tau_c_pos, w >= th),
                         (self.d_v * w - self.tau_c_neg, w <= -th),
                         (w / th * up, w >= 0), (w / th * down, True))

    def equations(self):
        return super().equations() + [Eq(self.w_rel, self.der(self.phi_rel)),
                                      Eq(self.tau, self.law(self.w_rel))]


class Pendulum(Component):
    """Gravity on a pendulum hung on flange: a point mass m at the distance l from the axis,
    phi = 0 hanging straight down (up to phi_offset, an encoder-zero offset):

        T = -m g l sin(phi + phi_offset)   [N m], the torque on the connected body,
        flange.tau = -T.

    It carries no inertia: connect an Inertia of J = m l^2 (+ the rotor's) to the same flange.

    Parameters:
        m [kg]           pendulum mass (> 0)
        l [m]            distance of the mass from the axis (> 0)
        g [m/s2]         gravitational acceleration (> 0)
        phi_offset [rad] angle of the true hanging position below the measured zero
    Variables: T [N m] gravity torque on the flange
    Ports: flange
    """
    m = Param(0.49, "kg", "pendulum mass", min=0.0, min_inclusive=False)
    l = Param(0.1, "m", "distance of the mass from the axis", min=0.0, min_inclusive=False)
    g = Param(9.80665, "m/s2", "gravitational acceleration", min=0.0, min_inclusive=False)
    # m and l are measured (known); the encoder zero is uncertain, but as an offset: an
    # absolute range on the angle's scale
    phi_offset = Param(0.0, "rad", "encoder-zero offset: gravity acts on phi + phi_offset",
                       min=-3.2, max=3.2, fit="offset")

    def setup(self):
        self.flange = self.add_port(RotationalFlange, "flange")
        self.T = self.variable("T", "N m", "gravity torque on the flange", nominal=1.0)

    def equations(self):
        return [Eq(self.T, -self.m * self.g * self.l * sin(self.flange.phi + self.phi_offset)),
                Eq(self.flange.tau, -self.T)]


class Resonator(Component):
    """A single torsional mode hung on a flange: modal inertia J on a torsion spring-damper
    tuned to frequency f [Hz] with damping ratio zeta (an unmodelled mode of a shaft, arm or
    fixture, as seen from the attachment point); the rotational twin of
    ``translational.Resonator``.

        J th'' = c (phi - th) + d (phi' - th'),   c = J (2 pi f)^2,   d = 2 zeta J (2 pi f)

    with phi = flange.phi; the flange carries the spring-damper torque.

    Parameters: J [kg m2] modal inertia (> 0), f [Hz] natural frequency (> 0), zeta [-]
        damping ratio (>= 0)
    Variables: th [rad], w [rad/s] angle and angular velocity of the modal inertia
    Ports: flange
    """
    J = Param(1.0, "kg m2", "modal inertia", min=0.0, min_inclusive=False, fit=(0.3, 3.0))
    f = Param(50.0, "Hz", "natural frequency", min=0.0, min_inclusive=False, fit=(0.5, 2.0))
    zeta = Param(0.02, "", "damping ratio", min=0.0, fit=(0.1, 10.0))

    def setup(self):
        self.flange = self.add_port(RotationalFlange, "flange")
        self.th = self.variable("th", "rad", "angle of the modal inertia", nominal=1.0)
        self.w = self.variable("w", "rad/s", "angular velocity of the modal inertia",
                               nominal=1.0)

    def equations(self):
        w = 2 * pi * self.f
        phi, dphi = self.flange.phi, self.der(self.flange.phi)
        torque = self.J * w**2 * (phi - self.th) + 2 * self.zeta * self.J * w * (dphi - self.w)
        return [Eq(self.der(self.th), self.w),
                Eq(self.J * self.der(self.w), torque),
                Eq(self.flange.tau, torque)]
