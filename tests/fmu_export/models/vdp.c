/* Van der Pol oscillator in Hairer & Wanner's scaled form (VDPOL, Solving ODEs II, IV.10):
 *   der(x) = y,   eps der(y) = (1 - x^2) y - x
 * eps = 1/mu^2 = 1e-6 is mu = 1000 with time scaled by mu: slow drifts along the manifold
 * (1 - x^2) y = x alternate with jumps where |y| reaches ~1e6 - very stiff.
 * Parameters: eps [-], solver.rtol [-]; states x, y (outputs). No inputs, no events. */
#include <math.h>
#include "hm_model.h"

enum { EPS, RTOL, X, Y, DER_X, DER_Y, N_REALS };

const char   hm_model_name[] = "VanDerPol";
const char   hm_guid[]       = "{c3a1f0d2-7e6b-4c59-8d40-1a2b3c4d5e63}";
const int    hm_n_reals      = N_REALS;
const int    hm_n_states     = 2;
const int    hm_n_inputs     = 0;
const int    hm_n_outputs    = 2;
const int    hm_n_params     = 2;
const int    hm_n_events     = 0;
const int    hm_n_work       = 1;
const int    hm_vr_rtol      = RTOL;

const double hm_start[N_REALS] = {1e-6, 1e-6, 2.0, -0.66, 0.0, 0.0};
const char *const hm_names[N_REALS] = {"eps", "solver.rtol", "x", "y", "der(x)", "der(y)"};
const int    hm_states[2]    = {X, Y};
const int    hm_ders[2]      = {DER_X, DER_Y};
const double hm_nominal[2]   = {1.0, 1.0};
const int    hm_inputs[1]    = {-1};
const int    hm_outputs[2]   = {X, Y};
const int    hm_params[2]    = {EPS, RTOL};
const double hm_param_min[2] = {1e-300, 1e-12};
const double hm_param_max[2] = {INFINITY, 1e-2};

int hm_eval(hm_ctx *ctx, double t, double *r, const int *modes)
{
    (void)ctx; (void)t; (void)modes;
    r[DER_X] = r[Y];
    r[DER_Y] = ((1.0 - r[X] * r[X]) * r[Y] - r[X]) / r[EPS];
    return HM_OK;
}

void hm_event_indicators(hm_ctx *ctx, double t, const double *r, const int *modes, double *z)
{
    (void)modes;
    (void)ctx; (void)t; (void)r; (void)z;
}

/* rows: der(x), der(y), x, y; columns: x, y, time */
int hm_jacobian(hm_ctx *ctx, double t, const double *r, const int *modes, double *J)
{
    double x = r[X], y = r[Y], mu = 1.0 / r[EPS];
    (void)ctx; (void)t; (void)modes;
    J[0] = 0.0;                       J[1] = 1.0;                    J[2] = 0.0;
    J[3] = mu * (-2.0 * x * y - 1.0); J[4] = mu * (1.0 - x * x);      J[5] = 0.0;
    J[6] = 1.0;                       J[7] = 0.0;                    J[8] = 0.0;
    J[9] = 0.0;                       J[10] = 1.0;                   J[11] = 0.0;
    return HM_OK;
}

double hm_next_time_event(const double *r, double t)
{
    (void)r; (void)t;
    return INFINITY;   /* no time events */
}
