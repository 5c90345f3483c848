"""A multi-actuator rig for scale tests: N copies of the demonstration rig's actuator (servo
valve, cylinder, Stribeck friction, load cell, position controller; RIG_SPEC §3, updated
values; the library's Actuator assembly) pushing at N points of one flexible structure.

The structure is a steel beam of the demonstration rig's section, clamped at both ends, N bays
of the rig's beam length L long, with actuator k attached at the middle of bay k.  Its FE
matrices (8 cubic Euler-Bernoulli elements per bay) are reduced to 2N modes by
``components.structure.ModalStructure``; each rod mass (m_act + m_tip) is lumped on its
attachment DOF before the modal analysis, as the demonstration rig's rigid interface does
(RIG_SPEC §3).  All actuators share one supply and one tank.

``build_multi_rig(N)`` returns the System: inputs ``reference_k`` [V], outputs ``u_valve_k``
[V], ``x_piston_k`` [m], ``F_loadcell_k`` [N], ``p_A_k``, ``p_B_k`` [Pa] for k = 1 .. N.

    python examples/multi_actuator_rig.py N      # export multi_rig_N.fmu, print the timings
"""
from __future__ import annotations

import os
import sys

import numpy as np
import sympy as sp

from hydromech import System, der
from hydromech.components import hydraulic as hy
from hydromech.components import structure as st
from hydromech.components.assemblies import Actuator

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_rig import GAINS, PARAMETERS, RealExpression, actuator_options  # noqa: E402

ELEMENTS_PER_BAY = 8


def bridge_matrices(n_bays: int, p: dict, masses) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """M, K [kg, N/m] of a beam clamped at both ends, n_bays bays of length p['L'], with the
    lumped ``masses`` [kg] (one per bay) at the bay midpoints; and the DOF index of each
    midpoint's translation."""
    n_el = ELEMENTS_PER_BAY * n_bays
    M, K = st.assemble_beam(p["L"] / ELEMENTS_PER_BAY, p["E_b"], p["I"], p["rho_b"], p["A_b"],
                            n_el)
    n = M.shape[0]
    keep = np.r_[2:n - 2]                     # both ends clamped: translation and rotation
    M, K = M[np.ix_(keep, keep)], K[np.ix_(keep, keep)]
    mid = [2 * (ELEMENTS_PER_BAY * k + ELEMENTS_PER_BAY // 2) - 2 for k in range(n_bays)]
    for dof, m in zip(mid, masses):
        M[dof, dof] += m
    return M, K, mid


def add_actuator(s: System, k: int, p: dict, gains, supply, tank, flange, accel) -> None:
    """Actuator k, the library's Actuator assembly ``actuator_k`` (valve, cylinder,
    friction, load cell, position controller; its parts named ``actuator_k.valve``, ...),
    between the shared supply/tank and the structure's ``flange``; ``accel``: that flange's
    acceleration as (coefficient, modal acceleration) pairs, for the rod's inertia m_act x''
    that the load-cell force excludes (the rod mass is lumped into the structure, so the
    assembly has no rod body of its own)."""
    ref = s.add_input(f"reference_{k}", unit="V", description=f"reference of actuator {k}")
    act = s.add(Actuator(f"actuator_{k}", **actuator_options(p, gains)))
    s.connect(supply.port, act.port_P)
    s.connect(tank.port, act.port_T)
    s.connect(act.flange, flange)
    s.connect(ref, act.reference)
    # F_loadcell = F_tip - m_act x'', built as one sum: sympy rebuilds a sum term by term
    # for every + or -, which for 2N modes and N actuators adds up
    F_lc = s.add(RealExpression(f"F_lc_{k}", sp.Add(act.force.v, *[
        float(-p["m_act"] * c) * a for c, a in accel]), "N"))

    cyl = s[f"actuator_{k}.cyl"]
    s.add_output(f"u_valve_{k}", act.command.v, unit="V", description=f"valve input {k}")
    s.add_output(f"x_piston_{k}", cyl.x, unit="m", description=f"piston position {k}")
    s.add_output(f"F_loadcell_{k}", F_lc.y.v, unit="N", nominal=1e3,
                 description=f"load-cell force {k}, positive pushing the structure")
    s.add_output(f"p_A_{k}", cyl.p_A, unit="Pa", nominal=1e7, description=f"p_A of {k}")
    s.add_output(f"p_B_{k}", cyl.p_B, unit="Pa", nominal=1e7, description=f"p_B of {k}")


def build_multi_rig(N: int, params: str = "updated", name: str | None = None) -> System:
    """N actuators on one clamped-clamped beam of N bays reduced to 2N modes (module doc)."""
    if int(N) != N or N < 1:
        raise ValueError(f"N = {N!r} must be a positive whole number of actuators")
    N = int(N)
    p = dict(PARAMETERS[params])
    gains = GAINS[(params, "position")]
    s = System(name or f"multi_rig_{N}", f"{N} servo-hydraulic actuators on one modal "
                                         f"structure of {2 * N} modes")
    supply = s.add(hy.PressureSource("supply", p=p["P_s"]))
    tank = s.add(hy.Tank("tank", p=0.0))
    M, K, dofs = bridge_matrices(N, p, [p["m_act"] + p["m_tip"]] * N)
    beam = s.add(st.ModalStructure("beam", M, K, {f"a_{k + 1}": d for k, d in enumerate(dofs)},
                                   2 * N, zeta=p["zeta_b"]))
    for k in range(1, N + 1):
        a = beam.attachments[f"a_{k}"]
        accel = [(beam.Phi[a, r], der(beam.deta[r])) for r in range(beam.n_modes)]
        add_actuator(s, k, p, gains, supply, tank, beam.flanges[f"a_{k}"], accel)
    return s


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    N = int(argv[0]) if argv else 4
    rig = build_multi_rig(N)
    fmu = rig.export_fmu(f"multi_rig_{N}.fmu", overwrite=True)
    print(f"exported {fmu}: " + ", ".join(f"{k} {v:.2f} s"
                                           for k, v in rig.last_export_timings.items()))


if __name__ == "__main__":
    sys.exit(main())
