"""The demonstration rig written by hand for scipy, as a user without hydromech would write it:
the equations of RIG_SPEC §3 as one right-hand side in plain Python, the beam's modes from its
FE matrices with numpy/scipy, integrated by ``scipy.integrate.solve_ivp`` (Radau) with its
finite-difference Jacobian and no event handling.  benchmarks/run.py times it against the FMU
of examples/demo_rig.py, which is built from the component library instead; both take their
numbers from demo_rig.PARAMETERS (RIG_SPEC §2) and the same controller gains.

State vector: x_v, v_v, p_A, p_B, [x_rod, v_rod (play interface only)], eta_1..n, deta_1..n,
c_1, c_2 (controller, controllable canonical form) - the order and nominal scales of the FMU's
states, so that the same relative tolerance means the same error test.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp


def beam_modes(L, E_b, I, rho_b, A_b, n_el, m_tip, n_modes):
    """(w [rad/s], phi_tip): the n_modes lowest modes of a cantilever of n_el cubic
    Euler-Bernoulli elements with m_tip lumped on the tip translation, mass-normalised,
    and their values at the tip translation (signed positive)."""
    l = L / n_el
    Me = rho_b * A_b * l / 420 * np.array([[156, 22 * l, 54, -13 * l],
                                           [22 * l, 4 * l**2, 13 * l, -3 * l**2],
                                           [54, 13 * l, 156, -22 * l],
                                           [-13 * l, -3 * l**2, -22 * l, 4 * l**2]])
    Ke = E_b * I / l**3 * np.array([[12, 6 * l, -12, 6 * l],
                                    [6 * l, 4 * l**2, -6 * l, 2 * l**2],
                                    [-12, -6 * l, 12, -6 * l],
                                    [6 * l, 2 * l**2, -6 * l, 4 * l**2]])
    n = 2 * (n_el + 1)
    M, K = np.zeros((n, n)), np.zeros((n, n))
    for e in range(n_el):
        M[2 * e:2 * e + 4, 2 * e:2 * e + 4] += Me
        K[2 * e:2 * e + 4, 2 * e:2 * e + 4] += Ke
    M, K = M[2:, 2:], K[2:, 2:]                  # clamped root
    M[-2, -2] += m_tip
    lam, Phi = scipy.linalg.eigh(K, M, subset_by_index=[0, n_modes - 1])
    phi_tip = Phi[-2]
    return np.sqrt(lam), np.abs(phi_tip)


class RigODE:
    """dy/dt of the rig (RIG_SPEC §3), position control, rigid or play interface."""

    def __init__(self, p: dict, gains, interface="rigid", friction=True):
        self.p, self.interface, self.friction = dict(p), interface, friction
        self.K_p, self.K_i, self.K_d = gains
        m_tip = p["m_act"] + p["m_tip"] if interface == "rigid" else p["m_tip"]
        self.w, self.phi = beam_modes(p["L"], p["E_b"], p["I"], p["rho_b"], p["A_b"],
                                      int(p["n_el"]), m_tip, int(p["n_modes"]))
        self.n = len(self.w)
        self.rod = 4 if interface == "play" else None     # index of x_rod
        self.eta = 6 if interface == "play" else 4
        self.ctrl = self.eta + 2 * self.n
        self.size = self.ctrl + 2
        nominal = [1.0, 100.0, 1e7, 1e7] + ([1e-3, 1e-2] if interface == "play" else [])
        self.nominal = np.array(nominal + [1e-3] * self.n + [1e-2] * self.n + [1.0, 1.0])
        # the friction force at v_th, the end of the linear region
        self.F_th = self._stribeck(p["v_th"])

    def y0(self):
        y = np.zeros(self.size)
        y[2] = y[3] = self.p["P_s"] / 2
        return y

    def _stribeck(self, v):
        p = self.p
        return p["F_v"] * v + math.copysign(p["F_c"] + (p["F_s"] - p["F_c"])
                                            * math.exp(-p["c_v"] * abs(v)), v)

    def friction_force(self, v):
        if not self.friction:
            return 0.0
        if abs(v) >= self.p["v_th"]:
            return self._stribeck(v)
        return v / self.p["v_th"] * self.F_th

    def orifice(self, A, dp):
        p = self.p
        return p["C_d"] * A * math.sqrt(2 / p["rho"]) * dp / (dp * dp + 1e6) ** 0.25   # dp_lam = 1e3 Pa

    def rhs(self, t, y, reference):
        return self.evaluate(t, y, reference)[0]

    def evaluate(self, t, y, reference):
        """(dy/dt, F_tip): the derivatives and the force on the beam tip."""
        p, n, e0 = self.p, self.n, self.eta
        x_v, v_v, p_A, p_B = y[0], y[1], y[2], y[3]
        eta, deta = y[e0:e0 + n], y[e0 + n:e0 + 2 * n]
        x_tip = float(self.phi @ eta)
        v_tip = float(self.phi @ deta)
        if self.rod is None:
            x, v = x_tip, v_tip
        else:
            x, v = y[4], y[5]
        # controller H(s) = (K_p s^2 + (293 K_i + K_p/2.3) s + 293 K_i/2.3) / (s^2 + (293 K_d + 1/2.3) s)
        c1, c2 = y[self.ctrl], y[self.ctrl + 1]
        e = reference(t) - p["K_sx"] * x
        a1 = 293.0 * self.K_d + 1 / 2.3
        b0, b1, b2 = 293.0 * self.K_i / 2.3, 293.0 * self.K_i + self.K_p / 2.3, self.K_p
        u = b2 * e + (b1 - b2 * a1) * c2 + b0 * c1
        # servo valve: spool, saturated command, four critically centred lands
        w_v = 2 * math.pi * p["f_v"]
        x_cmd = min(1.0, max(-1.0, p["K_v"] * u))
        a_v = w_v * w_v * (x_cmd - x_v) - 2 * p["D_v"] * w_v * v_v
        A_pos, A_neg = p["A_port"] * max(x_v, 0.0), p["A_port"] * max(-x_v, 0.0)
        Q_A = self.orifice(A_pos, p["P_s"] - p_A) - self.orifice(A_neg, p_A)
        Q_B = self.orifice(A_neg, p["P_s"] - p_B) - self.orifice(A_pos, p_B)
        # cylinder chambers, end stops (never reached), friction
        dp_A = p["E"] / (p["V_0"] + p["A_p"] * x) * (Q_A - p["A_p"] * v)
        dp_B = p["E"] / (p["V_0"] - p["A_p"] * x) * (Q_B + p["A_p"] * v)
        S = p["S"]
        F_stop = (-1e9 * (x - S) - 1e5 * v if x > S else
                  -1e9 * (x + S) - 1e5 * v if x < -S else 0.0)
        F_rod = (p_A - p_B) * p["A_p"] - self.friction_force(v) + F_stop
        dy = np.empty(self.size)
        dy[0], dy[1], dy[2], dy[3] = v_v, a_v, dp_A, dp_B
        if self.rod is None:
            F_tip = F_rod                     # rod lumped into the beam's tip mass
        else:
            d, dd, half = x - x_tip, v - v_tip, p["g"] / 2
            F_tip = (p["K_is"] * (d - half) + p["D_is"] * dd if d >= half else
                     p["K_is"] * (d + half) + p["D_is"] * dd if d <= -half else 0.0)
            dy[4], dy[5] = v, (F_rod - F_tip) / p["m_act"]
        w = self.w
        dy[e0:e0 + n] = deta
        dy[e0 + n:e0 + 2 * n] = (-2 * p["zeta_b"] * w * deta - w * w * eta + self.phi * F_tip)
        dy[self.ctrl], dy[self.ctrl + 1] = c2, e - a1 * c2
        return dy, F_tip

    def outputs(self, t, y, reference):
        """(x_piston, F_loadcell) at each column of y (states x times).  F_loadcell is the force
        the rod puts on the structure: the contact force with play; with a rigid interface the
        tip force less the inertia of the rod, which is lumped into the beam (RIG_SPEC §3)."""
        n, e0 = self.n, self.eta
        x_p, F_lc = np.empty(y.shape[1]), np.empty(y.shape[1])
        for k in range(y.shape[1]):
            dy, F_tip = self.evaluate(t[k], y[:, k], reference)
            if self.rod is None:
                x_p[k] = float(self.phi @ y[e0:e0 + n, k])
                F_lc[k] = F_tip - self.p["m_act"] * float(self.phi @ dy[e0 + n:e0 + 2 * n])
            else:
                x_p[k], F_lc[k] = y[4, k], F_tip
        return x_p, F_lc


def fatigue_profile(times, loads):
    """reference(t) of a fatigue load profile (thesis eq. 2.2): the condition loads F_i at
    times t_i joined by F(t) = (F_i+1 + F_i)/2 - (F_i+1 - F_i)/2 cos(pi (t - t_i)/(t_i+1 - t_i)),
    held before the first and after the last."""
    times, loads = np.asarray(times, float), np.asarray(loads, float)

    def reference(t):
        if t <= times[0]:
            return float(loads[0])
        if t >= times[-1]:
            return float(loads[-1])
        i = int(np.searchsorted(times, t, side="right")) - 1
        s = (t - times[i]) / (times[i + 1] - times[i])
        return float(0.5 * (loads[i + 1] + loads[i]) - 0.5 * (loads[i + 1] - loads[i])
                     * math.cos(math.pi * s))
    return reference


def simulate(model: RigODE, reference, t_end, rtol=1e-6, t_eval=None, method="Radau"):
    """solve_ivp of the rig from rest over [0, t_end], atol = rtol * nominal (the FMU's error
    test).  Returns (solve_ivp result, x_piston, F_loadcell at result.t)."""
    sol = solve_ivp(model.rhs, (0.0, t_end), model.y0(), method=method, rtol=rtol,
                    atol=rtol * model.nominal, t_eval=t_eval, args=(reference,))
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    x_p, F_lc = model.outputs(sol.t, sol.y, reference)
    return sol, x_p, F_lc


def simulate_sampled(model: RigODE, times, ref_values, rtol=1e-6, method="Radau"):
    """As a Co-Simulation master drives the FMU: the reference held at ref_values[k] over
    [times[k], times[k+1]], one solve_ivp per interval.  Returns (states at times,
    x_piston, F_loadcell at times)."""
    y = model.y0()
    ys = [y]
    for k in range(len(times) - 1):
        u = float(ref_values[k])
        sol = solve_ivp(model.rhs, (times[k], times[k + 1]), y, method=method, rtol=rtol,
                        atol=rtol * model.nominal, args=(lambda t, u=u: u,))
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at t = {times[k]}: {sol.message}")
        y = sol.y[:, -1]
        ys.append(y)
    Y = np.array(ys).T
    held = np.append(np.asarray(ref_values, float)[:len(times) - 1], ref_values[len(times) - 2])
    x_p, F_lc = np.empty(len(times)), np.empty(len(times))
    for k in range(len(times)):
        x_p[k:k + 1], F_lc[k:k + 1] = model.outputs(times[k:k + 1], Y[:, k:k + 1],
                                                    lambda t, u=held[k]: u)
    return Y, x_p, F_lc
