"""Controller tuning: the open-loop plant recovered from a closed-loop FMU, margins of the
thesis controller on the demonstration rig (RIG_SPEC section 3), and a small tuning run."""

import numpy as np
import pytest

from hydromech import study
from hydromech.analysis import tf_response

K_S = 50.0          # V/m, the servo's sensor gain


def test_loop_plant_recovers_the_open_loop_of_a_closed_loop_fmu(servo_fmu):
    # the servo's plant, controller output [N] -> x [m], is 1 / (m s^2 + d s + c)
    P = study.loop_plant(servo_fmu, "x", sensor_gain=K_S, command="u_valve")
    f = np.logspace(-1, 2, 31)
    np.testing.assert_allclose(P.freqresp(f), tf_response([1.0], [2.0, 40.0, 800.0], f),
                               rtol=1e-8)
    assert P.state_names == ["m.s", "m.v"]


def test_a_wrong_sensor_gain_is_caught(servo_fmu):
    with pytest.raises(study.StudyError, match="sensor gain"):
        study.loop_plant(servo_fmu, "x", sensor_gain=80.0, command="u_valve")


def test_tuning_the_servo_meets_the_margins_and_beats_the_untuned_gains(servo_fmu, tmp_path):
    t = np.arange(0.0, 2.0, 1e-3)
    r = 0.5 * np.sin(2 * np.pi * 1.0 * t) * np.minimum(t / 0.5, 1.0)
    tuning = study.tune_controller(servo_fmu, (t, r), feedback="x", sensor_gain=K_S,
                                   bounds={"K_p": (1e-2, 100.0), "K_i": (1e-3, 100.0)},
                                   baseline={"untuned": (1.0, 0.5, 0.0)}, n_screen=300,
                                   n_time=4, rounds=2, workers=2, out=tmp_path / "tune.csv")
    a = tuning.assessment
    assert a.stable and a.gain_margin_db >= 6.0 and a.phase_margin_deg >= 45.0
    assert tuning.error_pct < tuning.baseline["untuned"][2]
    assert len(tuning.runs) == 8 and len(study.load(tmp_path / "tune.csv")) == 9


@pytest.fixture(scope="module")
def rig_plant(tmp_path_factory):
    from demo_rig import build_rig
    fmu = build_rig("updated").export_fmu(tmp_path_factory.mktemp("rig") / "rig.fmu")
    # friction linearised to its viscous part, as the thesis does
    return study.loop_plant(fmu, "x_piston", sensor_gain=80.0,
                            start_values={"friction.F_s": 0.0, "friction.F_c": 0.0})


def test_rig_spec_baseline_gains_have_the_margins_rig_spec_gives(rig_plant):
    # RIG_SPEC section 3: PM about 70 deg, GM about 7 dB at 49 Hz, bandwidth about 5.7 Hz
    a = study.assess_loop(rig_plant, (0.45, 0.01, 0.0), sensor_gain=80.0)
    assert a.stable
    assert a.gain_margin_db == pytest.approx(7.0, abs=0.3)
    assert a.gain_margin_hz == pytest.approx(49.0, rel=0.01)
    assert a.first_phase_margin_deg == pytest.approx(70.0, abs=1.5)
    assert a.bandwidth_hz == pytest.approx(5.7, rel=0.02)


def test_the_thesis_gains_are_unstable_on_the_updated_plant(rig_plant):
    a = study.assess_loop(rig_plant, (3.5, 2.1, 0.0), sensor_gain=80.0)
    assert not a.stable and not a.feasible()
