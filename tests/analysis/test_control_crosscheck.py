"""hydromech's loop margins against python-control's ``margin`` (an independent
implementation: it solves for the crossovers on the polynomials, hydromech searches and refines
them on the frequency response), on loops written here as state-space matrices by hand and on
a linearised FMU; LinearModel.to_control carries the same model."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydromech import System
from hydromech.analysis import LinearModel, linearise, log_grid, loop_margins
from hydromech.components import signal as sg

control = pytest.importorskip("control")


def companion(num, den, name="L"):
    """LinearModel of num(s)/den(s) (strictly proper, den monic after scaling) in controller
    canonical form, built here from the coefficients (highest power first)."""
    den = np.asarray(den, float)
    num = np.asarray(num, float) / den[0]
    a = den[1:] / den[0]
    n = a.size
    A = np.zeros((n, n))
    A[0, :] = -a
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    b = np.zeros(n)
    b[n - num.size:] = num
    return LinearModel(A, B, b[None, :], [[0.0]], [f"{name}.x{k}" for k in range(n)], ["u"],
                       ["y"])


W, Z = 2 * math.pi * 20.0, 0.2          # a servo-valve/cylinder mode: 20 Hz, damping 0.2
LOOPS = {
    # position loop: integrating cylinder behind a second-order mode, K in 1/s
    "hydraulic position loop": ([30.0 * W ** 2], [1.0, 2 * Z * W, W ** 2, 0.0]),
    "K/(s(s+1)(s+2))": ([2.0], [1.0, 3.0, 2.0, 0.0]),
    "lead-lag on a double lag": (np.polymul([8.0], [0.05, 1.0]),
                                 np.polymul(np.polymul([0.5, 1.0], [0.01, 1.0]),
                                            [0.002, 1.0, 0.0])),
}


def control_margins(lin):
    """(GM [dB], phase crossover [Hz], PM [deg], gain crossover [Hz]) by python-control."""
    gm, pm, wcg, wcp = control.margin(lin.to_control())
    return 20 * math.log10(gm), wcg / (2 * math.pi), pm, wcp / (2 * math.pi)


@pytest.mark.parametrize("name", list(LOOPS))
def test_margins_agree_with_python_control(name):
    lin = companion(*LOOPS[name])
    m = loop_margins(lin)
    gm, f_pc, pm, f_gc = control_margins(lin)
    assert m.gain_margin_db == pytest.approx(gm, abs=1e-6)
    assert m.phase_crossover_hz == pytest.approx(f_pc, rel=1e-6)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-6)
    assert m.gain_crossover_hz == pytest.approx(f_gc, rel=1e-6)


def test_to_control_is_the_same_model():
    lin = companion(*LOOPS["lead-lag on a double lag"])
    sys = lin.to_control()
    assert sys.isctime() and sys.input_labels == ["u"] and sys.output_labels == ["y"]
    assert sys.state_labels == lin.state_names
    f = log_grid(0.1, 1e3, 20)
    np.testing.assert_allclose(sys(2j * np.pi * f), lin.freqresp(f), rtol=1e-10)
    assert float(sys.dcgain()) == pytest.approx(lin.dcgain()) or not np.isfinite(lin.dcgain())
    static = LinearModel(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.5]], [],
                         ["u"], ["y"]).to_control()
    assert float(static.dcgain()) == 2.5


def test_margins_of_a_linearised_fmu_agree_with_python_control():
    """The hydraulic position loop as a hydromech System (a TransferFunction block), exported,
    linearised through the FMU's Jacobian, and handed to python-control."""
    num, den = LOOPS["hydraulic position loop"]
    s = System("position_loop")
    u = s.add_input("u", unit="V")
    tf = s.add(sg.TransferFunction("tf", num, den))
    s.connect(u, tf.u)
    s.add_output("y", tf.y.v, unit="V")
    lin = linearise(s)
    m = loop_margins(lin)
    gm, f_pc, pm, f_gc = control_margins(lin)
    assert m.gain_margin_db == pytest.approx(gm, abs=1e-6)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-6)
    assert m.gain_crossover_hz == pytest.approx(f_gc, rel=1e-6)
    # and both on the loop's closed form: phase crossover at the mode, |L| = K / (2 zeta w)
    assert f_pc == pytest.approx(20.0, rel=1e-6)
    assert gm == pytest.approx(-20 * math.log10(30.0 / (2 * Z * W)), abs=1e-6)
