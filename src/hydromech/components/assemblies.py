"""Assemblies: reusable parts made of the library's components (composites, see
Component.add), such as a servo-hydraulic actuator with its valve, cylinder, rod friction,
load cell, position sensor and controller."""
from __future__ import annotations

from collections.abc import Mapping

from ..core import Component, ModelError, Option
from . import hydraulic as hy
from . import signal as sg
from . import translational as tr


def _modifier(value) -> dict:
    """A sub-component modifier: {keyword: value} passed to the sub-component's
    constructor (a Modelica modifier, ``ServoValve4Way valve(K_v = 1.25)``); the
    sub-component checks the keywords and values when it is built."""
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise ValueError("a mapping {parameter or option name: value}")
    return dict(value)


class Actuator(Component):
    """Servo-hydraulic actuator under closed-loop control [@thesis §4.2; @RIG_SPEC §3]: a
    4-way servo valve ``valve`` (ServoValve4Way) driving a double-acting cylinder ``cyl``
    (DoubleActingCylinder), friction on the rod against a fixed ``housing``, optionally the
    rod's own mass ``rod``, a load cell ``loadcell`` (ForceSensor) between the rod and the
    structure, and a ThesisController ``ctrl`` closing the loop

        u_valve = H(s) (reference - K_sx x)      (position control, sensor ``pos_sensor``)
        u_valve = H(s) (reference - K_sf F)      (force control, F the load-cell force)

    or, with ``control='open'``, the reference [V] is the valve command itself.  The supply,
    the tank and the structure are outside: connect ``port_P``, ``port_T`` and ``flange``.

    Its values are build-time options passed down to the parts, which hold the FMU
    parameters under their full names (``<name>.valve.K_v``, ``<name>.cyl.V_0``): the
    options ``valve_params``, ``cylinder_params``, ``friction_params`` and
    ``controller_params`` are modifiers, {keyword: value} given to that part's constructor
    (``valve_params=dict(K_v=1.25)``, its parameters in its units; the part checks them and
    names itself in any error).  A System
    that extends it (System.extend) names the parts ``valve``, ``cyl``, ... as its own.

    Options: valve_params, cylinder_params, friction_params, controller_params (modifiers,
        see above); friction
        ('stribeck': StribeckFriction ``friction`` between housing and rod; 'viscous': a
        Damper ``friction`` of d = friction_params F_v; 'stick': the rod a
        MassWithStickFriction with the Stribeck levels, which needs m_rod > 0; 'none');
        m_rod [kg] rod mass (0: no rod body, its mass belongs to the structure); control
        ('position', 'force', 'open'); K_sx [V/m] position sensor gain; K_sf [V/N] force
        sensor gain
    Sub-components: valve, cyl, housing (not with friction 'none' or 'stick'), friction
        (with 'stribeck' or 'viscous'), rod (m_rod > 0), loadcell, ctrl (not open loop),
        pos_sensor and K_sx (position control) or K_sf (force control)
    Ports (exposed): port_P, port_T (the valve's supply and tank ports, hydraulic); flange
        (the load cell's structure side, translational); reference (signal input [V]: the
        controller's set-point, or the valve command in open loop); force (signal output
        [N]: the load-cell force, positive pushing the structure in +x); command (signal
        output [V]: the valve command, closed loop only)
    """
    valve_params = Option({}, "", "modifier of the ServoValve4Way 'valve' (A_port, C_d, rho, "
                          "f_v, D_v, K_v, ...)", validate=_modifier)
    cylinder_params = Option({}, "", "modifier of the DoubleActingCylinder 'cyl' (A_p, V_0, "
                             "E, S, p_A0, p_B0, ...)", validate=_modifier)
    friction = Option("stribeck", description="rod friction model",
                      choices=("stribeck", "viscous", "stick", "none"))
    friction_params = Option({}, "", "modifier of the friction: StribeckFriction keywords "
                             "(F_s, F_c, F_v, c_v, v_th); 'viscous' takes F_v, 'stick' all "
                             "but v_th", validate=_modifier)
    m_rod = Option(0.0, "kg", "rod mass (0: no rod body; its mass is the structure's)",
                   min=0.0)
    control = Option("position", description="what the controller feeds back",
                     choices=("position", "force", "open"))
    controller_params = Option({}, "", "modifier of the ThesisController 'ctrl' (K_p, K_i, "
                               "K_d, ...)", validate=_modifier)
    K_sx = Option(80.0, "V/m", "position sensor gain (passed to K_sx.k)")
    K_sf = Option(4e-4, "V/N", "force sensor gain (passed to K_sf.k)")

    def setup(self):
        if self.friction == "stick" and self.m_rod <= 0:
            raise ModelError(f"Actuator '{self.name}': friction='stick' puts the friction in "
                             "the rod body (a MassWithStickFriction), so m_rod must be > 0")
        # built here, so that they are named <name>.valve, ... (see Component.add); the
        # order is the demonstration rig's, whose builder extends this assembly
        valve = self.add(hy.ServoValve4Way("valve", **self.valve_params))
        cyl = self.add(hy.DoubleActingCylinder("cyl", **self.cylinder_params))
        self.connect(valve.port_A, cyl.port_A)
        self.connect(valve.port_B, cyl.port_B)
        self.expose("port_P", valve.port_P)
        self.expose("port_T", valve.port_T)
        if self.friction in ("stribeck", "viscous"):
            housing = self.add(tr.Fixed("housing"))
        loadcell = self.add(tr.ForceSensor("loadcell"))
        self.connect(cyl.flange, loadcell.flange_a)
        if self.friction in ("stribeck", "viscous"):
            if self.friction == "stribeck":
                fric = self.add(tr.StribeckFriction("friction", **self.friction_params))
            else:   # friction linearised to its viscous part (RIG_SPEC §4)
                F_v = self.friction_params.get("F_v",
                                               tr.StribeckFriction.param_declarations()
                                               ["F_v"].default)
                fric = self.add(tr.Damper("friction", d=F_v))
            self.connect(housing.flange, fric.flange_a)
            self.connect(fric.flange_b, cyl.flange)
        if self.friction == "stick":
            levels = {k: v for k, v in self.friction_params.items() if k != "v_th"}
            rod = self.add(tr.MassWithStickFriction("rod", m=self.m_rod, **levels))
            self.connect(cyl.flange, rod.flange_a)
        elif self.m_rod > 0:
            rod = self.add(tr.Mass("rod", m=self.m_rod))
            self.connect(cyl.flange, rod.flange)
        self.expose("flange", loadcell.flange_b)
        self.expose("force", loadcell.y)
        if self.control == "open":
            self.expose("reference", valve.u)
            return
        ctrl = self.add(sg.ThesisController("ctrl", error_input=False,
                                            **self.controller_params))
        if self.control == "position":
            pos = self.add(tr.PositionSensor("pos_sensor"))
            self.connect(pos.flange, cyl.flange)
            k_fb = self.add(sg.Gain("K_sx", k=self.K_sx))
            self.connect(pos.y, k_fb.u)
        else:
            k_fb = self.add(sg.Gain("K_sf", k=self.K_sf))
            self.connect(loadcell.y, k_fb.u)
        self.connect(k_fb.y, ctrl.u_m)
        self.connect(ctrl.y, valve.u)
        self.expose("reference", ctrl.u_s)
        self.expose("command", ctrl.y)
