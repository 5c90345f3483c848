"""Hydraulics (isothermal, gauge pressure).

Hydraulic ports carry pressure p [Pa] (across) and volume flow q [m3/s] into the component
(through), as in the fluid libraries of Modelica and Simscape [@MSL Modelica.Fluid;
@Simscape Isothermal Liquid library].
"""
from __future__ import annotations

import sympy as sp
from sympy import Eq, Max, Rational, pi, sqrt

from ..core import Component, Flange, HydraulicPort, ModelError, Option, Param
from .fluid import as_fluid, entrained_air_bulk_modulus
from .signal import saturate
from .translational import stop_force

#: [Pa] atmospheric pressure: gauge pressures below -P_ATM are below absolute vacuum
P_ATM = 101325.0


def fluid_option():
    """The ``fluid`` option of a hydraulic component (see hydromech.components.fluid)."""
    return Option(None, "", "the hydraulic fluid (a hydromech.components.fluid.Fluid): sets the "
                  "defaults of rho, E, nu and the entrained air", validate=as_fluid)


def air_options():
    """The entrained-air declarations of Volume, PistonChamber and DoubleActingCylinder: the
    build-time options air_fraction and n_poly (air_fraction = 0, the default, gives the
    constant-E equations, without the law), and the parameters p_atm and p_min [Pa] of the
    law (parameters, so the law's pressures carry their unit through the unit check; with
    no air they are in no equation)."""
    return (
        Option(0.0, "", "entrained air volume fraction at atmospheric pressure "
               "(build-time; 0: constant bulk modulus E)", min=0.0, max=1.0,
               max_inclusive=False),
        Option(1.0, "", "polytropic index of the entrained air", min=1.0, max=1.4),
        Param(P_ATM, "Pa", "atmospheric pressure of the air law", min=0.0,
              min_inclusive=False),
        Param(1e3, "Pa", "absolute pressure floor of the air law", min=0.0,
              min_inclusive=False))


def oil_bulk_modulus(comp, p):
    """Bulk modulus [Pa] of the oil of ``comp`` (a component with E, air_fraction, n_poly,
    p_atm and p_min) at gauge pressure p [Pa]: the constant E when air_fraction is the
    build-time option 0, else fluid.entrained_air_bulk_modulus with the component's values
    (numbers for the option, FMU parameters when air_fraction is a Param, as on
    EntrainedAirVolume and EntrainedAirCylinder)."""
    if not isinstance(comp.air_fraction, sp.Basic) and comp.air_fraction == 0:
        return comp.E
    return entrained_air_bulk_modulus(comp.E, p, comp.air_fraction, comp.n_poly,
                                      comp.p_atm, comp.p_min)


#: the fluid fields of a component with oil compliance (Volume, cylinders)
_COMPLIANCE_FIELDS = {"E": "E", "air_fraction": "air_fraction", "n_poly": "n_poly",
                      "p_atm": "p_atm"}


class TwoPort(Component):
    """Partial model: port_a, port_b with dp = port_a.p - port_b.p [Pa] and the flow
    q [m3/s] from port_a to port_b (port_a.q = q, port_b.q = -q)."""

    def setup(self):
        self.port_a = self.add_port(HydraulicPort, "port_a")
        self.port_b = self.add_port(HydraulicPort, "port_b")
        self.dp = self.variable("dp", "Pa", "pressure drop port_a -> port_b", nominal=1e6)
        self.q = self.variable("q", "m3/s", "flow port_a -> port_b", nominal=1e-4)

    def equations(self):
        return [Eq(self.dp, self.port_a.p - self.port_b.p),
                Eq(self.port_a.q, self.q),
                Eq(self.port_a.q + self.port_b.q, 0)]


def turbulent_flow(Cd, area, rho, dp, dp_lam):
    """q [m3/s] through a sharp-edged orifice, Cd A sqrt(2|dp|/rho) sign(dp) for |dp| >> dp_lam,
    with the square root regularised, q = Cd A sqrt(2/rho) dp / (dp^2 + dp_lam^2)^(1/4), so the
    flow is smooth at dp = 0 (the form of [@Simscape Local Restriction (IL)]; [@RIG_SPEC §3])."""
    return Cd * area * sqrt(2 / rho) * dp / (dp**2 + dp_lam**2) ** Rational(1, 4)


class Orifice(TwoPort):
    """Sharp-edged turbulent orifice between port_a and port_b.

    Parameters:
        area [m2]      opening area (>= 0)
        C_d [-]        discharge coefficient (the keyword Cd is a deprecated alias)
        rho [kg/m3]    fluid density (default from ``fluid``)
        dp_lam [Pa]    pressure below which the square root is regularised
    Options: fluid (a Fluid: the default of rho)
    Ports: port_a, port_b
    """
    area = Param(1e-6, "m2", "opening area", min=0.0, fit=(0.3, 3.0))
    C_d = Param(0.611, "", "discharge coefficient", min=0.0, min_inclusive=False)
    rho = Param(855.6, "kg/m3", "fluid density", min=0.0, min_inclusive=False)
    dp_lam = Param(1e3, "Pa", "regularisation pressure of the square root", min=0.0,
                   min_inclusive=False)
    fluid = fluid_option()
    param_aliases = {"Cd": "C_d"}
    fluid_fields = {"rho": "rho"}

    def equations(self):
        return super().equations() + [
            Eq(self.q, turbulent_flow(self.C_d, self.area, self.rho, self.dp, self.dp_lam))]


class VariableOrifice(TwoPort):
    """Sharp-edged turbulent orifice whose opening area is a signal (a proportional valve land).

    Parameters:
        C_d [-]        discharge coefficient (the keyword Cd is a deprecated alias)
        rho [kg/m3]    fluid density (default from ``fluid``)
        dp_lam [Pa]    pressure below which the square root is regularised
    Options: fluid (a Fluid: the default of rho)
    Ports: port_a, port_b; A (signal input, m2: the opening area, clipped at 0 from below)
    """
    C_d = Param(0.611, "", "discharge coefficient", min=0.0, min_inclusive=False)
    rho = Param(855.6, "kg/m3", "fluid density", min=0.0, min_inclusive=False)
    dp_lam = Param(1e3, "Pa", "regularisation pressure of the square root", min=0.0,
                   min_inclusive=False)
    fluid = fluid_option()
    param_aliases = {"Cd": "C_d"}
    fluid_fields = {"rho": "rho"}

    def setup(self):
        super().setup()
        self.A = self.input("A", "m2", "opening area", nominal=1e-6)

    def equations(self):
        area = Max(self.A.v, 0)
        return super().equations() + [
            Eq(self.q, turbulent_flow(self.C_d, area, self.rho, self.dp, self.dp_lam))]


class LaminarResistance(TwoPort):
    """Linear (laminar) line resistance: dp = R q.

    Parameters: R [Pa s/m3] resistance (> 0).  Ports: port_a, port_b"""
    R = Param(1e9, "Pa s/m3", "hydraulic resistance", min=0.0, min_inclusive=False,
              fit=(0.1, 10.0))

    def equations(self):
        return super().equations() + [Eq(self.dp, self.R * self.q)]


class PressureSource(Component):
    """Ideal constant pressure source (supply), p [Pa] gauge.  Ports: port"""
    p = Param(210e5, "Pa", "supply pressure", fit=(0.5, 1.3))

    def setup(self):
        self.port = self.add_port(HydraulicPort, "port")

    def equations(self):
        return [Eq(self.port.p, self.p)]


class Tank(PressureSource):
    """Tank (reservoir) at pressure p [Pa] gauge, default 0.  Ports: port"""
    p = Param(0.0, "Pa", "tank pressure")


class Volume(Component):
    """Compressible fixed volume of oil: dp/dt = E_eff(p) / V * q.

    Without entrained air (air_fraction = 0, the default) E_eff = E, constant.  With an air
    fraction it is the air-oil law of ``fluid.entrained_air_bulk_modulus`` (the one of
    EntrainedAirCylinder), its air_fraction and n_poly being build-time options.

    Parameters:
        V [m3]       volume (> 0)
        E [Pa]       bulk modulus of the air-free oil (> 0; default from ``fluid``)
        p_atm [Pa]   atmospheric pressure of the air law (> 0; default from ``fluid``)
        p_min [Pa]   absolute pressure floor of the air law (> 0)
    Options: p0 [Pa] start value of p; fluid (a Fluid: the defaults of E and of the air);
        air_fraction [-] (>= 0, < 1, default 0), n_poly [-]: the entrained-air law
    Variables: p [Pa] (start via p0)
    Ports: port
    """
    V = Param(1e-4, "m3", "volume", min=0.0, min_inclusive=False, fit=(0.3, 3.0))
    E = Param(1.295e9, "Pa", "bulk modulus of the oil", min=0.0, min_inclusive=False,
              fit=(0.3, 2.0))

    p0 = Option(0.0, "Pa", "initial pressure (start value of p)", start_of="p")
    fluid = fluid_option()
    air_fraction, n_poly, p_atm, p_min = air_options()
    positional_args = ("p0",)
    fluid_fields = _COMPLIANCE_FIELDS

    def bulk_modulus(self, p):
        """Bulk modulus [Pa] at gauge pressure p [Pa]: see oil_bulk_modulus."""
        return oil_bulk_modulus(self, p)

    def setup(self):
        self.port = self.add_port(HydraulicPort, "port")
        self.p = self.variable("p", "Pa", "pressure", start=self.p0, nominal=1e7,
                               state_select="prefer", min=-P_ATM)   # vacuum: cavitation

    def equations(self):
        return [Eq(self.port.p, self.p),
                Eq(self.der(self.p), self.bulk_modulus(self.p) / self.V * self.port.q)]


class EntrainedAirVolume(Volume):
    """Volume whose oil carries undissolved air, with the air law's values as FMU parameters
    (fittable, as on EntrainedAirCylinder): dp/dt = E_eff(p) / V * q with

        E_eff = E (1 + a) / (1 + a E / (n P)),   a = alpha (p_atm / P)^(1/n),

    P = max(p + p_atm, p_min) the absolute pressure (the law of
    ``fluid.entrained_air_bulk_modulus`` [@Simscape Isothermal Liquid Properties (IL)]);
    alpha = 0 gives Volume's constant E.  A ``fluid`` sets their defaults all the same.

    Parameters (besides V, E of Volume):
        air_fraction [-]   alpha, air volume per mixture volume at p_atm (>= 0, < 1)
        n_poly [-]         polytropic index of the air (1 isothermal, 1.4 adiabatic)
        p_atm [Pa]         atmospheric pressure (> 0)
        p_min [Pa]         absolute pressure floor of the law (> 0)
    Options: p0 [Pa] start value of p; fluid
    Variables: p [Pa].  Ports: port
    """
    air_fraction = Param(0.0, "", "entrained air volume fraction at atmospheric pressure",
                         min=0.0, max=1.0, max_inclusive=False)
    n_poly = Param(1.0, "", "polytropic index of the air", min=1.0, max=1.4)
    # p_atm and p_min: Volume's parameters; bulk_modulus: Volume's, which gives the law for a
    # parameter air_fraction


class Piston(Component):
    """Ideal double-acting piston (translational-hydraulic converter) in a fixed housing, with
    incompressible chambers (connect Volumes to the ports for compliance).

    Chamber A grows with the rod position s = flange.s [m]: port_A.q = A ds/dt,
    port_B.q = -A ds/dt; the rod pushes with (p_A - p_B) A [N].

    Parameters:
        A [m2]   piston area, both sides (> 0)
    Ports: port_A, port_B (hydraulic), flange (rod)
    """
    A = Param(5.497e-4, "m2", "piston area", min=0.0, min_inclusive=False)

    def setup(self):
        self.port_A = self.add_port(HydraulicPort, "port_A")
        self.port_B = self.add_port(HydraulicPort, "port_B")
        self.flange = self.add_port(Flange, "flange")

    def equations(self):
        v = self.der(self.flange.s)
        return [Eq(self.port_A.q, self.A * v),
                Eq(self.port_B.q, -self.A * v),
                Eq(self.flange.f, -(self.port_A.p - self.port_B.p) * self.A)]


class PistonChamber(Component):
    """The oil chamber of a cylinder, one wall of which is the piston: a translational-
    hydraulic converter with a compressible, position-dependent volume [@Simscape
    Translational Mechanical Converter (IL)].  With x = flange.s
    [m], sigma = +1 (``grows``: the chamber grows as x increases, chamber A of a cylinder) or
    -1 (chamber B), Q the flow into port [m3/s]:

        V = V_0 + sigma A x,    p' = E_eff(p) / V (Q - sigma A x'),    flange.f = -sigma p A

    so the oil pushes the piston with p A out of the chamber.  Two of them on one flange,
    one of each sign, are the chambers of a double-acting cylinder (DoubleActingCylinder's
    equations).  V must stay positive: keep |x| below V_0 / A (the stroke's end stops).

    Parameters:
        A [m2]     piston area on this side (> 0)
        V_0 [m3]   chamber volume at x = 0, dead and line volume included (> 0)
        E [Pa]     bulk modulus of the air-free oil (> 0; default from ``fluid``)
        p_atm, p_min [Pa]   the air law's pressures, as on Volume
    Options: grows (True: sigma = +1; False: -1); p0 [Pa] start value of p; fluid; the
        entrained-air options of Volume (air_fraction, n_poly)
    Variables: p [Pa] chamber pressure, V [m3] chamber volume
    Ports: port (hydraulic), flange (the piston, translational)
    """
    A = Param(5.497e-4, "m2", "piston area", min=0.0, min_inclusive=False)
    V_0 = Param(1.37e-4, "m3", "chamber volume at x = 0", min=0.0, min_inclusive=False,
                fit=(0.3, 3.0))
    E = Param(1.295e9, "Pa", "bulk modulus of the oil", min=0.0, min_inclusive=False,
              fit=(0.3, 2.0))

    grows = Option(True, description="the chamber grows as flange.s increases (chamber A); "
                   "False: it shrinks (chamber B)")
    p0 = Option(0.0, "Pa", "initial pressure (start value of p)", start_of="p")
    fluid = fluid_option()
    air_fraction, n_poly, p_atm, p_min = air_options()
    fluid_fields = _COMPLIANCE_FIELDS
    bulk_modulus = Volume.bulk_modulus

    def setup(self):
        self.port = self.add_port(HydraulicPort, "port")
        self.flange = self.add_port(Flange, "flange")
        self.p = self.variable("p", "Pa", "chamber pressure", start=self.p0, nominal=1e7,
                               state_select="prefer", min=-P_ATM)
        self.V = self.variable("V", "m3", "chamber volume", nominal=1e-4)

    def equations(self):
        sigma = 1 if self.grows else -1
        x = self.flange.s
        return [Eq(self.port.p, self.p),
                Eq(self.V, self.V_0 + sigma * self.A * x),
                Eq(self.der(self.p), self.bulk_modulus(self.p) / self.V
                   * (self.port.q - sigma * self.A * self.der(x))),
                Eq(self.flange.f, -sigma * self.p * self.A)]


class SingleActingCylinder(Component):
    """Single-acting cylinder as a composite of library parts: a compressible chamber
    (Volume ``chamber``), a Piston ``piston`` whose port_A side is that chamber, and the
    other side vented to a Tank ``vent`` (p = 0 gauge).  The chamber's volume is constant
    (V, the linearisation about a position: the piston moves little against the oil column),
    so with Q the flow into ``port`` and x = flange.s (positive out of the chamber):

        p' = E / V (Q - A x'),    the rod pushed with p A [N]

    and a mass m on the rod oscillates on the oil column at omega = sqrt(A^2 E / (V m)) (the
    hydraulic spring stiffness A^2 E / V [N/m]).

    Its values are build-time options passed down to the parts, which hold the FMU
    parameters under their full names: ``<name>.chamber.V``, ``<name>.chamber.E``,
    ``<name>.piston.A``, ``<name>.vent.p``.

    Options: A [m2] piston area (> 0); V [m3] chamber volume (> 0); E [Pa] bulk modulus
        (None: the Volume's default, or the fluid's); p0 [Pa] start pressure of the chamber;
        fluid (a Fluid, passed to the chamber)
    Sub-components: chamber (Volume), piston (Piston), vent (Tank)
    Ports (exposed): port (the chamber's, hydraulic), flange (the rod, translational)
    """
    A = Option(5.0e-4, "m2", "piston area (passed to piston.A)", min=0.0, min_inclusive=False)
    V = Option(1.0e-4, "m3", "chamber volume (passed to chamber.V)", min=0.0,
               min_inclusive=False)
    E = Option(None, "Pa", "bulk modulus (passed to chamber.E; None: the Volume's default "
               "or the fluid's)", kind=float, min=0.0, min_inclusive=False)
    p0 = Option(0.0, "Pa", "initial chamber pressure (start value of chamber.p)")
    fluid = fluid_option()

    def setup(self):
        # built here, so that they are named <name>.chamber, ... (see Component.add)
        extra = {} if self.E is None else {"E": self.E}
        chamber = self.add(Volume("chamber", p0=self.p0, V=self.V, fluid=self.fluid, **extra))
        piston = self.add(Piston("piston", A=self.A))
        vent = self.add(Tank("vent"))
        self.connect(chamber.port, piston.port_A)
        self.connect(piston.port_B, vent.port)
        self.expose("port", chamber.port)
        self.expose("flange", piston.flange)


class DoubleActingCylinder(Component):
    """Double-acting, equal-area hydraulic cylinder in a fixed housing: the two compressible
    chambers, the piston area that couples them to the rod, the end stops and an optional
    cross-piston leakage ([@thesis §4.2.1, eqs. 4.11-4.12] with alpha = 1).

    The rod's mass and friction are not inside: connect a Mass and a StribeckFriction to
    ``flange``, so either can be changed or left out on its own.  With x = flange.s measured
    from the centre, positive out of chamber A, and Q_A, Q_B the flows into port_A, port_B:

        p_A' = E / (V_0 + A_p x) (Q_A - A_p x' - q_leak)
        p_B' = E / (V_0 - A_p x) (Q_B + A_p x' + q_leak),   q_leak = C_leak (p_A - p_B)

    and the cylinder pushes the rod with (p_A - p_B) A_p + F_stop, where F_stop is the end-stop
    force of the hard stops at x = +-S (stiffness K_stop, damping D_stop, acting only beyond a
    stop).  V_0 must exceed A_p S, so that neither chamber vanishes inside the stroke.

    Parameters:
        A_p [m2]             piston area, both sides (> 0)
        V_0 [m3]             chamber volume at the centre, dead and line volume included (> 0)
        E [Pa]               bulk modulus of the oil (> 0)
        S [m]                half stroke: the end stops are at x = +-S (> 0)
        K_stop [N/m]         end-stop contact stiffness (>= 0)
        D_stop [N s/m]       end-stop contact damping (>= 0)
        C_leak [m3/(s Pa)]   cross-piston leakage coefficient, A to B (>= 0, default 0)
        p_atm, p_min [Pa]    the air law's atmospheric pressure and absolute floor (> 0)
    Options: p_A0, p_B0 [Pa] start pressures; fluid (a Fluid: the defaults of E and of the
        air); air_fraction [-] (default 0: constant E), n_poly: a build-time entrained-air
        law as on Volume (EntrainedAirCylinder makes them fittable parameters)
    Variables: p_A, p_B [Pa] chamber pressures (start via p_A0, p_B0), x [m] rod position,
        v [m/s] rod velocity, F_stop [N] end-stop force on the rod, q_leak [m3/s] leakage A -> B
    Ports: port_A, port_B (hydraulic), flange (rod, translational)
    """
    # A_p, V_0 and S are checked against each other when the cylinder is built (V_0 > A_p S),
    # a check the FMU cannot repeat: not tunable during a simulation
    A_p = Param(5.497e-4, "m2", "piston area (both sides)", min=0.0, min_inclusive=False,
                tunable=False)
    V_0 = Param(1.37e-4, "m3", "chamber volume at the centre incl. dead volume", min=0.0,
                min_inclusive=False, fit=(0.3, 3.0), tunable=False)
    E = Param(1.295e9, "Pa", "bulk modulus of the oil", min=0.0, min_inclusive=False,
              fit=(0.3, 2.0))
    S = Param(0.125, "m", "half stroke (end stops at +-S)", min=0.0, min_inclusive=False,
              tunable=False)
    K_stop = Param(1e9, "N/m", "end-stop contact stiffness", min=0.0)
    D_stop = Param(1e5, "N s/m", "end-stop contact damping", min=0.0)
    C_leak = Param(0.0, "m3/(s Pa)", "cross-piston leakage coefficient", min=0.0)

    p_A0 = Option(0.0, "Pa", "initial pressure in chamber A (start value of p_A)",
                  start_of="p_A")
    p_B0 = Option(0.0, "Pa", "initial pressure in chamber B (start value of p_B)",
                  start_of="p_B")
    fluid = fluid_option()
    air_fraction, n_poly, p_atm, p_min = air_options()
    positional_args = ("p_A0", "p_B0")
    fluid_fields = _COMPLIANCE_FIELDS

    def check_parameters(self):
        name = self.name
        A_p, V_0, S = (self.params[k].value for k in ("A_p", "V_0", "S"))
        if V_0 <= A_p * S:
            raise ModelError(f"cylinder '{name}': V_0 = {V_0:g} m3 must exceed A_p S = "
                             f"{A_p * S:g} m3, or a chamber would vanish inside the stroke")

    def setup(self):
        self.port_A = self.add_port(HydraulicPort, "port_A")
        self.port_B = self.add_port(HydraulicPort, "port_B")
        self.flange = self.add_port(Flange, "flange")
        # below absolute vacuum the oil has cavitated and the model no longer holds: the FMU
        # refuses such a step and names the chamber
        self.p_A = self.variable("p_A", "Pa", "pressure in chamber A", start=self.p_A0,
                                 nominal=1e7, state_select="prefer", min=-P_ATM)
        self.p_B = self.variable("p_B", "Pa", "pressure in chamber B", start=self.p_B0,
                                 nominal=1e7, state_select="prefer", min=-P_ATM)
        self.x = self.variable("x", "m", "rod position from the centre", nominal=1e-3)
        self.v = self.variable("v", "m/s", "rod velocity", nominal=1e-2)
        self.F_stop = self.variable("F_stop", "N", "end-stop force on the rod", nominal=1e3)
        self.q_leak = self.variable("q_leak", "m3/s", "cross-piston leakage A -> B", nominal=1e-6)

    def bulk_modulus(self, p):
        """Bulk modulus [Pa] of the oil in a chamber at gauge pressure p [Pa]: see
        oil_bulk_modulus."""
        return oil_bulk_modulus(self, p)

    def equations(self):
        A_p, V_0, x, v = self.A_p, self.V_0, self.x, self.v
        return [Eq(self.x, self.flange.s),
                Eq(self.v, self.der(self.x)),
                Eq(self.port_A.p, self.p_A),
                Eq(self.port_B.p, self.p_B),
                Eq(self.q_leak, self.C_leak * (self.p_A - self.p_B)),
                Eq(self.der(self.p_A), self.bulk_modulus(self.p_A) / (V_0 + A_p * x)
                   * (self.port_A.q - A_p * v - self.q_leak)),
                Eq(self.der(self.p_B), self.bulk_modulus(self.p_B) / (V_0 - A_p * x)
                   * (self.port_B.q + A_p * v + self.q_leak)),
                Eq(self.F_stop, stop_force(x, v, -self.S, self.S, self.K_stop, self.D_stop)),
                Eq(self.flange.f, -((self.p_A - self.p_B) * A_p + self.F_stop))]


class EntrainedAirCylinder(DoubleActingCylinder):
    """DoubleActingCylinder whose oil carries undissolved air: the chamber stiffness drops at
    low pressure.  With air volume fraction alpha at atmospheric pressure p_atm, polytropic
    index n and absolute pressure P = p + p_atm, the effective bulk modulus is

        E_eff = E (1 + a) / (1 + a E / (n P)),   a = alpha (p_atm / P)^(1/n)

    (the air-oil mixture law of an isothermal liquid with entrained air [@Simscape Isothermal
    Liquid Properties (IL); @Merritt1967]); alpha = 0 gives E.  P is floored at p_min so a
    chamber drawn towards vacuum keeps a finite stiffness.

    Its air_fraction, n_poly, p_atm and p_min are FMU parameters (fittable), not the build-time
    options of DoubleActingCylinder; a ``fluid`` sets their defaults all the same.

    Parameters (besides those of DoubleActingCylinder):
        air_fraction [-]   alpha, air volume per mixture volume at p_atm (>= 0, < 1)
        n_poly [-]         polytropic index of the air (1 isothermal, 1.4 adiabatic)
        p_atm [Pa]         atmospheric pressure (> 0)
        p_min [Pa]         absolute pressure floor of the law (> 0)
    Ports: port_A, port_B, flange
    """
    air_fraction = Param(0.0, "", "entrained air volume fraction at atmospheric pressure",
                         min=0.0, max=1.0, max_inclusive=False)
    n_poly = Param(1.0, "", "polytropic index of the air", min=1.0, max=1.4)
    # p_atm and p_min: DoubleActingCylinder's parameters; bulk_modulus: its method, which
    # gives the law for a parameter air_fraction


def four_land_flows(valve, A_plus, A_minus) -> list:
    """The flow equations of a four-land spool valve (ports P, T, A, B; variables q_PA, q_AT,
    q_PB, q_BT [m3/s]): A_plus [m2] opens P->A and B->T, A_minus [m2] opens P->B and A->T,
    each land passing ``valve.land_flow(area, dp)``, and the port flows their sums."""
    p_P, p_T, p_A, p_B = valve.port_P.p, valve.port_T.p, valve.port_A.p, valve.port_B.p
    q = valve.land_flow
    return [Eq(valve.q_PA, q(A_plus, p_P - p_A)),
            Eq(valve.q_BT, q(A_plus, p_B - p_T)),
            Eq(valve.q_PB, q(A_minus, p_P - p_B)),
            Eq(valve.q_AT, q(A_minus, p_A - p_T)),
            Eq(valve.port_P.q, valve.q_PA + valve.q_PB),
            Eq(valve.port_T.q, -(valve.q_AT + valve.q_BT)),
            Eq(valve.port_A.q, valve.q_AT - valve.q_PA),
            Eq(valve.port_B.q, valve.q_BT - valve.q_PB)]


class ServoValve4Way(Component):
    """Critically centred (optionally underlapped) 4-way servo valve: second-order spool
    dynamics and four sharp-edged turbulent lands [@thesis §4.2.2; @RIG_SPEC §3].

    The normalised spool position x_v in [-1, 1] follows the command through

        x_v'' / w_v^2 + 2 D_v x_v' / w_v + x_v = sat(K_v u),   w_v = 2 pi f_v,

    sat clipping to [-1, 1] (full stroke at |u| = 1/K_v volts).  The lands P->A and B->T open for
    x_v > 0, P->B and A->T for x_v < 0, each with the area A_port max(+-x_v, 0) + A_leak
    ([@thesis eq. 4.22]; A_leak > 0 models underlap and gives a null leakage P->T at x_v = 0),
    and each passes the regularised turbulent flow q(A, dp) of the Orifice.  A_port is the area
    of one fully open land: A_port = 3.3175e-6 m2 passes 11 l/min at 35 bar per land, i.e.
    1.1 Q_N at the rated 70 bar valve drop.

    Parameters:
        A_port [m2]     opening area of one fully open land (> 0)
        A_leak [m2]     area of every land at x_v = 0 (underlap / leakage, >= 0, default 0)
        C_d [-]         discharge coefficient (> 0)
        rho [kg/m3]     oil density (> 0; default from ``fluid``)
        dp_lam [Pa]     regularisation pressure of the square root (> 0)
        f_v [Hz]        spool natural frequency (> 0)
        D_v [-]         spool damping ratio (> 0)
        K_v [1/V]       spool static gain (normalised command per volt)
    Variables: x_v [-] normalised spool position (start via x_v0), v_v [1/s] its rate,
        x_cmd [-] saturated command, q_PA, q_AT, q_PB, q_BT [m3/s] land flows
    Ports: port_P (supply), port_T (tank), port_A, port_B (hydraulic); u (signal input, V);
        y (signal output, -: the spool position x_v, the rig's x_spool channel)
    """
    A_port = Param(3.3175e-6, "m2", "opening area of one fully open land", min=0.0,
                   min_inclusive=False)
    A_leak = Param(0.0, "m2", "land area at the null position (underlap / leakage)", min=0.0)
    C_d = Param(0.611, "", "discharge coefficient", min=0.0, min_inclusive=False)
    rho = Param(855.6, "kg/m3", "oil density", min=0.0, min_inclusive=False)
    dp_lam = Param(1e3, "Pa", "regularisation pressure of the square root", min=0.0,
                   min_inclusive=False)
    f_v = Param(75.0, "Hz", "spool natural frequency", min=0.0, min_inclusive=False,
                fit=(0.3, 3.0))
    D_v = Param(0.8891, "", "spool damping ratio", min=0.0, min_inclusive=False,
                fit=(0.3, 3.0))
    K_v = Param(1.0, "1/V", "spool static gain")

    x_v0 = Option(0.0, "", "initial normalised spool position (start value of x_v)",
                  start_of="x_v")
    fluid = fluid_option()
    positional_args = ("x_v0",)
    fluid_fields = {"rho": "rho"}

    def setup(self):
        self.port_P = self.add_port(HydraulicPort, "port_P")
        self.port_T = self.add_port(HydraulicPort, "port_T")
        self.port_A = self.add_port(HydraulicPort, "port_A")
        self.port_B = self.add_port(HydraulicPort, "port_B")
        self.u = self.input("u", "V", "valve command", nominal=1.0)
        self.y = self.output("y", "", "normalised spool position", nominal=1.0)
        self.x_v = self.variable("x_v", "", "normalised spool position", start=self.x_v0,
                                 state_select="prefer")
        self.v_v = self.variable("v_v", "1/s", "spool rate", nominal=100.0, state_select="prefer")
        self.x_cmd = self.variable("x_cmd", "", "saturated spool command")
        self.q_PA, self.q_AT, self.q_PB, self.q_BT = (
            self.variable(f"q_{k}", "m3/s", f"flow through land {k[0]} -> {k[1]}", nominal=1e-4)
            for k in ("PA", "AT", "PB", "BT"))

    def land_flow(self, area, dp):
        """Flow [m3/s] through one land of opening area [m2] under the drop dp [Pa]: the
        regularised turbulent orifice law (subclasses add to it)."""
        return turbulent_flow(self.C_d, area, self.rho, dp, self.dp_lam)

    def equations(self):
        w = 2 * pi * self.f_v
        A_plus = self.A_port * Max(self.x_v, 0) + self.A_leak    # lands P->A, B->T
        A_minus = self.A_port * Max(-self.x_v, 0) + self.A_leak  # lands P->B, A->T
        return [Eq(self.x_cmd, saturate(self.K_v * self.u.v, -1, 1)),
                Eq(self.der(self.x_v), self.v_v),
                Eq(self.der(self.v_v) / w**2 + 2 * self.D_v * self.v_v / w + self.x_v, self.x_cmd),
                Eq(self.y.v, self.x_v)] + four_land_flows(self, A_plus, A_minus)
