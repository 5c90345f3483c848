/* introspect.c - non-FMI exports for Python (ctypes): integrator statistics for benchmarks
 * (hm_get_stats, and mode changes per event indicator in hm_get_event_counts),
 * the layout the model was compiled with, which the exporter compares against the ModelInfo it
 * wrote modelDescription.xml from, and a whole Co-Simulation run over an input table in one
 * call (hm_run_table: the FMI calls of an importer's loop, without its per-step overhead). */
#include "hm_runtime.h"

/* Integrator statistics of an instance since instantiation or fmi2Reset: accepted steps
 * (Co-Simulation: Rodas4 steps; Model Exchange: fmi2CompletedIntegratorStep calls), rejected
 * steps and events (event iterations that changed a mode).  Any pointer may be NULL. */
FMI2_Export fmi2Status hm_get_stats(fmi2Component c, long *steps, long *rejected, long *events)
{
    hm_instance *inst = (hm_instance *)c;
    if (!hm_live_has(c, HM_LIVE_INSTANCE) || inst->magic != HM_MAGIC) return fmi2Error;
    if (steps) *steps = inst->stats.steps;
    if (rejected) *rejected = inst->stats.rejected;
    if (events) *events = inst->stats.events;
    return fmi2OK;
}


/* The iteration matrix's sparse LU (hm_model.h, hm_slu) since instantiation: factorisations
 * made sparse, and those that failed the pivot test and were redone by the dense LU; both 0
 * for a model without one.  Any pointer may be NULL. */
FMI2_Export fmi2Status hm_get_lu_stats(fmi2Component c, long *sparse, long *fallback)
{
    hm_instance *inst = (hm_instance *)c;
    if (!hm_live_has(c, HM_LIVE_INSTANCE) || inst->magic != HM_MAGIC) return fmi2Error;
    if (sparse) *sparse = inst->sol.n_lu_sparse;
    if (fallback) *fallback = inst->sol.n_lu_fallback;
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

/* A whole Co-Simulation run in one call, for hydromech.simulate(fast=True): for k = 0 .. n-1
 * set the inputs in_vr to row k of in_values (n x n_in), then fmi2DoStep from times[k] to
 * times[k+1]; the outputs out_vr are read into row 0 of out_values ((n+1) x n_out) before the
 * first step and into row k+1 after step k.  It only calls the FMI functions an importer's own
 * loop would call, in the same order, so the FMU behaves exactly as under that loop; it saves
 * the importer's per-step overhead.  *done is the number of output rows written; the status is
 * that of the first call that was not fmi2OK (fmi2OK when all were). */
FMI2_Export fmi2Status hm_run_table(fmi2Component c, long n, const double *times, size_t n_in,
                                    const fmi2ValueReference *in_vr, const double *in_values,
                                    size_t n_out, const fmi2ValueReference *out_vr,
                                    double *out_values, long *done)
{
    fmi2Status st;
    long k;

    if (done) *done = 0;
    if (n < 0 || !times || (n_in && (!in_vr || !in_values)) || (n_out && (!out_vr || !out_values)))
        return fmi2Error;
    st = n_out ? fmi2GetReal(c, out_vr, n_out, out_values) : fmi2OK;
    if (st != fmi2OK) return st;
    if (done) *done = 1;
    for (k = 0; k < n; k++) {
        if (n_in) {
            st = fmi2SetReal(c, in_vr, n_in, in_values + (size_t)k * n_in);
            if (st != fmi2OK) return st;
        }
        st = fmi2DoStep(c, times[k], times[k + 1] - times[k], fmi2True);
        if (st != fmi2OK) return st;
        if (n_out) {
            st = fmi2GetReal(c, out_vr, n_out, out_values + (size_t)(k + 1) * n_out);
            if (st != fmi2OK) return st;
        }
        if (done) *done = k + 2;
    }
    return fmi2OK;
}

FMI2_Export int hm_get_event_counts(fmi2Component c, long *counts, int n)
{
    hm_instance *inst = (hm_instance *)c;
    int i;
    if (!hm_live_has(c, HM_LIVE_INSTANCE) || inst->magic != HM_MAGIC) return -1;
    for (i = 0; i < n && i < hm_n_events; i++) counts[i] = inst->sol.flips[i];
    return hm_n_events;
}
