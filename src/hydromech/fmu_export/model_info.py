"""What the code generator hands to the FMU exporter: the variables of the flat model with
their FMI attributes, and the generated model.c.  Plain data, no behaviour."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class ScalarVariable:
    """One FMI real variable.  ``vr`` is its index in the runtime's value array r[].

    FMI 2.0 rules the exporter enforces (ValueError naming the variable otherwise): a start value
    exactly when initial (or its default) is 'exact'/'approx', or for inputs; states need one
    (initial='exact' or 'approx': the runtime solves no initial equations); inputs carry no
    initial.  For parameters, min/max must equal hm_param_min/max of model.c (None = open), and
    start values and names must equal hm_start/hm_names - the build checks all of these."""
    name: str
    vr: int
    causality: str               # 'parameter', 'input', 'output', 'local'
    variability: str             # 'fixed', 'tunable', 'continuous'
    initial: str | None = None   # 'exact', 'approx', 'calculated' or None (FMI default)
    start: float | None = None
    unit: str | None = None      # e.g. 'Pa', 'm3/s', 'N s/m', '1/s', '' for dimensionless
    description: str = ""
    min: float | None = None
    max: float | None = None
    nominal: float | None = None
    derivative: int | None = None  # vr of the state this variable is the derivative of
    # an alias (FMI 2.0, 2.2.7): shares its vr with the one variable of that vr that is not
    # an alias, has the same value always, and is a calculated local without a start value
    alias: bool = False


@dataclass
class ModelInfo:
    """Everything the exporter writes into modelDescription.xml and the binary."""
    model_name: str
    guid: str
    description: str
    variables: list[ScalarVariable]
    states: list[int]            # vrs, same order as hm_states[]
    derivatives: list[int]       # vrs, same order as hm_ders[]
    inputs: list[int]
    outputs: list[int]
    n_event_indicators: int
    model_c: str                 # the generated model.c source
    # ModelStructure dependencies: vr of an output/derivative -> vrs of states and inputs it
    # depends on.  Missing key: depends on everything.
    dependencies: dict[int, list[int]] = field(default_factory=dict)
    default_experiment: dict[str, float] = field(default_factory=dict)  # startTime, stopTime, tolerance, stepSize
    # extra C compiler flags for model.c alone (the code generator asks for -O1 on large
    # models, whose straight-line code -O2 optimises slowly for little gain)
    model_cflags: tuple[str, ...] = ()
    # model.c defines hm_slu, a sparse LU of the iteration matrix (codegen/sparse_lu.py);
    # otherwise hm_variables.c defines it NULL and the integrator factors densely
    sparse_lu: bool = False
