/* sanitizer_driver.c - an FMI importer in C for the AddressSanitizer / UndefinedBehaviorSanitizer
 * / LeakSanitizer test: it dlopens an FMU binary built with -fsanitize=address,undefined and
 * drives it as a master would (CS and ME), then as a careless one would (bad arguments, calls in
 * the wrong state, corrupted and freed FMU states, double free, use after free).  Being
 * instrumented itself, it needs no LD_PRELOAD, and leak checking works at its exit.
 *
 *   sanitizer_driver <binary.so> <GUID> <n_reals> <vr of the input> <n_states> <n_events>
 *
 * Exit 0 when every check held; 1 with a message on stderr when one did not; the sanitizers
 * abort with their own report on anything they find. */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static int n_messages, n_bad_messages;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env; (void)name; (void)category;
    n_messages++;
    if (status >= fmi2Discard) n_bad_messages++;
    if (!message || !message[0]) n_bad_messages = -1000000;   /* an error must say why */
}

static fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};
static int failures;

#define CHECK(cond, what) do { if (!(cond)) { fprintf(stderr, "FAILED: %s (line %d)\n", what, \
                                                       __LINE__); failures++; } } while (0)
#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv)
{
    void *lib;
    const char *guid;
    int n_reals, nx, nz, i, k;
    fmi2ValueReference vr_in, all[4096];
    double values[4096], x[64], dx[64], z[64], t;
    fmi2Component cs, me, other;
    fmi2FMUstate s1 = NULL, s2 = NULL, s3 = NULL;
    fmi2EventInfo info;
    fmi2Boolean enter_event, terminate;
    size_t size;
    char *bytes;

    if (argc != 7) {
        fprintf(stderr, "usage: %s binary.so GUID n_reals vr_input n_states n_events\n", argv[0]);
        return 2;
    }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    guid = argv[2];
    n_reals = atoi(argv[3]);
    vr_in = (fmi2ValueReference)atoi(argv[4]);
    nx = atoi(argv[5]);
    nz = atoi(argv[6]);
    if (n_reals <= 0 || n_reals > 4096 || nx < 0 || nx > 64 || nz < 0 || nz > 64) return 2;
    for (i = 0; i < n_reals; i++) all[i] = (fmi2ValueReference)i;

    {
        LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment)
        LOAD(fmi2EnterInitializationMode) LOAD(fmi2ExitInitializationMode) LOAD(fmi2Terminate)
        LOAD(fmi2Reset) LOAD(fmi2GetReal) LOAD(fmi2SetReal) LOAD(fmi2DoStep)
        LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate)
        LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate)
        LOAD(fmi2NewDiscreteStates) LOAD(fmi2EnterContinuousTimeMode) LOAD(fmi2SetTime)
        LOAD(fmi2GetContinuousStates) LOAD(fmi2SetContinuousStates) LOAD(fmi2GetDerivatives)
        LOAD(fmi2GetEventIndicators) LOAD(fmi2CompletedIntegratorStep) LOAD(fmi2EnterEventMode)
        LOAD(fmi2GetDirectionalDerivative) LOAD(fmi2SetDebugLogging)

        /* ---- Co-Simulation as a master runs it -------------------------------------- */
        cs = fmi2Instantiate("cs", fmi2CoSimulation, guid, "", &callbacks, fmi2False, fmi2True);
        CHECK(cs != NULL, "instantiate CS");
        CHECK(fmi2SetDebugLogging(cs, fmi2True, 0, NULL) == fmi2OK, "debug logging on");
        CHECK(fmi2SetupExperiment(cs, fmi2True, 1e-6, 0.0, fmi2True, 1.0) == fmi2OK, "setup");
        CHECK(fmi2EnterInitializationMode(cs) == fmi2OK, "enter init");
        values[0] = 50.0;
        CHECK(fmi2SetReal(cs, &vr_in, 1, values) == fmi2OK, "set input");
        CHECK(fmi2ExitInitializationMode(cs) == fmi2OK, "exit init");
        for (k = 0, t = 0.0; k < 50; k++, t += 0.01)
            CHECK(fmi2DoStep(cs, t, 0.01, fmi2True) == fmi2OK, "doStep");
        CHECK(fmi2GetReal(cs, all, (size_t)n_reals, values) == fmi2OK, "get all reals");
        for (i = 0; i < n_reals; i++) CHECK(isfinite(values[i]), "finite reals");
        CHECK(fmi2GetFMUstate(cs, &s1) == fmi2OK && s1, "get state");
        CHECK(fmi2DoStep(cs, t, 0.01, fmi2True) == fmi2OK, "doStep after get state");
        CHECK(fmi2SetFMUstate(cs, s1) == fmi2OK, "set state");
        CHECK(fmi2GetFMUstate(cs, &s1) == fmi2OK, "overwrite state");
        CHECK(fmi2SerializedFMUstateSize(cs, s1, &size) == fmi2OK && size > 0, "state size");
        bytes = (char *)malloc(size);
        CHECK(fmi2SerializeFMUstate(cs, s1, bytes, size) == fmi2OK, "serialize");
        CHECK(fmi2DeSerializeFMUstate(cs, bytes, size, &s2) == fmi2OK && s2, "deserialize");
        CHECK(fmi2SetFMUstate(cs, s2) == fmi2OK, "set deserialized");
        /* corrupted bytes: every single-byte flip is refused or gives a state that runs */
        for (k = 0; k < (int)size; k += 7) {
            bytes[k] ^= 0x5A;
            if (fmi2DeSerializeFMUstate(cs, bytes, size, &s3) == fmi2OK) {
                (void)fmi2SetFMUstate(cs, s3);
                (void)fmi2DoStep(cs, t, 0.001, fmi2True);
                (void)fmi2GetReal(cs, all, (size_t)n_reals, values);
                (void)fmi2Reset(cs);
                (void)fmi2SetupExperiment(cs, fmi2False, 0.0, 0.0, fmi2True, 1.0);
                (void)fmi2EnterInitializationMode(cs);
                (void)fmi2ExitInitializationMode(cs);
                t = 0.0;
            }
            bytes[k] ^= 0x5A;
        }
        CHECK(fmi2DeSerializeFMUstate(cs, bytes, size - 1, &s3) == fmi2Error, "short bytes");
        free(bytes);
        CHECK(fmi2FreeFMUstate(cs, &s2) == fmi2OK && s2 == NULL, "free state");
        CHECK(fmi2SetFMUstate(cs, s1) == fmi2OK, "set state again");
        CHECK(fmi2Terminate(cs) == fmi2OK, "terminate");
        CHECK(fmi2DoStep(cs, t, 0.01, fmi2True) == fmi2Error, "doStep after terminate");
        CHECK(fmi2Reset(cs) == fmi2OK, "reset");
        /* s1 and s3 are left to fmi2FreeInstance */

        /* ---- Model Exchange with explicit Euler ------------------------------------- */
        me = fmi2Instantiate("me", fmi2ModelExchange, guid, "", &callbacks, fmi2False, fmi2False);
        CHECK(me != NULL, "instantiate ME");
        CHECK(fmi2SetupExperiment(me, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "ME setup");
        CHECK(fmi2EnterInitializationMode(me) == fmi2OK, "ME enter init");
        CHECK(fmi2ExitInitializationMode(me) == fmi2OK, "ME exit init");
        CHECK(fmi2NewDiscreteStates(me, &info) == fmi2OK, "new discrete states");
        CHECK(fmi2EnterContinuousTimeMode(me) == fmi2OK, "continuous");
        CHECK(fmi2GetContinuousStates(me, x, (size_t)nx) == fmi2OK, "get x");
        for (k = 1; k <= 200; k++) {
            CHECK(fmi2GetDerivatives(me, dx, (size_t)nx) == fmi2OK, "derivatives");
            for (i = 0; i < nx; i++) x[i] += 1e-5 * dx[i];
            CHECK(fmi2SetTime(me, 1e-5 * k) == fmi2OK, "set time");
            CHECK(fmi2SetContinuousStates(me, x, (size_t)nx) == fmi2OK, "set x");
            CHECK(fmi2GetEventIndicators(me, z, (size_t)nz) == fmi2OK, "indicators");
            CHECK(fmi2CompletedIntegratorStep(me, fmi2True, &enter_event, &terminate) == fmi2OK,
                  "completed step");
            if (enter_event) {
                CHECK(fmi2EnterEventMode(me) == fmi2OK, "enter event mode");
                CHECK(fmi2NewDiscreteStates(me, &info) == fmi2OK, "event iteration");
                CHECK(fmi2EnterContinuousTimeMode(me) == fmi2OK, "back to continuous");
            }
        }
        {
            fmi2ValueReference known = vr_in, unknown = 0;
            double seed = 1.0, out = 0.0;
            CHECK(fmi2GetDirectionalDerivative(me, &unknown, 1, &known, 1, &seed, &out)
                  == fmi2Error, "directional derivative of a parameter");
        }
        CHECK(fmi2GetDerivatives(me, dx, 1000) == fmi2Error, "wrong nx");
        CHECK(fmi2Terminate(me) == fmi2OK, "ME terminate");

        /* ---- a careless importer ---------------------------------------------------- */
        other = fmi2Instantiate("x", fmi2CoSimulation, "{not-the-guid}", "", &callbacks, 0, 0);
        CHECK(other == NULL, "wrong GUID");
        CHECK(fmi2Instantiate("", fmi2CoSimulation, guid, "", &callbacks, 0, 0) == NULL, "no name");
        CHECK(fmi2Instantiate("x", (fmi2Type)7, guid, "", &callbacks, 0, 0) == NULL, "bad type");
        CHECK(fmi2Instantiate("x", fmi2CoSimulation, guid, "", NULL, 0, 0) == NULL, "no callbacks");
        CHECK(fmi2DoStep(NULL, 0.0, 0.1, 0) == fmi2Error, "NULL instance");
        CHECK(fmi2GetReal(cs, NULL, 1, values) == fmi2Error, "NULL vr in instantiated");
        values[0] = INFINITY;
        CHECK(fmi2SetReal(cs, &vr_in, 1, values) == fmi2Error, "inf refused");
        all[0] = (fmi2ValueReference)n_reals + 5;
        CHECK(fmi2SetReal(cs, all, 1, values) == fmi2Error, "bad vr");
        all[0] = 0;
        CHECK(fmi2SetFMUstate(cs, (fmi2FMUstate)values) == fmi2Error, "foreign state pointer");
        s2 = s1;
        fmi2FreeInstance(cs);                    /* frees s1 and s3 too */
        CHECK(fmi2SetFMUstate(me, s2) == fmi2Error, "state of a freed instance");
        CHECK(fmi2Reset(cs) == fmi2Error, "use after free");
        CHECK(fmi2GetReal(cs, all, 1, values) == fmi2Error, "use after free (get)");
        fmi2FreeInstance(cs);                    /* double free: refused */
        fmi2FreeInstance(me);
        fmi2FreeInstance(me);
        fmi2FreeInstance(NULL);
    }
    if (n_bad_messages < 0) {
        fprintf(stderr, "FAILED: an error was logged without a message\n");
        failures++;
    }
    if (dlclose(lib) != 0) failures++;
    printf("%d checks failed, %d messages logged (%d errors or discards)\n", failures, n_messages,
           n_bad_messages);
    return failures ? 1 : 0;
}
