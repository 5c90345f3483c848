/* fmi3.c - the FMI 3.0 functions of a hydromech FMU (Model Exchange and Co-Simulation in one
 * binary), as a thin layer over the FMI 2.0 implementation in fmi2.c.
 *
 * The two standards share their state machines for what this runtime offers (real variables,
 * state events, an embedded solver), so every FMI 3 function translates its arguments and calls
 * the fmi2 function that holds the one implementation of the checks, the state machine, the
 * solver calls and the FMU state; nothing is done twice.  What FMI 3 adds is handled here:
 *  - logging through fmi3LogMessageCallback: a bridge logger is given to fmi2Instantiate, and
 *    it renames the FMI 2 function names in messages to the FMI 3 functions the importer called;
 *  - the independent variable (time) and the event indicators are Float64 variables with value
 *    references of their own (hm_fmi3_vr_time, then one per indicator, in hm_variables.c), as
 *    FMI 3 requires; they are read-only;
 *  - fmi3DoStep's extra results, and its fmi3Discard, which FMI 3 allows only "if the FMU is in
 *    the same state as before the call": a failed step is rolled back to where it started;
 *  - what FMI 3 allows and FMI 2 does not: start values from fmi3GetFloat64 in Instantiated,
 *    continuous states set by fmi3SetFloat64 in Model Exchange's Event and Continuous-Time
 *    Mode, derivatives and nominals in Initialization Mode (on the same instance data).
 * What the FMU does not offer (clocks, types other than Float64, configuration mode, event mode
 * in Co-Simulation, scheduled execution, adjoint derivatives) returns fmi3Error with a message
 * naming the function. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "hm_runtime.h"

/* Generated into hm_variables.c of an FMI 3 build: the value reference of time; the event
 * indicators follow it (hm_fmi3_vr_time + 1 + i for indicator i). */
extern const unsigned int hm_fmi3_vr_time;

/* What an FMI 3 instance needs beyond fmi2.c's: the importer's log callback and environment
 * (for the bridge logger), and the FMU state fmi3DoStep rolls back to when a step fails. */
typedef struct {
    fmi3LogMessageCallback  log;
    fmi3InstanceEnvironment env;
    const char             *instantiate;   /* the fmi3Instantiate... function called */
    fmi2FMUstate            before_step;   /* owned by the instance: freed with it */
} hm3_bridge;

/* FMI 2 names in messages that are not just the fmi3 name with another prefix. */
static const char *const renamed[][2] = {
    {"fmi2GetReal", "fmi3GetFloat64"},
    {"fmi2SetReal", "fmi3SetFloat64"},
    {"fmi2SetupExperiment", "fmi3EnterInitializationMode"},
    {"fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"},
    {"fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"},
    {"fmi2GetFMUstate", "fmi3GetFMUState"},
    {"fmi2SetFMUstate", "fmi3SetFMUState"},
    {"fmi2FreeFMUstate", "fmi3FreeFMUState"},
    {"fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"},
    {"fmi2SerializeFMUstate", "fmi3SerializeFMUState"},
    {"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"},
    {"fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives"},
};

static int ident_char(char ch)
{
    return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9')
           || ch == '_';
}

/* Copy msg to out, each fmi2 identifier replaced by its FMI 3 counterpart. */
static void rename_functions(const hm3_bridge *b, const char *msg, char *out, size_t size)
{
    size_t j = 0;
    while (*msg && j + 1 < size) {
        if (strncmp(msg, "fmi2", 4) == 0 && (j == 0 || !ident_char(out[j - 1]))) {
            size_t n = 4, k;
            const char *to = NULL;
            while (ident_char(msg[n])) n++;
            for (k = 0; k < sizeof renamed / sizeof renamed[0]; k++)
                if (strlen(renamed[k][0]) == n && strncmp(msg, renamed[k][0], n) == 0)
                    to = renamed[k][1];
            if (!to && n == 15 && strncmp(msg, "fmi2Instantiate", n) == 0) to = b->instantiate;
            if (to) {
                size_t len = strlen(to);
                if (j + len + 1 >= size) break;
                memcpy(out + j, to, len);
                j += len;
                msg += n;
                continue;
            }
            if (j + 5 >= size) break;
            memcpy(out + j, "fmi3", 4);
            j += 4;
            msg += 4;
            continue;
        }
        out[j++] = *msg++;
    }
    out[j] = '\0';
}

/* The fmi2CallbackLogger given to fmi2Instantiate: the runtime's message is a printf format
 * (hm_log escapes '%'); FMI 3 messages are plain text. */
static void bridge_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                          fmi2String category, fmi2String message, ...)
{
    const hm3_bridge *b = (const hm3_bridge *)env;
    char text[1400], renamed_text[1600];
    va_list ap;

    (void)name;   /* FMI 3 messages carry no instance name: the environment identifies it */
    if (!b || !b->log || !message) return;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    rename_functions(b, text, renamed_text, sizeof renamed_text);
    b->log(b->env, (fmi3Status)status, category, renamed_text);
}

/* The instance behind an fmi3Instance, or NULL for a pointer that is not a live instance of
 * this binary (looked up before it is dereferenced, as in fmi2.c). */
static hm_instance *live(fmi3Instance c)
{
    hm_instance *inst = (hm_instance *)c;
    if (!hm_live_has(c, HM_LIVE_INSTANCE) || inst->magic != HM_MAGIC) return NULL;
    return inst;
}

/* fmi3Error, with a message naming the function, for what this FMU does not provide. */
static fmi3Status unsupported(fmi3Instance c, const char *fname, const char *why)
{
    hm_instance *inst = live(c);
    if (inst) hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: not supported by this FMU (%s)", fname,
                     why);
    return fmi3Error;
}

static int null_arg(hm_instance *inst, const char *fname, const char *arg, const void *p)
{
    if (p) return 0;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: argument %s is NULL", fname, arg);
    return 1;
}

/* FMI 3 passes array sizes twice (valueReferences, values); for scalars they must agree. */
static int count_mismatch(hm_instance *inst, const char *fname, size_t nvr, size_t nvalues)
{
    if (nvr == nvalues) return 0;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: nValues = %lu, but %lu value references were "
           "given (every variable of this model is a scalar)", fname, (unsigned long)nvalues,
           (unsigned long)nvr);
    return 1;
}

static fmi3Status to3(fmi2Status s) { return s > fmi2Fatal ? fmi3Error : (fmi3Status)s; }

/* The bridge of an instance fmi3Instantiate... made, or NULL (the binary also exports
 * fmi2Instantiate, whose caller owns its environment). */
static hm3_bridge *bridge_of(const hm_instance *inst)
{
    return inst->cb.logger == bridge_logger ? (hm3_bridge *)inst->cb.componentEnvironment : NULL;
}

/* ------------------------------------------------------------------------------------------ */
/* Creation, destruction, logging                                                               */

const char *fmi3GetVersion(void) { return fmi3Version; }

static fmi3Instance instantiate(const char *fname, fmi2Type type, fmi3String instanceName,
                                fmi3String token, fmi3Boolean visible, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage)
{
    hm3_bridge *b = (hm3_bridge *)calloc(1, sizeof(hm3_bridge));
    /* the allocators are not used: the runtime allocates with calloc/free itself */
    const fmi2CallbackFunctions cb = {bridge_logger, calloc, free, NULL, b};
    fmi2Component c;

    if (!b) {
        if (logMessage) logMessage(env, fmi3Error, "logStatusError", "out of memory");
        return NULL;
    }
    b->log = logMessage;
    b->env = env;
    b->instantiate = fname;
    c = fmi2Instantiate(instanceName, type, token, NULL, &cb, visible, loggingOn);
    if (!c) free(b);
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)resourcePath;   /* the FMU has no resources */
    return instantiate("fmi3InstantiateModelExchange", fmi2ModelExchange, instanceName,
                       instantiationToken, visible, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    /* fmi3DoStep never returns early and offers no intermediate update
     * (mightReturnEarlyFromDoStep, providesIntermediateUpdate are false), so these are unused */
    (void)resourcePath; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no "
                       "event mode in Co-Simulation (hasEventMode=\"false\"): it handles its "
                       "events inside fmi3DoStep");
        return NULL;
    }
    return instantiate("fmi3InstantiateCoSimulation", fmi2CoSimulation, instanceName,
                       instantiationToken, visible, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: not supported by this FMU (it offers "
                   "Model Exchange and Co-Simulation only)");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    hm_instance *inst = live(instance);
    hm3_bridge *bridge;
    if (!inst) return;
    /* still used by fmi2FreeInstance's logging, so freed after it (its before_step state goes
     * with the instance's other FMU states) */
    bridge = bridge_of(inst);
    fmi2FreeInstance(inst);
    free(bridge);
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    return to3(fmi2SetDebugLogging(instance, loggingOn, nCategories, categories));
}

/* ------------------------------------------------------------------------------------------ */
/* Initialization, termination                                                                  */

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    /* FMI 3 folds fmi2SetupExperiment into this call */
    fmi2Status s = fmi2SetupExperiment(instance, toleranceDefined, tolerance, startTime,
                                       stopTimeDefined, stopTime);
    if (s > fmi2Warning) return to3(s);
    return to3(fmi2EnterInitializationMode(instance));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    return to3(fmi2ExitInitializationMode(instance));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return to3(fmi2EnterEventMode(instance));
}

fmi3Status fmi3Terminate(fmi3Instance instance) { return to3(fmi2Terminate(instance)); }

fmi3Status fmi3Reset(fmi3Instance instance) { return to3(fmi2Reset(instance)); }

/* ------------------------------------------------------------------------------------------ */
/* Float64 variables                                                                            */

static int is_time(fmi3ValueReference vr) { return vr == hm_fmi3_vr_time; }

static int indicator_of(fmi3ValueReference vr)
{
    if (vr > hm_fmi3_vr_time && vr - hm_fmi3_vr_time <= (fmi3ValueReference)hm_n_events)
        return (int)(vr - hm_fmi3_vr_time - 1);
    return -1;
}

/* fmi3GetFloat64 in Instantiated: FMI 3 (unlike FMI 2) allows it, for "the current start
 * values as defined in modelDescription.xml or as set by fmi3Set{VariableType}"; r[] holds
 * them until initialization computes the rest.  A calculated variable has none yet. */
static fmi3Status get_start_values(hm_instance *inst, const fmi3ValueReference vr[], size_t n,
                                   fmi3Float64 values[])
{
    const char *fname = "fmi3GetFloat64";
    size_t i;
    for (i = 0; i < n; i++) {
        if (is_time(vr[i])) continue;
        if (vr[i] >= (fmi3ValueReference)hm_n_reals && indicator_of(vr[i]) < 0) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: value reference %u is not a variable of "
                   "model '%s'", fname, vr[i], hm_model_name);
            return fmi3Error;
        }
        if (indicator_of(vr[i]) >= 0 || vr[i] >= (fmi3ValueReference)hm_n_var_kind
            || hm_var_kind[vr[i]] == HM_VAR_CALCULATED) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: %s (vr %u) is calculated and has no value "
                   "before fmi3EnterInitializationMode (only variables with a start value do)",
                   fname, indicator_of(vr[i]) >= 0 ? "an event indicator" : hm_names[vr[i]],
                   vr[i]);
            return fmi3Error;
        }
    }
    for (i = 0; i < n; i++) values[i] = is_time(vr[i]) ? inst->time : inst->r[vr[i]];
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    const char *fname = "fmi3GetFloat64";
    hm_instance *inst = live(instance);
    fmi2ValueReference *vrs = NULL;
    double *got = NULL, *z = NULL;
    size_t i, n = 0;
    int need_z = 0;
    fmi2Status s;

    if (!inst) return fmi3Error;
    if (nValueReferences == 0) return fmi3OK;
    if (null_arg(inst, fname, "valueReferences", valueReferences)
        || null_arg(inst, fname, "values", values)
        || count_mismatch(inst, fname, nValueReferences, nValues))
        return fmi3Error;
    if (inst->state == HM_ST_INSTANTIATED) {
        hm_log(inst, fmi2OK, HM_LOG_CALLS, "%s", fname);
        return get_start_values(inst, valueReferences, nValueReferences, values);
    }
    vrs = (fmi2ValueReference *)calloc(nValueReferences + 1, sizeof(fmi2ValueReference));
    got = (double *)calloc(nValueReferences + 1, sizeof(double));
    z = (double *)calloc((size_t)(hm_n_events > 0 ? hm_n_events : 1), sizeof(double));
    if (!vrs || !got || !z) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: out of memory", fname);
        s = fmi2Error;
        goto done;
    }
    /* The model's own reals go to fmi2GetReal in one call, which checks the state and the
     * value references and brings derived values up to date. */
    for (i = 0; i < nValueReferences; i++) {
        fmi3ValueReference vr = valueReferences[i];
        if (is_time(vr)) continue;
        if (indicator_of(vr) >= 0) { need_z = 1; continue; }
        vrs[n++] = vr;
    }
    /* time or indicators alone: one real still goes along, for the state check and the
     * update of r[] the indicators are computed from */
    if (n == 0) vrs[n++] = 0;
    s = fmi2GetReal(instance, vrs, n, got);
    if (s > fmi2Warning) goto done;
    if (need_z && hm_n_events > 0)
        hm_event_indicators(&inst->ctx, inst->time, inst->r, inst->modes, z);
    for (i = 0, n = 0; i < nValueReferences; i++) {
        fmi3ValueReference vr = valueReferences[i];
        int k = indicator_of(vr);
        if (is_time(vr)) values[i] = inst->time;
        else if (k >= 0) values[i] = z[k];
        else values[i] = got[n++];
    }
done:
    free(vrs); free(got); free(z);
    return to3(s);
}

static int state_index(fmi3ValueReference vr)
{
    int i;
    for (i = 0; i < hm_n_states; i++)
        if ((fmi3ValueReference)hm_states[i] == vr) return i;
    return -1;
}

/* fmi3SetFloat64 in Model Exchange's Event and Continuous-Time Mode, where FMI 3 (unlike
 * FMI 2, whose fmi2SetReal refuses them there) lets the importer set continuous states too,
 * as fmi3SetContinuousStates does: the other variables go through fmi2SetReal's checks
 * first, then the states are written; all or nothing. */
static fmi3Status set_with_states(hm_instance *inst, const fmi3ValueReference vr[], size_t n,
                                  const fmi3Float64 values[])
{
    const char *fname = "fmi3SetFloat64";
    fmi2ValueReference *other_vr;
    double *other_val;
    size_t i, n_other = 0;
    fmi2Status s = fmi2OK;

    if (null_arg(inst, fname, "values", values)) return fmi3Error;
    for (i = 0; i < n; i++) {
        if (state_index(vr[i]) >= 0 && !isfinite(values[i])) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: value for state %s (vr %u) is %g; values "
                   "must be finite", fname, hm_names[vr[i]], vr[i], values[i]);
            return fmi3Error;
        }
    }
    other_vr = (fmi2ValueReference *)calloc(n, sizeof(fmi2ValueReference));
    other_val = (double *)calloc(n, sizeof(double));
    if (!other_vr || !other_val) {
        hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: out of memory", fname);
        free(other_vr); free(other_val);
        return fmi3Error;
    }
    for (i = 0; i < n; i++) {
        if (state_index(vr[i]) >= 0) continue;
        other_vr[n_other] = vr[i];
        other_val[n_other++] = values[i];
    }
    if (n_other > 0) s = fmi2SetReal(inst, other_vr, n_other, other_val);
    else hm_log(inst, fmi2OK, HM_LOG_CALLS, "%s", fname);
    free(other_vr); free(other_val);
    if (s > fmi2Warning) return to3(s);
    for (i = 0; i < n; i++) {
        if (state_index(vr[i]) < 0) continue;
        inst->r[vr[i]] = values[i];
        inst->dirty = 1;   /* derived values are stale, as after fmi3SetContinuousStates */
    }
    return to3(s);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    const char *fname = "fmi3SetFloat64";
    hm_instance *inst = live(instance);
    size_t i;

    if (!inst) return fmi3Error;
    if (nValueReferences == 0) return fmi3OK;
    if (null_arg(inst, fname, "valueReferences", valueReferences)
        || count_mismatch(inst, fname, nValueReferences, nValues))
        return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {
        fmi3ValueReference vr = valueReferences[i];
        if (is_time(vr) || indicator_of(vr) >= 0) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: vr %u is %s and cannot be set", fname,
                   vr, is_time(vr) ? "the independent variable time (use fmi3SetTime or "
                   "fmi3DoStep)" : "an event indicator, calculated by the model");
            return fmi3Error;
        }
    }
    if (inst->type == fmi2ModelExchange && (inst->state & (HM_ST_EVENT | HM_ST_CONTINUOUS)))
        return set_with_states(inst, valueReferences, nValueReferences, values);
    /* fmi3ValueReference and fmi2ValueReference are both 32-bit unsigned */
    return to3(fmi2SetReal(instance, (const fmi2ValueReference *)valueReferences,
                           nValueReferences, values));
}

/* The model has only Float64 variables: other types are fine for no variables, an error for
 * any. */
static fmi3Status no_such_type(fmi3Instance c, const char *fname, const char *type,
                               const fmi3ValueReference vr[], size_t nvr)
{
    hm_instance *inst = live(c);
    if (!inst) return fmi3Error;
    if (nvr == 0) return fmi3OK;
    hm_log(inst, fmi2Error, HM_LOG_ERROR, "%s: model '%s' has no %s variables (asked for vr %u)",
           fname, hm_model_name, type, vr ? vr[0] : 0u);
    return fmi3Error;
}

#define HM_NO_TYPE(T)                                                                          \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference valueReferences[],   \
                          size_t nValueReferences, fmi3##T values[], size_t nValues)           \
    {                                                                                          \
        (void)values; (void)nValues;                                                           \
        return no_such_type(instance, "fmi3Get" #T, #T, valueReferences, nValueReferences);    \
    }                                                                                          \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference valueReferences[],   \
                          size_t nValueReferences, const fmi3##T values[], size_t nValues)     \
    {                                                                                          \
        (void)values; (void)nValues;                                                           \
        return no_such_type(instance, "fmi3Set" #T, #T, valueReferences, nValueReferences);    \
    }
HM_NO_TYPE(Float32)
HM_NO_TYPE(Int8)
HM_NO_TYPE(UInt8)
HM_NO_TYPE(Int16)
HM_NO_TYPE(UInt16)
HM_NO_TYPE(Int32)
HM_NO_TYPE(UInt32)
HM_NO_TYPE(Int64)
HM_NO_TYPE(UInt64)
HM_NO_TYPE(Boolean)
HM_NO_TYPE(String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return no_such_type(instance, "fmi3GetBinary", "Binary", valueReferences, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return no_such_type(instance, "fmi3SetBinary", "Binary", valueReferences, nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    (void)values;
    return no_such_type(instance, "fmi3GetClock", "Clock", valueReferences, nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    (void)values;
    return no_such_type(instance, "fmi3SetClock", "Clock", valueReferences, nValueReferences);
}

/* ------------------------------------------------------------------------------------------ */
/* Dependencies, derivatives                                                                    */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies",
                       "the dependencies are in the ModelStructure of modelDescription.xml");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents;
    (void)elementIndicesOfIndependents; (void)dependencyKinds; (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies",
                       "the dependencies are in the ModelStructure of modelDescription.xml");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                        const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns,
                                        const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    const char *fname = "fmi3GetDirectionalDerivative";
    hm_instance *inst = live(instance);
    if (!inst) return fmi3Error;
    if (count_mismatch(inst, fname, nKnowns, nSeed)
        || count_mismatch(inst, fname, nUnknowns, nSensitivity))
        return fmi3Error;
    return to3(fmi2GetDirectionalDerivative(instance, (const fmi2ValueReference *)unknowns,
                                            nUnknowns, (const fmi2ValueReference *)knowns,
                                            nKnowns, seed, sensitivity));
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed;
    (void)sensitivity; (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative",
                       "providesAdjointDerivatives=\"false\"; use fmi3GetDirectionalDerivative");
}

/* ------------------------------------------------------------------------------------------ */
/* FMU state: fmi2.c's snapshots                                                                */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return to3(fmi2GetFMUstate(instance, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    return to3(fmi2SetFMUstate(instance, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return to3(fmi2FreeFMUstate(instance, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    return to3(fmi2SerializedFMUstateSize(instance, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    return to3(fmi2SerializeFMUstate(instance, FMUState, (fmi2Byte *)serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    return to3(fmi2DeSerializeFMUstate(instance, (const fmi2Byte *)serializedState, size,
                                       FMUState));
}

/* ------------------------------------------------------------------------------------------ */
/* Configuration mode, clocks, scheduled execution: not offered                                 */

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterConfigurationMode", "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3ExitConfigurationMode", "no structural parameters");
}

#define HM_NO_CLOCK(fn, ...)                                                                   \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference valueReferences[],           \
                  size_t nValueReferences, __VA_ARGS__)                                        \
    {                                                                                          \
        (void)valueReferences; (void)nValueReferences;                                         \
        return unsupported(instance, #fn, "the model has no clocks");                          \
    }
HM_NO_CLOCK(fmi3GetIntervalDecimal, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
HM_NO_CLOCK(fmi3GetIntervalFraction, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
            fmi3IntervalQualifier qualifiers[])
HM_NO_CLOCK(fmi3GetShiftDecimal, fmi3Float64 shifts[])
HM_NO_CLOCK(fmi3GetShiftFraction, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
HM_NO_CLOCK(fmi3SetIntervalDecimal, const fmi3Float64 intervals[])
HM_NO_CLOCK(fmi3SetIntervalFraction, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
HM_NO_CLOCK(fmi3SetShiftDecimal, const fmi3Float64 shifts[])
HM_NO_CLOCK(fmi3SetShiftFraction, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EvaluateDiscreteStates",
                       "providesEvaluateDiscreteStates=\"false\"");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference; (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition", "no Scheduled Execution");
}

/* ------------------------------------------------------------------------------------------ */
/* Model Exchange                                                                               */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    const char *fname = "fmi3UpdateDiscreteStates";
    hm_instance *inst = live(instance);
    fmi2EventInfo ei;
    fmi2Status s;

    if (!inst) return fmi3Error;
    if (null_arg(inst, fname, "discreteStatesNeedUpdate", discreteStatesNeedUpdate)
        || null_arg(inst, fname, "terminateSimulation", terminateSimulation)
        || null_arg(inst, fname, "nominalsOfContinuousStatesChanged",
                    nominalsOfContinuousStatesChanged)
        || null_arg(inst, fname, "valuesOfContinuousStatesChanged",
                    valuesOfContinuousStatesChanged)
        || null_arg(inst, fname, "nextEventTimeDefined", nextEventTimeDefined)
        || null_arg(inst, fname, "nextEventTime", nextEventTime))
        return fmi3Error;
    memset(&ei, 0, sizeof ei);
    s = fmi2NewDiscreteStates(instance, &ei);
    if (s > fmi2Warning) return to3(s);
    *discreteStatesNeedUpdate = ei.newDiscreteStatesNeeded ? fmi3True : fmi3False;
    *terminateSimulation = ei.terminateSimulation ? fmi3True : fmi3False;
    *nominalsOfContinuousStatesChanged = ei.nominalsOfContinuousStatesChanged ? fmi3True
                                                                              : fmi3False;
    *valuesOfContinuousStatesChanged = ei.valuesOfContinuousStatesChanged ? fmi3True : fmi3False;
    *nextEventTimeDefined = ei.nextEventTimeDefined ? fmi3True : fmi3False;
    *nextEventTime = ei.nextEventTime;
    return to3(s);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return to3(fmi2EnterContinuousTimeMode(instance));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    hm_instance *inst = live(instance);
    fmi2Boolean enter = fmi2False, terminate = fmi2False;
    fmi2Status s;

    if (!inst) return fmi3Error;
    if (null_arg(inst, "fmi3CompletedIntegratorStep", "enterEventMode", enterEventMode)
        || null_arg(inst, "fmi3CompletedIntegratorStep", "terminateSimulation",
                    terminateSimulation))
        return fmi3Error;
    s = fmi2CompletedIntegratorStep(instance, noSetFMUStatePriorToCurrentPoint, &enter,
                                    &terminate);
    *enterEventMode = enter ? fmi3True : fmi3False;
    *terminateSimulation = terminate ? fmi3True : fmi3False;
    return to3(s);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    return to3(fmi2SetTime(instance, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    return to3(fmi2SetContinuousStates(instance, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    hm_instance *inst = live(instance);
    /* FMI 3 also allows it in Initialization Mode, where fmi2GetDerivatives does not: there the
     * derivatives are read as the reals they are (fmi2GetReal brings them up to date) */
    if (inst && inst->state == HM_ST_INIT && inst->type == fmi2ModelExchange
        && nContinuousStates == (size_t)hm_n_states && hm_n_states > 0 && derivatives) {
        fmi2ValueReference *vrs = (fmi2ValueReference *)calloc((size_t)hm_n_states,
                                                               sizeof(fmi2ValueReference));
        fmi2Status s;
        int i;
        if (!vrs) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi3GetContinuousStateDerivatives: out of "
                   "memory");
            return fmi3Error;
        }
        for (i = 0; i < hm_n_states; i++) vrs[i] = (fmi2ValueReference)hm_ders[i];
        s = fmi2GetReal(instance, vrs, (size_t)hm_n_states, derivatives);
        free(vrs);
        return to3(s);
    }
    return to3(fmi2GetDerivatives(instance, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    return to3(fmi2GetEventIndicators(instance, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    return to3(fmi2GetContinuousStates(instance, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    hm_instance *inst = live(instance);
    /* FMI 3 also allows it in Initialization Mode; the nominals are constants of the model */
    if (inst && inst->state == HM_ST_INIT && inst->type == fmi2ModelExchange) {
        int i;
        if (nContinuousStates != (size_t)hm_n_states) {
            hm_log(inst, fmi2Error, HM_LOG_ERROR, "fmi3GetNominalsOfContinuousStates: "
                   "nContinuousStates = %lu, but model '%s' has %d",
                   (unsigned long)nContinuousStates, hm_model_name, hm_n_states);
            return fmi3Error;
        }
        if (hm_n_states > 0 && null_arg(inst, "fmi3GetNominalsOfContinuousStates", "nominals",
                                        nominals))
            return fmi3Error;
        for (i = 0; i < hm_n_states; i++) nominals[i] = hm_nominal[i];
        return fmi3OK;
    }
    return to3(fmi2GetNominalsOfContinuousStates(instance, nominals, nContinuousStates));
}

/* The two counts of FMI 3.0's Model Exchange interface: checked like every getter. */
static fmi3Status get_count(fmi3Instance instance, const char *fname, const char *arg,
                            size_t *out, int n)
{
    hm_instance *inst = live(instance);
    if (!inst || null_arg(inst, fname, arg, out)) return fmi3Error;
    *out = (size_t)n;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    return get_count(instance, "fmi3GetNumberOfEventIndicators", "nEventIndicators",
                     nEventIndicators, hm_n_events);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    return get_count(instance, "fmi3GetNumberOfContinuousStates", "nContinuousStates",
                     nContinuousStates, hm_n_states);
}

/* ------------------------------------------------------------------------------------------ */
/* Co-Simulation                                                                                */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterStepMode",
                       "no event mode in Co-Simulation (hasEventMode=\"false\")");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    (void)orders; (void)values; (void)nValues; (void)valueReferences;
    if (nValueReferences == 0) return live(instance) ? fmi3OK : fmi3Error;
    return unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder=\"0\"");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    const char *fname = "fmi3DoStep";
    hm_instance *inst = live(instance);
    hm3_bridge *b;
    fmi2Status s;
    int saved = 0, calls_logged;

    if (!inst) return fmi3Error;
    if (null_arg(inst, fname, "eventHandlingNeeded", eventHandlingNeeded)
        || null_arg(inst, fname, "terminateSimulation", terminateSimulation)
        || null_arg(inst, fname, "earlyReturn", earlyReturn)
        || null_arg(inst, fname, "lastSuccessfulTime", lastSuccessfulTime))
        return fmi3Error;
    /* the state to roll back to (one per instance, overwritten at every step: a copy of r[]) */
    b = bridge_of(inst);
    calls_logged = inst->log_on[HM_LOG_CALLS];
    inst->log_on[HM_LOG_CALLS] = 0;   /* the importer did not call fmi3GetFMUState */
    if (b && inst->state == HM_ST_STEP_COMPLETE)
        saved = fmi2GetFMUstate(instance, &b->before_step) == fmi2OK;
    inst->log_on[HM_LOG_CALLS] = calls_logged;
    s = fmi2DoStep(instance, currentCommunicationPoint, communicationStepSize,
                   noSetFMUStatePriorToCurrentPoint);
    if (s == fmi2Discard) {
        if (saved) {
            /* the work was done: the statistics keep counting it */
            hm_stats stats = inst->stats;
            int restored;
            inst->log_on[HM_LOG_CALLS] = 0;
            restored = fmi2SetFMUstate(instance, b->before_step) == fmi2OK;
            inst->log_on[HM_LOG_CALLS] = calls_logged;
            if (restored) {
                inst->stats = stats;
                hm_log(inst, fmi2Discard, HM_LOG_DISCARD, "%s: the FMU is back at t = %.17g s, "
                       "as before the call; a smaller communication step may succeed", fname,
                       inst->time);
            } else {
                s = fmi2Error;   /* not the same state as before: the standard's fmi3Error */
            }
        } else {
            s = fmi2Error;
        }
    }
    /* events are handled inside the step; it never returns early, nor asks to stop */
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    *terminateSimulation = fmi3False;
    *lastSuccessfulTime = inst->time;
    return to3(s);
}
