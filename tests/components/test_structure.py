"""FE beam and modal structures: frequencies and stiffness against the thesis and closed forms."""
import numpy as np
import pytest

from hydromech import ModelError, System
from hydromech.components import structure as st
from hydromech.components import translational as tr

EI = 210e9 * 2.8658e-6
RHO_A = 7456.14 * 0.0019


@pytest.mark.parametrize("L, thesis_hz", [
    (3.0, [12.81, 80.31, 224.9, 440.7]),              # Table 6.2
    (3.1013, [11.99, 75.15, 210.43, 412.37]),         # Table 6.3
])
def test_beam_modes_match_the_thesis_tables(L, thesis_hz):
    beam = st.EulerBernoulliBeam("beam", L=L, n_el=60, n_modes=4)
    np.testing.assert_allclose(beam.frequencies, thesis_hz, rtol=5e-3)


def test_beam_first_modes_converge_to_the_continuous_cantilever():
    # beta_r L of the clamped-free Euler-Bernoulli beam
    betaL = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])
    exact = betaL**2 / (2 * np.pi) * np.sqrt(EI / (RHO_A * 3.0**4))
    beam = st.EulerBernoulliBeam("beam", L=3.0, n_el=60, n_modes=4)
    np.testing.assert_allclose(beam.frequencies, exact, rtol=1e-5)


@pytest.mark.parametrize("L", [3.0, 3.1013])
def test_static_tip_stiffness_is_3EI_over_L_cubed(L):
    beam = st.EulerBernoulliBeam("beam", L=L, n_el=60)
    assert beam.static_tip_stiffness() == pytest.approx(3 * EI / L**3, rel=1e-9)
    if L == 3.0:
        assert beam.static_tip_stiffness() == pytest.approx(6.6869e4, rel=1e-4)   # D.1.1


def test_heavy_tip_mass_gives_the_spring_mass_frequency_of_the_tip_stiffness():
    # m_tip >> beam mass: f1 -> sqrt(3EI/L^3 / (m_tip + 33/140 m_beam)) / 2 pi
    m_tip, L = 1000.0, 3.0
    beam = st.EulerBernoulliBeam("beam", L=L, m_tip=m_tip, n_modes=1)
    f = np.sqrt(3 * EI / L**3 / (m_tip + 33 / 140 * RHO_A * L)) / (2 * np.pi)
    assert beam.frequencies[0] == pytest.approx(f, rel=1e-4)


def test_modes_are_mass_normalised_and_the_tip_shape_is_positive():
    beam = st.EulerBernoulliBeam("beam", L=3.0, n_el=20, n_modes=4, m_tip=10.15)
    np.testing.assert_allclose(beam.Phi.T @ beam.M @ beam.Phi, np.eye(4), atol=1e-10)
    np.testing.assert_allclose(beam.Phi.T @ beam.K @ beam.Phi, np.diag(beam.omega**2),
                               rtol=1e-9, atol=1e-10 * beam.omega[-1]**2)
    assert np.all(beam.Phi[beam.tip_dof] > 0)


def test_modal_structure_from_user_matrices_has_the_two_mass_chain_frequencies():
    # ground -k1- m1 -k2- m2: w^2 roots of m1 m2 w^4 - (m1 k2 + m2 (k1 + k2)) w^2 + k1 k2 = 0
    m1, m2, k1, k2 = 2.0, 1.0, 1000.0, 500.0
    M = np.diag([m1, m2])
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    s = st.ModalStructure("chain", M, K, {"m2": 1}, n_modes=2)
    a, b, c = m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2
    w2 = np.sort(np.roots([a, b, c]).real)
    np.testing.assert_allclose(s.omega, np.sqrt(w2), rtol=1e-12)
    assert set(s.ports) == {"m2"}


def test_a_mass_rigidly_on_a_modal_dof_adds_no_states():
    M = np.diag([2.0, 1.0, 1.0])
    K = np.array([[3.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 1.0]]) * 1e4
    sys = System("struct")
    s = sys.add(st.ModalStructure("s", M, K, [0, 2], n_modes=2, zeta=0.02))
    m = sys.add(tr.Mass("m", m=0.5))
    sys.connect(s.dof_2, m.flange)
    model = sys.compile()
    # the mass moves with x_2 = sum phi_r(2) eta_r: index reduction leaves 2 modes x 2 states
    assert len(model.states) == 4


def test_per_mode_damping_gives_one_parameter_per_mode():
    beam = st.EulerBernoulliBeam("beam", n_el=10, n_modes=3, per_mode_zeta=True, zeta=0.0083,
                                 zeta_2=0.02)
    values = {k: p.value for k, p in beam.params.items()}
    assert values == {"f_scale": 1.0, "zeta_1": 0.0083, "zeta_2": 0.02, "zeta_3": 0.0083}


@pytest.mark.parametrize("M, K, att, n, match", [
    (np.array([[1.0, 0.5], [0.0, 1.0]]), np.eye(2), [0], 1, "M must be symmetric"),
    (np.eye(2), np.diag([1.0, -1.0]), [0], 1, "negative eigenvalue"),
    (np.diag([1.0, 0.0]), np.eye(2), [0], 1, "positive definite"),
    (np.eye(2), np.eye(2), [5], 1, "DOF 5 is not one of the DOFs 0..1"),
    (np.eye(2), np.eye(2), [0], 3, "n_modes = 3"),
    (np.eye(3), np.eye(2), [0], 1, "same size"),
])
def test_bad_fe_data_is_rejected_naming_the_structure(M, K, att, n, match):
    with pytest.raises(ModelError, match=rf"structure 's'.*{match}"):
        st.ModalStructure("s", M, K, att, n_modes=n)


def test_negative_modal_damping_is_rejected():
    with pytest.raises(ModelError, match=r"'beam'.*parameter zeta = -0.1 must be >= 0"):
        st.EulerBernoulliBeam("beam", n_el=4, n_modes=1, zeta=-0.1)


def test_bad_beam_geometry_is_rejected():
    with pytest.raises(ModelError, match=r"n_el = 0"):
        st.EulerBernoulliBeam("beam", n_el=0)
    with pytest.raises(ModelError, match=r"EulerBernoulliBeam 'beam': option L = -3 m must be > 0"):
        st.EulerBernoulliBeam("beam", L=-3.0)
