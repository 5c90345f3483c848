"""Steady-state start: a loaded spring settles where c x = F; a volume filled through an
orifice from a source settles at the source pressure."""
import numpy as np
import pytest

import hydromech
from hydromech import System
from hydromech.components import hydraulic as hy
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from hydromech.initialise import steady_state


def loaded_spring():
    s = System("loaded")
    m = s.add(tr.Mass("m", m=2.0))
    k = s.add(tr.Spring("k", c=800.0))
    d = s.add(tr.Damper("d", d=4.0))
    fx = s.add(tr.Fixed("fx"))
    f = s.add(tr.Force("f"))
    c = s.add(sg.Constant("c", k=40.0))
    s.connect(c.y, f.f)
    s.connect(m.flange, k.flange_b, d.flange_b, f.flange)
    s.connect(fx.flange, k.flange_a, d.flange_a)
    s.add_output("x", m.s, unit="m")
    return s


def test_loaded_spring_starts_at_its_static_deflection(export):
    fmu = export(loaded_spring())
    x0 = steady_state(fmu, {"c.k": 80.0})
    assert x0["m.s"] == pytest.approx(80.0 / 800.0, rel=1e-9)
    assert x0["m.v"] == pytest.approx(0.0, abs=1e-12)
    res = hydromech.simulate(fmu, stop_time=0.5, start_values={"c.k": 80.0, **x0},
                             output=["x"], output_interval=1e-2)
    np.testing.assert_allclose(res["x"], 0.1, rtol=1e-8)       # it stays there


def test_filled_volume_reaches_the_source_pressure(export):
    s = System("fill")
    src = s.add(hy.PressureSource("src", p=50e5))
    o = s.add(hy.Orifice("o", area=1e-6))
    v = s.add(hy.Volume("v", V=1e-4, p0=1e5))
    s.connect(src.port, o.port_a)
    s.connect(o.port_b, v.port)
    x0 = steady_state(export(s))
    assert x0["v.p"] == pytest.approx(50e5, rel=1e-6)
