"""What an importer reads from a System's FMU besides the equations: nominals of outputs,
display units, aliases sharing a value reference, tunable parameters (FMI 2.0, section 2.2).

Each FMU is built from a small System through ``System.export_fmu`` and checked by reading
modelDescription.xml (with fmpy, which also validates it) or by running it."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from hydromech import System
from hydromech.components import hydraulic as hy
from hydromech.components import translational as tr

P_S = 100e5            # supply [Pa]
R = 2e11               # laminar resistance [Pa s/m3]
V = 1e-4               # volume [m3]
E = 1e9                # bulk modulus [Pa]
TAU = R * V / E        # time constant of the filling [s]: 0.02


def filling(name="filling"):
    """A volume filled from a pressure source through a laminar resistance,
    p(t) = p_s (1 - exp(-t / tau)), tau = R V / E, and a mass on a spring beside it."""
    s = System(name, "a volume filled through a laminar resistance; a mass on a spring")
    src = s.add(hy.PressureSource("src", p=P_S))
    res = s.add(hy.LaminarResistance("res", R=R))
    vol = s.add(hy.Volume("vol", V=V, E=E, p0=0.0))
    s.connect(src.port, res.port_a)
    s.connect(res.port_b, vol.port)
    m = s.add(tr.Mass("m", m=1.0, s0=0.01))
    k = s.add(tr.Spring("k", c=100.0))
    fx = s.add(tr.Fixed("fx"))
    s.connect(fx.flange, k.flange_a)
    s.connect(k.flange_b, m.flange)
    s.add_output("p", vol.p, unit="Pa", nominal=1e7)
    s.add_output("q", res.q, unit="m3/s", nominal=1e-4)
    s.add_output("x", m.s, unit="m")          # no nominal declared: FMI's default 1
    return s


@pytest.fixture
def filling_fmu(export):
    return export(filling())


def _variables(path):
    return {v.name: v for v in read_model_description(str(path), validate=True).modelVariables}


def test_declared_output_nominals_are_in_the_model_description(filling_fmu):
    var = _variables(filling_fmu)
    assert var["p"].causality == "output" and float(var["p"].nominal) == 1e7
    assert float(var["q"].nominal) == 1e-4
    assert var["x"].nominal is None        # FMI 2.0 default (1.0) left implicit
    # component variables keep theirs too: the pressure state, the resistance's flow
    assert float(var["vol.p"].nominal) == 1e7
    assert float(var["res.q"].nominal) == 1e-4
