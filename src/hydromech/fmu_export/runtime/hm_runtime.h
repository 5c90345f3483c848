/* hm_runtime.h - internals shared by the files of the fixed hydromech runtime:
 *   instance.c  an FMU instance: allocation, logging, checked model evaluation, event modes
 *   fmi2.c      the FMI 2.0 functions (ME and CS) and their state machine
 *   solver.c    the embedded Rodas4 integrator with event location, used by fmi2DoStep
 *   linalg.c    dense LU (also offered to the generated code through hm_model.h)
 * Nothing here is seen by the generated model.c, which only knows hm_model.h. */
#ifndef HM_RUNTIME_H
#define HM_RUNTIME_H

#include "fmi2Functions.h"
#include "hm_model.h"

/* States of the FMI 2.0 state machines (ME and CS share one set; bit flags so that a function's
 * set of allowed states is one mask). */
#define HM_ST_INSTANTIATED   (1 << 0)
#define HM_ST_INIT           (1 << 1)
#define HM_ST_EVENT          (1 << 2)   /* ME */
#define HM_ST_CONTINUOUS     (1 << 3)   /* ME */
#define HM_ST_STEP_COMPLETE  (1 << 4)   /* CS */
#define HM_ST_STEP_FAILED    (1 << 5)   /* CS, after fmi2DoStep returned fmi2Discard */
#define HM_ST_TERMINATED     (1 << 6)
#define HM_ST_ERROR          (1 << 7)

/* Log categories, in the order of the LogCategories the exporter writes to modelDescription.xml.
 * Errors, discards and warnings are always passed to the logger; the rest only when debug
 * logging is on for that category. */
enum {
    HM_LOG_ERROR,      /* logStatusError */
    HM_LOG_DISCARD,    /* logStatusDiscard */
    HM_LOG_WARNING,    /* logStatusWarning */
    HM_LOG_EVENTS,     /* logEvents: located events and mode changes */
    HM_LOG_SOLVER,     /* logSolver: integrator statistics and failures */
    HM_LOG_CALLS,      /* logCalls: FMI function calls */
    HM_N_LOG
};
extern const char *const hm_log_category_names[HM_N_LOG];

/* What the FMI interface may do with a value reference, from the variables' causality,
 * variability and initial in modelDescription.xml.  The exporter generates hm_var_kind[] into
 * hm_variables.c from the same ModelInfo it writes modelDescription.xml from, so the runtime
 * enforces exactly what the model description announces. */
#define HM_VAR_CALCULATED    0   /* computed by hm_eval (or no variable): never set */
#define HM_VAR_FIXED_PARAM   1   /* settable before the end of initialization */
#define HM_VAR_TUNABLE_PARAM 2   /* also settable in event mode (ME) and between steps (CS) */
#define HM_VAR_INPUT         3   /* settable at any time */
#define HM_VAR_START         4   /* initial exact/approx non-parameter (e.g. a state): before init ends */
extern const int hm_n_var_kind;          /* length of hm_var_kind[]; vrs beyond it are calculated */
extern const signed char hm_var_kind[];
/* The declared ranges (min/max of modelDescription.xml) of states and calculated variables,
 * also generated into hm_variables.c: hm_bound_vr[k] must stay in [hm_bound_min[k],
 * hm_bound_max[k]] (+-INFINITY where open).  Checked at every accepted step and communication
 * point; leaving the range fails the step (a chamber volume through zero, a pressure below
 * vacuum: the model is no longer valid, whatever the numbers say). */
extern const int hm_n_bounds;
extern const int hm_bound_vr[];
extern const double hm_bound_min[];
extern const double hm_bound_max[];

typedef struct {
    long steps;        /* accepted integrator steps */
    long rejected;     /* rejected steps (error test, failed evaluation, singular matrix) */
    long jacobians;    /* hm_jacobian evaluations */
    long events;       /* event iterations that changed at least one mode */
    long evals;        /* hm_eval calls */
} hm_stats;

/* Rodas4 workspace and the step size carried from one fmi2DoStep to the next. */
typedef struct {
    double  h;         /* step size to try next [s]; 0: estimate one */
    double *y0, *f0;   /* state and derivative at the start of the current step */
    double *y1, *f1;   /* ... at its end (then the cubic Hermite interpolant needs no more) */
    double *k;         /* 6 stage vectors, 6*nx */
    double *ytmp, *ftmp, *ft, *sc;
    double *E;         /* iteration matrix I/(gamma h) - df/dx, nx*nx, LU-factored */
    int    *piv;
    double *LU;        /* ... its sparse factors when the model has hm_slu (hm_slu->nnz) */
    int     lu_sparse; /* the current step's factors are LU (1) or E and piv (0) */
    long    n_lu_sparse, n_lu_fallback;  /* sparse factorisations, and those whose pivot
                        * test failed and were redone densely (hm_get_lu_stats) */
    double *zlo, *zhi, *zmid;  /* event indicators at the ends and inside of a root bracket */
    long   *flips;     /* per indicator: mode changes at Co-Simulation events since
                        * instantiation (hm_get_event_counts) */
    int    *mode_before;
    /* Input interpolation (canInterpolateInputs): over a communication step from tc the
     * inputs are u(t) = u0 + du (t - tc), u0 the values at tc, du the first derivatives set by
     * fmi2SetRealInputDerivatives (zero until set; kept until set again; not part of an FMU
     * state, like the importer's other calls), by input index. */
    double *u0, *du;
    double  tu;        /* tc of the step being integrated */
} hm_solver;

#define HM_MAGIC 0x484d4931u      /* "HMI1": catches pointers that are not (or no longer) ours */

typedef struct {
    unsigned   magic;
    fmi2Type   type;
    char      *name;
    fmi2CallbackFunctions cb;    /* a copy: the importer's struct need not outlive the call */
    int        logging_on;
    int        log_on[HM_N_LOG];
    int        state;            /* HM_ST_* */
    double     time;             /* [s] */
    double     start_time, stop_time;
    int        stop_time_defined;
    double    *r;                /* hm_n_reals values, vr = index */
    int       *modes;            /* hm_n_events frozen signs, +1/-1 (at least 1 element) */
    double    *z;                /* hm_n_events indicators */
    double    *jac;              /* (nx+ny) x (nx+nu+1), row-major */
    int        dirty;            /* r[] changed since the last hm_eval: derived values are stale */
    hm_ctx     ctx;
    hm_solver  sol;
    hm_stats   stats;
    double     last_successful_time;
    /* r[] indices of the optional solver parameters solver.max_step and solver.fixed_step,
     * found by name in hm_names[] at instantiation (a model without them: -1, adaptive steps
     * without a limit), so that hand-written models need not declare them. */
    int        vr_max_step, vr_fixed_step;
    char       err[1024];        /* why the last failing helper failed */
} hm_instance;

/* instance.c: the registry of live objects.  Every instance and FMU state this binary hands
 * out is registered until it is freed; the FMI functions look a pointer up here before touching
 * it, so a freed instance, a double free or a pointer that was never ours is refused with
 * fmi2Error instead of being dereferenced (calling into a freed instance is undefined behaviour
 * by the standard; this makes it harmless).  One limit remains: once the allocator hands the
 * freed memory to a new instance, the stale pointer is that instance again.  The registry is
 * guarded by a mutex, so instances may live in different threads. */
#define HM_LIVE_INSTANCE 1
#define HM_LIVE_STATE    2
int   hm_live_add(void *p, int kind, void *owner);   /* HM_OK, or HM_FAIL: out of memory */
void  hm_live_remove(void *p);
int   hm_live_has(const void *p, int kind);
void *hm_live_pop_owned(const void *owner, int kind);  /* unregister one object of owner, or NULL */

/* instance.c */
hm_instance *hm_instance_new(fmi2String name, fmi2Type type, const fmi2CallbackFunctions *cb,
                             int logging_on);
void hm_instance_free(hm_instance *inst);
void hm_instance_reset(hm_instance *inst);
void hm_log(hm_instance *inst, fmi2Status status, int category, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 4, 5)))
#endif
    ;
void hm_set_err(hm_instance *inst, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Evaluate the model at time t with the frozen modes; check_all: check every real for finiteness
 * (else only derivatives, outputs and states).  HM_FAIL with inst->err naming time and variable. */
int  hm_evaluate(hm_instance *inst, double t, int check_all);
/* Set modes from the signs of the indicators at time t and re-evaluate until they agree
 * (an event iteration).  *changed: whether any mode changed.  HM_FAIL on chattering. */
int  hm_update_modes(hm_instance *inst, double t, int *changed);
/* Index of the first indicator whose sign disagrees with its mode at the current r[], or -1. */
int  hm_mode_mismatch(hm_instance *inst, const double *z);
/* HM_FAIL, with inst->err naming variable, value, range and time t, when a bounded variable
 * of the current r[] is outside its declared range. */
int  hm_check_bounds(hm_instance *inst, double t);
double hm_rtol(const hm_instance *inst);
/* The real-time settings of the Co-Simulation solver [s]: *max_step (0: unlimited) and
 * *fixed_step (0: off) from the parameters solver.max_step and solver.fixed_step (0 when the
 * model has none).  HM_FAIL, with why (why_size bytes) naming the parameter, when a value is
 * not finite or negative. */
int  hm_solver_settings(const hm_instance *inst, double *max_step, double *fixed_step,
                        char *why, size_t why_size);

/* solver.c */
#define HM_MAX_FIXED_STEPS 500000L   /* fixed steps within one fmi2DoStep (solver.fixed_step) */
int  hm_solver_alloc(hm_instance *inst);
void hm_solver_free(hm_instance *inst);
/* Integrate from inst->time to t_end with inputs held; on HM_FAIL inst->time/r[] hold the last
 * successful point and inst->err says why.  With solver.fixed_step > 0: ceil(span / fixed_step)
 * equal steps without error control (the real-time mode); else adaptive steps, at most
 * solver.max_step long when that is > 0.  The settings must have passed hm_solver_settings. */
int  hm_solver_integrate(hm_instance *inst, double t_end);

/* introspect.c: exports for Python (ctypes), outside the FMI API. */
FMI2_Export fmi2Status hm_get_stats(fmi2Component c, long *steps, long *rejected, long *events);
FMI2_Export fmi2Status hm_get_lu_stats(fmi2Component c, long *sparse, long *fallback);
/* Mode changes per event indicator since instantiation, Co-Simulation (introspect.c): copies
 * min(n, number of indicators) counts and returns the number of indicators, or -1. */
FMI2_Export int hm_get_event_counts(fmi2Component c, long *counts, int n);
/* A whole Co-Simulation run over a table of communication points and inputs (introspect.c). */
FMI2_Export fmi2Status hm_run_table(fmi2Component c, long n, const double *times, size_t n_in,
                                    const fmi2ValueReference *in_vr, const double *in_values,
                                    size_t n_out, const fmi2ValueReference *out_vr,
                                    double *out_values, long *done);

/* The layout model.c was compiled with; mirrors hm_model.h.  The field order is part of the
 * exporter's ctypes declaration (build.py, _Layout). */
typedef struct {
    const char *model_name;
    const char *guid;
    int n_reals, n_states, n_inputs, n_outputs, n_params, n_events, n_work, vr_rtol;
    const double *start;
    const char *const *names;
    const int *states, *ders;
    const double *nominal;
    const int *inputs, *outputs, *params;
    const double *param_min, *param_max;
    int n_var_kind;
    const signed char *var_kind;
} hm_layout;
FMI2_Export const hm_layout *hm_get_layout(void);

#endif
