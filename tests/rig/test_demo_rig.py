"""The demonstration rig (examples/demo_rig.py) against the thesis and RIG_SPEC §4."""
import numpy as np
import pytest
from scipy import signal

import hydromech
from demo_rig import CHANNELS, PARAMETERS, build_rig, fatigue_reference, profile_signal
from hydromech.analysis import estimate_frf, linearise

pytestmark = pytest.mark.slow     # the demonstration rig, compiled and simulated

K_SX = 80.0


def reference_input(t, ref):
    inp = np.zeros(t.size, dtype=[("time", float), ("reference", float)])
    inp["time"], inp["reference"] = t, ref
    return inp


@pytest.fixture(scope="module")
def rig_fmu(tmp_path_factory):
    return build_rig("updated").export_fmu(tmp_path_factory.mktemp("rig") / "rig.fmu")


def test_fmu_has_the_recorded_channels_of_rig_spec(rig_fmu):
    from fmpy import read_model_description
    md = read_model_description(str(rig_fmu))
    causality = {v.name: v.causality for v in md.modelVariables}
    assert causality["reference"] == "input"
    for ch in CHANNELS[1:]:
        assert causality[ch] == "output", ch


def tracking(res, t, ref, settle):
    """(amplitude ratio, rms and max tracking error in % of amplitude) after ``settle`` s."""
    x_ref = np.interp(res["time"], t, ref) / K_SX
    k = res["time"] > settle
    amp = np.max(np.abs(x_ref[k]))
    e = res["x_piston"][k] - x_ref[k]
    ratio = np.ptp(res["x_piston"][k]) / np.ptp(x_ref[k])
    return ratio, 100 * np.sqrt(np.mean(e**2)) / amp, 100 * np.max(np.abs(e)) / amp


def test_position_loop_tracks_a_5_hz_sine_stably(rig_fmu):
    t = np.arange(0, 3.0, 5e-4)
    ref = 0.08 * np.sin(2 * np.pi * 5 * t)            # 1 mm
    res = hydromech.simulate(rig_fmu, stop_time=3.0, input=reference_input(t, ref),
                             output=["x_piston", "F_loadcell"], output_interval=5e-4)
    ratio, rms, peak = tracking(res, t, ref, 1.0)
    print(f"5 Hz sine: amplitude ratio {ratio:.3f}, tracking error rms {rms:.1f} %, max {peak:.1f} %")
    # stable: bounded, no growth from the second to the third second
    x = res["x_piston"]
    a2 = np.ptp(x[(res["time"] > 1) & (res["time"] < 2)])
    a3 = np.ptp(x[res["time"] > 2])
    assert a3 == pytest.approx(a2, rel=0.05)
    # closed-loop bandwidth ~5.7 Hz (RIG_SPEC §3): near unity gain at 5 Hz, lagging
    assert 0.6 < ratio < 1.4
    assert rms < 100


def test_position_loop_follows_a_fatigue_profile(rig_fmu):
    times, loads = fatigue_reference(t_step=0.2, amplitude=0.4, n=25)
    t = np.arange(0, times[-1] + 0.5, 5e-4)
    ref = profile_signal(times, loads, t)
    res = hydromech.simulate(rig_fmu, stop_time=t[-1], input=reference_input(t, ref),
                             output=["x_piston", "F_loadcell", "p_A", "p_B"],
                             output_interval=5e-4)
    ratio, rms, peak = tracking(res, t, ref, 0.0)
    print(f"fatigue profile, 0.2 s steps: tracking error rms {rms:.1f} %, max {peak:.1f} % "
          "of amplitude")
    assert rms < 40 and peak < 100
    # pressures stay between tank and supply (no cavitation, no overshoot beyond P_s)
    assert res["p_A"].min() > 0 and res["p_A"].max() < PARAMETERS["updated"]["P_s"]
    # back at rest after the last condition: x returns to 0 within 5 % of the amplitude
    assert abs(res["x_piston"][-1]) < 0.05 * np.max(np.abs(ref)) / K_SX


def reversal_spikes(gap, tmp_path, friction=False):
    """Peak high-frequency force [N] around force reversals with an interface play ``gap``."""
    rig = build_rig("updated", interface="play", gap=gap, friction=friction,
                    name=f"play_{int(gap * 1e6)}")
    fmu = rig.export_fmu(tmp_path / f"play_{int(gap * 1e6)}.fmu")
    t = np.arange(0, 2.0, 2e-4)
    ref = 0.16 * np.sin(2 * np.pi * 2 * t)
    res = hydromech.simulate(fmu, stop_time=2.0, input=reference_input(t, ref),
                             output=["F_loadcell"], output_interval=2e-4)
    F = res["F_loadcell"]
    b, a = signal.butter(2, 30.0, fs=5e3)               # the smooth load, below 30 Hz
    smooth = signal.filtfilt(b, a, F)
    k = res["time"] > 0.5
    return np.max(np.abs(F[k] - smooth[k])), F[k], smooth[k], res["time"][k]


def test_play_gives_force_spikes_at_reversals_that_grow_with_the_gap(tmp_path):
    spikes = []
    for gap in (0.02e-3, 0.17e-3, 0.4e-3):
        peak, F, smooth, t = reversal_spikes(gap, tmp_path)
        spikes.append(peak)
        # the spikes sit where the transmitted force changes sign (thesis §5.1.2)
        big = np.abs(F - smooth) > 0.5 * peak
        zero_crossings = t[:-1][np.sign(smooth[:-1]) != np.sign(smooth[1:])]
        near = [np.min(np.abs(zero_crossings - ti)) < 0.05 for ti in t[big]]
        assert np.mean(near) > 0.8
    print("force spikes at reversals [N] for gaps 0.02, 0.17, 0.4 mm:", np.round(spikes, 1))
    assert spikes[0] < spikes[1] < spikes[2]


def test_frf_from_a_simulated_sweep_matches_the_linearised_loop(tmp_path):
    # friction off: a smooth plant whose small-signal behaviour is its linearisation
    rig = build_rig("updated", friction=False, name="rig_nofric")
    fmu = rig.export_fmu(tmp_path / "rig_nofric.fmu")
    fs, T = 2000.0, 16.0
    t = np.arange(0, T, 1 / fs)
    ref = 0.02 * signal.chirp(t, 0.5, T, 40.0, method="logarithmic")
    res = hydromech.simulate(fmu, stop_time=T, input=reference_input(t, ref),
                             output=["x_piston"], output_interval=1 / fs)
    n = min(len(res["time"]), len(t))
    frf = estimate_frf(res["time"][:n], ref[:n], res["x_piston"][:n], nperseg=4096)
    lin = linearise(fmu, inputs=["reference"], outputs=["x_piston"])
    H_lin = lin.freqresp(frf.f, "reference", "x_piston")
    band = frf.coherent_band(0.98) & (frf.f > 1.0) & (frf.f < 35.0)
    assert band.sum() > 20
    err = np.abs(np.abs(frf.H[band]) / np.abs(H_lin[band]) - 1)
    print(f"sweep FRF vs linearisation: max magnitude error {100 * err.max():.2f} % over "
          f"{frf.f[band].min():.1f}-{frf.f[band].max():.1f} Hz")
    assert err.max() < 0.03


def test_rig_reproduces_the_numbers_of_rig_spec_section_4():
    from rig_numbers import anti_resonance, loop_numbers, plant
    P = plant("nominal")
    f, z = P.eig(oscillatory_only=True)
    np.testing.assert_allclose(np.sort(f[z < 0.1]), [52.4, 104.0, 198.0, 394.0], rtol=0.01)
    assert anti_resonance(P) == pytest.approx(12.8, rel=0.01)
    m, bw, stable = loop_numbers(P, (3.5, 2.1, 0.0))
    assert stable and m.gain_margin_db == pytest.approx(1.0, abs=0.15)
    assert m.phase_crossover_hz == pytest.approx(41.7, rel=0.01)
    assert bw == pytest.approx(53.0, rel=0.01)
    m, bw, stable = loop_numbers(P, (3.5, 2.1, 0.6))
    assert not stable and m.gain_margin_db == pytest.approx(-7.36, abs=0.4)
    Pu = plant("updated")
    m, bw, stable = loop_numbers(Pu, (0.45, 0.01, 0.0))
    f_pm, pm = min(m.all_phase_margins)
    assert stable and pm == pytest.approx(70, abs=3) and m.gain_margin_db == pytest.approx(7, abs=0.5)
    assert m.phase_crossover_hz == pytest.approx(49, rel=0.02) and bw == pytest.approx(5.7, rel=0.03)
