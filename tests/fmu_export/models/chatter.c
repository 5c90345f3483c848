/* An indicator that always disagrees with its own mode (z = -mode): no consistent mode exists,
 * so every event iteration must stop with 'chattering' instead of looping. */
#include <math.h>
#include "hm_model.h"

enum { RTOL, X, DER_X, N_REALS };

const char   hm_model_name[] = "Chatter";
const char   hm_guid[]       = "{a7e5b4f6-1c0d-4a9e-8b84-5e6f7a8b9ca7}";
const int    hm_n_reals      = N_REALS;
const int    hm_n_states     = 1;
const int    hm_n_inputs     = 0;
const int    hm_n_outputs    = 1;
const int    hm_n_params     = 1;
const int    hm_n_events     = 1;
const int    hm_n_work       = 1;
const int    hm_vr_rtol      = RTOL;

const double hm_start[N_REALS] = {1e-6, 0.0, 0.0};
const char *const hm_names[N_REALS] = {"solver.rtol", "x", "der(x)"};
const int    hm_states[1]    = {X};
const int    hm_ders[1]      = {DER_X};
const double hm_nominal[1]   = {1.0};
const int    hm_inputs[1]    = {-1};
const int    hm_outputs[1]   = {X};
const int    hm_params[1]    = {RTOL};
const double hm_param_min[1] = {1e-12};
const double hm_param_max[1] = {1e-2};

int hm_eval(hm_ctx *ctx, double t, double *r, const int *modes)
{
    (void)ctx; (void)t;
    r[DER_X] = (double)modes[0];
    return HM_OK;
}

void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z)
{
    (void)modes;
    (void)ctx; (void)t;
    z[0] = -r[DER_X];   /* der(x) = mode: the indicator is minus the mode */
}

int hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J)
{
    (void)ctx; (void)t; (void)r; (void)modes;
    J[0] = 0.0; J[1] = 0.0; J[2] = 1.0; J[3] = 0.0;
    return HM_OK;
}

double hm_next_time_event(const double *r, double t)
{
    (void)r; (void)t;
    return INFINITY;   /* no time events */
}
