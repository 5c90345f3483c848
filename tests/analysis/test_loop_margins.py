"""Loop margins and closed-loop bandwidth against closed forms."""
import numpy as np
import pytest

from hydromech.analysis import (LinearModel, close_loop, closed_loop_bandwidth, log_grid,
                                loop_margins, loop_transfer, margins, tf_response)

# L(s) = K / (s (s + 1) (s + 2)) = K / (s^3 + 3 s^2 + 2 s)
DEN3 = [1.0, 3.0, 2.0, 0.0]


def third_order_closed_form(K):
    """(phase crossover [Hz], GM [dB], gain crossover [Hz], PM [deg]) of K/(s(s+1)(s+2)).

    Phase -90 - atan(w) - atan(w/2) = -180  <=>  w^2 = 2: w_pc = sqrt(2) rad/s, where
    |L| = K / (sqrt2 sqrt3 sqrt6) = K / 6.  Gain crossover: w^2 (w^2 + 1)(w^2 + 4) = K^2,
    a cubic in w^2 with one positive root."""
    r = np.roots([1.0, 5.0, 4.0, -K**2])
    w_gc = np.sqrt(r[np.isreal(r) & (r.real > 0)].real[0])
    pm = 90.0 - np.degrees(np.arctan(w_gc) + np.arctan(w_gc / 2))
    return np.sqrt(2) / (2 * np.pi), 20 * np.log10(6.0 / K), w_gc / (2 * np.pi), pm


@pytest.mark.parametrize("K", [0.5, 2.0, 4.0])
def test_third_order_loop_margins_on_a_coarse_grid_match_closed_form(K):
    f = log_grid(1e-3, 10.0, 25)                      # 25 points per decade, interpolated
    m = margins(tf_response([K], DEN3, f), f)
    f_pc, gm, f_gc, pm = third_order_closed_form(K)
    assert m.phase_crossover_hz == pytest.approx(f_pc, rel=2e-3)
    assert m.gain_margin_db == pytest.approx(gm, abs=0.02)
    assert m.gain_crossover_hz == pytest.approx(f_gc, rel=2e-3)
    assert m.phase_margin_deg == pytest.approx(pm, abs=0.05)


def test_margins_refined_on_a_callable_are_exact():
    K = 2.0
    f = log_grid(1e-3, 10.0, 10)
    m = margins(lambda ff: tf_response([K], DEN3, ff), f)
    f_pc, gm, f_gc, pm = third_order_closed_form(K)
    assert m.phase_crossover_hz == pytest.approx(f_pc, rel=1e-10)
    assert m.gain_margin_db == pytest.approx(gm, abs=1e-9)
    assert m.gain_crossover_hz == pytest.approx(f_gc, rel=1e-10)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-8)


def test_gain_above_six_makes_both_margins_negative():
    # K = 12: GM = 20 log10(6/12) = -6.02 dB, and the closed loop has poles in the right half
    K = 12.0
    f = log_grid(1e-3, 10.0, 50)
    m = margins(tf_response([K], DEN3, f), f)
    assert m.gain_margin_db == pytest.approx(-6.0206, abs=0.01)
    assert m.phase_margin_deg < 0
    plant = LinearModel([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]],
                        ["x", "v"], ["u"], ["y"])          # 1 / ((s + 1)(s + 2))
    assert not close_loop(plant, ([K], [1.0, 0.0])).is_stable()
    assert close_loop(plant, ([2.0], [1.0, 0.0])).is_stable()


def test_loop_from_state_space_plant_and_controller_polynomials_gives_the_same_margins():
    # P = 1/((s+1)(s+2)) as a state-space model, C = K/s, sensor gain 2: L = 2K/(s(s+1)(s+2))
    plant = LinearModel([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]],
                        ["x", "v"], ["u"], ["y"])
    f = log_grid(1e-3, 10.0, 20)
    loop = loop_transfer(plant, f, controller=([1.5], [1.0, 0.0]), sensor_gain=2.0)
    f_pc, gm, f_gc, pm = third_order_closed_form(3.0)
    m = loop.margins()
    assert m.gain_margin_db == pytest.approx(gm, abs=1e-9)
    assert m.phase_margin_deg == pytest.approx(pm, abs=1e-8)
    assert m.gain_crossover_hz == pytest.approx(f_gc, rel=1e-10)
    # and the sampled loop is the product of the two
    np.testing.assert_allclose(loop.L, tf_response([3.0], DEN3, f), rtol=1e-12)


def test_loop_margins_of_a_linear_model_do_not_depend_on_the_grid():
    # open loop K/(s(s+1)(s+2)) in companion form
    K = 2.0
    A = [[0, 1, 0], [0, 0, 1], [0, -2, -3]]
    lin = LinearModel(A, [[0], [0], [1]], [[K, 0, 0]], [[0]], ["x1", "x2", "x3"], ["e"], ["y"])
    f_pc, gm, f_gc, pm = third_order_closed_form(K)
    for m in (loop_margins(lin), loop_margins(lin, log_grid(1e-2, 10, 8))):
        assert m.gain_margin_db == pytest.approx(gm, abs=1e-9)
        assert m.phase_margin_deg == pytest.approx(pm, abs=1e-8)


def test_loop_without_crossovers_has_infinite_margins():
    f = log_grid(1e-2, 1e2, 50)
    m = margins(tf_response([0.5], [1.0, 1.0], f), f)  # |L| < 1, phase > -90
    assert m.gain_margin_db == np.inf and np.isnan(m.phase_crossover_hz)
    assert m.phase_margin_deg == np.inf and np.isnan(m.gain_crossover_hz)


def test_pure_delay_loop_reports_the_crossover_nearest_to_instability():
    # L = K e^{-s tau}: phase crossovers at f = (2k+1)/(2 tau); every GM equals -20 log10 K
    K, tau = 0.5, 0.01
    f = log_grid(1.0, 400.0, 400)
    m = margins(lambda ff: K * np.exp(-2j * np.pi * ff * tau), f)
    assert [fz for fz, _ in m.all_gain_margins] == pytest.approx([50.0, 150.0, 250.0, 350.0])
    assert m.gain_margin_db == pytest.approx(-20 * np.log10(K))


@pytest.mark.parametrize("K,tau", [(1.0, 0.01), (9.0, 0.05)])
def test_first_order_loop_bandwidth_matches_closed_form(K, tau):
    # L = K/(tau s + 1): T = K/(tau s + 1 + K), |T|^2 = K^2 / ((1+K)^2 + (tau w)^2), so |T| is
    # 10 log10(2) = 3.0103 dB below its DC gain exactly at the pole w = (1+K)/tau.  The
    # reference is |T| at the grid's first point w0, which moves the crossing to
    # (tau w)^2 = (1+K)^2 (1/r - 1) + (tau w0)^2 / r   for a power ratio r = 10^(-drop/10).
    f = log_grid(1e-2, 1e4, 40)
    loop = loop_transfer(lambda ff: tf_response([K], [tau, 1.0], ff), f)

    def f_bw(drop_db):
        r = 10 ** (-drop_db / 10)
        w0 = 2 * np.pi * f[0]
        return np.sqrt((1 + K) ** 2 * (1 / r - 1) + (tau * w0) ** 2 / r) / (2 * np.pi * tau)

    drop = 10 * np.log10(2.0)
    assert f_bw(drop) == pytest.approx((1 + K) / (2 * np.pi * tau), rel=1e-6)   # the pole
    assert closed_loop_bandwidth(loop.T, f, drop_db=drop) == pytest.approx(f_bw(drop), rel=2e-3)
    assert loop.bandwidth(drop_db=drop) == pytest.approx(f_bw(drop), rel=1e-10)
    assert loop.bandwidth() == pytest.approx(f_bw(3.0), rel=1e-10)


def test_bandwidth_beyond_the_grid_is_an_error():
    f = log_grid(1e-2, 1.0, 20)
    with pytest.raises(ValueError, match="extend the frequency grid"):
        closed_loop_bandwidth(tf_response([1.0], [1e-3, 1.0], f), f)


def test_margins_reject_an_unsorted_grid():
    f = np.array([1.0, 3.0, 2.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        margins(np.ones(3), f)


@pytest.mark.parametrize("feedthrough", [False, True])
def test_closed_loop_model_matches_the_sampled_T(feedthrough):
    # PI controller (direct feedthrough) on 1/((s+1)(s+2)), or on (s+3)/(s+1) whose own
    # feedthrough makes the loop algebraic; sensor gain 3
    if feedthrough:
        plant = LinearModel([[-1.0]], [[1.0]], [[2.0]], [[1.0]], ["x"], ["u"], ["y"])
    else:
        plant = LinearModel([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]],
                            ["x", "v"], ["u"], ["y"])
    ctrl = ([2.0, 1.0], [1.0, 0.0])
    f = log_grid(1e-2, 1e2, 20)
    loop = loop_transfer(plant, f, controller=ctrl, sensor_gain=3.0)
    cl = close_loop(plant, ctrl, sensor_gain=3.0)
    assert cl.output_names == ["y", "u", "e"]
    np.testing.assert_allclose(3.0 * cl.freqresp(f, "reference", "y"), loop.T, rtol=1e-10)
    np.testing.assert_allclose(cl.freqresp(f, "reference", "e"), loop.S, rtol=1e-10)
    np.testing.assert_allclose(cl.freqresp(f, "reference", "u"), loop.C * loop.S, rtol=1e-10)
