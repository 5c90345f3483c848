"""Small systems with closed-form behaviour, shared by the pipeline tests."""
import sympy as sp
from sympy import Eq

from hydromech import Component, Param, System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from hydromech.core import Flange


def mass_spring_damper(m=2.0, c=800.0, d=4.0, x0=0.01):
    s = System("msd", "mass-spring-damper, free response from x0")
    mass = s.add(tr.Mass("m", m=m, s0=x0))
    k = s.add(tr.Spring("k", c=c))
    dmp = s.add(tr.Damper("d", d=d))
    fx = s.add(tr.Fixed("fx"))
    s.connect(mass.flange, k.flange_b, dmp.flange_b)
    s.connect(fx.flange, k.flange_a, dmp.flange_a)
    s.add_output("x", mass.s, unit="m")
    return s


def rigid_masses(m1=1.0, m2=3.0, c=400.0, x0=0.02, lever=None):
    """Two masses rigidly joined (directly, or through a lever of ratio n) on a spring."""
    s = System("rigid" if lever is None else "lever")
    a = s.add(tr.Mass("m1", m=m1, s0=x0))
    b = s.add(tr.Mass("m2", m=m2, s0=x0 if lever is None else lever * x0))
    k = s.add(tr.Spring("k", c=c))
    fx = s.add(tr.Fixed("fx"))
    s.connect(fx.flange, k.flange_a)
    s.connect(k.flange_b, a.flange)
    if lever is None:
        s.connect(a.flange, b.flange)
    else:
        lv = s.add(tr.Lever("lv", n=lever))
        s.connect(a.flange, lv.flange_a)
        s.connect(lv.flange_b, b.flange)
    s.add_output("x", a.s, unit="m")
    return s


def cylinder_oscillator(A=5.497e-4, V=1.37e-4, E=1.295e9, m=10.0, v0=0.01, p0=105e5):
    """Ideal piston between two compressible volumes carrying a mass."""
    s = System("cyl")
    mass = s.add(tr.Mass("m", m=m, v0=v0))
    p = s.add(hy.Piston("p", A=A))
    va = s.add(hy.Volume("va", V=V, E=E, p0=p0))
    vb = s.add(hy.Volume("vb", V=V, E=E, p0=p0))
    s.connect(p.port_A, va.port)
    s.connect(p.port_B, vb.port)
    s.connect(p.flange, mass.flange)
    s.add_output("x", mass.s, unit="m")
    return s


def orifice_between_sources(area=2e-6, pa=100e5, pb=20e5):
    s = System("orifice")
    a = s.add(hy.PressureSource("a", p=pa))
    b = s.add(hy.PressureSource("b", p=pb))
    o = s.add(hy.Orifice("o", area=area))
    s.connect(a.port, o.port_a)
    s.connect(o.port_b, b.port)
    s.add_output("q", o.q, unit="m3/s")
    return s


class CoulombFriction(Component):
    """Coulomb friction with a linear region |v| < v_th (test-local, the library has Stribeck)."""
    F_c = Param(100.0, "N", "Coulomb friction force")
    v_th = Param(1e-4, "m/s", "linear region")

    def setup(self):
        self.flange = self.add_port(Flange, "flange")
        self.f = self.variable("f", "N", "friction force")

    def equations(self):
        v = self.der(self.flange.s)
        law = sp.Piecewise((self.F_c * v / self.v_th, sp.Abs(v) < self.v_th),
                           (self.F_c * sp.sign(v), True))
        return [Eq(self.f, law), Eq(self.flange.f, self.f)]


def friction_mass(m=5.0, F_c=100.0, F0=300.0, f=2.0):
    s = System("fric")
    mass = s.add(tr.Mass("m", m=m))
    fr = s.add(CoulombFriction("fr", F_c=F_c))
    src = s.add(sg.Sine("src", amplitude=F0, f=f))
    force = s.add(tr.Force("force"))
    s.connect(src.y, force.f)
    s.connect(force.flange, mass.flange, fr.flange)
    s.add_output("v", mass.v, unit="m/s")
    s.add_output("F", src.y.v, unit="N")
    return s
