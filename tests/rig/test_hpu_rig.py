"""examples/hpu_rig.py: the demonstration rig fed by a power unit through hoses."""
import numpy as np
import pytest

import hydromech
from demo_rig import PARAMETERS
from hpu_rig import HPU, build_hpu_rig, pump_flow


def test_hoses_take_over_the_line_volume_the_rig_lumps_into_its_chambers():
    rig = build_hpu_rig("updated", segments=3)
    V_l = 7.42e-5
    for side in "AB":
        hose = rig[f"hose_{side}"]
        v = {k: i.value for k, i in hose.params.items()}
        assert np.pi * v["d"] ** 2 / 4 * v["L"] == pytest.approx(V_l, rel=1e-12)
    assert rig["cyl"].params["V_0"].value == pytest.approx(PARAMETERS["updated"]["V_0"] - V_l)
    assert "supply" not in rig.components


def test_power_unit_at_rest_holds_the_relief_setting_at_the_valve(export):
    """No demand: the whole pump flow crosses the relief valve, so the HPU node settles at
    p = p_crack + Q / G with Q the pump's flow at its outlet pressure (a check-valve drop above
    the node); with no flow in the filter and the hose the valve's port P sees the same.
    Without friction: the updated Stribeck friction makes the resting rig chatter after some
    10 s (RIG_SPEC §3), and the accumulator needs some 30 s (7 C_acc / G) to settle."""
    rig = build_hpu_rig("updated", segments=3, name="hpu_rest", friction=False)
    res = hydromech.simulate(export(rig), stop_time=30.0,
                             output=["p_supply", "p_acc", "q_relief", "q_pump", "p_pump"],
                             output_interval=1e-2)
    end = {k: res[k][-1] for k in res.dtype.names}
    G = pump_flow() / (HPU["p_set"] - HPU["p_crack"])
    assert end["q_pump"] == pytest.approx(pump_flow(end["p_pump"]), rel=1e-9)
    assert end["q_relief"] == pytest.approx(end["q_pump"], rel=1e-6)
    assert end["p_acc"] == pytest.approx(HPU["p_crack"] + end["q_pump"] / G, rel=1e-7)
    assert end["p_supply"] == pytest.approx(end["p_acc"], rel=1e-7)
    # the check valve's drop (cracking 0.5 bar and its opening) lowers p by k_leak dp_cv / G
    assert 0.5e5 < end["p_pump"] - end["p_acc"] < 2.5e5
    assert end["p_acc"] == pytest.approx(HPU["p_set"], rel=2e-4)
