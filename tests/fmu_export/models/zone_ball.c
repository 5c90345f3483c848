/* A ball falling under gravity into a braking zone below h_zone, where an extra constant upward
 * acceleration a_up acts: it bounces periodically.  The zone is a mode of the event indicator
 * z = h - h_zone, so the right-hand side jumps at each crossing and a late or early event shows
 * up directly as a velocity error a_up * dt.
 *
 *   der(h) = v,   der(v) = -g + (mode < 0 ? a_up : 0)
 *
 * Parameters: g [m/s2], a_up [m/s2], h_zone [m], solver.rtol [-]; states h [m], v [m/s], both
 * outputs. */
#include <math.h>
#include "hm_model.h"

enum { G, A_UP, H_ZONE, RTOL, H, V, DER_H, DER_V, N_REALS };

const char   hm_model_name[] = "ZoneBall";
const char   hm_guid[]       = "{0b7e2f64-9d3c-4a8e-b1f2-3c4d5e6f7a82}";
const int    hm_n_reals      = N_REALS;
const int    hm_n_states     = 2;
const int    hm_n_inputs     = 0;
const int    hm_n_outputs    = 2;
const int    hm_n_params     = 4;
const int    hm_n_events     = 1;
const int    hm_n_work       = 1;
const int    hm_vr_rtol      = RTOL;

const double hm_start[N_REALS] = {9.81, 30.0, 1.0, 1e-6, 3.0, 0.0, 0.0, 0.0};
const char *const hm_names[N_REALS] = {"g", "a_up", "h_zone", "solver.rtol", "h", "v", "der(h)",
                                       "der(v)"};
const int    hm_states[2]    = {H, V};
const int    hm_ders[2]      = {DER_H, DER_V};
const double hm_nominal[2]   = {1.0, 1.0};
const int    hm_inputs[1]    = {-1};      /* no inputs: C99 has no empty arrays */
const int    hm_outputs[2]   = {H, V};
const int    hm_params[4]    = {G, A_UP, H_ZONE, RTOL};
const double hm_param_min[4] = {0.0, 0.0, -INFINITY, 1e-12};
const double hm_param_max[4] = {INFINITY, INFINITY, INFINITY, 1e-2};

int hm_eval(hm_ctx *ctx, double t, double *r, const int *modes)
{
    (void)ctx; (void)t;
    r[DER_H] = r[V];
    r[DER_V] = -r[G] + (modes[0] < 0 ? r[A_UP] : 0.0);
    return HM_OK;
}

void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z)
{
    (void)modes;
    (void)ctx; (void)t;
    z[0] = r[H] - r[H_ZONE];
}

/* rows: der(h), der(v), h, v; columns: h, v, time */
int hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J)
{
    static const double Jc[4][3] = {{0, 1, 0}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    int i, j;
    (void)ctx; (void)t; (void)r; (void)modes;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 3; j++) J[i * 3 + j] = Jc[i][j];
    return HM_OK;
}

double hm_next_time_event(const double *r, double t)
{
    (void)r; (void)t;
    return INFINITY;   /* no time events */
}
