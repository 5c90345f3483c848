"""1-D rotational mechanics, the counterpart of ``translational``.

Flanges carry the angle phi [rad] (across) and the torque tau [N m] (through, positive into
the component), as in [@MSL Modelica.Mechanics.Rotational].  A component that exerts the
torque T on the body connected to its flange therefore has flange.tau = -T.

Gears (IdealGear, GearWithBacklash) and the hydraulic-rotational converters
(RotaryHydraulicMotor, RotaryActuator) sit in a fixed housing, like translational.Lever and
hydraulic.Piston: the reaction torque goes to the ground.
"""
from __future__ import annotations

from sympy import Eq, Piecewise, pi, sin

from ..core import Component, HydraulicPort, ModelError, Option, Param, RotationalFlange
from .hydraulic import P_ATM
from .translational import gap_force, stop_force


def flank_contact(what: str):
    """The contact declarations of a rotational gap (Backlash, GearWithBacklash): stiffness
    c [N m/rad], damping d [N m s/rad] and the damping_pulls option, ``what`` naming the
    flanks ('tooth', 'flank')."""
    return (Param(1e5, "N m/rad", f"{what} contact stiffness", min=0.0, fit=(0.1, 10.0)),
            Param(10.0, "N m s/rad", f"{what} contact damping", min=0.0, fit=(0.1, 10.0)),
            Option(True, description=f"the contact damping may pull while the {what} faces "
                   "separate (as translational.Play); False: a contact torque that never "
                   "pulls (Modelica's ElastoGap / ElastoBacklash)"))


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
    phi0 = Option(0.0, "rad", "initial angle (start value of phi)", start_of="phi")
    w0 = Option(0.0, "rad/s", "initial angular velocity (start value of w)", start_of="w")
    positional_args = ("phi0", "w0")

    def setup(self):
        self.flange = self.add_port(RotationalFlange, "flange")
        self.phi = self.variable("phi", "rad", "angle", start=self.phi0, nominal=1.0,
                                 state_select="prefer")
        self.w = self.variable("w", "rad/s", "angular velocity", start=self.w0, nominal=1.0,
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


class Backlash(TwoFlange):
    """Backlash (play) between two shafts with stiff, damped flank contact: the rotational
    translational.Play [@MSL Modelica.Mechanics.Rotational.Components.ElastoBacklash].  Total
    free travel b, a gap of b/2 on either side of the centred position phi_rel = 0:

        tau = c (phi_rel - b/2) + d phi_rel'    for phi_rel >=  b/2
        tau = c (phi_rel + b/2) + d phi_rel'    for phi_rel <= -b/2
        tau = 0                                 otherwise

    As in Play, ``damping_pulls=False`` keeps the contact torque from pulling while the
    flanks separate, the choice of [@MSL Modelica.Mechanics.Rotational.Components.ElastoBacklash].

    Parameters:
        b [rad]          total backlash, free travel between the flanks (>= 0)
        c [N m/rad]      flank contact stiffness (>= 0)
        d [N m s/rad]    flank contact damping (>= 0)
    Variables: phi_rel [rad], w_rel [rad/s], tau [N m] contact torque
    Ports: flange_a, flange_b
    """
    b = Param(1e-3, "rad", "total backlash (free travel)", min=0.0)
    c, d, damping_pulls = flank_contact("flank")
    positional_args = ("damping_pulls",)

    def setup(self):
        super().setup()
        self.w_rel = self.variable("w_rel", "rad/s", "relative angular velocity", nominal=1e-2)

    def equations(self):
        return super().equations() + [
            Eq(self.w_rel, self.der(self.phi_rel)),
            Eq(self.tau, gap_force(self.phi_rel, self.w_rel, self.b / 2, self.c, self.d,
                                   self.damping_pulls))]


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


class IdealGear(Component):
    """Ideal, massless and lossless gear [@MSL Modelica.Mechanics.Rotational.Components.IdealGear]
    in a fixed housing:
    flange_a (input) turns ratio times as far as flange_b (output), and no power is stored,

        flange_a.phi = ratio flange_b.phi,      ratio flange_a.tau + flange_b.tau = 0,

    so the output torque is ratio times the input torque and the output speed 1/ratio times
    the input speed (ratio > 1: a reduction); an inertia J_b on flange_b feels like
    J_b / ratio^2 on flange_a.  Coupling inertias on both sides makes their angles dependent: a
    higher-index system that index reduction resolves.  A reversing stage is not a negative
    ratio here: count the angle of its output the other way.

    Parameters:
        ratio [-]    transmission ratio phi_a / phi_b (> 0)
    Ports: flange_a (input), flange_b (output)
    """
    ratio = Param(2.0, "", "transmission ratio phi_a / phi_b", min=0.0, min_inclusive=False)

    def setup(self):
        self.flange_a = self.add_port(RotationalFlange, "flange_a")
        self.flange_b = self.add_port(RotationalFlange, "flange_b")

    def equations(self):
        return [Eq(self.flange_a.phi, self.ratio * self.flange_b.phi),
                Eq(self.ratio * self.flange_a.tau + self.flange_b.tau, 0)]


class GearWithBacklash(Component):
    """Gear of ratio phi_a / phi_b with backlash in its mesh: IdealGear followed by the gap
    with stiff, damped tooth contact of translational.Play (IdealGear and ElastoBacklash in
    series [@MSL Modelica.Mechanics.Rotational.Components.IdealGear;
    @MSL Modelica.Mechanics.Rotational.Components.ElastoBacklash]),
    the backlash b measured at the output flange_b (seen from flange_a it is ratio b):

        phi_rel = flange_b.phi - flange_a.phi / ratio                               [rad]
        tau = c (phi_rel - b/2) + d phi_rel'    for phi_rel >=  b/2
        tau = c (phi_rel + b/2) + d phi_rel'    for phi_rel <= -b/2
        tau = 0                                 inside the backlash
        flange_b.tau = tau,      flange_a.tau = -tau / ratio

    so no torque passes inside the gap; in contact the output gets ratio times the input torque
    after the teeth have deflected by tau / c.  The contact stores or dissipates only
    tau phi_rel' (the power of the two flanges sums to it).  As in Play, damping_pulls=False
    (constructor switch) keeps the contact torque from pulling while the teeth separate.

    Parameters:
        ratio [-]        transmission ratio phi_a / phi_b (> 0)
        b [rad]          total backlash at flange_b, free travel between the flanks (>= 0)
        c [N m/rad]      tooth contact stiffness at flange_b (>= 0)
        d [N m s/rad]    tooth contact damping at flange_b (>= 0)
    Variables: phi_rel [rad] output-side relative angle, w_rel [rad/s] its rate, tau [N m]
        mesh torque at flange_b
    Ports: flange_a (input), flange_b (output)
    """
    ratio = Param(2.0, "", "transmission ratio phi_a / phi_b", min=0.0, min_inclusive=False)
    b = Param(1e-3, "rad", "total backlash at the output flange", min=0.0)
    c, d, damping_pulls = flank_contact("tooth")
    positional_args = ("damping_pulls",)

    def setup(self):
        self.flange_a = self.add_port(RotationalFlange, "flange_a")
        self.flange_b = self.add_port(RotationalFlange, "flange_b")
        self.phi_rel = self.variable("phi_rel", "rad", "output-side relative angle",
                                     nominal=1e-3)
        self.w_rel = self.variable("w_rel", "rad/s", "output-side relative angular velocity",
                                   nominal=1e-2)
        self.tau = self.variable("tau", "N m", "mesh torque at flange_b", nominal=1.0)

    def equations(self):
        return [Eq(self.phi_rel, self.flange_b.phi - self.flange_a.phi / self.ratio),
                Eq(self.w_rel, self.der(self.phi_rel)),
                Eq(self.tau, gap_force(self.phi_rel, self.w_rel, self.b / 2, self.c, self.d,
                                       self.damping_pulls)),
                Eq(self.flange_b.tau, self.tau),
                Eq(self.flange_a.tau, -self.tau / self.ratio)]


class RotaryHydraulicMotor(Component):
    """Fixed-displacement hydraulic motor in a fixed housing, incompressible inside (connect
    Volumes to its ports for the oil in its chambers and lines), converting the hydraulic port
    pair A/B into the rotation of the shaft flange.  Flow into port_A turns the shaft in +phi:
    with w = d(flange.phi)/dt [rad/s] and dp = port_A.p - port_B.p [Pa],

        port_A.q = D w + q_leak,     port_B.q = -(D w + q_leak),    q_leak = C_leak dp
        T = eta_m D dp - d_v w                         [N m], the torque on the shaft
        flange.tau = -T

    so an unloaded motor fed with Q turns at w = (Q - C_leak dp) / D (= Q / D without
    losses), a stalled one (w = 0) holds T = eta_m D dp and leaks C_leak dp, and under a load
    with viscous loss d_v only the steady speed is w = Q / (D + C_leak d_v / (eta_m D)).
    q_leak is the internal (cross-port, laminar) leakage; the volumetric efficiency at (w, dp)
    is D w / (D w + C_leak dp).  eta_m scales the hydraulic torque in every quadrant (the
    constant-efficiency simplification, as in power_unit.Pump): right for motoring, where it
    is rated; back-driven as a pump, the model asks eta_m^2 times the torque a real motor
    would.

    Parameters:
        D [m3/rad]             displacement per radian (per revolution: 2 pi D; > 0)
        C_leak [m3/(s Pa)]     internal leakage coefficient A -> B (>= 0)
        eta_m [-]              mechanical (hydro-mechanical) efficiency (0 < eta_m <= 1)
        d_v [N m s/rad]        viscous friction of the shaft (>= 0)
    Variables: w [rad/s] shaft speed, dp [Pa], q_leak [m3/s] internal leakage A -> B,
        T [N m] torque on the shaft
    Ports: port_A, port_B (hydraulic), flange (shaft, rotational)
    """
    D = Param(1e-6, "m3/rad", "displacement per radian", min=0.0, min_inclusive=False)
    C_leak = Param(0.0, "m3/(s Pa)", "internal leakage coefficient A -> B", min=0.0,
                   fit=(0.1, 10.0))
    eta_m = Param(1.0, "", "mechanical efficiency", min=0.0, max=1.0, min_inclusive=False)
    d_v = Param(0.0, "N m s/rad", "viscous friction of the shaft", min=0.0, fit=(0.1, 10.0))

    def setup(self):
        self.port_A = self.add_port(HydraulicPort, "port_A")
        self.port_B = self.add_port(HydraulicPort, "port_B")
        self.flange = self.add_port(RotationalFlange, "flange")
        self.w = self.variable("w", "rad/s", "shaft speed", nominal=10.0)
        self.dp = self.variable("dp", "Pa", "pressure drop port_A -> port_B", nominal=1e7)
        self.q_leak = self.variable("q_leak", "m3/s", "internal leakage A -> B", nominal=1e-6)
        self.T = self.variable("T", "N m", "torque on the shaft", nominal=10.0)

    def equations(self):
        return [Eq(self.w, self.der(self.flange.phi)),
                Eq(self.dp, self.port_A.p - self.port_B.p),
                Eq(self.q_leak, self.C_leak * self.dp),
                Eq(self.port_A.q, self.D * self.w + self.q_leak),
                Eq(self.port_A.q + self.port_B.q, 0),
                Eq(self.T, self.eta_m * self.D * self.dp - self.d_v * self.w),
                Eq(self.flange.tau, -self.T)]


class RotaryActuator(Component):
    """Limited-angle rotary actuator (vane or rack-and-pinion type) in a fixed housing, the
    rotational twin of hydraulic.DoubleActingCylinder: two compressible chambers coupled to the
    shaft by the displacement D [m3/rad], end stops at phi = +-phi_max and a cross-vane
    leakage.  With phi = flange.phi from the centre, positive growing chamber A, w = phi':

        p_A' = E / (V_0 + D phi) (Q_A - D w - q_leak)
        p_B' = E / (V_0 - D phi) (Q_B + D w + q_leak),    q_leak = C_leak (p_A - p_B)
        T = (p_A - p_B) D + T_stop,    flange.tau = -T

    T_stop is the torque of the stops (stiffness K_stop, damping D_stop beyond +-phi_max).
    Blocked at the centre, the two oil columns make the hydraulic spring
    c_h = D^2 E (1/V_0 + 1/V_0) = 2 D^2 E / V_0: with an inertia J on the shaft it rings at
    sqrt(c_h / J), the hydraulic natural frequency [@Merritt1967].  V_0 must exceed D phi_max.

    Parameters:
        D [m3/rad]            displacement per radian (> 0)
        V_0 [m3]              chamber volume at the centre, dead volume included (> 0)
        E [Pa]                bulk modulus of the oil (> 0)
        phi_max [rad]         the end stops are at +-phi_max (> 0)
        K_stop [N m/rad]      end-stop stiffness (>= 0)
        D_stop [N m s/rad]    end-stop damping (>= 0)
        C_leak [m3/(s Pa)]    cross-vane leakage coefficient A -> B (>= 0)
    Variables: p_A, p_B [Pa] chamber pressures (start via p_A0, p_B0), phi [rad], w [rad/s],
        T_stop [N m], q_leak [m3/s]
    Ports: port_A, port_B (hydraulic), flange (shaft, rotational)
    """
    # checked against each other when built (V_0 > D phi_max): not tunable in the FMU
    D = Param(2e-5, "m3/rad", "displacement per radian", min=0.0, min_inclusive=False,
              tunable=False)
    V_0 = Param(1e-4, "m3", "chamber volume at the centre incl. dead volume", min=0.0,
                min_inclusive=False, fit=(0.3, 3.0), tunable=False)
    E = Param(1.295e9, "Pa", "bulk modulus of the oil", min=0.0, min_inclusive=False,
              fit=(0.3, 2.0))
    phi_max = Param(2.0, "rad", "end stops at +-phi_max", min=0.0, min_inclusive=False,
                    tunable=False)
    K_stop = Param(1e7, "N m/rad", "end-stop stiffness", min=0.0)
    D_stop = Param(1e3, "N m s/rad", "end-stop damping", min=0.0)
    C_leak = Param(0.0, "m3/(s Pa)", "cross-vane leakage coefficient", min=0.0,
                   fit=(0.1, 10.0))

    p_A0 = Option(0.0, "Pa", "initial pressure in chamber A (start value of p_A)",
                  start_of="p_A")
    p_B0 = Option(0.0, "Pa", "initial pressure in chamber B (start value of p_B)",
                  start_of="p_B")
    positional_args = ("p_A0", "p_B0")

    def check_parameters(self):
        name = self.name
        D, V_0, phi_max = (self.params[k].value for k in ("D", "V_0", "phi_max"))
        if V_0 <= D * phi_max:
            raise ModelError(f"rotary actuator '{name}': V_0 = {V_0:g} m3 must exceed "
                             f"D phi_max = {D * phi_max:g} m3, or a chamber would vanish "
                             "inside the travel")

    def setup(self):
        self.port_A = self.add_port(HydraulicPort, "port_A")
        self.port_B = self.add_port(HydraulicPort, "port_B")
        self.flange = self.add_port(RotationalFlange, "flange")
        self.p_A = self.variable("p_A", "Pa", "pressure in chamber A", start=self.p_A0,
                                 nominal=1e7, state_select="prefer", min=-P_ATM)
        self.p_B = self.variable("p_B", "Pa", "pressure in chamber B", start=self.p_B0,
                                 nominal=1e7, state_select="prefer", min=-P_ATM)
        self.phi = self.variable("phi", "rad", "shaft angle from the centre", nominal=1.0)
        self.w = self.variable("w", "rad/s", "shaft angular velocity", nominal=1.0)
        self.T_stop = self.variable("T_stop", "N m", "end-stop torque on the shaft",
                                    nominal=10.0)
        self.q_leak = self.variable("q_leak", "m3/s", "cross-vane leakage A -> B",
                                    nominal=1e-6)

    def equations(self):
        D, V_0, phi, w = self.D, self.V_0, self.phi, self.w
        return [Eq(self.phi, self.flange.phi),
                Eq(self.w, self.der(self.phi)),
                Eq(self.port_A.p, self.p_A),
                Eq(self.port_B.p, self.p_B),
                Eq(self.q_leak, self.C_leak * (self.p_A - self.p_B)),
                Eq(self.der(self.p_A), self.E / (V_0 + D * phi)
                   * (self.port_A.q - D * w - self.q_leak)),
                Eq(self.der(self.p_B), self.E / (V_0 - D * phi)
                   * (self.port_B.q + D * w + self.q_leak)),
                Eq(self.T_stop, stop_force(phi, w, -self.phi_max, self.phi_max, self.K_stop,
                                           self.D_stop)),
                Eq(self.flange.tau, -((self.p_A - self.p_B) * D + self.T_stop))]
