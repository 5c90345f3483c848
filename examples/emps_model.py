"""The EMPS electro-mechanical positioning system (../shared/data/real/emps, Janot et al.
2019) as a hydromech model: a load of mass M on a ball screw, driven by a DC motor whose
force is gtau * vir, in the benchmark's cascaded position/velocity loop

    vir = kp kv (qg - qm) - kv dqm/dt,    M qm'' = gtau vir - Fv qm' (- friction)

with the published parameters, and deliberately *without* Coulomb friction: the diagnosis
has to find it in the real recording.

    hydromech diagnose examples/emps_model.py ../shared/data/real/emps/DATA_EMPS.mat \
        --inputs qg --outputs qm,vir --report emps_report
"""
from hydromech import System
from hydromech.components import signal as sg
from hydromech.components import translational as tr

#: the benchmark's values (SOURCE.md): drive gain, loop gains, identified mass and viscous term
GTAU, KP, KV = 35.1507, 160.18, 243.45
M, FV = 95.1089, 203.5034


def build(M=M, Fv=FV) -> System:
    """The closed-loop EMPS without Coulomb friction.  Input qg [m]; outputs qm [m] (motor
    position on the load side) and vir [V] (controller output)."""
    s = System("emps", "EMPS positioning system, cascaded P/PD loop, viscous friction only")
    qg = s.add_input("qg", unit="m", description="reference position")
    load = s.add(tr.Mass("load", m=M))
    viscous = s.add(tr.Damper("viscous", d=Fv))
    frame = s.add(tr.Fixed("frame"))
    motor = s.add(tr.Force("motor"))
    pos = s.add(tr.PositionSensor("encoder"))
    vel = s.add(tr.VelocitySensor("speed"))
    err = s.add(sg.Add("position_error", k1=KP * KV, k2=-KP * KV))
    loop = s.add(sg.Add("velocity_loop", k1=1.0, k2=-KV))
    drive = s.add(sg.Gain("drive", k=GTAU))
    s.connect(frame.flange, viscous.flange_a)
    s.connect(viscous.flange_b, load.flange, motor.flange, pos.flange, vel.flange)
    s.connect(qg, err.u1)
    s.connect(pos.y, err.u2)
    s.connect(err.y, loop.u1)
    s.connect(vel.y, loop.u2)
    s.connect(loop.y, drive.u)
    s.connect(drive.y, motor.f)
    s.add_output("qm", load.s, unit="m", description="motor position, load side")
    s.add_output("vir", loop.y.v, unit="V", description="controller output")
    return s
