"""A rotary test rig (a torsion fatigue test of a shaft specimen), built from library parts:
an electric drive (torque source through a current amplifier, rotor inertia), a gearbox, a
torque cell, a drive shaft, the specimen's clamped inertia and its torsional stiffness,
closed by a PID on the motor encoder.  Another machine and another domain than the
demonstration rig, for the diagnosis' held-out cases (benchmarks/diagnose_holdout.py,
``motor_*``): its effects are placed on the rotational parts (friction at the load,
backlash in the gearbox and at the torque cell, the specimen's stiffness).

    python examples/motor_rig.py        # 2 s of the fatigue profile, the channels' ranges
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hydromech import System
from hydromech.components import rotational as ro
from hydromech.components import signal as sg

#: the rig's values: rotor and load inertia [kg m2], gear ratio [-], shaft and specimen
#: stiffness [N m/rad] and damping [N m s/rad], encoder gain [V/rad], amplifier and torque
#: constant [N m/V], PID gains (K_p [-], K_i [1/s], K_d [s], T_f [s])
MOTOR = dict(J_m=2e-3, J_l=0.5, ratio=10.0, c_shaft=2e4, d_shaft=5.0, c_spec=2e3,
             d_spec=2.0, K_s=1.0, K_t=1.0, K_p=60.0, K_i=10.0, K_d=1.0, T_f=1e-3)

#: the recorded channels (the input first) and their sensor noise (standard deviation, SI)
CHANNELS = ["reference", "phi_motor", "phi_load", "tau_shaft"]
NOISE = {"phi_motor": 2e-5, "phi_load": 2e-6, "tau_shaft": 0.2}


def motor_rig(name="motor_rig", **overrides):
    """The rig as a System: input 'reference' [V] (the motor angle's set point through the
    encoder gain), outputs phi_motor [rad] (encoder), phi_load [rad] (the specimen's clamp)
    and tau_shaft [N m] (the torque cell); ``overrides`` replace MOTOR's values."""
    p = {**MOTOR, **overrides}
    s = System(name)
    ref = s.add_input("reference", unit="V")
    amp = s.add(sg.Gain("K_t", k=p["K_t"]))
    motor = s.add(ro.Torque("motor"))
    rotor = s.add(ro.Inertia("rotor", J=p["J_m"]))
    gear = s.add(ro.IdealGear("gearbox", ratio=p["ratio"]))
    cell = s.add(ro.TorqueSensor("torque_cell"))
    shaft = s.add(ro.RotationalSpringDamper("shaft", c=p["c_shaft"], d=p["d_shaft"]))
    load = s.add(ro.Inertia("load", J=p["J_l"]))
    spec = s.add(ro.RotationalSpringDamper("specimen", c=p["c_spec"], d=p["d_spec"]))
    ground = s.add(ro.Fixed("ground"))
    enc = s.add(ro.AngleSensor("encoder"))
    clamp = s.add(ro.AngleSensor("clamp_angle"))
    k_s = s.add(sg.Gain("K_s", k=p["K_s"]))
    ctrl = s.add(sg.PID("ctrl", error_input=False, K_p=p["K_p"], K_i=p["K_i"], K_d=p["K_d"],
                        T_f=p["T_f"]))
    s.connect(motor.flange, rotor.flange, gear.flange_a, enc.flange)
    s.connect(gear.flange_b, cell.flange_a)
    s.connect(cell.flange_b, shaft.flange_a)
    s.connect(shaft.flange_b, load.flange, spec.flange_b, clamp.flange)
    s.connect(spec.flange_a, ground.flange)
    s.connect(enc.y, k_s.u)
    s.connect(ref, ctrl.u_s)
    s.connect(k_s.y, ctrl.u_m)
    s.connect(ctrl.y, amp.u)
    s.connect(amp.y, motor.tau)
    s.add_output("phi_motor", enc.y.v, unit="rad")
    s.add_output("phi_load", clamp.y.v, unit="rad")
    s.add_output("tau_shaft", cell.y.v, unit="N m")
    return s


if __name__ == "__main__":
    import numpy as np

    import hydromech
    from rig_recordings import excitation
    s = motor_rig()
    t, ref = excitation("fatigue", 2.0, 1000.0)
    s.drive_input("reference", s.add(sg.TablePlayback("reference_signal", t, ref)).y)
    res = hydromech.simulate(s.export_fmu("motor_rig.fmu", overwrite=True), stop_time=2.0,
                             output=CHANNELS[1:], output_interval=1e-3)
    for ch in CHANNELS[1:]:
        print(f"{ch:>10}: {np.min(res[ch]):.4g} .. {np.max(res[ch]):.4g}")
