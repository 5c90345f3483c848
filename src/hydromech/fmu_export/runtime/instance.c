/* instance.c - one FMU instance: allocation, logging, checked model evaluation and the event
 * iteration that makes the frozen modes consistent with the event indicators. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hm_runtime.h"

#if defined(_WIN32)
#if !defined(_WIN32_WINNT) || _WIN32_WINNT < 0x0600
#undef _WIN32_WINNT
#define _WIN32_WINNT 0x0600      /* slim reader/writer locks: Windows Vista and later */
#endif
#include <windows.h>
static SRWLOCK live_lock = SRWLOCK_INIT;
static void live_acquire(void) { AcquireSRWLockExclusive(&live_lock); }
static void live_release(void) { ReleaseSRWLockExclusive(&live_lock); }
#else
#include <pthread.h>
static pthread_mutex_t live_lock = PTHREAD_MUTEX_INITIALIZER;
static void live_acquire(void) { pthread_mutex_lock(&live_lock); }
static void live_release(void) { pthread_mutex_unlock(&live_lock); }
#endif

/* The registry (see hm_runtime.h): a small unordered array; a process holds a handful of
 * instances and states, so a linear search costs less than the function call around it. */
typedef struct { void *p; int kind; const void *owner; } hm_live;
static hm_live *live;
static size_t n_live, cap_live;

int hm_live_add(void *p, int kind, void *owner)
{
    int rc = HM_OK;
    live_acquire();
    if (n_live == cap_live) {
        size_t cap = cap_live ? 2 * cap_live : 16;
        hm_live *grown = (hm_live *)realloc(live, cap * sizeof(hm_live));
        if (grown) { live = grown; cap_live = cap; }
    }
    if (n_live < cap_live) {
        live[n_live].p = p;
        live[n_live].kind = kind;
        live[n_live].owner = owner;
        n_live++;
    } else {
        rc = HM_FAIL;
    }
    live_release();
    return rc;
}

void hm_live_remove(void *p)
{
    size_t i;
    live_acquire();
    for (i = 0; i < n_live; i++) {
        if (live[i].p == p) {
            live[i] = live[--n_live];
            break;
        }
    }
    if (n_live == 0) {   /* give the memory back when nothing is alive (leak checkers) */
        free(live);
        live = NULL;
        cap_live = 0;
    }
    live_release();
}

int hm_live_has(const void *p, int kind)
{
    size_t i;
    int found = 0;
    if (!p) return 0;
    live_acquire();
    for (i = 0; i < n_live && !found; i++) found = live[i].p == p && live[i].kind == kind;
    live_release();
    return found;
}

void *hm_live_pop_owned(const void *owner, int kind)
{
    size_t i;
    void *p = NULL;
    live_acquire();
    for (i = 0; i < n_live; i++) {
        if (live[i].owner == owner && live[i].kind == kind) {
            p = live[i].p;
            live[i] = live[--n_live];
            break;
        }
    }
    live_release();
    return p;
}

/* Longer than this many mode updates at one instant means the modes flip-flop (chattering). */
#define HM_MAX_MODE_ITERATIONS 50

const char *const hm_log_category_names[HM_N_LOG] = {
    "logStatusError", "logStatusDiscard", "logStatusWarning", "logEvents", "logSolver", "logCalls"
};

static int max_int(int a, int b) { return a > b ? a : b; }

hm_instance *hm_instance_new(fmi2String name, fmi2Type type, const fmi2CallbackFunctions *cb,
                             int logging_on)
{
    /* The runtime allocates with calloc/free (modelDescription says
     * canNotUseMemoryManagementFunctions="true"), so importers may pass NULL allocators. */
    hm_instance *inst = (hm_instance *)calloc(1, sizeof(hm_instance));
    int nx = hm_n_states, nu = hm_n_inputs, ny = hm_n_outputs;
    size_t len;
    int i;

    if (!inst) return NULL;
    memcpy(&inst->cb, cb, sizeof(fmi2CallbackFunctions));
    inst->type = type;
    len = strlen(name);
    inst->name = (char *)malloc(len + 1);
    inst->r = (double *)calloc((size_t)max_int(hm_n_reals, 1), sizeof(double));
    inst->modes = (int *)calloc((size_t)max_int(hm_n_events, 1), sizeof(int));
    inst->z = (double *)calloc((size_t)max_int(hm_n_events, 1), sizeof(double));
    inst->jac = (double *)calloc((size_t)max_int((nx + ny) * (nx + nu + 1), 1), sizeof(double));
    inst->ctx.work = (double *)calloc((size_t)max_int(hm_n_work, 1), sizeof(double));
    inst->ctx.iwork = (int *)calloc((size_t)max_int(hm_n_work, 1), sizeof(int));
    if (!inst->name || !inst->r || !inst->modes || !inst->z || !inst->jac || !inst->ctx.work
        || !inst->ctx.iwork || hm_solver_alloc(inst) != HM_OK) {
        hm_instance_free(inst);
        return NULL;
    }
    memcpy(inst->name, name, len + 1);
    inst->vr_max_step = inst->vr_fixed_step = -1;
    for (i = 0; i < hm_n_params; i++) {
        int vr = hm_params[i];
        if (vr < 0 || vr >= hm_n_reals || !hm_names[vr]) continue;
        if (strcmp(hm_names[vr], "solver.max_step") == 0) inst->vr_max_step = vr;
        if (strcmp(hm_names[vr], "solver.fixed_step") == 0) inst->vr_fixed_step = vr;
    }
    inst->magic = HM_MAGIC;
    inst->logging_on = logging_on ? 1 : 0;
    for (i = 0; i < HM_N_LOG; i++) inst->log_on[i] = 1;
    hm_instance_reset(inst);
    return inst;
}

void hm_instance_free(hm_instance *inst)
{
    if (!inst) return;
    inst->magic = 0;
    hm_solver_free(inst);
    free(inst->name);
    free(inst->r);
    free(inst->modes);
    free(inst->z);
    free(inst->jac);
    free(inst->ctx.work);
    free(inst->ctx.iwork);
    free(inst);
}

/* Back to the state right after fmi2Instantiate: start values, time 0, no statistics. */
void hm_instance_reset(hm_instance *inst)
{
    int i;
    memcpy(inst->r, hm_start, (size_t)hm_n_reals * sizeof(double));
    for (i = 0; i < hm_n_events; i++) inst->modes[i] = 1;
    inst->state = HM_ST_INSTANTIATED;
    inst->time = inst->start_time = inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
    inst->dirty = 1;
    inst->sol.h = 0.0;
    for (i = 0; i < hm_n_inputs; i++) inst->sol.du[i] = 0.0;   /* inputs held until told */
    memset(&inst->stats, 0, sizeof(hm_stats));
    inst->last_successful_time = 0.0;
    inst->err[0] = '\0';
}

void hm_log(hm_instance *inst, fmi2Status status, int category, const char *fmt, ...)
{
    char msg[1200], escaped[2400];
    size_t i, j;
    va_list ap;

    if (!inst || !inst->cb.logger) return;
    if (status == fmi2OK && (!inst->logging_on || !inst->log_on[category])) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* The logger treats the message as a printf format: a '%' in a variable name or in the
     * model's own message must not be read as a conversion. */
    for (i = 0, j = 0; msg[i] && j + 2 < sizeof escaped; i++) {
        if (msg[i] == '%') escaped[j++] = '%';
        escaped[j++] = msg[i];
    }
    escaped[j] = '\0';
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status,
                    hm_log_category_names[category], escaped);
}

void hm_set_err(hm_instance *inst, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(inst->err, sizeof inst->err, fmt, ap);
    va_end(ap);
}

static const char *name_of(int vr)
{
    return (vr >= 0 && vr < hm_n_reals && hm_names[vr]) ? hm_names[vr] : "?";
}

static int check_finite(hm_instance *inst, double t, int vr)
{
    if (isfinite(inst->r[vr])) return HM_OK;
    hm_set_err(inst, "non-finite value %g of '%s' (vr %d) at t = %.17g s", inst->r[vr],
               name_of(vr), vr, t);
    return HM_FAIL;
}

int hm_evaluate(hm_instance *inst, double t, int check_all)
{
    int i;

    inst->ctx.msg[0] = '\0';
    inst->stats.evals++;
    if (hm_eval(&inst->ctx, t, inst->r, inst->modes) != HM_OK) {
        hm_set_err(inst, "model evaluation failed at t = %.17g s: %s", t,
                   inst->ctx.msg[0] ? inst->ctx.msg : "(no reason given)");
        inst->dirty = 1;
        return HM_FAIL;
    }
    inst->dirty = 0;
    if (check_all) {
        for (i = 0; i < hm_n_reals; i++)
            if (check_finite(inst, t, i) != HM_OK) return HM_FAIL;
        return HM_OK;
    }
    /* In the integrator's inner loop only what it reads: a NaN elsewhere reaches these anyway. */
    for (i = 0; i < hm_n_states; i++)
        if (check_finite(inst, t, hm_states[i]) != HM_OK || check_finite(inst, t, hm_ders[i]) != HM_OK)
            return HM_FAIL;
    for (i = 0; i < hm_n_outputs; i++)
        if (check_finite(inst, t, hm_outputs[i]) != HM_OK) return HM_FAIL;
    return HM_OK;
}

int hm_check_bounds(hm_instance *inst, double t)
{
    int k;
    for (k = 0; k < hm_n_bounds; k++) {
        int vr = hm_bound_vr[k];
        double v = inst->r[vr];
        if (v < hm_bound_min[k] || v > hm_bound_max[k]) {
            hm_set_err(inst, "%s = %g left its valid range [%g, %g] at t = %.17g s",
                       name_of(vr), v, hm_bound_min[k], hm_bound_max[k], t);
            return HM_FAIL;
        }
    }
    return HM_OK;
}

int hm_mode_mismatch(hm_instance *inst, const double *z)
{
    int i;
    for (i = 0; i < hm_n_events; i++)
        if ((z[i] >= 0.0 ? 1 : -1) != inst->modes[i]) return i;
    return -1;
}

int hm_update_modes(hm_instance *inst, double t, int *changed)
{
    int iter, i, flipped;

    *changed = 0;
    if (hm_evaluate(inst, t, 1) != HM_OK) return HM_FAIL;
    for (iter = 0; iter < HM_MAX_MODE_ITERATIONS; iter++) {
        hm_event_indicators(&inst->ctx, t, inst->r, inst->modes, inst->z);
        flipped = 0;
        for (i = 0; i < hm_n_events; i++) {
            int m;
            if (!isfinite(inst->z[i])) {
                hm_set_err(inst, "event indicator %d is %g at t = %.17g s", i, inst->z[i], t);
                return HM_FAIL;
            }
            m = inst->z[i] >= 0.0 ? 1 : -1;
            if (m != inst->modes[i]) {
                hm_log(inst, fmi2OK, HM_LOG_EVENTS, "t = %.17g s: event indicator %d = %g, mode %+d -> %+d",
                       t, i, inst->z[i], inst->modes[i], m);
                inst->modes[i] = m;
                flipped = 1;
            }
        }
        if (!flipped) return HM_OK;
        *changed = 1;
        /* The new modes change the equations, and so possibly the indicators: evaluate again. */
        if (hm_evaluate(inst, t, 1) != HM_OK) return HM_FAIL;
    }
    hm_set_err(inst, "chattering: the modes of the event indicators did not settle after %d "
               "iterations at t = %.17g s", HM_MAX_MODE_ITERATIONS, t);
    return HM_FAIL;
}

double hm_rtol(const hm_instance *inst)
{
    /* A model without the solver.rtol parameter still gets a sensible default. */
    double rtol = (hm_vr_rtol >= 0 && hm_vr_rtol < hm_n_reals) ? inst->r[hm_vr_rtol] : 1e-6;
    if (!(rtol > 0.0) || !isfinite(rtol)) rtol = 1e-6;
    if (rtol < 1e-14) rtol = 1e-14;   /* below this the error test only measures round-off */
    return rtol;
}

/* One step-size setting [s]: 0 when the model lacks it; HM_FAIL when not finite or negative. */
static int step_setting(const hm_instance *inst, int vr, const char *what, double *out,
                        char *why, size_t why_size)
{
    double v = (vr >= 0 && vr < hm_n_reals) ? inst->r[vr] : 0.0;
    *out = 0.0;
    if (!isfinite(v) || v < 0.0) {
        snprintf(why, why_size, "parameter %s = %g s is invalid: it must be a finite step "
                 "size >= 0 s (0: %s)", vr >= 0 ? hm_names[vr] : "?", v, what);
        return HM_FAIL;
    }
    *out = v;
    return HM_OK;
}

int hm_solver_settings(const hm_instance *inst, double *max_step, double *fixed_step,
                       char *why, size_t why_size)
{
    if (step_setting(inst, inst->vr_max_step, "unlimited", max_step, why, why_size) != HM_OK)
        return HM_FAIL;
    return step_setting(inst, inst->vr_fixed_step, "off, adaptive steps", fixed_step, why,
                        why_size);
}
