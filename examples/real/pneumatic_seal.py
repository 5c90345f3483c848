"""The 25 mm pneumatic cylinder with an O-ring seal (../shared/data/real/pneumatic_seal_friction,
E. Zillen, TU Delft 2021) as a hydromech model *without* the seal friction.

The chamber is held at a (nearly) constant pressure p while an external drive moves the rod
back and forth through a force sensor.  With s [m] the laser position of the rod (positive
outwards, the direction in which the drive has to push more when it moves: the pressure pushes
the rod in -s), the rod of mass m obeys

    m s'' = F_sensor - p A   (- F_friction, the seal: LEFT OUT),   A = pi (0.0125 m)^2,

so the model's force sensor reads F_sensor = p A + m s''.  The recorded laser position drives
the rod through ``translational.PositionSource`` (exact=False: a critically damped filter of
cut-off f_crit, so the rod acceleration exists without differentiating the table); the
recorded pressure acts on the piston area.

What the diagnosis has to find: Coulomb friction on the rod, asymmetric and growing with the
pressure; the author's method (mean of F - p A above / below its mean, SOURCE.md) gives
+4.68/-3.15 N (1 bar), +7.66/-3.22 N (3 bar), +9.05/-4.78 N (5 bar), +11.16/-4.46 N (7 bar).

Channels (SI): inputs x_rod [m] (laser position), p_chamber [Pa] (gauge); output F_sensor [N].

    hydromech diagnose examples/real/pneumatic_seal.py <csv written by recording().to_csv>
        --inputs x_rod,p_chamber --outputs F_sensor
"""
import os

import numpy as np

import _playback
from hydromech import System
from hydromech.components import signal as sg
from hydromech.components import translational as tr
from hydromech.diagnose.recording import Recording

#: piston area [m2] of the 25 mm bore
AREA = np.pi * 0.0125**2
#: the author's friction levels (SOURCE.md) [N]: pressure [bar] -> (above mean, below mean)
REFERENCE = {1: (4.68, -3.15), 3: (7.66, -3.22), 5: (9.05, -4.78), 7: (11.16, -4.46)}
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared",
                    "data", "real", "pneumatic_seal_friction")
INPUTS, OUTPUTS = ["x_rod", "p_chamber"], ["F_sensor"]


def build(bar=3, m_rod=0.05, A=AREA, f_crit=20.0, x0=0.0) -> System:
    """Rod driven to the recorded position, chamber pressure on the piston, no seal friction.

    bar: which recording (1, 3, 5, 7; only names the model); m_rod [kg] moving mass of rod and
    piston (a guess: 3D-printed parts; its inertia force, mostly laser noise through
    the position filter, stays below 0.2 N); A [m2] piston
    area; f_crit [Hz] cut-off of the position filter (the laser is sampled at 100 Hz);
    x0 [m] start position of the rod (give the recording's first x_rod, else the filter's
    catch-up from 0 shows as an inertia force spike m s'' at the start).
    Inputs x_rod [m], p_chamber [Pa]; output F_sensor [N]."""
    s = System(f"pneumatic_seal_{int(bar)}bar",
               f"25 mm O-ring pneumatic cylinder at {bar} bar, rod driven by position, "
               "no seal friction")
    x = s.add_input("x_rod", unit="m", description="laser position of the rod", nominal=1e-2)
    p = s.add_input("p_chamber", unit="Pa", description="chamber gauge pressure",
                    start=bar * 1e5, nominal=1e5)
    drive = s.add(tr.PositionSource("drive", f_crit=f_crit))
    drive.set_start("s", x0)
    sensor = s.add(tr.ForceSensor("load_cell"))
    rod = s.add(tr.Mass("rod", m=m_rod))
    piston = s.add(tr.Force("piston"))
    area = s.add(sg.Gain("area", k=-A))          # the pressure pushes the rod in -s
    s.connect(x, drive.s_ref)
    s.connect(p, area.u)
    s.connect(area.y, piston.f)
    s.connect(drive.flange, sensor.flange_a)
    s.connect(sensor.flange_b, rod.flange, piston.flange)
    s.add_output("F_sensor", sensor.y, unit="N", description="force of the drive on the rod",
                 nominal=100.0)
    return s


def recording(path=None, bar=3, t0=None, t1=None, skip=15, dt=0.01) -> Recording:
    """The measured run at ``bar`` (1, 3, 5, 7) in SI: x_rod [m] (laser mm), p_chamber [Pa]
    (bar), F_sensor [N], time [s] from 0.

    The file is whitespace separated, no header: time ms, laser V, pressure V, force V,
    laser mm, pressure bar, force N.  As the author's script does, the first ``skip`` samples
    are dropped (they precede a 2.7 s pause in the 3 bar run).  The LabVIEW time stamps have
    pauses of up to 0.3 s, so the record is put on a uniform grid of ``dt`` [s] by linear
    interpolation (a note says so).  t0, t1 [s]: optional excerpt."""
    path = path or os.path.join(DATA, f"O-ring_{int(bar)}bar.csv")
    d = np.loadtxt(path)[skip:]
    t = (d[:, 0] - d[0, 0]) * 1e-3
    grid = np.arange(0.0, t[-1] + 0.5 * dt, dt)
    grid = grid[grid <= t[-1]]
    gaps = np.diff(t)
    ch = {"x_rod": d[:, 4] * 1e-3, "p_chamber": d[:, 5] * 1e5, "F_sensor": d[:, 6]}
    rec = Recording(grid, {k: np.interp(grid, t, v) for k, v in ch.items()}, path,
                    [f"resampled to {1 / dt:g} Hz; longest pause {gaps.max():.3g} s bridged "
                     "linearly"])
    return _playback.excerpt(rec, t0, t1)


def friction_levels(rec: Recording, A=AREA):
    """The author's method, independently: FF = F - p A [N], mean above / below its mean."""
    ff = rec["F_sensor"] - rec["p_chamber"] * A
    return float(ff[ff > ff.mean()].mean()), float(ff[ff < ff.mean()].mean())


def coulomb_fit(rec: Recording, A=AREA, v_min=2e-3):
    """Least squares of F - p A on [1(v > 0), -1(v < 0)] (v = ds/dt from the laser [m/s],
    samples slower than v_min [m/s] left out): the Coulomb levels (F_c_pos, F_c_neg) [N]
    of the friction the model lacks."""
    ff = rec["F_sensor"] - rec["p_chamber"] * A
    v = np.gradient(rec["x_rod"], rec.time)
    k = np.abs(v) > v_min
    X = np.column_stack([(v[k] > 0).astype(float), -(v[k] < 0).astype(float)])
    (pos, neg), *_ = np.linalg.lstsq(X, ff[k], rcond=None)
    return float(pos), float(neg)
