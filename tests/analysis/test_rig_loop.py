"""RIG_SPEC section 4: the nominal rig's linear plant (valve command u [V] -> piston position
[m]; m_tip = 0, rigid interface, friction linearised to its viscous part F_v, K_v = 1) and its
position loop under the thesis controller with K_sx = 80 V/m."""
import numpy as np
import pytest

from hydromech import System
from hydromech.analysis import close_loop, linearise, log_grid, loop_transfer
from hydromech.components import hydraulic as hy
from hydromech.components import structure as st
from hydromech.components import translational as tr

pytestmark = pytest.mark.slow     # the demonstration rig, compiled and linearised

K_SX = 80.0      # V/m


def nominal_plant():
    s = System("rig_plant", "nominal rig, open loop, friction linearised to F_v")
    u = s.add_input("u", unit="V", description="valve command")
    supply = s.add(hy.PressureSource("supply", p=210e5))
    tank = s.add(hy.Tank("tank", p=0.0))
    valve = s.add(hy.ServoValve4Way("valve", A_port=3.3175e-6, C_d=0.611, rho=855.6, f_v=75.0,
                                    D_v=0.8891, K_v=1.0))
    cyl = s.add(hy.DoubleActingCylinder("cyl", p_A0=105e5, p_B0=105e5, A_p=5.497e-4,
                                        V_0=1.37e-4, E=1.295e9, S=0.125))
    housing = s.add(tr.Fixed("housing"))
    viscous = s.add(tr.Damper("viscous", d=218.75))
    beam = s.add(st.EulerBernoulliBeam("beam", m_tip=10.0, L=3.0, E_b=210e9, I=2.8658e-6,
                                       rho_b=7456.14, A_b=0.0019, n_el=60, n_modes=4,
                                       zeta=0.01))
    s.connect(u, valve.u)
    s.connect(supply.port, valve.port_P)
    s.connect(tank.port, valve.port_T)
    s.connect(valve.port_A, cyl.port_A)
    s.connect(valve.port_B, cyl.port_B)
    s.connect(housing.flange, viscous.flange_a)
    s.connect(viscous.flange_b, cyl.flange, beam.tip)
    s.add_output("x_piston", cyl.x, unit="m")
    return s


def thesis_controller(K_p, K_i, K_d):
    """H(s) of RIG_SPEC section 3 as (num, den) in descending powers of s."""
    return ([K_p, 293 * K_i + K_p / 2.3, 293 * K_i / 2.3], [1.0, 293 * K_d + 1 / 2.3, 0.0])


@pytest.fixture(scope="module")
def plant(tmp_path_factory):
    fmu = nominal_plant().export_fmu(tmp_path_factory.mktemp("rig") / "rig_plant.fmu")
    return linearise(fmu, inputs=["u"], outputs=["x_piston"])


def test_coupled_eigenfrequencies_match_table_5_1(plant):
    # Table 5.1: 52.4, 104, 198, 398 Hz (an independent implementation: 394 Hz for the fourth)
    f, zeta = plant.eig(oscillatory_only=True)
    lightly_damped = f[zeta < 0.1]
    np.testing.assert_allclose(lightly_damped, [52.4, 104.0, 198.0, 394.0], rtol=0.01)
    # the fifth oscillatory mode is the spool: 75 Hz, D_v = 0.8891
    assert f[zeta > 0.5] == pytest.approx([75.0], rel=1e-6)


def test_thesis_gains_leave_the_loop_barely_stable(plant):
    # section 5.4.3: GM 1.23 dB at 41.7 Hz (independent implementation: 1.0 dB), PM 4.1 deg at
    # 34.7 Hz, stable; closed-loop bandwidth 53 Hz.  This plant gives PM 3.7 deg at 35.5 Hz.
    f = log_grid(1.0, 1e3, 200)
    loop = loop_transfer(plant, f, controller=thesis_controller(3.5, 2.1, 0.0),
                         sensor_gain=K_SX)
    m = loop.margins()
    assert m.gain_margin_db == pytest.approx(1.0, abs=0.1)
    assert m.phase_crossover_hz == pytest.approx(41.7, rel=0.01)
    assert 0 < m.phase_margin_deg < 5
    assert m.gain_crossover_hz == pytest.approx(34.7, rel=0.03)
    assert loop.bandwidth() == pytest.approx(53.0, rel=0.01)
    assert close_loop(plant, thesis_controller(3.5, 2.1, 0.0), sensor_gain=K_SX).is_stable()


def test_damping_gain_destabilises_the_loop(plant):
    # section 5.4.3, K_d = 0.6: GM -7.36 dB at 51.5 Hz, PM 21.3 deg at 49.3 Hz: unstable
    f = log_grid(1.0, 1e3, 200)
    ctrl = thesis_controller(3.5, 2.1, 0.6)
    m = loop_transfer(plant, f, controller=ctrl, sensor_gain=K_SX).margins()
    assert m.gain_margin_db == pytest.approx(-7.36, abs=0.4)
    assert m.phase_crossover_hz == pytest.approx(51.5, rel=0.01)
    assert m.phase_margin_deg == pytest.approx(21.3, abs=0.5)
    assert m.gain_crossover_hz == pytest.approx(49.3, rel=0.01)
    assert not close_loop(plant, ctrl, sensor_gain=K_SX).is_stable()
