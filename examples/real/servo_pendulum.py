"""The Dynamixel XL330 pendulum (../shared/data/real/servo_pendulum_friction, Rhoban BAM logs of
2026-01-15) in its free swing, as a hydromech model *without* the gearbox friction.

In the lift_and_drop runs the servo lifts the pendulum (0.49 kg at 0.1 m) towards -pi/2 and
switches its torque off at t = 2 s; the pendulum then swings freely on the unpowered gearbox:

    J phi'' = -m g l sin(phi + q_offset)   (- friction: LEFT OUT),   J = m l^2 + armature,

with phi [rad] the encoder angle (0 = hanging, up to the encoder-zero offset q_offset).  The
swing has no input: the model starts at the measured release angle (build kw ``phi0``), at
rest.  Armature and offset default to the BAM m1 values (params_xl330_m1.json).

What the diagnosis has to find: Coulomb + viscous friction on the joint, BAM m1
friction_base 0.00697 N m, friction_viscous 0.0105 N m s/rad (the free least-squares fit of
SOURCE.md: Fc 0.0087 N m, b 0.0082 N m s/rad).  Without it the model's RMS error over the
swing is 203 / 336 / 371 / 520 mrad for kp 100 / 200 / 400 / 800 (SOURCE.md).

Channels (SI): no inputs; outputs phi [rad] (encoder angle) and w [rad/s] (servo speed).
"""
import json
import os

import numpy as np

import _playback
from hydromech import System
from hydromech.components import rotational as ro
from hydromech.diagnose.recording import Recording

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared",
                    "data", "real", "servo_pendulum_friction")
#: the four lift_and_drop logs by firmware gain kp
LIFT_AND_DROP = {100: "2026-01-15_10h28m17.json", 200: "2026-01-15_10h28m49.json",
                 400: "2026-01-15_10h29m21.json", 800: "2026-01-15_10h29m54.json"}
#: BAM m1 (params_xl330_m1.json)
M1 = dict(armature=0.001643216859746982, q_offset=0.01795252374733891,
          friction_base=0.0069659724474934286, friction_viscous=0.010494765451601431,
          kt=0.32321138819018436, R=4.7636501514851926)
#: the free least-squares fit of SOURCE.md (armature, Fc, b, q_offset to the four swings)
FREE_FIT = dict(armature=0.00196, friction_base=0.0087, friction_viscous=0.0082, q_offset=0.027)
M, L, G = 0.49, 0.1, 9.80665
INPUTS, OUTPUTS = [], ["phi"]


def build(phi0=-0.9495, w0=0.0, m=M, l=L, armature=M1["armature"],
          q_offset=M1["q_offset"]) -> System:
    """Frictionless free swing of the pendulum from phi0 [rad] at w0 [rad/s].

    m [kg] pendulum mass, l [m] its distance from the axis, armature [kg m2] rotor inertia
    seen at the output, q_offset [rad] encoder-zero offset (gravity acts on phi + q_offset).
    No inputs; outputs phi [rad], w [rad/s]."""
    s = System("servo_pendulum", "XL330 pendulum, free swing, no gearbox friction")
    body = s.add(ro.Inertia("pendulum", J=m * l**2 + armature, phi0=phi0, w0=w0))
    grav = s.add(ro.Pendulum("gravity", m=m, l=l, phi_offset=q_offset))
    enc = s.add(ro.AngleSensor("encoder"))
    spd = s.add(ro.SpeedSensor("speed"))
    s.connect(body.flange, grav.flange, enc.flange, spd.flange)
    s.add_output("phi", enc.y, unit="rad", description="encoder angle")
    s.add_output("w", spd.y, unit="rad/s", description="angular speed")
    return s


def load_log(path):
    """(header dict, {field: array}) of one BAM log (timestamps [s], position [rad], speed
    [rad/s], goal_position [rad], torque_enable, load (raw PWM, signed), input_volts [V])."""
    with open(path) as fh:
        d = json.load(fh)
    e = d.pop("entries")
    out = {k: np.array([x[k] for x in e], dtype=float) for k in
           ("timestamp", "position", "speed", "goal_position", "input_volts")}
    out["torque_enable"] = np.array([bool(x["torque_enable"]) for x in e])
    raw = np.array([x["load"] for x in e], dtype=np.int64)
    out["duty"] = np.where(raw > 32767, raw - 65536, raw) / 885.0
    return d, out


def recording(path=None, kp=800, part="free", t0=None, t1=None, dt=None) -> Recording:
    """A lift_and_drop run (firmware gain kp 100/200/400/800) in SI: phi [rad], w [rad/s].

    part='free' (default): from the first torque_enable = false sample to the end, the time
    shifted to start at 0 (so the model starts at the release, build(phi0=rec['phi'][0]));
    part='all': the whole run, with goal [rad] and torque_on [0/1] channels as well.  The
    irregular bus timestamps (~3.5 ms) are put on a uniform grid of dt [s] (default: their
    mean interval) by linear interpolation.  t0, t1 [s]: optional excerpt of the result."""
    path = path or os.path.join(DATA, LIFT_AND_DROP[int(kp)])
    _, d = load_log(path)
    t = d["timestamp"]
    k = np.ones(t.size, bool)
    if part == "free":
        k = np.arange(t.size) >= int(np.argmax(~d["torque_enable"]))
    t = t[k] - t[k][0]
    dt = dt or float(np.mean(np.diff(t)))
    grid = np.arange(0.0, t[-1] + 0.5 * dt, dt)
    grid = grid[grid <= t[-1] + 1e-12]
    ch = {"phi": d["position"][k], "w": d["speed"][k]}
    if part != "free":
        ch.update(goal=d["goal_position"][k], torque_on=d["torque_enable"][k].astype(float))
    rec = Recording(grid, {n: np.interp(grid, t, v) for n, v in ch.items()}, path,
                    [f"irregular timestamps resampled to {1 / dt:.4g} Hz"])
    return _playback.excerpt(rec, t0, t1)


def swing(t, phi0, Fc=0.0, b=0.0, armature=M1["armature"], q_offset=M1["q_offset"],
          h=5e-4, w0=0.0):
    """Independent numpy simulation of the free swing with Coulomb + viscous friction and
    sticking (SOURCE.md's check): semi-implicit Euler of step h [s]; each step the friction
    impulse h Fc / J stops the joint if it exceeds the free speed, else it is taken off it.
    Returns phi [rad] at the times t [s] (t[0] = release)."""
    J = M * L**2 + armature
    mgl = M * G * L
    n = int(np.ceil((t[-1] - t[0]) / h)) + 1
    q = np.empty(n)
    qk, wk = phi0, w0
    for i in range(n):
        q[i] = qk
        w_free = wk + h * (-mgl * np.sin(qk + q_offset) - b * wk) / J
        stop = h * Fc / J
        wk = 0.0 if abs(w_free) <= stop else w_free - np.sign(w_free) * stop
        qk += h * wk
    return np.interp(t - t[0], h * np.arange(n), q)


def fit_friction(recs, armature=M1["armature"], q_offset=M1["q_offset"], free=False):
    """Least squares (scipy, on the numpy simulation ``swing``) of Coulomb Fc [N m] and viscous
    b [N m s/rad] to free swings ``recs``; with free=True armature [kg m2] and q_offset [rad]
    are fitted too.  Returns dict(friction_base, friction_viscous, armature, q_offset,
    rms [rad] per record)."""
    from scipy.optimize import least_squares

    def unpack(x):
        return (x[0], x[1], x[2], x[3]) if free else (x[0], x[1], armature, q_offset)

    def resid(x):
        Fc, b, ja, off = unpack(x)
        return np.concatenate([swing(r.time, r["phi"][0], Fc, b, ja, off, h=1e-3) - r["phi"]
                               for r in recs])

    x0 = [0.005, 0.005] + ([armature, q_offset] if free else [])
    lo = [0, 0] + ([1e-4, -0.1] if free else [])
    hi = [0.1, 0.1] + ([1e-2, 0.1] if free else [])
    sol = least_squares(resid, x0, bounds=(lo, hi), diff_step=1e-2, x_scale="jac")
    Fc, b, ja, off = unpack(sol.x)
    rms = [float(np.sqrt(np.mean((swing(r.time, r["phi"][0], Fc, b, ja, off) - r["phi"])**2)))
           for r in recs]
    return dict(friction_base=float(Fc), friction_viscous=float(b), armature=float(ja),
                q_offset=float(off), rms=rms)
