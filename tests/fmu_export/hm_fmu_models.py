"""ModelInfos around the hand-written model.c files in models/ (what the code generator will hand
the exporter).  Each must agree with its C file; the build checks that it does."""
from __future__ import annotations

import math
from pathlib import Path

from hydromech.fmu_export import ModelInfo, ScalarVariable as SV

MODELS = Path(__file__).with_name("models")


def _c(name: str) -> str:
    return (MODELS / name).read_text()


def _rtol(vr: int, start: float = 1e-6) -> SV:
    return SV("solver.rtol", vr, "parameter", "fixed", start=start, min=1e-12, max=1e-2,
              description="relative tolerance of the embedded integrator (Co-Simulation)")


def msd_info() -> ModelInfo:
    """Mass-spring-damper, models/msd.c: m der(v) = F - c s - d v."""
    c = (2 * math.pi) ** 2   # 1 Hz undamped with m = 1 kg
    variables = [
        SV("m", 0, "parameter", "tunable", start=1.0, unit="kg", min=1e-6, description="mass"),
        SV("c", 1, "parameter", "tunable", start=c, unit="N/m", min=0.0, description="stiffness"),
        SV("d", 2, "parameter", "tunable", start=0.5, unit="N s/m", min=0.0, description="damping"),
        _rtol(3),
        SV("s", 4, "output", "continuous", initial="exact", start=0.1, unit="m", nominal=0.1,
           description="position"),
        SV("v", 5, "local", "continuous", initial="exact", start=0.0, unit="m/s", nominal=1.0,
           description="velocity"),
        SV("der(s)", 6, "local", "continuous", unit="m/s", derivative=4),
        SV("der(v)", 7, "local", "continuous", unit="m/s2", derivative=5),
        SV("F", 8, "input", "continuous", start=0.0, unit="N", description="external force"),
        SV("spring.f", 9, "output", "continuous", unit="N", description="spring force c s"),
    ]
    return ModelInfo(
        model_name="MassSpringDamper", guid="{5f1d3a2e-0c4b-4f55-9a1e-6d2b7c9e0a11}",
        description="mass-spring-damper driven by a force", variables=variables,
        states=[4, 5], derivatives=[6, 7], inputs=[8], outputs=[4, 9], n_event_indicators=0,
        model_c=_c("msd.c"),
        dependencies={6: [5], 7: [4, 5, 8], 4: [4], 9: [4]},
        default_experiment={"startTime": 0.0, "stopTime": 2.0, "stepSize": 1e-3},
    )


def zone_ball_info() -> ModelInfo:
    """Ball bouncing in a braking zone, models/zone_ball.c."""
    variables = [
        SV("g", 0, "parameter", "fixed", start=9.81, unit="m/s2", min=0.0),
        SV("a_up", 1, "parameter", "fixed", start=30.0, unit="m/s2", min=0.0,
           description="upward acceleration inside the zone"),
        SV("h_zone", 2, "parameter", "fixed", start=1.0, unit="m", description="zone top"),
        _rtol(3),
        SV("h", 4, "output", "continuous", initial="exact", start=3.0, unit="m", nominal=1.0),
        SV("v", 5, "output", "continuous", initial="exact", start=0.0, unit="m/s", nominal=1.0),
        SV("der(h)", 6, "local", "continuous", unit="m/s", derivative=4),
        SV("der(v)", 7, "local", "continuous", unit="m/s2", derivative=5),
    ]
    return ModelInfo(
        model_name="ZoneBall", guid="{0b7e2f64-9d3c-4a8e-b1f2-3c4d5e6f7a82}",
        description="ball bouncing in a constant-force zone", variables=variables,
        states=[4, 5], derivatives=[6, 7], inputs=[], outputs=[4, 5], n_event_indicators=1,
        model_c=_c("zone_ball.c"), dependencies={6: [5], 7: [], 4: [4], 5: [5]},
    )


def vdp_info() -> ModelInfo:
    """Van der Pol, scaled, eps = 1e-6 (mu = 1000), models/vdp.c."""
    variables = [
        SV("eps", 0, "parameter", "fixed", start=1e-6, min=1e-300),
        _rtol(1),
        SV("x", 2, "output", "continuous", initial="exact", start=2.0, nominal=1.0),
        SV("y", 3, "output", "continuous", initial="exact", start=-0.66, nominal=1.0),
        SV("der(x)", 4, "local", "continuous", derivative=2),
        SV("der(y)", 5, "local", "continuous", derivative=3),
    ]
    return ModelInfo(
        model_name="VanDerPol", guid="{c3a1f0d2-7e6b-4c59-8d40-1a2b3c4d5e63}",
        description="stiff Van der Pol oscillator", variables=variables, states=[2, 3],
        derivatives=[4, 5], inputs=[], outputs=[2, 3], n_event_indicators=0, model_c=_c("vdp.c"),
    )


def robertson_info() -> ModelInfo:
    """Robertson kinetics, models/robertson.c."""
    variables = [
        SV("k1", 0, "parameter", "fixed", start=0.04, unit="1/s", min=0.0),
        SV("k2", 1, "parameter", "fixed", start=3e7, unit="1/s", min=0.0),
        SV("k3", 2, "parameter", "fixed", start=1e4, unit="1/s", min=0.0),
        _rtol(3),
        SV("y1", 4, "output", "continuous", initial="exact", start=1.0, nominal=1.0),
        SV("y2", 5, "output", "continuous", initial="exact", start=0.0, nominal=1e-4),
        SV("y3", 6, "output", "continuous", initial="exact", start=0.0, nominal=1.0),
        SV("der(y1)", 7, "local", "continuous", unit="1/s", derivative=4),
        SV("der(y2)", 8, "local", "continuous", unit="1/s", derivative=5),
        SV("der(y3)", 9, "local", "continuous", unit="1/s", derivative=6),
        SV("total", 10, "output", "continuous", description="y1 + y2 + y3, conserved"),
    ]
    return ModelInfo(
        model_name="Robertson", guid="{d4b2e1c3-8f7a-4d6b-9e51-2b3c4d5e6f74}",
        description="Robertson chemical kinetics", variables=variables, states=[4, 5, 6],
        derivatives=[7, 8, 9], inputs=[], outputs=[4, 5, 6, 10], n_event_indicators=0,
        model_c=_c("robertson.c"),
    )


def stiff_stop_info() -> ModelInfo:
    """Mass dropped on a stiff spring-damper stop, models/stiff_stop.c."""
    variables = [
        SV("m", 0, "parameter", "fixed", start=1.0, unit="kg", min=1e-9),
        SV("g", 1, "parameter", "fixed", start=9.81, unit="m/s2", min=0.0),
        SV("k", 2, "parameter", "fixed", start=1e7, unit="N/m", min=0.0),
        SV("d", 3, "parameter", "fixed", start=200.0, unit="N s/m", min=0.0),
        _rtol(4),
        SV("x", 5, "output", "continuous", initial="exact", start=0.05, unit="m", nominal=0.01),
        SV("v", 6, "output", "continuous", initial="exact", start=0.0, unit="m/s", nominal=1.0),
        SV("der(x)", 7, "local", "continuous", unit="m/s", derivative=5),
        SV("der(v)", 8, "local", "continuous", unit="m/s2", derivative=6),
        SV("stop.f", 9, "output", "continuous", unit="N", description="contact force"),
    ]
    return ModelInfo(
        model_name="StiffStop", guid="{e5c3f2d4-9a8b-4e7c-8f62-3c4d5e6f7a85}",
        description="mass on a stiff end stop", variables=variables, states=[5, 6],
        derivatives=[7, 8], inputs=[], outputs=[5, 6, 9], n_event_indicators=1,
        model_c=_c("stiff_stop.c"),
    )


def blowup_info() -> ModelInfo:
    """der(y) = y^2 with an evaluation that refuses y > y_max, models/blowup.c."""
    variables = [
        SV("y_max", 0, "parameter", "fixed", start=1e6, min=0.0),
        _rtol(1),
        SV("y", 2, "output", "continuous", initial="exact", start=1.0, nominal=1.0),
        SV("der(y)", 3, "local", "continuous", derivative=2),
    ]
    return ModelInfo(
        model_name="Blowup", guid="{f6d4a3e5-0b9c-4f8d-9a73-4d5e6f7a8b96}",
        description="finite-time blow-up", variables=variables, states=[2], derivatives=[3],
        inputs=[], outputs=[2], n_event_indicators=0, model_c=_c("blowup.c"),
    )


def chatter_info() -> ModelInfo:
    """An event indicator without a consistent mode, models/chatter.c."""
    variables = [
        _rtol(0),
        SV("x", 1, "output", "continuous", initial="exact", start=0.0),
        SV("der(x)", 2, "local", "continuous", derivative=1),
    ]
    return ModelInfo(
        model_name="Chatter", guid="{a7e5b4f6-1c0d-4a9e-8b84-5e6f7a8b9ca7}",
        description="chattering modes", variables=variables, states=[1], derivatives=[2],
        inputs=[], outputs=[1], n_event_indicators=1, model_c=_c("chatter.c"),
    )
