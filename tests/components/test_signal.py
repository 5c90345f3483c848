"""Signal blocks: realisations against scipy and the thesis formulas, sources against their
closed forms, all from the blocks' own equations."""
from math import factorial

import numpy as np
import pytest
import scipy.signal

from hydromech import ModelError
from hydromech.components import signal as sg
from component_helpers import evaluate, frequency_response, state_space, value


def realisation(block, **params):
    states = [x for x in getattr(block, "x", [])] + [
        getattr(block, n) for n in ("x_i", "x_f") if hasattr(block, n)]
    inp = block.u.v if hasattr(block, "u") else None
    return state_space(block, states, [inp], block.y.v,
                       params={f"{block.name}.{k}": v for k, v in params.items()})


W = np.logspace(-2, 3, 40)


@pytest.mark.parametrize("num, den", [
    ([1.0], [1.0, 2.0]),                                   # first-order lag
    ([2.0, 0.0, 400.0], [1.0, 6.0, 400.0]),                # biproper notch-like
    ([3.0, 1.0], [0.5, 4.0, 100.0, 30.0]),                 # strictly proper, non-monic
    ([1.0, 0.0], [1.0, 0.0, 0.0]),                         # pure integrator s/s^2
    ([5.0], [2.0]),                                        # static gain
])
def test_transfer_function_realisation_has_the_frequency_response_of_num_over_den(num, den):
    tf = sg.TransferFunction("tf", num, den)
    A, B, C, D = realisation(tf)
    _, H = scipy.signal.freqs(num, den, worN=W)
    np.testing.assert_allclose(frequency_response(A, B, C, D, W), H, rtol=1e-9)


def test_improper_transfer_function_is_rejected():
    with pytest.raises(ModelError, match=r"transfer function 'tf': numerator degree 2 exceeds "
                                         r"denominator degree 1"):
        sg.TransferFunction("tf", [1.0, 2.0, 3.0], [1.0, 1.0])
    with pytest.raises(ModelError, match=r"denominator is zero"):
        sg.TransferFunction("tf", [1.0], [0.0])


def thesis_H(s, K_p, K_i, K_d):
    """RIG_SPEC section 3 / thesis section 5.4.2."""
    return (K_p * s**2 + (293 * K_i + K_p / 2.3) * s + 293 * K_i / 2.3) / \
        (s**2 + (293 * K_d + 1 / 2.3) * s)


@pytest.mark.parametrize("gains", [(3.5, 2.1, 0.0), (3.5, 2.1, 0.6), (0.45, 0.01, 0.0)])
def test_thesis_controller_realises_the_thesis_transfer_function(gains):
    K_p, K_i, K_d = gains
    ctl = sg.ThesisController("ctl")
    A, B, C, D = state_space(ctl, ctl.x, [ctl.u.v], ctl.y.v,
                             params={"ctl.K_p": K_p, "ctl.K_i": K_i, "ctl.K_d": K_d})
    np.testing.assert_allclose(frequency_response(A, B, C, D, W),
                               thesis_H(1j * W, K_p, K_i, K_d), rtol=1e-9)


def test_controller_with_set_point_and_measurement_acts_on_their_difference():
    ctl = sg.ThesisController("ctl", error_input=False)
    known = evaluate(ctl, {"ctl.u_s": 0.7, "ctl.u_m": 0.2, "ctl.x_1": 0.0, "ctl.x_2": 0.0})
    assert value(known, "ctl.y") == pytest.approx(3.5 * 0.5)     # direct feedthrough K_p e


def test_pid_has_the_parallel_form_with_a_filtered_derivative():
    K_p, K_i, K_d, T_f = 2.0, 5.0, 0.1, 0.01
    pid = sg.PID("pid", K_p=K_p, K_i=K_i, K_d=K_d, T_f=T_f)
    A, B, C, D = realisation(pid)
    s = 1j * W
    np.testing.assert_allclose(frequency_response(A, B, C, D, W),
                               K_p + K_i / s + K_d * s / (T_f * s + 1), rtol=1e-9)


@pytest.mark.parametrize("order", [1, 3, 5])
def test_pade_delay_has_unit_gain_and_the_phase_of_a_delay_at_low_frequency(order):
    T = 0.01
    d = sg.TransportDelay("d", order=order, T=T)
    A, B, C, D = realisation(d)
    w = np.array([1.0, 10.0, 30.0])                   # w T = 0.01 .. 0.3
    H = frequency_response(A, B, C, D, w)
    np.testing.assert_allclose(np.abs(H), 1.0, rtol=1e-9)
    phase_error = np.abs(np.angle(H * np.exp(1j * w * T)))
    # the [n/n] Pade approximant's error constant: (n!)^2 / ((2n)! (2n+1)!) (w T)^(2n+1)
    n = order
    bound = factorial(n)**2 / (factorial(2 * n) * factorial(2 * n + 1)) * (w * T) ** (2 * n + 1)
    assert np.all(phase_error <= 1.01 * bound + 1e-15)
    assert phase_error[-1] > 0.5 * bound[-1] or bound[-1] < 1e-15   # and it is that order


def test_pade_delay_states_stay_of_the_order_of_the_input():
    # the scaled canonical form: no state is the input divided by (120/T^3)
    d = sg.TransportDelay("d", order=3, T=1e-3)
    A, B, C, D = realisation(d)
    x_dc = np.linalg.solve(-A, B)                       # states for a unit constant input
    assert np.all(np.abs(x_dc) <= 1.0 + 1e-12) and np.max(np.abs(x_dc)) > 1e-3


def test_delay_order_must_be_a_small_whole_number():
    with pytest.raises(ModelError, match=r"TransportDelay 'd': option order = 0 must be >= 1"):
        sg.TransportDelay("d", order=0)
    with pytest.raises(ModelError, match=r"'d'.*parameter T = 0 s must be > 0"):
        sg.TransportDelay("d", T=0.0)


def output_at(block, t):
    return value(evaluate(block, {"time": t}), block.y.v)


def eq_2_2(t, loads, t_step):
    """Thesis eq. 2.2, F = (F_{i+1} + F_i)/2 - (F_{i+1} - F_i)/2 cos(pi j / n_s)."""
    i = min(int(t // t_step), len(loads) - 2)
    tau = t - i * t_step
    return (loads[i + 1] + loads[i]) / 2 - (loads[i + 1] - loads[i]) / 2 * np.cos(np.pi * tau / t_step)


def test_fatigue_profile_follows_thesis_eq_2_2_between_the_condition_loads():
    loads = [0.0, 4e3, -2e3, 6e3, 1e3]
    fp = sg.FatigueProfile("fp", loads, t_step=0.5)
    for t in np.linspace(0.0, 2.0, 37):
        assert output_at(fp, t) == pytest.approx(eq_2_2(t, loads, 0.5), abs=1e-9)
    # the condition loads themselves are passed at t_i = i t_step, and held after the last
    for i, F in enumerate(loads):
        assert output_at(fp, i * 0.5) == pytest.approx(F, abs=1e-9)
    assert output_at(fp, 7.0) == pytest.approx(1e3)


def test_fatigue_profile_step_time_and_scale_are_parameters():
    loads = [0.0, 4e3, -2e3]
    fp = sg.FatigueProfile("fp", loads)
    known = evaluate(fp, {"time": 0.75}, params={"fp.t_step": 0.5, "fp.scale": 2.0})
    assert value(known, "fp.y") == pytest.approx(2.0 * eq_2_2(0.75, loads, 0.5))


def test_table_playback_interpolates_the_recording_linearly():
    t = [0.0, 0.1, 0.3]
    y = [1.0, 3.0, -1.0]
    tp = sg.TablePlayback("tp", t, y, scale=2.0, offset=0.5)
    for tk in (0.0, 0.05, 0.2, 0.3, 1.0):
        assert output_at(tp, tk) == pytest.approx(0.5 + 2.0 * np.interp(tk, t, y))


def test_linear_sweep_has_the_chirp_phase_and_is_off_outside_its_window():
    sw = sg.LinearSweep("sw", amplitude=2.0, f0=1.0, f1=21.0, T=4.0, t0=0.5, offset=0.1)
    for t in (0.7, 2.0, 4.4):
        tau = t - 0.5
        assert output_at(sw, t) == pytest.approx(
            0.1 + 2.0 * np.sin(2 * np.pi * (tau + 20.0 / 8.0 * tau**2)), abs=1e-12)
    assert output_at(sw, 0.2) == pytest.approx(0.1) and output_at(sw, 4.6) == pytest.approx(0.1)
    # chirp checked against scipy's
    t = 1.7
    assert output_at(sw, t) == pytest.approx(
        0.1 + 2.0 * scipy.signal.chirp(t - 0.5, 1.0, 4.0, 21.0, method="linear", phi=-90), abs=1e-9)


def test_log_sweep_matches_scipys_logarithmic_chirp():
    sw = sg.LogSweep("sw", f0=2.0, f1=200.0, T=5.0)
    for t in (0.3, 2.2, 4.9):
        assert output_at(sw, t) == pytest.approx(
            scipy.signal.chirp(t, 2.0, 5.0, 200.0, method="logarithmic", phi=-90), abs=1e-9)
    with pytest.raises(ModelError, match=r"log sweep 'sw': f0 = f1 = 5 Hz"):
        sg.LogSweep("sw", f0=5.0, f1=5.0)


def test_step_and_saturation():
    st = sg.Step("st", height=2.0, offset=-1.0, t0=0.3)
    assert output_at(st, 0.29) == -1.0 and output_at(st, 0.31) == 1.0
    sat = sg.Saturation("sat", lower=-0.5, upper=2.0)
    for u, y in ((-3.0, -0.5), (0.7, 0.7), (5.0, 2.0)):
        assert value(evaluate(sat, {"sat.u": u}), "sat.y") == y
    with pytest.raises(ModelError, match=r"saturation 'sat': lower = 1 must be below upper = 0"):
        sg.Saturation("sat", lower=1.0, upper=0.0)
