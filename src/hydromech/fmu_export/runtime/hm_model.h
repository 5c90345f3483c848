/* hm_model.h - the contract between a generated model.c and the fixed hydromech runtime.
 *
 * A model is a flat array r[] of every real variable (parameters, states, derivatives, inputs,
 * outputs, algebraics); the FMI value reference of a real is its index in r[].  The generated
 * code only evaluates equations; the runtime (FMI glue, solver, events) never changes per model.
 *
 * Events: discontinuous functions (sign, abs, min, max, piecewise) are evaluated with *frozen
 * modes*: modes[i] is +1 or -1, the sign of event indicator i at the last event.  Between events
 * the right-hand side is therefore smooth; the runtime locates sign changes of the indicators,
 * and at each event sets modes[i] = (z[i] >= 0) ? +1 : -1, re-evaluating until the modes are
 * consistent.
 *
 * What the runtime relies on (refinements of the above, no new symbols):
 *  - hm_eval, hm_event_indicators and hm_jacobian are pure functions of (t, r[], modes): the
 *    integrator calls them at trial points (Rosenbrock stages, root-finding iterates) that are
 *    later discarded, so no static or global state may carry over between calls.
 *  - The indicators must be continuous in time while the modes are frozen (z is evaluated on the
 *    old branch past the crossing), and an indicator that should trigger an event must change
 *    sign, not just touch zero.
 *  - Every array is defined even when its count is 0: C99 has no empty arrays, so give it one
 *    dummy element (e.g. const int hm_inputs[1] = {-1}; with hm_n_inputs = 0).
 *  - hm_names[] has no NULL entries; hm_nominal[] > 0; hm_vr_rtol is one of hm_params[].
 *  - Optional, found by name among hm_params[] at instantiation: "solver.max_step" and
 *    "solver.fixed_step" [s], the Co-Simulation solver's real-time settings (solver.c); a
 *    model without them gets the adaptive solver without a step limit.
 *  - hm_start[] holds the start value of every real; states start from it (the runtime solves
 *    no initial equations), derived reals are recomputed by hm_eval before anyone reads them.
 *  - hm_param_min/max are checked, inclusive, when initialization ends (and when a tunable
 *    parameter is set later); they must equal the min/max of the ModelInfo.
 *  - The exporter compiles model.c together with the runtime and a generated hm_variables.c,
 *    then checks hm_guid, the counts, the vr lists, names, start values, nominals and parameter
 *    ranges against the ModelInfo; a mismatch is a BuildError.
 */
#ifndef HM_MODEL_H
#define HM_MODEL_H

#define HM_OK   0
#define HM_FAIL 1            /* evaluation failed: reason written to ctx->msg */

typedef struct {
    char    msg[512];        /* why the last failing call failed */
    double *work;            /* scratch, hm_n_work doubles, owned by the runtime */
    int    *iwork;           /* scratch, hm_n_work ints, owned by the runtime */
} hm_ctx;

extern const char   hm_model_name[];
extern const char   hm_guid[];
extern const int    hm_n_reals;      /* length of r[] */
extern const int    hm_n_states;
extern const int    hm_n_inputs;
extern const int    hm_n_outputs;
extern const int    hm_n_params;
extern const int    hm_n_events;     /* number of event indicators */
extern const int    hm_n_work;       /* scratch doubles (and ints) needed by hm_eval / hm_jacobian, >= 1 */
extern const int    hm_vr_rtol;      /* index in r[] of the parameter solver.rtol */

extern const double hm_start[];      /* [hm_n_reals] start value of every real */
extern const char  *const hm_names[];/* [hm_n_reals] full variable names, for messages */
extern const int    hm_states[];     /* [hm_n_states]  vr of each state */
extern const int    hm_ders[];       /* [hm_n_states]  vr of the derivative of each state */
extern const double hm_nominal[];    /* [hm_n_states]  nominal magnitude of each state (> 0) */
extern const int    hm_inputs[];     /* [hm_n_inputs]  vr of each input */
extern const int    hm_outputs[];    /* [hm_n_outputs] vr of each output */
extern const int    hm_params[];     /* [hm_n_params]  vr of each parameter */
extern const double hm_param_min[];  /* [hm_n_params]  valid range, -INFINITY/INFINITY when open */
extern const double hm_param_max[];

/* Given parameters, states and inputs in r[], time t and the frozen modes, compute every other
 * real (algebraics, derivatives, outputs) in place.  Returns HM_OK, or HM_FAIL with ctx->msg set
 * (an implicit block whose Newton iteration did not converge, a non-finite result). */
int  hm_eval(hm_ctx *ctx, double t, double *r, const int *modes);

/* Event indicators z[hm_n_events] at the current r[] (call after hm_eval), with the same frozen
 * modes: a discontinuity nested inside an indicator stays frozen, so z is continuous between
 * events. */
void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z);

/* The earliest time event strictly after t (INFINITY when there is none), from the parameters
 * in r[]: a time at which an event indicator depending on time and parameters only changes
 * sign (a step's t0), or a breakpoint of a linear or hold table of time.  Pure.  Model Exchange
 * announces it as nextEventTime; Co-Simulation steps to it exactly. */
double hm_next_time_event(const double *r, double t);

/* Analytic Jacobian at the current r[] (call after hm_eval), row-major, dense:
 * (hm_n_states + hm_n_outputs) rows = derivatives then outputs;
 * (hm_n_states + hm_n_inputs + 1) columns = states, inputs, then time.
 * Returns HM_OK or HM_FAIL.  The integrator uses the df/dx block and the df/dt column (zero for
 * an autonomous model); fmi2GetDirectionalDerivative uses all of it.  Entries must be exact:
 * Rosenbrock methods lose their order with an approximate Jacobian. */
int  hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J);

/* Optional: a sparse LU of the integrator's iteration matrix E = fac I - df/dx, generated
 * with the model when its Jacobian's structure makes that cheaper than the runtime's dense LU
 * (codegen/sparse_lu.py).  hm_slu is NULL when the model has none (the exporter then defines
 * it so in hm_variables.c), and the integrator uses its dense LU.
 *  - factor(J, fac, LU): J the dense Jacobian as hm_jacobian fills it; LU := the factors of
 *    fac I - J (nnz doubles, reciprocal pivots on the diagonal), static diagonal pivots in an
 *    order fixed at build time.  Returns 0, or 1 when a pivot fails its threshold test (zero,
 *    non-finite, or too small for its row or column): the caller factors E densely instead.
 *  - solve(LU, b): b := E^-1 b.
 *  - jac_index[n_jac]: the entries of J (index i * (nx + nu + 1) + j) that can be nonzero in
 *    the df/dx block; every other entry of that block is always zero. */
typedef struct {
    int nnz;
    int n_jac;
    const int *jac_index;
    int  (*factor)(const double *J, double fac, double *LU);
    void (*solve)(const double *LU, double *b);
} hm_sparse_lu;
extern const hm_sparse_lu *const hm_slu;

/* Dense LU with partial pivoting, provided by the runtime (generated Newton loops call them).
 * A is n x n row-major, factored in place.  hm_lu_factor returns 0, or 1 if A is singular. */
int  hm_lu_factor(int n, double *A, int *piv);
void hm_lu_solve(int n, const double *A, const int *piv, double *b);

#endif
