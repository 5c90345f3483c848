/* fmi2.c - the FMI 2.0 functions of a hydromech FMU, Model Exchange and Co-Simulation in one
 * binary, with the state machines of the standard (sections 3.2.3 and 4.2.4).
 *
 * Every function checks its instance pointer and the state it is called in first; a call in the
 * wrong state, with a bad value reference or a bad argument returns fmi2Error with a logged
 * message and leaves the instance as it was, so an importer can recover.  The pointer is looked
 * up in the registry of live instances (instance.c) before it is touched: NULL, a freed
 * instance (also a second fmi2FreeInstance) or a foreign pointer is fmi2Error without a message,
 * as there is no logger to give it to.  FMU states are registered likewise and freed with the
 * instance that made them.  A failure of the model itself during initialization, at an event
 * or in any evaluation outside Model Exchange's continuous-time mode (fmi2GetReal after a bad
 * input, say) is fmi2Error and moves the instance to the error state; a failed integration in
 * fmi2DoStep returns fmi2Discard (state stepFailed), with the reason logged. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hm_runtime.h"

#define ALL_STATES (HM_ST_INSTANTIATED | HM_ST_INIT | HM_ST_EVENT | HM_ST_CONTINUOUS \
                    | HM_ST_STEP_COMPLETE | HM_ST_STEP_FAILED | HM_ST_TERMINATED | HM_ST_ERROR)
#define AFTER_INIT_START (HM_ST_INIT | HM_ST_EVENT | HM_ST_CONTINUOUS | HM_ST_STEP_COMPLETE \
                          | HM_ST_STEP_FAILED | HM_ST_TERMINATED | HM_ST_ERROR)

#define MASK_GetReal            AFTER_INIT_START
#define MASK_SetReal            (HM_ST_INSTANTIATED | HM_ST_INIT | HM_ST_EVENT | HM_ST_CONTINUOUS \
                                 | HM_ST_STEP_COMPLETE)
#define MASK_SetOther           (HM_ST_INSTANTIATED | HM_ST_INIT | HM_ST_EVENT | HM_ST_STEP_COMPLETE)
#define MASK_Terminate          (HM_ST_EVENT | HM_ST_CONTINUOUS | HM_ST_STEP_COMPLETE | HM_ST_STEP_FAILED)
#define MASK_GetIndicators      (HM_ST_INIT | HM_ST_EVENT | HM_ST_CONTINUOUS | HM_ST_TERMINATED \
                                 | HM_ST_ERROR)
#define MASK_GetDerivatives     (HM_ST_EVENT | HM_ST_CONTINUOUS | HM_ST_TERMINATED | HM_ST_ERROR)
#define MASK_GetNominals        (HM_ST_INSTANTIATED | HM_ST_EVENT | HM_ST_CONTINUOUS \
                                 | HM_ST_TERMINATED | HM_ST_ERROR)
#define MASK_CSStatus           (HM_ST_STEP_COMPLETE | HM_ST_STEP_FAILED | HM_ST_TERMINATED)

enum { FOR_BOTH, FOR_ME, FOR_CS };

/* Tolerance [relative to max(1, |t|)] within which fmi2DoStep's currentCommunicationPoint is
 * taken to be the FMU's time: masters compute it by adding step sizes, which rounds. */
#define COMM_POINT_TOL 1e-9
/* Overshoot of stopTime [relative to max(1, |stopTime|)] still taken as landing on it. */
#define STOP_TIME_TOL 1e-8

static const char *state_name(int state)
{
    switch (state) {
    case HM_ST_INSTANTIATED:  return "instantiated";
    case HM_ST_INIT:          return "initializationMode";
    case HM_ST_EVENT:         return "eventMode";
    case HM_ST_CONTINUOUS:    return "continuousTimeMode";
    case HM_ST_STEP_COMPLETE: return "stepComplete";
    case HM_ST_STEP_FAILED:   return "stepFailed";
    case HM_ST_TERMINATED:    return "terminated";
    case HM_ST_ERROR:         return "error";
    default:                  return "unknown";
    }
}

static const char *var_name(fmi2ValueReference vr)
{
    return (vr < (fmi2ValueReference)hm_n_reals && hm_names[vr]) ? hm_names[vr] : "?";
}

static int var_kind(fmi2ValueReference vr)
{
    return (vr < (fmi2ValueReference)hm_n_var_kind) ? hm_var_kind[vr] : HM_VAR_CALCULATED;
}

/* The common entry check: a live instance of the right interface type in an allowed state.
 * A pointer that is not a live instance of this binary (NULL, freed, foreign) is refused before
 * it is dereferenced; there is no logger to tell it to. */
static hm_instance *enter(fmi2Component c, const char *fname, int mask, int interface)
{
    hm_instance *inst = (hm_instance *)c;
    if (!hm_live_has(c, HM_LIVE_INSTANCE) || inst->magic != HM_MAGIC) return NULL;
    hm_log(inst, fmi2OK, HM_LOG_CALLS, "%s", fname);
    if (interface == FOR_ME && inst->type != fmi2ModelExchange) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s is a Model Exchange function, but this instance "
               "was instantiated for Co-Simulation", fname);
        return NULL;
    }
    if (interface == FOR_CS && inst->type != fmi2CoSimulation) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s is a Co-Simulation function, but this instance "
               "was instantiated for Model Exchange", fname);
        return NULL;
    }
    if (!(inst->state & mask)) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s may not be called in state %s", fname,
               state_name(inst->state));
        return NULL;
    }
    return inst;
}

static int null_arg(hm_instance *inst, const char *fname, const char *arg, const void *p)
{
    if (p) return 0;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: argument %s is NULL", fname, arg);
    return 1;
}

static int bad_vr(hm_instance *inst, const char *fname, fmi2ValueReference vr)
{
    if (vr < (fmi2ValueReference)hm_n_reals) return 0;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: value reference %u is not a variable of model '%s' "
           "(its Real value references are 0 .. %d)", fname, vr, hm_model_name, hm_n_reals - 1);
    return 1;
}

/* Bring derived values up to date after inputs, parameters, states or time changed.  In
 * initialization mode the modes are not frozen yet, so they are made consistent too.  A model
 * failure is fmi2Discard in Model Exchange time stepping (the integrator may retry with a smaller
 * step; the state is not changed), fmi2Error otherwise, and after fmi2Error the instance is in
 * the error state (FMI 2.0, 2.1.3: the simulation cannot go on; fmi2Reset, fmi2FreeInstance,
 * fmi2SetFMUstate and the getters for debugging remain). */
static fmi2Status refresh(hm_instance *inst, const char *fname)
{
    int changed, rc;
    fmi2Status status;

    if (!inst->dirty || inst->state == HM_ST_ERROR) return fmi2OK;
    if (inst->state == HM_ST_INIT) rc = hm_update_modes(inst, inst->time, &changed);
    else rc = hm_evaluate(inst, inst->time, 1);
    if (rc == HM_OK) return fmi2OK;
    status = (inst->type == fmi2ModelExchange && inst->state == HM_ST_CONTINUOUS)
             ? fmi2Discard : fmi2Error;
    hm_log(inst, status, status == fmi2Discard ? HM_LOG_DISCARD : HM_LOG_ERROR, "%s: %s", fname,
           inst->err);
    if (status == fmi2Error) inst->state = HM_ST_ERROR;
    return status;
}

/* ------------------------------------------------------------------------------------------ */
/* Creation, destruction, logging                                                               */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    hm_instance tmp, *inst;
    char name[256];

    (void)fmuResourceLocation;   /* the FMU has no resources */
    (void)visible;               /* nor a user interface */
    if (!functions) return NULL;
    /* A stand-in so that errors before the instance exists go through the same logger path. */
    memset(&tmp, 0, sizeof tmp);
    memcpy(&tmp.cb, functions, sizeof tmp.cb);
    snprintf(name, sizeof name, "%s", instanceName ? instanceName : "");
    tmp.name = name;
    if (!instanceName || !instanceName[0]) {
        hm_log(&tmp, fmi2Error, HM_LOG_ERROR, "fmi2Instantiate: instanceName is missing");
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        hm_log(&tmp, fmi2Error, HM_LOG_ERROR, "fmi2Instantiate: fmuType %d is neither "
               "fmi2ModelExchange (0) nor fmi2CoSimulation (1)", (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, hm_guid) != 0) {
        hm_log(&tmp, fmi2Error, HM_LOG_ERROR, "fmi2Instantiate: GUID '%s' does not match the "
               "binary of model '%s' (GUID '%s'); modelDescription.xml and binary come from "
               "different builds", fmuGUID ? fmuGUID : "(null)", hm_model_name, hm_guid);
        return NULL;
    }
    inst = hm_instance_new(instanceName, fmuType, functions, loggingOn);
    if (inst && hm_live_add(inst, HM_LIVE_INSTANCE, NULL) != HM_OK) {
        hm_instance_free(inst);
        inst = NULL;
    }
    if (!inst) {
        hm_log(&tmp, fmi2Error, HM_LOG_ERROR, "fmi2Instantiate: out of memory");
        return NULL;
    }
    hm_log(inst, fmi2OK, HM_LOG_CALLS, "fmi2Instantiate: model '%s', %s", hm_model_name,
           fmuType == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    return inst;
}

static void snapshot_free(void *s);

void fmi2FreeInstance(fmi2Component c)
{
    hm_instance *inst = enter(c, "fmi2FreeInstance", ALL_STATES, FOR_BOTH);
    void *s;
    if (!inst) return;
    /* "frees all the allocated memory" (FMI 2.0, 2.1.5): the FMU states it made included */
    while ((s = hm_live_pop_owned(inst, HM_LIVE_STATE)) != NULL) snapshot_free(s);
    hm_live_remove(inst);
    hm_instance_free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    hm_instance *inst = enter(c, "fmi2SetDebugLogging", ALL_STATES, FOR_BOTH);
    int on[HM_N_LOG], i;
    size_t k;

    if (!inst) return fmi2Error;
    if (nCategories > 0 && null_arg(inst, "fmi2SetDebugLogging", "categories", categories))
        return fmi2Error;
    /* No categories: all of them; otherwise only those listed. */
    for (i = 0; i < HM_N_LOG; i++) on[i] = nCategories == 0;
    for (k = 0; k < nCategories; k++) {
        for (i = 0; i < HM_N_LOG; i++)
            if (categories[k] && strcmp(categories[k], hm_log_category_names[i]) == 0) break;
        if (i == HM_N_LOG) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetDebugLogging: unknown log category "
                   "'%s' (known: logStatusError, logStatusDiscard, logStatusWarning, logEvents, "
                   "logSolver, logCalls)", categories[k] ? categories[k] : "(null)");
            return fmi2Error;
        }
        on[i] = 1;
    }
    memcpy(inst->log_on, on, sizeof on);
    inst->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Experiment, initialization, termination                                                      */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    hm_instance *inst = enter(c, "fmi2SetupExperiment", HM_ST_INSTANTIATED, FOR_BOTH);
    if (!inst) return fmi2Error;
    if (!isfinite(startTime)) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetupExperiment: startTime = %g s is not finite",
               startTime);
        return fmi2Error;
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetupExperiment: stopTime = %g s is before "
               "startTime = %g s", stopTime, startTime);
        return fmi2Error;
    }
    if (toleranceDefined) {
        if (!(tolerance > 0.0) || !isfinite(tolerance)) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetupExperiment: tolerance = %g must be "
                   "finite and > 0", tolerance);
            return fmi2Error;
        }
        /* The importer's tolerance is the integrator's relative tolerance (CS); its range is
         * checked with the other parameters when initialization ends. */
        if (hm_vr_rtol >= 0 && hm_vr_rtol < hm_n_reals) {
            inst->r[hm_vr_rtol] = tolerance;
            inst->dirty = 1;
        }
    }
    inst->time = inst->start_time = startTime;
    inst->stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->stop_time = stopTime;
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    hm_instance *inst = enter(c, "fmi2EnterInitializationMode", HM_ST_INSTANTIATED, FOR_BOTH);
    if (!inst) return fmi2Error;
    inst->state = HM_ST_INIT;
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    hm_instance *inst = enter(c, "fmi2ExitInitializationMode", HM_ST_INIT, FOR_BOTH);
    int i, bad = 0, changed;

    if (!inst) return fmi2Error;
    for (i = 0; i < hm_n_params; i++) {
        int vr = hm_params[i];
        double v = inst->r[vr];
        if (isnan(v) || v < hm_param_min[i] || v > hm_param_max[i]) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2ExitInitializationMode: parameter %s = %g "
                   "is outside its valid range [%g, %g]", hm_names[vr], v, hm_param_min[i],
                   hm_param_max[i]);
            bad = 1;
        }
    }
    if (bad) {
        inst->state = HM_ST_ERROR;
        return fmi2Error;
    }
    if (hm_update_modes(inst, inst->time, &changed) != HM_OK
        || hm_check_bounds(inst, inst->time) != HM_OK) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2ExitInitializationMode: %s", inst->err);
        inst->state = HM_ST_ERROR;
        return fmi2Error;
    }
    inst->last_successful_time = inst->time;
    inst->sol.h = 0.0;
    inst->state = inst->type == fmi2ModelExchange ? HM_ST_EVENT : HM_ST_STEP_COMPLETE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    hm_instance *inst = enter(c, "fmi2Terminate", MASK_Terminate, FOR_BOTH);
    if (!inst) return fmi2Error;
    hm_log(inst, fmi2OK, HM_LOG_SOLVER, "statistics at t = %.17g s: %ld steps, %ld rejected, "
           "%ld Jacobians, %ld events, %ld model evaluations", inst->time, inst->stats.steps,
           inst->stats.rejected, inst->stats.jacobians, inst->stats.events, inst->stats.evals);
    inst->state = HM_ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    hm_instance *inst = enter(c, "fmi2Reset", ALL_STATES, FOR_BOTH);
    if (!inst) return fmi2Error;
    hm_instance_reset(inst);
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Getting and setting values                                                                   */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    hm_instance *inst = enter(c, "fmi2GetReal", MASK_GetReal, FOR_BOTH);
    fmi2Status status;
    size_t i;

    if (!inst) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (null_arg(inst, "fmi2GetReal", "vr", vr) || null_arg(inst, "fmi2GetReal", "value", value))
        return fmi2Error;
    for (i = 0; i < nvr; i++)
        if (bad_vr(inst, "fmi2GetReal", vr[i])) return fmi2Error;
    status = refresh(inst, "fmi2GetReal");
    for (i = 0; i < nvr; i++) value[i] = inst->r[vr[i]];
    return status;
}

static int settable(int kind, int state)
{
    switch (state) {
    case HM_ST_INSTANTIATED:
    case HM_ST_INIT:          return kind != HM_VAR_CALCULATED;
    case HM_ST_EVENT:
    case HM_ST_STEP_COMPLETE: return kind == HM_VAR_TUNABLE_PARAM || kind == HM_VAR_INPUT;
    case HM_ST_CONTINUOUS:    return kind == HM_VAR_INPUT;
    default:                  return 0;
    }
}

static const char *kind_name(int kind)
{
    switch (kind) {
    case HM_VAR_FIXED_PARAM:   return "a fixed parameter";
    case HM_VAR_TUNABLE_PARAM: return "a tunable parameter";
    case HM_VAR_INPUT:         return "an input";
    case HM_VAR_START:         return "a variable with a start value";
    default:                   return "calculated by the model";
    }
}

static int param_index(int vr)
{
    int i;
    for (i = 0; i < hm_n_params; i++)
        if (hm_params[i] == vr) return i;
    return -1;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    hm_instance *inst = enter(c, "fmi2SetReal", MASK_SetReal, FOR_BOTH);
    size_t i;

    if (!inst) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (null_arg(inst, "fmi2SetReal", "vr", vr) || null_arg(inst, "fmi2SetReal", "value", value))
        return fmi2Error;
    /* Check everything first: either all values are set or none. */
    for (i = 0; i < nvr; i++) {
        int kind;
        if (bad_vr(inst, "fmi2SetReal", vr[i])) return fmi2Error;
        kind = var_kind(vr[i]);
        if (!settable(kind, inst->state)) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetReal: %s (vr %u) is %s and cannot be "
                   "set in state %s (to %.17g at t = %.17g s)", var_name(vr[i]), vr[i],
                   kind_name(kind), state_name(inst->state), value[i], inst->time);
            return fmi2Error;
        }
        /* inf is no more a parameter, input or state than NaN: it only turns up later as a
         * NaN somewhere else, far from the call that caused it */
        if (!isfinite(value[i])) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetReal: value for %s (vr %u) is %g; "
                   "values must be finite", var_name(vr[i]), vr[i], value[i]);
            return fmi2Error;
        }
        /* Before initialization ends the range is checked once, in fmi2ExitInitializationMode;
         * a tunable parameter changed later is checked here. */
        if (kind == HM_VAR_TUNABLE_PARAM && inst->state != HM_ST_INSTANTIATED
            && inst->state != HM_ST_INIT) {
            int p = param_index((int)vr[i]);
            if (p >= 0 && (value[i] < hm_param_min[p] || value[i] > hm_param_max[p])) {
                hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetReal: parameter %s = %g is outside "
                       "its valid range [%g, %g]", var_name(vr[i]), value[i], hm_param_min[p],
                       hm_param_max[p]);
                return fmi2Error;
            }
        }
    }
    for (i = 0; i < nvr; i++) inst->r[vr[i]] = value[i];
    inst->dirty = 1;
    return fmi2OK;
}

/* The model has only Real variables: Integer, Boolean and String access is fine for no
 * variables and an error for any. */
static fmi2Status no_such_type(fmi2Component c, const char *fname, int mask, const char *type,
                               const fmi2ValueReference vr[], size_t nvr)
{
    hm_instance *inst = enter(c, fname, mask, FOR_BOTH);
    if (!inst) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: model '%s' has no %s variables (asked for vr %u)",
           fname, hm_model_name, type, vr ? vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    (void)value;
    return no_such_type(c, "fmi2GetInteger", MASK_GetReal, "Integer", vr, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    (void)value;
    return no_such_type(c, "fmi2GetBoolean", MASK_GetReal, "Boolean", vr, nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    (void)value;
    return no_such_type(c, "fmi2GetString", MASK_GetReal, "String", vr, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    (void)value;
    return no_such_type(c, "fmi2SetInteger", MASK_SetOther, "Integer", vr, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    (void)value;
    return no_such_type(c, "fmi2SetBoolean", MASK_SetOther, "Boolean", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    (void)value;
    return no_such_type(c, "fmi2SetString", MASK_SetOther, "String", vr, nvr);
}

/* ------------------------------------------------------------------------------------------ */
/* FMU state: a copy of everything that determines the future of the instance                   */

#define SNAPSHOT_MAGIC 0x484d5331u   /* "HMS1" */

typedef struct {
    unsigned magic;
    int      state, dirty;
    double   time, h, last_successful_time;
    hm_stats stats;
    double  *r;
    int     *modes;
} hm_snapshot;

static void snapshot_take(const hm_instance *inst, hm_snapshot *s)
{
    s->magic = SNAPSHOT_MAGIC;
    s->state = inst->state;
    s->dirty = inst->dirty;
    s->time = inst->time;
    s->h = inst->sol.h;
    s->last_successful_time = inst->last_successful_time;
    s->stats = inst->stats;
    memcpy(s->r, inst->r, (size_t)hm_n_reals * sizeof(double));
    memcpy(s->modes, inst->modes, (size_t)hm_n_events * sizeof(int));
}

/* A new FMU state, registered as owned by inst (fmi2FreeInstance frees what is left of them). */
static hm_snapshot *snapshot_new(hm_instance *inst)
{
    hm_snapshot *s = (hm_snapshot *)calloc(1, sizeof(hm_snapshot));
    if (!s) return NULL;
    s->r = (double *)calloc((size_t)(hm_n_reals > 0 ? hm_n_reals : 1), sizeof(double));
    s->modes = (int *)calloc((size_t)(hm_n_events > 0 ? hm_n_events : 1), sizeof(int));
    if (!s->r || !s->modes || hm_live_add(s, HM_LIVE_STATE, inst) != HM_OK) {
        free(s->r); free(s->modes); free(s);
        return NULL;
    }
    s->magic = SNAPSHOT_MAGIC;
    return s;
}

/* Free an FMU state that is no longer registered. */
static void snapshot_free(void *p)
{
    hm_snapshot *s = (hm_snapshot *)p;
    s->magic = 0;
    free(s->r); free(s->modes); free(s);
}

static int bad_snapshot(hm_instance *inst, const char *fname, const hm_snapshot *s)
{
    /* looked up, not dereferenced: a freed state or a foreign pointer is simply not found */
    if (hm_live_has(s, HM_LIVE_STATE) && s->magic == SNAPSHOT_MAGIC) return 0;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: the FMU state pointer is not a state of model '%s'",
           fname, hm_model_name);
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    hm_instance *inst = enter(c, "fmi2GetFMUstate", ALL_STATES, FOR_BOTH);
    hm_snapshot *s;

    if (!inst || null_arg(inst, "fmi2GetFMUstate", "FMUstate", FMUstate)) return fmi2Error;
    s = (hm_snapshot *)*FMUstate;   /* non-NULL: a previous state to overwrite */
    if (s && bad_snapshot(inst, "fmi2GetFMUstate", s)) return fmi2Error;
    if (!s && !(s = snapshot_new(inst))) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    snapshot_take(inst, s);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    hm_instance *inst = enter(c, "fmi2SetFMUstate", ALL_STATES, FOR_BOTH);
    const hm_snapshot *s = (const hm_snapshot *)FMUstate;
    const int cs_steps = HM_ST_STEP_COMPLETE | HM_ST_STEP_FAILED;

    if (!inst || bad_snapshot(inst, "fmi2SetFMUstate", s)) return fmi2Error;
    /* Past initialization nothing checks the parameters again: a state saved before
     * fmi2ExitInitializationMode refused them must not bring them in through the back door. */
    if (!(inst->state & (HM_ST_INSTANTIATED | HM_ST_INIT))) {
        int i;
        for (i = 0; i < hm_n_params; i++) {
            double v = s->r[hm_params[i]];
            if (!isfinite(v) || v < hm_param_min[i] || v > hm_param_max[i]) {
                hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetFMUstate: the state holds parameter "
                       "%s = %g, outside its valid range [%g, %g]", hm_names[hm_params[i]], v,
                       hm_param_min[i], hm_param_max[i]);
                return fmi2Error;
            }
        }
    }
    memcpy(inst->r, s->r, (size_t)hm_n_reals * sizeof(double));
    memcpy(inst->modes, s->modes, (size_t)hm_n_events * sizeof(int));
    inst->time = s->time;
    inst->sol.h = s->h;
    inst->last_successful_time = s->last_successful_time;
    inst->stats = s->stats;
    inst->dirty = 1;
    /* Restoring a state saved before a failed step is how a CS master retries it: the instance is
     * then back in stepComplete.  Otherwise the state machine is the importer's business. */
    if ((inst->state & cs_steps) && (s->state & cs_steps)) inst->state = s->state;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    hm_instance *inst = enter(c, "fmi2FreeFMUstate", ALL_STATES, FOR_BOTH);
    hm_snapshot *s;

    if (!inst) return fmi2Error;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    s = (hm_snapshot *)*FMUstate;
    if (bad_snapshot(inst, "fmi2FreeFMUstate", s)) return fmi2Error;
    hm_live_remove(s);
    snapshot_free(s);
    *FMUstate = NULL;
    return fmi2OK;
}

/* Serialized layout, native byte order (a state is only restored into the same binary):
 * header of 8 unsigned (magic, GUID hash, n_reals, n_events, state, dirty, 0, 0), 3 doubles
 * (time, h, last successful time), 5 doubles of statistics, n_reals doubles, n_events ints. */
#define SER_NU 8
#define SER_ND 8

/* A state this runtime can be in: exactly one of the HM_ST_* bits. */
static int valid_state(unsigned st)
{
    return st != 0u && (st & (st - 1u)) == 0u && (st & (unsigned)ALL_STATES) == st;
}

static unsigned guid_hash(void)
{
    unsigned h = 2166136261u;   /* FNV-1a */
    const char *p;
    for (p = hm_guid; *p; p++) { h ^= (unsigned char)*p; h *= 16777619u; }
    return h;
}

static size_t serialized_size(void)
{
    return SER_NU * sizeof(unsigned) + (SER_ND + (size_t)hm_n_reals) * sizeof(double)
           + (size_t)hm_n_events * sizeof(int);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    hm_instance *inst = enter(c, "fmi2SerializedFMUstateSize", ALL_STATES, FOR_BOTH);
    if (!inst || bad_snapshot(inst, "fmi2SerializedFMUstateSize", (hm_snapshot *)FMUstate)
        || null_arg(inst, "fmi2SerializedFMUstateSize", "size", size))
        return fmi2Error;
    *size = serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    hm_instance *inst = enter(c, "fmi2SerializeFMUstate", ALL_STATES, FOR_BOTH);
    const hm_snapshot *s = (const hm_snapshot *)FMUstate;
    unsigned head[SER_NU];
    double d[SER_ND];
    char *p = serializedState;

    if (!inst || bad_snapshot(inst, "fmi2SerializeFMUstate", s)
        || null_arg(inst, "fmi2SerializeFMUstate", "serializedState", serializedState))
        return fmi2Error;
    if (size < serialized_size()) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SerializeFMUstate: buffer of %lu bytes is "
               "smaller than the %lu bytes needed", (unsigned long)size,
               (unsigned long)serialized_size());
        return fmi2Error;
    }
    head[0] = SNAPSHOT_MAGIC; head[1] = guid_hash();
    head[2] = (unsigned)hm_n_reals; head[3] = (unsigned)hm_n_events;
    head[4] = (unsigned)s->state; head[5] = (unsigned)s->dirty; head[6] = head[7] = 0;
    d[0] = s->time; d[1] = s->h; d[2] = s->last_successful_time;
    d[3] = (double)s->stats.steps; d[4] = (double)s->stats.rejected;
    d[5] = (double)s->stats.jacobians; d[6] = (double)s->stats.events;
    d[7] = (double)s->stats.evals;
    memcpy(p, head, sizeof head); p += sizeof head;
    memcpy(p, d, sizeof d); p += sizeof d;
    memcpy(p, s->r, (size_t)hm_n_reals * sizeof(double)); p += (size_t)hm_n_reals * sizeof(double);
    memcpy(p, s->modes, (size_t)hm_n_events * sizeof(int));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    hm_instance *inst = enter(c, "fmi2DeSerializeFMUstate", ALL_STATES, FOR_BOTH);
    unsigned head[SER_NU];
    double d[SER_ND];
    const char *p = serializedState;
    hm_snapshot *s;
    int i;

    if (!inst || null_arg(inst, "fmi2DeSerializeFMUstate", "serializedState", serializedState)
        || null_arg(inst, "fmi2DeSerializeFMUstate", "FMUstate", FMUstate))
        return fmi2Error;
    if (size != serialized_size()) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DeSerializeFMUstate: %lu bytes given, a state "
               "of model '%s' has %lu", (unsigned long)size, hm_model_name,
               (unsigned long)serialized_size());
        return fmi2Error;
    }
    memcpy(head, p, sizeof head); p += sizeof head;
    memcpy(d, p, sizeof d); p += sizeof d;
    if (head[0] != SNAPSHOT_MAGIC || head[1] != guid_hash() || head[2] != (unsigned)hm_n_reals
        || head[3] != (unsigned)hm_n_events) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DeSerializeFMUstate: the bytes are not a "
               "serialized state of model '%s' (GUID %s)", hm_model_name, hm_guid);
        return fmi2Error;
    }
    /* The bytes come from outside: every field must be one this runtime could have written, or
     * the state machine, the solver or a float-to-long conversion would act on garbage. */
    for (i = 0; i < SER_ND; i++) {
        if (!isfinite(d[i]) || (i >= 3 && !(d[i] >= 0.0 && d[i] <= 9.0e15))) break;
    }
    if (i < SER_ND || !valid_state(head[4]) || head[5] > 1u || d[1] < 0.0) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DeSerializeFMUstate: the serialized state of "
               "model '%s' is corrupt (its state, time, step size or statistics are invalid)",
               hm_model_name);
        return fmi2Error;
    }
    for (i = 0; i < hm_n_events; i++) {
        int m;
        memcpy(&m, p + (size_t)hm_n_reals * sizeof(double) + (size_t)i * sizeof(int), sizeof m);
        if (m != 1 && m != -1) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DeSerializeFMUstate: the serialized state "
                   "of model '%s' is corrupt (mode %d of event indicator %d is not +1 or -1)",
                   hm_model_name, m, i);
            return fmi2Error;
        }
    }
    s = (hm_snapshot *)*FMUstate;
    if (s && bad_snapshot(inst, "fmi2DeSerializeFMUstate", s)) return fmi2Error;
    if (!s && !(s = snapshot_new(inst))) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    s->state = (int)head[4]; s->dirty = (int)head[5];
    s->time = d[0]; s->h = d[1]; s->last_successful_time = d[2];
    s->stats.steps = (long)d[3]; s->stats.rejected = (long)d[4];
    s->stats.jacobians = (long)d[5]; s->stats.events = (long)d[6]; s->stats.evals = (long)d[7];
    memcpy(s->r, p, (size_t)hm_n_reals * sizeof(double)); p += (size_t)hm_n_reals * sizeof(double);
    memcpy(s->modes, p, (size_t)hm_n_events * sizeof(int));
    *FMUstate = s;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Directional derivatives from the analytic Jacobian                                           */

static int index_of(const int *list, int n, int vr)
{
    int i;
    for (i = 0; i < n; i++)
        if (list[i] == vr) return i;
    return -1;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    const char *fname = "fmi2GetDirectionalDerivative";
    hm_instance *inst = enter(c, fname, MASK_GetReal, FOR_BOTH);
    int nx = hm_n_states, ncol = hm_n_states + hm_n_inputs + 1;
    int *rows = NULL, *cols = NULL;
    fmi2Status status = fmi2OK;
    size_t i, j;

    if (!inst) return fmi2Error;
    if (nUnknown == 0) return fmi2OK;
    if (null_arg(inst, fname, "vUnknown_ref", vUnknown_ref)
        || null_arg(inst, fname, "dvUnknown", dvUnknown)
        || (nKnown > 0 && (null_arg(inst, fname, "vKnown_ref", vKnown_ref)
                           || null_arg(inst, fname, "dvKnown", dvKnown))))
        return fmi2Error;
    rows = (int *)calloc(nUnknown, sizeof(int));
    cols = (int *)calloc(nKnown > 0 ? nKnown : 1, sizeof(int));
    if (!rows || !cols) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: out of memory", fname);
        status = fmi2Error;
        goto done;
    }
    /* Rows of hm_jacobian: derivatives, then outputs.  A state that is also an output is an
     * output row when unknown and a state column when known. */
    for (i = 0; i < nUnknown; i++) {
        int vr = (int)vUnknown_ref[i], k = index_of(hm_ders, nx, vr);
        if (k < 0 && (k = index_of(hm_outputs, hm_n_outputs, vr)) >= 0) k += nx;
        if (k < 0) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: unknown vr %u (%s) is neither a state "
                   "derivative nor an output", fname, vUnknown_ref[i], var_name(vUnknown_ref[i]));
            status = fmi2Error;
            goto done;
        }
        rows[i] = k;
    }
    for (j = 0; j < nKnown; j++) {
        int vr = (int)vKnown_ref[j], k = index_of(hm_states, nx, vr);
        if (k < 0 && (k = index_of(hm_inputs, hm_n_inputs, vr)) >= 0) k += nx;
        if (k < 0) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: known vr %u (%s) is neither a state nor an "
                   "input", fname, vKnown_ref[j], var_name(vKnown_ref[j]));
            status = fmi2Error;
            goto done;
        }
        cols[j] = k;
    }
    if ((status = refresh(inst, fname)) > fmi2Warning) goto done;
    inst->ctx.msg[0] = '\0';
    if (hm_jacobian(&inst->ctx, inst->time, inst->r, inst->modes, inst->jac) != HM_OK) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: Jacobian evaluation failed at t = %.17g s: %s",
               fname, inst->time, inst->ctx.msg);
        status = fmi2Error;
        goto done;
    }
    inst->stats.jacobians++;
    for (i = 0; i < nUnknown; i++) {
        double sum = 0.0;
        for (j = 0; j < nKnown; j++) sum += inst->jac[rows[i] * ncol + cols[j]] * dvKnown[j];
        dvUnknown[i] = sum;
    }
done:
    free(rows);
    free(cols);
    return status;
}

/* ------------------------------------------------------------------------------------------ */
/* Model Exchange                                                                               */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    hm_instance *inst = enter(c, "fmi2EnterEventMode", HM_ST_EVENT | HM_ST_CONTINUOUS, FOR_ME);
    if (!inst) return fmi2Error;
    inst->state = HM_ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    hm_instance *inst = enter(c, "fmi2NewDiscreteStates", HM_ST_EVENT, FOR_ME);
    int changed;

    if (!inst || null_arg(inst, "fmi2NewDiscreteStates", "eventInfo", eventInfo))
        return fmi2Error;
    /* The runtime iterates the modes to consistency itself, so one call always suffices; states
     * are never reset by an event in this model class. */
    if (hm_update_modes(inst, inst->time, &changed) != HM_OK) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2NewDiscreteStates: %s", inst->err);
        inst->state = HM_ST_ERROR;
        return fmi2Error;
    }
    if (changed) {
        inst->stats.events++;
        hm_log(inst, fmi2OK, HM_LOG_EVENTS, "event at t = %.17g s", inst->time);
    }
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    /* time events (a step's time, table breakpoints) from the current parameters */
    {
        double te = hm_next_time_event(inst->r, inst->time);
        eventInfo->nextEventTimeDefined = isfinite(te) ? fmi2True : fmi2False;
        eventInfo->nextEventTime = isfinite(te) ? te : 0.0;
    }
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    hm_instance *inst = enter(c, "fmi2EnterContinuousTimeMode", HM_ST_EVENT, FOR_ME);
    if (!inst) return fmi2Error;
    inst->state = HM_ST_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    const char *fname = "fmi2CompletedIntegratorStep";
    hm_instance *inst = enter(c, fname, HM_ST_CONTINUOUS, FOR_ME);
    fmi2Status status;

    (void)noSetFMUStatePriorToCurrentPoint;
    if (!inst || null_arg(inst, fname, "enterEventMode", enterEventMode)
        || null_arg(inst, fname, "terminateSimulation", terminateSimulation))
        return fmi2Error;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    if ((status = refresh(inst, fname)) > fmi2Warning) return status;
    if (hm_check_bounds(inst, inst->time) != HM_OK) {
        /* the accepted point itself is invalid: no smaller step can help */
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: %s", fname, inst->err);
        inst->state = HM_ST_ERROR;
        return fmi2Error;
    }
    inst->stats.steps++;
    /* A safety net for integrators without root finding: an indicator that disagrees with its
     * mode at the end of a step asks for an event there. */
    if (hm_n_events > 0) {
        hm_event_indicators(&inst->ctx, inst->time, inst->r, inst->modes, inst->z);
        if (hm_mode_mismatch(inst, inst->z) >= 0) *enterEventMode = fmi2True;
    }
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    hm_instance *inst = enter(c, "fmi2SetTime", HM_ST_EVENT | HM_ST_CONTINUOUS, FOR_ME);
    if (!inst) return fmi2Error;
    if (!isfinite(time)) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2SetTime: time = %g s is not finite", time);
        return fmi2Error;
    }
    inst->time = time;
    inst->dirty = 1;
    return fmi2OK;
}

static int bad_count(hm_instance *inst, const char *fname, const char *what, size_t n, int expected)
{
    if (n == (size_t)expected) return 0;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: %s = %lu, but model '%s' has %d", fname, what,
           (unsigned long)n, hm_model_name, expected);
    return 1;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    const char *fname = "fmi2SetContinuousStates";
    hm_instance *inst = enter(c, fname, HM_ST_CONTINUOUS, FOR_ME);
    int i;

    if (!inst || bad_count(inst, fname, "nx", nx, hm_n_states)) return fmi2Error;
    if (nx > 0 && null_arg(inst, fname, "x", x)) return fmi2Error;
    for (i = 0; i < hm_n_states; i++) inst->r[hm_states[i]] = x[i];
    inst->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    const char *fname = "fmi2GetDerivatives";
    hm_instance *inst = enter(c, fname, MASK_GetDerivatives, FOR_ME);
    fmi2Status status;
    int i;

    if (!inst || bad_count(inst, fname, "nx", nx, hm_n_states)) return fmi2Error;
    if (nx > 0 && null_arg(inst, fname, "derivatives", derivatives)) return fmi2Error;
    if ((status = refresh(inst, fname)) > fmi2Warning) return status;
    for (i = 0; i < hm_n_states; i++) derivatives[i] = inst->r[hm_ders[i]];
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    const char *fname = "fmi2GetEventIndicators";
    hm_instance *inst = enter(c, fname, MASK_GetIndicators, FOR_ME);
    fmi2Status status;

    if (!inst || bad_count(inst, fname, "ni", ni, hm_n_events)) return fmi2Error;
    if (ni == 0) return fmi2OK;
    if (null_arg(inst, fname, "eventIndicators", eventIndicators)) return fmi2Error;
    if ((status = refresh(inst, fname)) > fmi2Warning) return status;
    hm_event_indicators(&inst->ctx, inst->time, inst->r, inst->modes, eventIndicators);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    const char *fname = "fmi2GetContinuousStates";
    hm_instance *inst = enter(c, fname, MASK_GetIndicators, FOR_ME);
    int i;

    if (!inst || bad_count(inst, fname, "nx", nx, hm_n_states)) return fmi2Error;
    if (nx > 0 && null_arg(inst, fname, "x", x)) return fmi2Error;
    for (i = 0; i < hm_n_states; i++) x[i] = inst->r[hm_states[i]];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    const char *fname = "fmi2GetNominalsOfContinuousStates";
    hm_instance *inst = enter(c, fname, MASK_GetNominals, FOR_ME);
    int i;

    if (!inst || bad_count(inst, fname, "nx", nx, hm_n_states)) return fmi2Error;
    if (nx > 0 && null_arg(inst, fname, "x_nominal", x_nominal)) return fmi2Error;
    for (i = 0; i < hm_n_states; i++) x_nominal[i] = hm_nominal[i];
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Co-Simulation                                                                                */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    const char *fname = "fmi2SetRealInputDerivatives";
    hm_instance *inst = enter(c, fname, HM_ST_INSTANTIATED | HM_ST_INIT | HM_ST_STEP_COMPLETE,
                              FOR_CS);
    size_t i;

    if (!inst) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (null_arg(inst, fname, "vr", vr) || null_arg(inst, fname, "order", order)
        || null_arg(inst, fname, "value", value))
        return fmi2Error;
    /* Check everything first: either all derivatives are set or none. */
    for (i = 0; i < nvr; i++) {
        if (bad_vr(inst, fname, vr[i])) return fmi2Error;
        if (index_of(hm_inputs, hm_n_inputs, (int)vr[i]) < 0) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: %s (vr %u) is not an input", fname,
                   var_name(vr[i]), vr[i]);
            return fmi2Error;
        }
        if (order[i] != 1) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: derivative of order %d for %s (vr %u); "
                   "inputs are interpolated to first order only", fname, (int)order[i],
                   var_name(vr[i]), vr[i]);
            return fmi2Error;
        }
        if (!isfinite(value[i])) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: derivative of %s (vr %u) is %g; values "
                   "must be finite", fname, var_name(vr[i]), vr[i], value[i]);
            return fmi2Error;
        }
    }
    for (i = 0; i < nvr; i++)
        inst->sol.du[index_of(hm_inputs, hm_n_inputs, (int)vr[i])] = value[i];
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    hm_instance *inst = enter(c, "fmi2GetRealOutputDerivatives",
                              HM_ST_STEP_COMPLETE | HM_ST_STEP_FAILED | HM_ST_TERMINATED
                              | HM_ST_ERROR, FOR_CS);
    (void)vr; (void)order; (void)value;
    if (!inst) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2GetRealOutputDerivatives: not provided "
           "(maxOutputDerivativeOrder=\"0\")");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    hm_instance *inst = enter(c, "fmi2DoStep", HM_ST_STEP_COMPLETE, FOR_CS);
    double tc = currentCommunicationPoint, h = communicationStepSize;

    (void)noSetFMUStatePriorToCurrentPoint;
    if (!inst) return fmi2Error;
    if (!isfinite(tc) || !isfinite(h) || !(h > 0.0)) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DoStep: communication step from t = %g s with "
               "size %g s; the size must be finite and > 0", tc, h);
        return fmi2Error;
    }
    if (fabs(tc - inst->time) > COMM_POINT_TOL * (fabs(inst->time) > 1.0 ? fabs(inst->time) : 1.0)) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DoStep: currentCommunicationPoint = %.17g s, "
               "but the FMU is at t = %.17g s", tc, inst->time);
        return fmi2Error;
    }
    if (!isfinite(tc + h)) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DoStep: the step from t = %g s by %g s ends "
               "at a time that is not finite", tc, h);
        return fmi2Error;
    }
    /* "if the environment tries to compute past stopTime the FMU has to return fmi2Error"
     * (FMI 2.0, fmi2SetupExperiment); a master's last step may overshoot by round-off. */
    if (inst->stop_time_defined
        && tc + h > inst->stop_time + STOP_TIME_TOL * (fabs(inst->stop_time) > 1.0
                                                       ? fabs(inst->stop_time) : 1.0)) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DoStep: the step from t = %.17g s to %.17g s "
               "would pass stopTime = %.17g s set in fmi2SetupExperiment", tc, tc + h,
               inst->stop_time);
        return fmi2Error;
    }
    /* The real-time settings (solver.max_step, solver.fixed_step): their ranges were checked
     * when they were set, but an FMU state restored from bytes is not; a bad value is the
     * caller's error, before any work, and the instance stays as it was. */
    {
        double max_step, fixed_step;
        char why[256];
        if (hm_solver_settings(inst, &max_step, &fixed_step, why, sizeof why) != HM_OK) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DoStep: %s", why);
            return fmi2Error;
        }
        if (fixed_step > 0.0 && ceil(h / fixed_step - 1e-9) > (double)HM_MAX_FIXED_STEPS) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi2DoStep: parameter solver.fixed_step = %g s "
                   "would take %.0f steps over the communication step of %g s (at most %ld)",
                   fixed_step, ceil(h / fixed_step - 1e-9), h, (long)HM_MAX_FIXED_STEPS);
            return fmi2Error;
        }
    }
    inst->time = tc;
    if (hm_solver_integrate(inst, tc + h) != HM_OK
        || hm_check_bounds(inst, inst->time) != HM_OK) {
        hm_log(inst, fmi2Discard, HM_LOG_DISCARD, "fmi2DoStep from t = %.17g s to %.17g s stopped "
               "at t = %.17g s: %s", tc, tc + h, inst->time, inst->err);
        inst->last_successful_time = inst->time;
        inst->state = HM_ST_STEP_FAILED;
        return fmi2Discard;
    }
    inst->last_successful_time = inst->time;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    /* fmi2DoStep never returns fmi2Pending, so there is never a step to cancel. */
    hm_instance *inst = enter(c, "fmi2CancelStep", 0, FOR_CS);
    (void)inst;
    return fmi2Error;
}

static fmi2Status status_not_available(hm_instance *inst, const char *fname, fmi2StatusKind s)
{
    hm_log(inst, fmi2Discard, HM_LOG_DISCARD, "%s: status kind %d is not available (fmi2DoStep "
           "runs synchronously)", fname, (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    hm_instance *inst = enter(c, "fmi2GetStatus", MASK_CSStatus, FOR_CS);
    if (!inst || null_arg(inst, "fmi2GetStatus", "value", value)) return fmi2Error;
    return status_not_available(inst, "fmi2GetStatus", s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    hm_instance *inst = enter(c, "fmi2GetRealStatus", MASK_CSStatus, FOR_CS);
    if (!inst || null_arg(inst, "fmi2GetRealStatus", "value", value)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return status_not_available(inst, "fmi2GetRealStatus", s);
    *value = inst->last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    hm_instance *inst = enter(c, "fmi2GetIntegerStatus", MASK_CSStatus, FOR_CS);
    if (!inst || null_arg(inst, "fmi2GetIntegerStatus", "value", value)) return fmi2Error;
    return status_not_available(inst, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    hm_instance *inst = enter(c, "fmi2GetBooleanStatus", MASK_CSStatus, FOR_CS);
    if (!inst || null_arg(inst, "fmi2GetBooleanStatus", "value", value)) return fmi2Error;
    if (s != fmi2Terminated) return status_not_available(inst, "fmi2GetBooleanStatus", s);
    /* A failed step is reported by fmi2Discard; the model itself never asks to stop. */
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    hm_instance *inst = enter(c, "fmi2GetStringStatus", MASK_CSStatus, FOR_CS);
    if (!inst || null_arg(inst, "fmi2GetStringStatus", "value", value)) return fmi2Error;
    return status_not_available(inst, "fmi2GetStringStatus", s);
}
