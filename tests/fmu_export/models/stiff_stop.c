/* A mass dropped onto a stiff spring-damper end stop.  Contact is a mode of the indicator
 * z = x (gap to the stop): in contact (mode < 0) the stop pushes with -k x - d v.
 *
 *   der(x) = v,   m der(v) = -m g + (mode < 0 ? -k x - d v : 0)
 *
 * Parameters: m [kg], g [m/s2], k [N/m], d [N s/m], solver.rtol; states x [m], v [m/s]
 * (outputs); output stop.f [N] the contact force. */
#include <math.h>
#include "hm_model.h"

enum { M, G, K, D, RTOL, X, V, DER_X, DER_V, F_STOP, N_REALS };

const char   hm_model_name[] = "StiffStop";
const char   hm_guid[]       = "{e5c3f2d4-9a8b-4e7c-8f62-3c4d5e6f7a85}";
const int    hm_n_reals      = N_REALS;
const int    hm_n_states     = 2;
const int    hm_n_inputs     = 0;
const int    hm_n_outputs    = 3;
const int    hm_n_params     = 5;
const int    hm_n_events     = 1;
const int    hm_n_work       = 1;
const int    hm_vr_rtol      = RTOL;

const double hm_start[N_REALS] = {1.0, 9.81, 1e7, 200.0, 1e-6, 0.05, 0.0, 0, 0, 0};
const char *const hm_names[N_REALS] = {"m", "g", "k", "d", "solver.rtol", "x", "v", "der(x)",
                                       "der(v)", "stop.f"};
const int    hm_states[2]    = {X, V};
const int    hm_ders[2]      = {DER_X, DER_V};
const double hm_nominal[2]   = {0.01, 1.0};
const int    hm_inputs[1]    = {-1};
const int    hm_outputs[3]   = {X, V, F_STOP};
const int    hm_params[5]    = {M, G, K, D, RTOL};
const double hm_param_min[5] = {1e-9, 0.0, 0.0, 0.0, 1e-12};
const double hm_param_max[5] = {INFINITY, INFINITY, INFINITY, INFINITY, 1e-2};

int hm_eval(hm_ctx *ctx, double t, double *r, const int *modes)
{
    (void)ctx; (void)t;
    r[F_STOP] = modes[0] < 0 ? -r[K] * r[X] - r[D] * r[V] : 0.0;
    r[DER_X] = r[V];
    r[DER_V] = -r[G] + r[F_STOP] / r[M];
    return HM_OK;
}

void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z)
{
    (void)modes;
    (void)ctx; (void)t;
    z[0] = r[X];
}

/* rows: der(x), der(v), x, v, stop.f; columns: x, v, time */
int hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J)
{
    double in = modes[0] < 0 ? 1.0 : 0.0;
    const double rows[5][3] = {
        {0, 1, 0},
        {-in * r[K] / r[M], -in * r[D] / r[M], 0},
        {1, 0, 0}, {0, 1, 0},
        {-in * r[K], -in * r[D], 0},
    };
    int i, j;
    (void)ctx; (void)t;
    for (i = 0; i < 5; i++)
        for (j = 0; j < 3; j++) J[i * 3 + j] = rows[i][j];
    return HM_OK;
}

double hm_next_time_event(const double *r, double t)
{
    (void)r; (void)t;
    return INFINITY;   /* no time events */
}
