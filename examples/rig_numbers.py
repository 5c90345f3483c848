"""Every number of RIG_SPEC §4 computed by hydromech from the demonstration rig, printed as
the Markdown table of the README.

    python examples/rig_numbers.py
"""
from __future__ import annotations

import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_rig import PARAMETERS, build_rig  # noqa: E402

from hydromech.analysis import close_loop, linearise, log_grid, loop_transfer  # noqa: E402
from hydromech.components import structure as st  # noqa: E402


def thesis_controller(K_p, K_i, K_d):
    """H(s) of RIG_SPEC §3 as (num, den), descending powers of s."""
    return ([K_p, 293 * K_i + K_p / 2.3, 293 * K_i / 2.3], [1.0, 293 * K_d + 1 / 2.3, 0.0])


def beam_modes(L):
    """First four modes [Hz] of the 60-element beam without tip mass."""
    p = PARAMETERS["nominal"]
    b = st.EulerBernoulliBeam("b", L=L, E_b=p["E_b"], I=p["I"], rho_b=p["rho_b"], A_b=p["A_b"])
    return b.frequencies, b.static_tip_stiffness()


def oil_column(which):
    """sqrt(2 A^2 E / (V_0 m)) / 2 pi [Hz] of the actuator at centre."""
    p = PARAMETERS[which]
    return np.sqrt(2 * p["A_p"] ** 2 * p["E"] / (p["V_0"] * p["m_act"])) / (2 * np.pi)


def valve_flow_at_70_bar():
    """Flow [l/min] of the fully open valve at a 70 bar valve drop (35 bar per land)."""
    p = PARAMETERS["nominal"]
    return p["C_d"] * p["A_port"] * np.sqrt(2 * 35e5 / p["rho"]) * 60e3


def plant(which="nominal", workdir=None):
    """Linearised open-loop rig (valve command -> x_piston, F_loadcell), friction linearised to
    its viscous part, rigid interface; m_tip = 0 for the nominal plant as in Table 5.1."""
    rig = build_rig(which, control="open", friction="viscous", name=f"plant_{which}")
    workdir = workdir or tempfile.mkdtemp()
    fmu = rig.export_fmu(os.path.join(workdir, f"plant_{which}.fmu"), overwrite=True)
    return linearise(fmu, inputs=["reference"], outputs=["x_piston", "F_loadcell"])


def loop_numbers(P, gains, K_sx=80.0):
    """(margins, closed-loop bandwidth [Hz], stable) of the position loop."""
    f = log_grid(0.01, 1e3, 300)    # from near DC: the bandwidth is relative to |T(0)| = 1
    loop = loop_transfer(P, f, controller=thesis_controller(*gains), sensor_gain=K_sx,
                         input="reference", output="x_piston")
    stable = close_loop(P, thesis_controller(*gains), sensor_gain=K_sx, input="reference",
                        output="x_piston").is_stable()
    return loop.margins(), loop.bandwidth(), stable


def anti_resonance(P):
    """First minimum [Hz] of |F_loadcell / u| below 40 Hz."""
    f = np.linspace(2.0, 40.0, 20000)
    H = np.abs(P.freqresp(f, "reference", "F_loadcell"))
    return float(f[np.argmin(H)])


def rows():
    """[(quantity, thesis, hydromech, remark)] for the README table."""
    out = []
    m30, k30 = beam_modes(3.0)
    m31, _ = beam_modes(3.1013)
    fmt = lambda v: ", ".join(f"{x:.4g}" for x in v)  # noqa: E731
    out.append(("beam modes, L = 3.0 m [Hz]", "12.81, 80.31, 224.9, 440.7", fmt(m30), ""))
    out.append(("beam modes, L = 3.1013 m [Hz]", "11.99, 75.15, 210.43, 412.37", fmt(m31), ""))
    out.append(("tip stiffness 3EI/L^3 [N/m]", "6.6869e4", f"{k30:.5g}", "static FE solution"))
    out.append(("oil column, nominal [Hz]", "120", f"{oil_column('nominal'):.1f}", ""))
    out.append(("oil column, updated [Hz]", "130", f"{oil_column('updated'):.1f}", ""))
    out.append(("valve flow, full opening, 70 bar [l/min]", "1.1 Q_N = 11",
                f"{valve_flow_at_70_bar():.3f}", ""))
    P = plant("nominal")
    f, z = P.eig(oscillatory_only=True)
    modes = np.sort(f[z < 0.1])
    out.append(("coupled eigenfrequencies [Hz]", "52.4, 104, 198, 398", fmt(modes),
                "independent implementation: 394 Hz for the fourth"))
    out.append(("first anti-resonance u -> F_loadcell [Hz]", "12.8 (model)",
                f"{anti_resonance(P):.2f}", "8.7 Hz measured on the rig"))
    for K_d, thesis in ((0.0, "GM 1.23 dB at 41.7 Hz, PM 4.1 deg at 34.7 Hz, stable; BW 53 Hz"),
                        (0.6, "GM -7.36 dB at 51.5 Hz, PM 21.3 deg at 49.3 Hz, unstable")):
        m, bw, stable = loop_numbers(P, (3.5, 2.1, K_d))
        got = (f"GM {m.gain_margin_db:.2f} dB at {m.phase_crossover_hz:.1f} Hz, PM "
               f"{m.phase_margin_deg:.1f} deg at {m.gain_crossover_hz:.1f} Hz, "
               f"{'stable' if stable else 'unstable'}"
               + (f"; BW {bw:.1f} Hz" if stable else ""))
        out.append((f"position loop K_p 3.5, K_i 2.1, K_d {K_d}", thesis, got,
                    "independent implementation: GM 1.0 dB" if K_d == 0 else ""))
    Pu = plant("updated")
    m, bw, stable = loop_numbers(Pu, (0.45, 0.01, 0.0), PARAMETERS["updated"]["K_sx"])
    f_pm, pm = min(m.all_phase_margins)       # the classical margin: first gain crossover
    out.append(("updated plant, K_p 0.45, K_i 0.01", "PM ~70 deg, GM ~7 dB at 49 Hz, BW ~5.7 Hz",
                f"GM {m.gain_margin_db:.2f} dB at {m.phase_crossover_hz:.1f} Hz, PM "
                f"{pm:.1f} deg at {f_pm:.2f} Hz, {'stable' if stable else 'unstable'}; "
                f"BW {bw:.2f} Hz",
                "RIG_SPEC §3; the loop gain also reaches 1 at the 88 Hz coupled mode (closed loop stable)"))
    return out


def main():
    print("| quantity | thesis / RIG_SPEC | hydromech | remark |")
    print("|---|---|---|---|")
    for r in rows():
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
