"""LinearModel: modes, frequency responses and channel selection of known state-space models."""
import numpy as np
import pytest

from hydromech.analysis import LinearModel, bode, freqresp, plot_bode


def oscillator(wn, zeta):
    return np.array([[0.0, 1.0], [-wn**2, -2 * zeta * wn]])


def two_modes_and_a_pole():
    """Modes at 3 Hz (zeta 0.05) and 40 Hz (zeta 0.3) and a real pole at -5 1/s, mixed by a
    random similarity transform so that A is dense."""
    A = np.zeros((5, 5))
    A[:2, :2] = oscillator(2 * np.pi * 3.0, 0.05)
    A[2:4, 2:4] = oscillator(2 * np.pi * 40.0, 0.3)
    A[4, 4] = -5.0
    T = np.random.default_rng(4).standard_normal((5, 5)) + 3 * np.eye(5)
    return T @ A @ np.linalg.inv(T)


def test_eig_returns_the_natural_frequencies_and_damping_of_each_mode():
    lin = LinearModel(two_modes_and_a_pole(), np.zeros((5, 1)), np.zeros((1, 5)), [[0.0]],
                      [f"x{i}" for i in range(5)], ["u"], ["y"])
    f, zeta = lin.eig()
    np.testing.assert_allclose(f, [5 / (2 * np.pi), 3.0, 40.0], rtol=1e-9)
    np.testing.assert_allclose(zeta, [1.0, 0.05, 0.3], rtol=1e-8)
    f, zeta = lin.eig(oscillatory_only=True)
    np.testing.assert_allclose(f, [3.0, 40.0], rtol=1e-9)
    assert lin.is_stable()


def test_negative_damping_marks_an_unstable_mode():
    lin = LinearModel(oscillator(2 * np.pi * 85.0, -0.02), np.zeros((2, 1)), np.zeros((1, 2)),
                      [[0.0]], ["x", "v"], ["u"], ["y"])
    f, zeta = lin.eig()
    assert f == pytest.approx([85.0]) and zeta == pytest.approx([-0.02])
    assert not lin.is_stable()


def test_mass_spring_damper_response_matches_its_transfer_function():
    m, c, d = 2.0, 800.0, 4.0
    lin = LinearModel([[0, 1], [-c / m, -d / m]], [[0], [1 / m]], [[1, 0], [0, 1]],
                      [[0], [0]], ["s", "v"], ["F"], ["x", "v"])
    f = np.logspace(-1, 2, 300)
    s = 2j * np.pi * f
    np.testing.assert_allclose(lin.freqresp(f, "F", "x"), 1 / (m * s**2 + d * s + c), rtol=1e-12)
    np.testing.assert_allclose(lin.freqresp(f, "F", "v"), s / (m * s**2 + d * s + c), rtol=1e-12)
    assert lin.dcgain("F", "x") == pytest.approx(1 / c)
    mag, ph = bode(lin, "F", "x", f)
    assert mag[0] == pytest.approx(20 * np.log10(1 / c), abs=0.01)    # (w/w0)^2 = 1e-3
    assert ph[-1] == pytest.approx(-180.0, abs=1.0)        # unwrapped, not +180
    np.testing.assert_allclose(lin.to_scipy().A, lin.A)


def test_selected_subsystem_keeps_the_chosen_channels():
    A = oscillator(10.0, 0.1)
    lin = LinearModel(A, [[0, 1], [1, 2]], [[1, 0], [0, 1], [1, 1]], np.arange(6).reshape(3, 2),
                      ["s", "v"], ["u1", "u2"], ["y1", "y2", "y3"])
    sub = lin.select(inputs=["u2"], outputs=["y3", "y1"])
    assert sub.input_names == ["u2"] and sub.output_names == ["y3", "y1"]
    np.testing.assert_array_equal(sub.B, [[1], [2]])
    np.testing.assert_array_equal(sub.C, [[1, 1], [1, 0]])
    np.testing.assert_array_equal(sub.D, [[5], [1]])
    f = np.array([0.5, 3.0])
    np.testing.assert_allclose(sub.freqresp(f, output="y3"), lin.freqresp(f, "u2", "y3"))
    with pytest.raises(ValueError, match="no input 'u3'"):
        lin.select(inputs=["u3"])
    with pytest.raises(ValueError, match="name the input"):
        lin.freqresp(f)


def test_batched_frequency_response_equals_a_direct_solve_per_frequency():
    A = two_modes_and_a_pole()
    rng = np.random.default_rng(5)
    B, C, D = rng.standard_normal((5, 2)), rng.standard_normal((3, 5)), rng.standard_normal((3, 2))
    f = np.logspace(-1, 3, 700)                       # more than one batch
    H = freqresp(A, B, C, D, f)
    for k in (0, 255, 256, 699):
        w = 2 * np.pi * f[k]
        np.testing.assert_allclose(H[k], C @ np.linalg.solve(1j * w * np.eye(5) - A, B) + D,
                                   rtol=1e-10)


def test_plot_bode_overlays_model_and_measurement(tmp_path):
    from hydromech.analysis import FRF
    lin = LinearModel(oscillator(2 * np.pi * 5, 0.1), [[0], [1]], [[1, 0]], [[0]], ["s", "v"],
                      ["u"], ["y"])
    f = np.logspace(-1, 2, 100)
    meas = FRF(f, lin.freqresp(f) * 1.05, np.linspace(1, 0.5, 100), np.ones(100), np.ones(100))
    fig = plot_bode(f, {"model": lin}, measured=meas, title="oscillator")
    assert len(fig.axes) == 3
    fig.savefig(tmp_path / "bode.png")
    assert (tmp_path / "bode.png").stat().st_size > 0


def test_a_conserved_quantity_leaves_a_loop_marginally_stable_not_unstable():
    # first-order plant 1/(s+1) plus a state no input reaches and no output sees (like
    # p_A + p_B behind a closed valve): its eigenvalue 0 survives any feedback
    from hydromech.analysis import close_loop
    plant = LinearModel([[-1.0, 0.0], [0.0, 0.0]], [[1.0], [0.0]], [[1.0, 0.0]], [[0.0]],
                        ["x", "p_sum"], ["u"], ["y"])
    cl = close_loop(plant, ([2.0, 1.0], [1.0, 0.0]))       # PI
    assert cl.is_stable() and not cl.is_stable(marginal=False)
    assert np.sort(cl.eig()[0])[0] == 0.0
    assert not close_loop(plant, -5.0).is_stable()          # positive feedback: pole at +4
