/* introspect.c - two non-FMI exports for Python (ctypes): integrator statistics for benchmarks,
 * and the layout the model was compiled with, which the exporter compares against the
 * ModelInfo it wrote modelDescription.xml from. */
#include "hm_runtime.h"

/* Integrator statistics of an instance since instantiation or fmi2Reset: accepted steps
 * (Co-Simulation: Rodas4 steps; Model Exchange: fmi2CompletedIntegratorStep calls), rejected
 * steps and events (event iterations that changed a mode).  Any pointer may be NULL. */
FMI2_Export fmi2Status hm_get_stats(fmi2Component c, long *steps, long *rejected, long *events)
{
    hm_instance *inst = (hm_instance *)c;
    if (!inst || inst->magic != HM_MAGIC) return fmi2Error;
    if (steps) *steps = inst->stats.steps;
    if (rejected) *rejected = inst->stats.rejected;
    if (events) *events = inst->stats.events;
    return fmi2OK;
}


FMI2_Export const hm_layout *hm_get_layout(void)
{
    static hm_layout layout;
    layout.model_name = hm_model_name;
    layout.guid = hm_guid;
    layout.n_reals = hm_n_reals;
    layout.n_states = hm_n_states;
    layout.n_inputs = hm_n_inputs;
    layout.n_outputs = hm_n_outputs;
    layout.n_params = hm_n_params;
    layout.n_events = hm_n_events;
    layout.n_work = hm_n_work;
    layout.vr_rtol = hm_vr_rtol;
    layout.start = hm_start;
    layout.names = hm_names;
    layout.states = hm_states;
    layout.ders = hm_ders;
    layout.nominal = hm_nominal;
    layout.inputs = hm_inputs;
    layout.outputs = hm_outputs;
    layout.params = hm_params;
    layout.param_min = hm_param_min;
    layout.param_max = hm_param_max;
    layout.n_var_kind = hm_n_var_kind;
    layout.var_kind = hm_var_kind;
    return &layout;
}
