/* der(y) = y^2 with y(0) = 1 blows up at t = 1.  The evaluation refuses y > y_max, as a
 * generated Newton block or property function refuses to leave its valid range: the integrator
 * can then only creep towards t = 1 - 1/y_max and must give up cleanly. */
#include <math.h>
#include <stdio.h>
#include "hm_model.h"

enum { Y_MAX, RTOL, Y, DER_Y, N_REALS };

const char   hm_model_name[] = "Blowup";
const char   hm_guid[]       = "{f6d4a3e5-0b9c-4f8d-9a73-4d5e6f7a8b96}";
const int    hm_n_reals      = N_REALS;
const int    hm_n_states     = 1;
const int    hm_n_inputs     = 0;
const int    hm_n_outputs    = 1;
const int    hm_n_params     = 2;
const int    hm_n_events     = 0;
const int    hm_n_work       = 1;
const int    hm_vr_rtol      = RTOL;

const double hm_start[N_REALS] = {1e6, 1e-6, 1.0, 0.0};
const char *const hm_names[N_REALS] = {"y_max", "solver.rtol", "y", "der(y)"};
const int    hm_states[1]    = {Y};
const int    hm_ders[1]      = {DER_Y};
const double hm_nominal[1]   = {1.0};
const int    hm_inputs[1]    = {-1};
const int    hm_outputs[1]   = {Y};
const int    hm_params[2]    = {Y_MAX, RTOL};
const double hm_param_min[2] = {0.0, 1e-12};
const double hm_param_max[2] = {INFINITY, 1e-2};

int hm_eval(hm_ctx *ctx, double t, double *r, const int *modes)
{
    (void)t; (void)modes;
    if (!(r[Y] <= r[Y_MAX])) {
        snprintf(ctx->msg, sizeof ctx->msg, "y = %g exceeds y_max = %g", r[Y], r[Y_MAX]);
        return HM_FAIL;
    }
    r[DER_Y] = r[Y] * r[Y];
    return HM_OK;
}

void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z)
{
    (void)modes;
    (void)ctx; (void)t; (void)r; (void)z;
}

/* rows: der(y), y; columns: y, time */
int hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J)
{
    (void)ctx; (void)t; (void)modes;
    J[0] = 2.0 * r[Y]; J[1] = 0.0;
    J[2] = 1.0;        J[3] = 0.0;
    return HM_OK;
}

double hm_next_time_event(const double *r, double t)
{
    (void)r; (void)t;
    return INFINITY;   /* no time events */
}
