"""Mass-spring-damper: build, export an FMU, simulate it through fmpy, compare with the closed form.

    python examples/msd.py [output.fmu]
"""
import sys

import numpy as np

import hydromech
from hydromech import System
from hydromech.components import translational as tr


def build(m=2.0, c=800.0, d=4.0, x0=0.01) -> System:
    """Mass m [kg] on a spring c [N/m] and damper d [N s/m], released from x0 [m]."""
    s = System("msd", "mass-spring-damper released from rest")
    mass = s.add(tr.Mass("m", m=m, s0=x0))
    k = s.add(tr.Spring("k", c=c))
    dmp = s.add(tr.Damper("d", d=d))
    fx = s.add(tr.Fixed("fx"))
    s.connect(mass.flange, k.flange_b, dmp.flange_b)
    s.connect(fx.flange, k.flange_a, dmp.flange_a)
    s.add_output("x", mass.s, unit="m", description="position of the mass")
    return s


def main(path="msd.fmu"):
    system = build()
    print(system.compile())
    fmu = system.export_fmu(path, overwrite=True)
    res = hydromech.simulate(fmu, stop_time=2.0, start_values={"m.m": 3.0}, output=["x"],
                             output_interval=1e-3, tolerance=1e-10)
    m, c, d, x0 = 3.0, 800.0, 4.0, 0.01
    w0, z = np.sqrt(c / m), d / (2 * np.sqrt(c * m))
    wd = w0 * np.sqrt(1 - z**2)
    t = res["time"]
    exact = np.exp(-z * w0 * t) * x0 * (np.cos(wd * t) + z * w0 / wd * np.sin(wd * t))
    print(f"{fmu}: max relative error vs closed form = "
          f"{np.max(np.abs(res['x'] - exact)) / x0:.2e}")


if __name__ == "__main__":
    main(*sys.argv[1:])
