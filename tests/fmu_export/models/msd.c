/* Mass-spring-damper, written by hand against hm_model.h (what the code generator produces).
 *
 *   m der(v) = F - c s - d v,   der(s) = v
 *
 * Parameters: m [kg], c [N/m], d [N s/m], solver.rtol [-]
 * States: s [m] (also an output), v [m/s]; input F [N]; output spring.f = c s [N]. */
#include <math.h>
#include "hm_model.h"

enum { M, C, D, RTOL, S, V, DER_S, DER_V, F, F_SPRING, N_REALS };

const char   hm_model_name[] = "MassSpringDamper";
const char   hm_guid[]       = "{5f1d3a2e-0c4b-4f55-9a1e-6d2b7c9e0a11}";
const int    hm_n_reals      = N_REALS;
const int    hm_n_states     = 2;
const int    hm_n_inputs     = 1;
const int    hm_n_outputs    = 2;
const int    hm_n_params     = 4;
const int    hm_n_events     = 0;
const int    hm_n_work       = 1;
const int    hm_vr_rtol      = RTOL;

const double hm_start[N_REALS] = {1.0, 39.47841760435743, 0.5, 1e-6, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0};
const char *const hm_names[N_REALS] = {"m", "c", "d", "solver.rtol", "s", "v", "der(s)", "der(v)",
                                       "F", "spring.f"};
const int    hm_states[2]    = {S, V};
const int    hm_ders[2]      = {DER_S, DER_V};
const double hm_nominal[2]   = {0.1, 1.0};
const int    hm_inputs[1]    = {F};
const int    hm_outputs[2]   = {S, F_SPRING};
const int    hm_params[4]    = {M, C, D, RTOL};
const double hm_param_min[4] = {1e-6, 0.0, 0.0, 1e-12};
const double hm_param_max[4] = {INFINITY, INFINITY, INFINITY, 1e-2};

int hm_eval(hm_ctx *ctx, double t, double *r, const int *modes)
{
    (void)ctx; (void)t; (void)modes;
    r[DER_S] = r[V];
    r[DER_V] = (r[F] - r[C] * r[S] - r[D] * r[V]) / r[M];
    r[F_SPRING] = r[C] * r[S];
    return HM_OK;
}

void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z)
{
    (void)modes;
    (void)ctx; (void)t; (void)r; (void)z;
}

/* rows: der(s), der(v), s, spring.f; columns: s, v, F, time */
int hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J)
{
    (void)ctx; (void)t; (void)modes;
    double Jv[4][4] = {
        {0.0,             1.0,             0.0,        0.0},
        {-r[C] / r[M],    -r[D] / r[M],    1.0 / r[M], 0.0},
        {1.0,             0.0,             0.0,        0.0},
        {r[C],            0.0,             0.0,        0.0},
    };
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) J[i * 4 + j] = Jv[i][j];
    return HM_OK;
}

double hm_next_time_event(const double *r, double t)
{
    (void)r; (void)t;
    return INFINITY;   /* no time events */
}
