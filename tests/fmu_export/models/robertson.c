/* Robertson's chemical kinetics (three species, rate constants spanning 9 decades):
 *   der(y1) = -k1 y1 + k3 y2 y3
 *   der(y2) =  k1 y1 - k3 y2 y3 - k2 y2^2
 *   der(y3) =  k2 y2^2
 * Parameters: k1 = 0.04, k2 = 3e7, k3 = 1e4 [1/s in the normalised units], solver.rtol;
 * states y1, y2, y3 (outputs); output total = y1 + y2 + y3 (conserved). */
#include <math.h>
#include "hm_model.h"

enum { K1, K2, K3, RTOL, Y1, Y2, Y3, D1, D2, D3, TOTAL, N_REALS };

const char   hm_model_name[] = "Robertson";
const char   hm_guid[]       = "{d4b2e1c3-8f7a-4d6b-9e51-2b3c4d5e6f74}";
const int    hm_n_reals      = N_REALS;
const int    hm_n_states     = 3;
const int    hm_n_inputs     = 0;
const int    hm_n_outputs    = 4;
const int    hm_n_params     = 4;
const int    hm_n_events     = 0;
const int    hm_n_work       = 1;
const int    hm_vr_rtol      = RTOL;

const double hm_start[N_REALS] = {0.04, 3e7, 1e4, 1e-6, 1.0, 0.0, 0.0, 0, 0, 0, 0};
const char *const hm_names[N_REALS] = {"k1", "k2", "k3", "solver.rtol", "y1", "y2", "y3",
                                       "der(y1)", "der(y2)", "der(y3)", "total"};
const int    hm_states[3]    = {Y1, Y2, Y3};
const int    hm_ders[3]      = {D1, D2, D3};
const double hm_nominal[3]   = {1.0, 1e-4, 1.0};
const int    hm_inputs[1]    = {-1};
const int    hm_outputs[4]   = {Y1, Y2, Y3, TOTAL};
const int    hm_params[4]    = {K1, K2, K3, RTOL};
const double hm_param_min[4] = {0.0, 0.0, 0.0, 1e-12};
const double hm_param_max[4] = {INFINITY, INFINITY, INFINITY, 1e-2};

int hm_eval(hm_ctx *ctx, double t, double *r, const int *modes)
{
    double y1 = r[Y1], y2 = r[Y2], y3 = r[Y3];
    (void)ctx; (void)t; (void)modes;
    r[D1] = -r[K1] * y1 + r[K3] * y2 * y3;
    r[D2] = r[K1] * y1 - r[K3] * y2 * y3 - r[K2] * y2 * y2;
    r[D3] = r[K2] * y2 * y2;
    r[TOTAL] = y1 + y2 + y3;
    return HM_OK;
}

void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z)
{
    (void)modes;
    (void)ctx; (void)t; (void)r; (void)z;
}

/* rows: der(y1..y3), y1, y2, y3, total; columns: y1, y2, y3, time */
int hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J)
{
    double y2 = r[Y2], y3 = r[Y3], k1 = r[K1], k2 = r[K2], k3 = r[K3];
    const double rows[7][4] = {
        {-k1, k3 * y3, k3 * y2, 0},
        {k1, -k3 * y3 - 2 * k2 * y2, -k3 * y2, 0},
        {0, 2 * k2 * y2, 0, 0},
        {1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {1, 1, 1, 0},
    };
    int i, j;
    (void)ctx; (void)t; (void)modes;
    for (i = 0; i < 7; i++)
        for (j = 0; j < 4; j++) J[i * 4 + j] = rows[i][j];
    return HM_OK;
}

double hm_next_time_event(const double *r, double t)
{
    (void)r; (void)t;
    return INFINITY;   /* no time events */
}
