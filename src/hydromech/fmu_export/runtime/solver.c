/* solver.c - the integrator behind fmi2DoStep: Rodas4 with state-event location.
 *
 * Rodas4 (Hairer & Wanner, Solving ODEs II, section IV.7, code rodas.f) is a 6-stage
 * Rosenbrock method of order 4 with an embedded order-3 solution; it is L-stable and stiffly
 * accurate, so it damps the fast modes of stiff hydraulics (oil compressibility against small
 * volumes) instead of resolving them.  Each stage solves a linear system with the same matrix
 * E = I/(gamma h) - df/dx, built from the analytic Jacobian of hm_jacobian; there is no Newton
 * iteration to fail.
 *
 * Between events the modes are frozen, so the right-hand side is smooth over a step.  After
 * every accepted step the event indicators are evaluated at the new point; if one disagrees
 * with its mode, the earliest sign change is located on the cubic Hermite interpolant of the
 * step, the state is moved to just after it, the modes are updated, and the integration restarts
 * from there.
 *
 * Real-time mode (solver.fixed_step = hf > 0): a communication step of size H takes
 * n = ceil(H / hf) equal Rodas4 steps of H / n, with no error test and no rejection by it: each
 * step costs one Jacobian, one LU and six right-hand sides (Newton iterations exist only in the
 * model's implicit blocks, bounded there).  Events are still handled: a time event inside a
 * fixed step ends a (shorter) step on it exactly; a state event is located on the step's
 * interpolant as above, the modes switch there and the rest of the fixed step is one more
 * step, so the grid is kept.  At most FIXED_MAX_EVENTS such splits per fixed step keep the cost
 * bounded; past them an event is switched at the end of the fixed step (late, by < hf).
 * A step that fails outright (model evaluation, singular matrix, non-finite state, a
 * declared range left; there is no error test to fail) is retried with half its size, at
 * most FIXED_MAX_RETRIES times per fixed step, then the communication step fails.  A fixed step therefore costs at most
 * 1 + FIXED_MAX_EVENTS + FIXED_MAX_RETRIES accepted Rodas4 steps and FIXED_MAX_RETRIES failed
 * ones, plus the root finding of its events.
 * solver.max_step (> 0) caps the adaptive steps. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hm_runtime.h"

#define SAFETY        0.9      /* aim the next step at 90% of the error-optimal one */
#define FAC_SHRINK    0.2      /* a rejected step shrinks at most 5x at once ... */
#define FAC_GROW      6.0      /* ... an accepted one grows at most 6x (as in rodas.f) */
#define FAIL_SHRINK   0.25     /* after a failed evaluation or singular matrix */
#define EVENT_SHRINK  0.5      /* restart after an event with half the step that found it */
#define MAX_STEPS     500000L  /* accepted steps within one fmi2DoStep */
#define MAX_REJECTS   40       /* consecutive rejections before giving up */
#define MAX_EVENTS    10000L   /* events within one fmi2DoStep (Zeno behaviour) */
#define MAX_ROOT_ITER 100
#define H_FLOOR_REL   1e-14    /* smallest step relative to max(1, |t|) */
#define T_TOL_REL     1e-12    /* event time tolerance relative to max(1, |t|) */
#define FIXED_MAX_EVENTS 4     /* located events (state or time) per fixed step, real-time mode */
#define FIXED_MAX_RETRIES 3    /* halvings of a failed step per fixed step, real-time mode */

/* Rodas4 coefficients in the W-transformed form of rodas.f: stage i solves
 *   E k_i = f(t + c_i h, y0 + sum_j A_ij k_j) + sum_j (C_ij / h) k_j + d_i h df/dt.
 * Row 5 is the embedded stage: its argument y0 + sum A_5j k_j + k_5 is the order-3 solution;
 * the order-4 solution adds k_6, which is therefore also the error estimate. */
static const double GAMMA = 0.25;
static const double A[6][5] = {
    {0.0, 0.0, 0.0, 0.0, 0.0},
    {1.544000000000000, 0.0, 0.0, 0.0, 0.0},
    {0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0},
    {3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0},
    {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 0.0},
    {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0},
};
static const double C[6][5] = {
    {0.0, 0.0, 0.0, 0.0, 0.0},
    {-5.668800000000000, 0.0, 0.0, 0.0, 0.0},
    {-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0},
    {-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0},
    {7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160, 0.0},
    {8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136,
     -6.058818238834054},
};
static const double CT[6] = {0.0, 0.386, 0.21, 0.63, 1.0, 1.0};
static const double D[6] = {0.25, -0.1043, 0.1035, -0.03620000000000023, 0.0, 0.0};

static double dmax(double a, double b) { return a > b ? a : b; }
static double dmin(double a, double b) { return a < b ? a : b; }

/* err^(-1/4), the step-size factor of an order-3 error estimate, without pow() */
static double inv_root4(double err) { return 1.0 / sqrt(sqrt(err)); }

/* The iteration matrix's LU, solver-private: hm_lu_factor's partial pivoting on a matrix stored
 * by columns (M[j * n + i] = M_ij), with 1/U_kk kept on the diagonal.  By columns, the
 * elimination and both substitutions run along contiguous memory as independent updates
 * (where solving row by row is one chain of dependent multiply-adds), and the six stage
 * solves of every step multiply where they would divide. */
static int lu_factor_cols(int n, double *restrict M, int *restrict piv)
{
    int i, j, k, p;

    for (k = 0; k < n; k++) {
        double *ck = M + k * n, amax = fabs(ck[k]), d;
        p = k;
        for (i = k + 1; i < n; i++) {
            double a = fabs(ck[i]);
            if (a > amax) { amax = a; p = i; }
        }
        piv[k] = p;
        if (!(amax > 0.0) || !isfinite(amax)) return 1;
        if (p != k) {
            for (j = 0; j < n; j++) {
                double t = M[j * n + k];
                M[j * n + k] = M[j * n + p];
                M[j * n + p] = t;
            }
        }
        d = 1.0 / ck[k];
        ck[k] = d;
        for (i = k + 1; i < n; i++) ck[i] *= d;              /* column k of L */
        for (j = k + 1; j < n; j++) {
            double *cj = M + j * n;
            const double u = cj[k];
            if (u != 0.0)
                for (i = k + 1; i < n; i++) cj[i] -= ck[i] * u;
        }
    }
    return 0;
}

static void lu_solve_cols(int n, const double *restrict M, const int *restrict piv,
                          double *restrict b)
{
    int i, j;

    for (i = 0; i < n; i++) {
        int p = piv[i];
        if (p != i) { double t = b[i]; b[i] = b[p]; b[p] = t; }
    }
    for (j = 0; j < n - 1; j++) {          /* L y = P b, L unit lower */
        const double bj = b[j], *cj = M + j * n;
        if (bj != 0.0)
            for (i = j + 1; i < n; i++) b[i] -= cj[i] * bj;
    }
    for (j = n - 1; j >= 0; j--) {         /* U x = y, 1/U_jj on the diagonal */
        const double *cj = M + j * n, bj = (b[j] *= cj[j]);
        if (bj != 0.0)
            for (i = 0; i < j; i++) b[i] -= cj[i] * bj;
    }
}

int hm_solver_alloc(hm_instance *inst)
{
    hm_solver *s = &inst->sol;
    size_t nx = (size_t)(hm_n_states > 0 ? hm_n_states : 1);
    size_t nz = (size_t)(hm_n_events > 0 ? hm_n_events : 1);

    s->y0 = (double *)calloc(nx, sizeof(double));
    s->f0 = (double *)calloc(nx, sizeof(double));
    s->y1 = (double *)calloc(nx, sizeof(double));
    s->f1 = (double *)calloc(nx, sizeof(double));
    s->k = (double *)calloc(6 * nx, sizeof(double));
    s->ytmp = (double *)calloc(nx, sizeof(double));
    s->ftmp = (double *)calloc(nx, sizeof(double));
    s->ft = (double *)calloc(nx, sizeof(double));
    s->sc = (double *)calloc(nx, sizeof(double));
    s->E = (double *)calloc(nx * nx, sizeof(double));
    s->piv = (int *)calloc(nx, sizeof(int));
    s->LU = (double *)calloc(hm_slu && hm_slu->nnz > 0 ? (size_t)hm_slu->nnz : 1, sizeof(double));
    s->zlo = (double *)calloc(nz, sizeof(double));
    s->zhi = (double *)calloc(nz, sizeof(double));
    s->zmid = (double *)calloc(nz, sizeof(double));
    s->flips = (long *)calloc(nz, sizeof(long));
    s->mode_before = (int *)calloc(nz, sizeof(int));
    s->u0 = (double *)calloc(hm_n_inputs > 0 ? (size_t)hm_n_inputs : 1, sizeof(double));
    s->du = (double *)calloc(hm_n_inputs > 0 ? (size_t)hm_n_inputs : 1, sizeof(double));
    if (!s->u0 || !s->du || !s->y0 || !s->f0 || !s->y1 || !s->f1 || !s->k || !s->ytmp || !s->ftmp || !s->ft
        || !s->sc || !s->E || !s->piv || !s->LU || !s->zlo || !s->zhi || !s->zmid || !s->flips
        || !s->mode_before)
        return HM_FAIL;
    return HM_OK;
}

void hm_solver_free(hm_instance *inst)
{
    hm_solver *s = &inst->sol;
    free(s->u0); free(s->du);
    free(s->y0); free(s->f0); free(s->y1); free(s->f1); free(s->k);
    free(s->ytmp); free(s->ftmp); free(s->ft); free(s->sc); free(s->E); free(s->piv); free(s->LU);
    free(s->zlo); free(s->zhi); free(s->zmid); free(s->flips); free(s->mode_before);
}

static const char *state_name(int i)
{
    int vr = hm_states[i];
    return (vr >= 0 && vr < hm_n_reals && hm_names[vr]) ? hm_names[vr] : "?";
}

/* The inputs at time t of the current step, interpolated to first order from the values and
 * derivatives at its start (hm_solver.u0, du; held when no derivative was set). */
static void put_inputs(hm_instance *inst, double t)
{
    const hm_solver *s = &inst->sol;
    int j;
    for (j = 0; j < hm_n_inputs; j++) inst->r[hm_inputs[j]] = s->u0[j] + s->du[j] * (t - s->tu);
}

/* The state y and the inputs at time t into r[]. */
static void put_state(hm_instance *inst, double t, const double *y)
{
    int i;
    for (i = 0; i < hm_n_states; i++) inst->r[hm_states[i]] = y[i];
    put_inputs(inst, t);
    inst->dirty = 1;
}

/* f = dx/dt at (t, y) with the frozen modes; leaves r[] evaluated there.  The integrator's
 * inner loop calls hm_eval directly: it checks the derivatives itself, the states are checked
 * after every step and everything at the communication point, so hm_evaluate's checks would
 * only repeat them.  When hm_eval fails, hm_evaluate repeats the evaluation for its message. */
static int rhs(hm_instance *inst, double t, const double *y, double *f)
{
    int i;
    put_state(inst, t, y);
    inst->ctx.msg[0] = '\0';
    inst->stats.evals++;
    if (hm_eval(&inst->ctx, t, inst->r, inst->modes) != HM_OK) {
        (void)hm_evaluate(inst, t, 0);
        return HM_FAIL;
    }
    inst->dirty = 0;
    for (i = 0; i < hm_n_states; i++) f[i] = inst->r[hm_ders[i]];
    return HM_OK;
}

/* df/dx (left in inst->jac) and df/dt (copied to sol.ft) at the point r[] was evaluated at. */
static int jacobian(hm_instance *inst, double t)
{
    int nx = hm_n_states, ncol = hm_n_states + hm_n_inputs + 1;
    int i, j;

    inst->stats.jacobians++;
    inst->ctx.msg[0] = '\0';
    if (hm_jacobian(&inst->ctx, t, inst->r, inst->modes, inst->jac) != HM_OK) {
        hm_set_err(inst, "Jacobian evaluation failed at t = %.17g s: %s", t,
                   inst->ctx.msg[0] ? inst->ctx.msg : "(no reason given)");
        return HM_FAIL;
    }
    if (hm_slu) {
        /* the model's sparse LU lists the entries of df/dx that can be nonzero (the rest are
         * zeros hm_jacobian wrote): only those need checking */
        for (j = 0; j < hm_slu->n_jac; j++) {
            const int e = hm_slu->jac_index[j];
            if (!isfinite(inst->jac[e])) {
                hm_set_err(inst, "non-finite Jacobian entry d der(%s)/d %s = %g at t = %.17g s",
                           state_name(e / ncol), state_name(e % ncol), inst->jac[e], t);
                return HM_FAIL;
            }
        }
    }
    for (i = 0; i < nx; i++) {
        for (j = 0; j < (hm_slu ? 0 : nx); j++) {
            if (!isfinite(inst->jac[i * ncol + j])) {
                hm_set_err(inst, "non-finite Jacobian entry d der(%s)/d %s = %g at t = %.17g s",
                           state_name(i), state_name(j), inst->jac[i * ncol + j], t);
                return HM_FAIL;
            }
        }
        inst->sol.ft[i] = inst->jac[i * ncol + nx + hm_n_inputs];
        /* interpolated inputs move with time too: d f/d t + d f/d u du */
        for (j = 0; j < hm_n_inputs; j++) inst->sol.ft[i] += inst->jac[i * ncol + nx + j] * inst->sol.du[j];
        if (!isfinite(inst->sol.ft[i])) {
            hm_set_err(inst, "non-finite Jacobian entry d der(%s)/dt = %g at t = %.17g s",
                       state_name(i), inst->sol.ft[i], t);
            return HM_FAIL;
        }
    }
    return HM_OK;
}

/* One Rodas4 step of size h from (t, y0) using f0 and the Jacobian at that point.  On HM_OK,
 * y1 holds the new state and *err the RMS of the error weighted by
 * sc_i = atol_i + rtol max(|y0_i|, |y1_i|), atol_i = rtol nominal_i; *worst is the state with the
 * largest weighted error.  HM_FAIL (evaluation failed, singular matrix, non-finite result) means
 * the step must be retried smaller. */
static int rodas_step(hm_instance *inst, double t, double h, double rtol, double *err, int *worst)
{
    hm_solver *s = &inst->sol;
    int nx = hm_n_states, ncol = hm_n_states + hm_n_inputs + 1;
    double fac = 1.0 / (h * GAMMA), sum = 0.0, wmax = -1.0;
    double *k6 = s->k + 5 * nx;
    int i, j, m;

    /* The model's sparse LU when it has one (static pivots, hm_model.h); when one of its
     * pivots fails the threshold test, or without one, the dense LU with partial pivoting. */
    s->lu_sparse = hm_slu && hm_slu->factor(inst->jac, fac, s->LU) == 0;
    if (hm_slu) {
        if (s->lu_sparse) s->n_lu_sparse++;
        else s->n_lu_fallback++;
    }
    if (!s->lu_sparse) {
        for (i = 0; i < nx; i++) {             /* E by columns (lu_factor_cols) */
            for (j = 0; j < nx; j++) s->E[j * nx + i] = -inst->jac[i * ncol + j];
            s->E[i * nx + i] += fac;
        }
        if (lu_factor_cols(nx, s->E, s->piv) != 0) {
            hm_set_err(inst, "the iteration matrix I/(gamma h) - df/dx is singular at t = %.17g s "
                       "with h = %g s", t, h);
            return HM_FAIL;
        }
    }
    for (i = 0; i < 6; i++) {
        double *ki = s->k + i * nx;
        if (i == 0) {
            memcpy(ki, s->f0, (size_t)nx * sizeof(double));
        } else {
            for (m = 0; m < nx; m++) {
                double y = s->y0[m];
                for (j = 0; j < i; j++) y += A[i][j] * s->k[j * nx + m];
                s->ytmp[m] = y;
            }
            if (rhs(inst, t + CT[i] * h, s->ytmp, s->ftmp) != HM_OK) return HM_FAIL;
            for (m = 0; m < nx; m++) {
                double v = s->ftmp[m];
                for (j = 0; j < i; j++) v += (C[i][j] / h) * s->k[j * nx + m];
                ki[m] = v;
            }
        }
        if (D[i] != 0.0)
            for (m = 0; m < nx; m++) ki[m] += h * D[i] * s->ft[m];
        if (s->lu_sparse) hm_slu->solve(s->LU, ki);
        else lu_solve_cols(nx, s->E, s->piv, ki);
    }
    *worst = 0;
    for (m = 0; m < nx; m++) {
        double e;
        s->y1[m] = s->ytmp[m] + k6[m];      /* ytmp is the argument of the last stage */
        s->sc[m] = rtol * hm_nominal[m] + rtol * dmax(fabs(s->y0[m]), fabs(s->y1[m]));
        e = k6[m] / s->sc[m];
        sum += e * e;
        if (!isfinite(s->y1[m]) || !isfinite(e)) {
            *worst = m;
            hm_set_err(inst, "non-finite state %s = %g after a step from t = %.17g s with h = %g s",
                       state_name(m), s->y1[m], t, h);
            return HM_FAIL;
        }
        if (fabs(e) > wmax) { wmax = fabs(e); *worst = m; }
    }
    *err = sqrt(sum / nx);
    return HM_OK;
}

static double wrms(const double *v, const double *sc, int n)
{
    double sum = 0.0;
    int i;
    for (i = 0; i < n; i++) sum += (v[i] / sc[i]) * (v[i] / sc[i]);
    return sqrt(sum / n);
}

/* First step size [s] (Hairer, Norsett & Wanner, Solving ODEs I, II.4): a step such that an
 * explicit Euler step would change y by ~1% of its scale, refined by an estimate of the second
 * derivative; the error controller corrects it within a few steps.  Overwrites r[]. */
static double initial_step(hm_instance *inst, double t, double span, double rtol)
{
    hm_solver *s = &inst->sol;
    int nx = hm_n_states, i;
    double d0, d1, d2, h0, h1;

    if (!(span > 0.0)) return 0.0;   /* nothing to step over; the next call estimates again */
    for (i = 0; i < nx; i++) s->sc[i] = rtol * hm_nominal[i] + rtol * fabs(s->y0[i]);
    d0 = wrms(s->y0, s->sc, nx);
    d1 = wrms(s->f0, s->sc, nx);
    h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = dmin(h0, span);
    for (i = 0; i < nx; i++) s->ytmp[i] = s->y0[i] + h0 * s->f0[i];
    if (rhs(inst, t + h0, s->ytmp, s->ftmp) != HM_OK) return 0.1 * h0;
    for (i = 0; i < nx; i++) s->ftmp[i] -= s->f0[i];
    d2 = wrms(s->ftmp, s->sc, nx) / h0;
    if (!isfinite(d2)) return 0.1 * h0;
    if (dmax(d1, d2) <= 1e-15) h1 = dmax(1e-6, 1e-3 * h0);
    else h1 = pow(0.01 / dmax(d1, d2), 1.0 / 5.0);   /* 1/(order + 1) */
    return dmin(dmin(100.0 * h0, h1), span);
}

/* Cubic Hermite interpolant of the step (t0, y0, f0) -> (t0 + h, y1, f1) at time t. */
static void interpolate(const hm_solver *s, int nx, double t0, double h, double t, double *out)
{
    double th = (t - t0) / h, th2 = th * th, th3 = th2 * th;
    double h00 = 2 * th3 - 3 * th2 + 1, h10 = th3 - 2 * th2 + th;
    double h01 = -2 * th3 + 3 * th2, h11 = th3 - th2;
    int i;
    for (i = 0; i < nx; i++)
        out[i] = h00 * s->y0[i] + h10 * h * s->f0[i] + h01 * s->y1[i] + h11 * h * s->f1[i];
}

/* Event indicators at time t inside the step, on the interpolant, with the old modes. */
static int indicators_at(hm_instance *inst, double t0, double h, double t, double *z)
{
    interpolate(&inst->sol, hm_n_states, t0, h, t, inst->sol.ytmp);
    put_state(inst, t, inst->sol.ytmp);
    if (hm_evaluate(inst, t, 0) != HM_OK) return HM_FAIL;
    hm_event_indicators(&inst->ctx, t, inst->r, inst->modes, z);
    return HM_OK;
}

static int changed_any(const hm_instance *inst, const double *z)
{
    int i;
    for (i = 0; i < hm_n_events; i++)
        if ((z[i] >= 0.0 ? 1 : -1) != inst->modes[i]) return 1;
    return 0;
}

/* Locate the earliest sign change of the indicators in (t0, t0 + h]: sol.zlo holds them at t0
 * (agreeing with the modes), sol.zhi at t0 + h (at least one disagreeing).  Illinois-modified
 * regula falsi on the bracket [tlo, thi], as in CVODE's root finder: the estimate is the
 * earliest secant root among the indicators that changed; when the same end moves twice in a
 * row the stale end's value is weighted down so the bracket keeps shrinking from both sides.
 * Returns in *t_event the right end of the final bracket, a point just after the root. */
static int locate_event(hm_instance *inst, double t0, double h, double *t_event)
{
    hm_solver *s = &inst->sol;
    int nz = hm_n_events, i, iter, side = 0, side_prev = 0;
    double tlo = t0, thi = t0 + h, alpha = 1.0;
    double ttol = T_TOL_REL * dmax(1.0, fabs(thi));

    for (iter = 0; iter < MAX_ROOT_ITER && thi - tlo > ttol; iter++) {
        double tmid = thi;
        for (i = 0; i < nz; i++) {
            if ((s->zhi[i] >= 0.0 ? 1 : -1) != inst->modes[i]) {
                double tr = thi - (thi - tlo) * s->zhi[i] / (s->zhi[i] - alpha * s->zlo[i]);
                if (tr < tmid) tmid = tr;
            }
        }
        /* Keep the trial point inside the bracket so that it shrinks by at least ttol/2. */
        if (tmid - tlo < 0.5 * ttol) tmid = tlo + 0.5 * ttol;
        if (thi - tmid < 0.5 * ttol) tmid = thi - 0.5 * ttol;
        if (indicators_at(inst, t0, h, tmid, s->zmid) != HM_OK) return HM_FAIL;
        if (changed_any(inst, s->zmid)) {
            thi = tmid;
            memcpy(s->zhi, s->zmid, (size_t)nz * sizeof(double));
            side = 1;
        } else {
            tlo = tmid;
            memcpy(s->zlo, s->zmid, (size_t)nz * sizeof(double));
            side = 2;
        }
        if (side == side_prev) alpha = (side == 1) ? 0.5 * alpha : 2.0 * alpha;
        else alpha = 1.0;
        side_prev = side;
    }
    if (thi - tlo > ttol)
        hm_log(inst, fmi2OK, HM_LOG_EVENTS, "event near t = %.17g s located only to %g s",
               thi, thi - tlo);
    *t_event = thi;
    return HM_OK;
}

/* The state with the largest rate relative to its scale, |f_i| / (nominal_i + |y_i|), at the
 * start of the current step: the one a failing integration is chasing. */
static int fastest_state(const hm_solver *s, int nx)
{
    int i, best = 0;
    double rmax = -1.0;
    for (i = 0; i < nx; i++) {
        double rate = fabs(s->f0[i]) / (hm_nominal[i] + fabs(s->y0[i]));
        if (rate > rmax) { rmax = rate; best = i; }
    }
    return best;
}

/* hm_update_modes, counting the mode changes of each indicator (hm_get_event_counts). */
static int update_modes(hm_instance *inst, double t, int *changed)
{
    hm_solver *s = &inst->sol;
    int i, rc;

    if (hm_n_events > 0) memcpy(s->mode_before, inst->modes, (size_t)hm_n_events * sizeof(int));
    rc = hm_update_modes(inst, t, changed);
    if (rc == HM_OK && *changed)
        for (i = 0; i < hm_n_events; i++)
            if (inst->modes[i] != s->mode_before[i]) s->flips[i]++;
    return rc;
}

/* On failure: put r[] back to the last accepted point so that getters show a consistent state at
 * the last successful time, and keep the reason in inst->err. */
static int fail_at(hm_instance *inst, double t, const char *why)
{
    char msg[sizeof inst->err];
    snprintf(msg, sizeof msg, "%s", why);
    put_state(inst, t, inst->sol.y0);
    (void)hm_evaluate(inst, t, 0);
    inst->time = t;
    memcpy(inst->err, msg, sizeof msg);
    hm_log(inst, fmi2OK, HM_LOG_SOLVER, "integrator gave up at t = %.17g s: %s", t, msg);
    return HM_FAIL;
}

/* The modes switched at t_switch (the event counted); a failure gives up at t_fail, the last
 * accepted point. */
static int switch_modes(hm_instance *inst, double t_switch, double t_fail)
{
    int changed = 0;

    if (update_modes(inst, t_switch, &changed) != HM_OK) return fail_at(inst, t_fail, inst->err);
    if (changed) inst->stats.events++;
    return HM_OK;
}

/* End of a successful integration at t (t_end within round-off): r[] evaluated exactly at
 * t_end and fully checked, the instance's time t_end. */
static int land(hm_instance *inst, double t, double t_end)
{
    char tmp[sizeof inst->err];
    put_state(inst, t_end, inst->sol.y0);
    if (hm_evaluate(inst, t_end, 1) != HM_OK) {
        snprintf(tmp, sizeof tmp, "%s", inst->err);
        return fail_at(inst, t, tmp);
    }
    inst->time = t_end;
    return HM_OK;
}

/* After an event at t (r[] evaluated there with the new modes): restart from it. */
static void restart_at(hm_instance *inst, double t)
{
    hm_solver *s = &inst->sol;
    int i;
    for (i = 0; i < hm_n_states; i++) {
        s->y0[i] = inst->r[hm_states[i]];
        s->f0[i] = inst->r[hm_ders[i]];
    }
    if (hm_n_events > 0) hm_event_indicators(&inst->ctx, t, inst->r, inst->modes, s->zlo);
}

/* The real-time mode (see the top of this file): from inst->time, where y0, f0, zlo and the
 * Jacobian are those of the start point, to t_end in ceil((t_end - t) / hf) equal steps. */
static int fixed_integrate(hm_instance *inst, double t_end, double hf, double rtol)
{
    hm_solver *s = &inst->sol;
    int nz = hm_n_events, need_jac = 0, worst = 0;
    double t0 = inst->time, t = t0, err = 0.0, *swap;
    double span = t_end - t0, hs;
    long n = (long)ceil(span / hf - 1e-9), k;
    char tmp[sizeof inst->err];

    if (n < 1) n = 1;
    hs = span / (double)n;
    for (k = 1; k <= n; k++) {
        double tk = (k == n) ? t_end : t0 + (double)k * hs;   /* the grid point */
        double floor_k = H_FLOOR_REL * dmax(1.0, fabs(tk));
        int splits = 0, retries = 0;

        while (tk - t > floor_k) {
            double target = tk, t_te = hm_next_time_event(inst->r, t), t_event;
            int at_time_event = 0;

            if (splits < FIXED_MAX_EVENTS && t_te <= tk) {
                if (t_te - t <= H_FLOOR_REL * dmax(1.0, fabs(t))) {
                    /* a time event within round-off of t: switch the modes, state unchanged */
                    t = t_te;
                    put_state(inst, t, s->y0);
                    if (switch_modes(inst, t, t) != HM_OK) return HM_FAIL;
                    restart_at(inst, t);
                    need_jac = 1;
                    splits++;
                    continue;
                }
                target = t_te;
                at_time_event = 1;
            }
            if (need_jac) {
                /* r[] is evaluated at (t, y0): after a step or an event */
                if (jacobian(inst, t) != HM_OK) return fail_at(inst, t, inst->err);
                need_jac = 0;
            }
            /* no error test; a step that fails outright (a model evaluation, a singular
             * matrix, a non-finite state, a declared range left) is tried again with half
             * the size, at most FIXED_MAX_RETRIES times per fixed step, the rest of it
             * stepped next */
            while (rodas_step(inst, t, target - t, rtol, &err, &worst) != HM_OK
                   || rhs(inst, target, s->y1, s->f1) != HM_OK
                   || hm_check_bounds(inst, target) != HM_OK) {
                if (retries >= FIXED_MAX_RETRIES) {
                    snprintf(tmp, sizeof tmp, "fixed step from t = %.17g s to %.17g s failed "
                             "after %d halvings (real-time mode, solver.fixed_step = %g s): "
                             "%.700s", t, target, FIXED_MAX_RETRIES, hf, inst->err);
                    return fail_at(inst, t, tmp);
                }
                retries++;
                inst->stats.rejected++;
                hm_log(inst, fmi2OK, HM_LOG_SOLVER, "fixed step from t = %.17g s halved to "
                       "%g s: %s", t, 0.5 * (target - t), inst->err);
                target = t + 0.5 * (target - t);
                at_time_event = 0;
            }
            inst->stats.steps++;
            need_jac = 1;
            if (at_time_event) {
                /* landed on the time event: the modes switch here, exactly */
                splits++;
                if (switch_modes(inst, target, t) != HM_OK) return HM_FAIL;
                hm_log(inst, fmi2OK, HM_LOG_EVENTS, "time event at t = %.17g s", target);
                t = target;
                restart_at(inst, t);
                continue;
            }
            if (nz > 0) hm_event_indicators(&inst->ctx, target, inst->r, inst->modes, s->zhi);
            if (nz > 0 && changed_any(inst, s->zhi) && splits < FIXED_MAX_EVENTS) {
                /* a state event inside the step: located, switched, the rest stepped next */
                splits++;
                if (locate_event(inst, t, target - t, &t_event) != HM_OK)
                    return fail_at(inst, t, inst->err);
                interpolate(s, hm_n_states, t, target - t, t_event, s->ytmp);
                put_state(inst, t_event, s->ytmp);
                if (switch_modes(inst, t_event, t) != HM_OK) return HM_FAIL;
                hm_log(inst, fmi2OK, HM_LOG_EVENTS, "state event at t = %.17g s", t_event);
                t = t_event;
                restart_at(inst, t);
                continue;
            }
            t = target;
            swap = s->y0; s->y0 = s->y1; s->y1 = swap;
            swap = s->f0; s->f0 = s->f1; s->f1 = swap;
            if (nz > 0 && changed_any(inst, s->zhi)) {
                /* more events in this fixed step than FIXED_MAX_EVENTS: switched late, at its
                 * end (r[] is evaluated at (t, y0) by rhs above) */
                if (switch_modes(inst, t, t) != HM_OK) return HM_FAIL;
                hm_log(inst, fmi2OK, HM_LOG_EVENTS, "event switched at the end of the fixed "
                       "step, t = %.17g s (more than %d in it)", t, FIXED_MAX_EVENTS);
                restart_at(inst, t);
            } else if (nz > 0) {
                memcpy(s->zlo, s->zhi, (size_t)nz * sizeof(double));
            }
        }
        t = tk;
    }
    return land(inst, t, t_end);
}

int hm_solver_integrate(hm_instance *inst, double t_end)
{
    hm_solver *s = &inst->sol;
    int nx = hm_n_states, nz = hm_n_events;
    double t = inst->time, t_start = inst->time, rtol = hm_rtol(inst), h, err = 0.0;
    double h_carry, h_max = 0.0, h_fixed = 0.0;
    long steps = 0, events = 0;
    int rejects = 0, worst = 0, changed, need_jac = 1, i;
    char why[sizeof inst->err], tmp[sizeof inst->err];

    /* The inputs as set for the communication point, the origin of their interpolation. */
    s->tu = t;
    for (i = 0; i < hm_n_inputs; i++) s->u0[i] = inst->r[hm_inputs[i]];
    /* The start point: inputs or tunable parameters may have changed since the last step, which
     * may flip indicators - an event at the communication point. */
    if (hm_evaluate(inst, t, 1) != HM_OK) return HM_FAIL;
    hm_event_indicators(&inst->ctx, t, inst->r, inst->modes, inst->z);
    if (nz > 0 && hm_mode_mismatch(inst, inst->z) >= 0) {
        if (update_modes(inst, t, &changed) != HM_OK) return HM_FAIL;
        if (changed) inst->stats.events++;
    }
    if (nx == 0) {   /* nothing to integrate: the model is algebraic in time */
        put_inputs(inst, t_end);
        if (hm_evaluate(inst, t_end, 1) != HM_OK) return HM_FAIL;
        if (update_modes(inst, t_end, &changed) != HM_OK) return HM_FAIL;
        if (changed) inst->stats.events++;
        inst->time = t_end;
        return HM_OK;
    }
    for (i = 0; i < nx; i++) {
        s->y0[i] = inst->r[hm_states[i]];
        s->f0[i] = inst->r[hm_ders[i]];
    }
    if (nz > 0) hm_event_indicators(&inst->ctx, t, inst->r, inst->modes, s->zlo);
    if (jacobian(inst, t) != HM_OK) return fail_at(inst, t, inst->err);
    need_jac = 0;
    if (hm_solver_settings(inst, &h_max, &h_fixed, tmp, sizeof tmp) != HM_OK)
        return fail_at(inst, t, tmp);   /* fmi2DoStep checked them: only a direct caller */
    if (h_fixed > 0.0) return fixed_integrate(inst, t_end, h_fixed, rtol);
    h = s->h;
    if (!(h > 0.0) || !isfinite(h)) h = initial_step(inst, t, t_end - t, rtol);
    h_carry = h;
    why[0] = '\0';

    for (;;) {
        double remaining = t_end - t, h_natural, t1;
        double t_time_event = hm_next_time_event(inst->r, t);
        int last = 0, at_time_event = 0;

        if (remaining <= H_FLOOR_REL * dmax(1.0, fabs(t_end))) break;   /* landed */
        if (steps >= MAX_STEPS) {
            snprintf(tmp, sizeof tmp, "more than %ld steps between t = %.17g s and %.17g s "
                     "(stuck at t = %.17g s with h = %g s)", MAX_STEPS, t_start, t_end, t, h);
            return fail_at(inst, t, tmp);
        }
        if (t_time_event <= t_end && t_time_event - t <= H_FLOOR_REL * dmax(1.0, fabs(t))) {
            /* a time event within round-off of t (no step could land on it): switch the
             * modes at it, the state unchanged */
            t = t_time_event;
            put_state(inst, t, s->y0);
            if (switch_modes(inst, t, t) != HM_OK) return HM_FAIL;
            for (i = 0; i < nx; i++) s->f0[i] = inst->r[hm_ders[i]];
            if (nz > 0) hm_event_indicators(&inst->ctx, t, inst->r, inst->modes, s->zlo);
            need_jac = 1;
            continue;
        }
        if (need_jac) {
            /* r[] is evaluated at (t, y0) here: after an accepted step or an event restart. */
            if (jacobian(inst, t) != HM_OK) return fail_at(inst, t, inst->err);
            need_jac = 0;
        }
        if (h_max > 0.0 && h > h_max) h = h_max;   /* solver.max_step */
        h_natural = h;
        if (t + 1.01 * h >= t_end) { h = remaining; last = 1; }   /* land exactly on t_end */
        /* ... or on a time event before it, known in advance (hm_next_time_event) */
        if (t_time_event <= t_end && t + 1.01 * h >= t_time_event) {
            h = t_time_event - t;
            last = 0;
            at_time_event = 1;
        }
        if (h < H_FLOOR_REL * dmax(1.0, fabs(t))) {
            /* name a state even when no step was rejected (the steps then shrank while being
             * accepted, as they do towards a singularity): the one changing fastest */
            int fast = fastest_state(s, nx);
            snprintf(tmp, sizeof tmp, "step size %g s at t = %.17g s fell below the floor; "
                     "fastest-changing state %s = %g (rate %g /s); last rejection: %s", h, t,
                     state_name(fast), s->y0[fast], s->f0[fast],
                     why[0] ? why : "none, the accepted steps shrank (a singularity ahead?)");
            return fail_at(inst, t, tmp);
        }

        if (rodas_step(inst, t, h, rtol, &err, &worst) != HM_OK) {
            snprintf(why, sizeof why, "%s", inst->err);
            h *= FAIL_SHRINK;
        } else if (err > 1.0) {
            snprintf(why, sizeof why, "error test failed with h = %g s: weighted error %.3g, "
                     "largest in state %s", h, err, state_name(worst));
            h *= dmax(FAC_SHRINK, SAFETY * inv_root4(err));
        } else {
            t1 = last ? t_end : (at_time_event ? t_time_event : t + h);
            if (rhs(inst, t1, s->y1, s->f1) == HM_OK) {
                double fac = dmin(FAC_GROW, dmax(FAC_SHRINK, SAFETY * inv_root4(dmax(err, 1e-10))));
                double h_new = h * (rejects > 0 ? dmin(fac, 1.0) : fac);
                double t_event, *swap;

                /* a declared range left (hm_runtime.h): no step may be accepted beyond it */
                if (hm_check_bounds(inst, t1) != HM_OK) return fail_at(inst, t, inst->err);
                steps++;
                inst->stats.steps++;
                rejects = 0;
                if (at_time_event) {
                    /* landed on the time event: the modes switch here, exactly */
                    if (++events > MAX_EVENTS) {
                        snprintf(tmp, sizeof tmp, "more than %ld events between t = %.17g s and "
                                 "%.17g s (Zeno behaviour?)", MAX_EVENTS, t_start, t_end);
                        return fail_at(inst, t, tmp);
                    }
                    if (switch_modes(inst, t1, t) != HM_OK) return HM_FAIL;
                    hm_log(inst, fmi2OK, HM_LOG_EVENTS, "time event at t = %.17g s", t1);
                    t = t1;
                    for (i = 0; i < nx; i++) {
                        s->y0[i] = inst->r[hm_states[i]];
                        s->f0[i] = inst->r[hm_ders[i]];
                    }
                    if (nz > 0) hm_event_indicators(&inst->ctx, t, inst->r, inst->modes, s->zlo);
                    need_jac = 1;
                    h = h_natural;          /* a time event says nothing about the step size */
                    h_carry = h;
                    continue;
                }
                if (nz > 0) hm_event_indicators(&inst->ctx, t1, inst->r, inst->modes, s->zhi);
                if (nz > 0 && changed_any(inst, s->zhi)) {
                    if (++events > MAX_EVENTS) {
                        snprintf(tmp, sizeof tmp, "more than %ld events between t = %.17g s and "
                                 "%.17g s (Zeno behaviour?)", MAX_EVENTS, t_start, t_end);
                        return fail_at(inst, t, tmp);
                    }
                    if (locate_event(inst, t, h, &t_event) != HM_OK)
                        return fail_at(inst, t, inst->err);
                    interpolate(s, nx, t, h, t_event, s->ytmp);
                    put_state(inst, t_event, s->ytmp);
                    if (switch_modes(inst, t_event, t) != HM_OK) return HM_FAIL;
                    hm_log(inst, fmi2OK, HM_LOG_EVENTS, "state event at t = %.17g s", t_event);
                    t = t_event;
                    for (i = 0; i < nx; i++) {
                        s->y0[i] = inst->r[hm_states[i]];
                        s->f0[i] = inst->r[hm_ders[i]];
                    }
                    hm_event_indicators(&inst->ctx, t, inst->r, inst->modes, s->zlo);
                    need_jac = 1;
                    h = EVENT_SHRINK * h;
                    h_carry = h;
                    continue;
                }
                t = t1;
                swap = s->y0; s->y0 = s->y1; s->y1 = swap;
                swap = s->f0; s->f0 = s->f1; s->f1 = swap;
                if (nz > 0) memcpy(s->zlo, s->zhi, (size_t)nz * sizeof(double));
                need_jac = 1;
                /* A step cut short to land on t_end says nothing about the natural step size:
                 * carry the larger one into the next communication interval. */
                h_carry = last ? dmax(h_new, h_natural) : h_new;
                h = h_new;
                continue;
            }
            snprintf(why, sizeof why, "%s", inst->err);
            h *= FAIL_SHRINK;
        }
        /* rejected */
        inst->stats.rejected++;
        if (++rejects > MAX_REJECTS) {
            snprintf(tmp, sizeof tmp, "%d consecutive step rejections at t = %.17g s (h = %g s); "
                     "last: %s", MAX_REJECTS, t, h, why);
            return fail_at(inst, t, tmp);
        }
    }
    /* A communication step too short to take any step (a master landing on an event time)
     * says nothing about the step size; its span-limited estimate must not be carried into
     * the next interval, where it would start below the floor. */
    if (steps > 0) s->h = h_carry;
    /* Leave r[] evaluated exactly at t_end (t may differ from it by round-off) and fully checked. */
    return land(inst, t, t_end);
}
