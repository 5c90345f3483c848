"""Localisation finds a mismatch planted at known places, times and frequencies."""
import numpy as np
import pytest

from hydromech.diagnose.localise import locate, nrmse, time_segments


def test_nrmse_of_a_scaled_copy_is_the_scale_error():
    t = np.linspace(0, 1, 1001)
    x = np.sin(2 * np.pi * 3 * t)
    assert nrmse(1.1 * x, x) == pytest.approx(0.1, rel=1e-2)
    assert nrmse(x, x) == 0.0


def test_burst_is_found_in_time():
    t = np.arange(0, 4, 1e-3)
    resid = 1e-3 * np.random.default_rng(1).standard_normal(t.size)
    resid[(t > 2.0) & (t < 2.3)] += 0.05 * np.sin(2 * np.pi * 40 * t[(t > 2.0) & (t < 2.3)])
    segs = time_segments(t, resid)
    assert len(segs) == 1
    a, b = segs[0]
    assert a == pytest.approx(2.0, abs=0.05) and b == pytest.approx(2.3, abs=0.05)


def test_force_error_after_velocity_reversals_is_attributed_to_them():
    rng = np.random.default_rng(2)
    t = np.arange(0, 4, 5e-4)
    x = 1e-3 * np.sin(2 * np.pi * 1.0 * t)              # reverses at t = 0.25 + k/2
    F = 1e3 * np.sin(2 * np.pi * 1.0 * t + 1.0)
    spike = np.zeros_like(t)
    for tr in 0.25 + 0.5 * np.arange(8):
        k = (t >= tr) & (t < tr + 0.03)
        spike[k] += 200 * np.exp(-(t[k] - tr) / 0.01)
    rec = {"x_piston": x + 1e-7 * rng.standard_normal(t.size), "F_loadcell": F + spike}
    sim = {"x_piston": x, "F_loadcell": F}
    units = {"x_piston": "m", "F_loadcell": "N"}
    loc = {l.channel: l for l in locate(t, sim, rec, units)}
    assert loc["F_loadcell"].condition.startswith("velocity reversal")
    assert loc["F_loadcell"].concentration > 3
    assert loc["x_piston"].condition == ""               # nothing planted there beyond noise
