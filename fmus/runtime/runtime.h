/* The runtime's core: what every native tcpa-fmi model.c includes, the hooks it implements and the services it
 * calls, in the shape of the Modelica Reference-FMUs.  Two layers implement the services:
 *   - the FMI layer (the FMUs): instance.c implements the instance once (state machine, allocation, variable
 *     access by value reference, CS stepping, ME states/derivatives/events, FMU state, formatted log messages),
 *     fmi2_runtime.c and fmi3_runtime.c are its FMI 2.0 and FMI 3.0 faces;
 *   - a deployed package (tcpa_fmi.orchestration.deploy, its generated model_interface.h defines
 *     TCPA_FREESTANDING): no C library, no allocation; the caller owns the instance, a problem is counted and
 *     its message kept as the static text of its format (the values are not formatted).
 * core.c, clock.h, tcpa_math.c and lti_block.c are shared by both, byte for byte; each FMU's model.c implements
 * only its equations through the hooks below.
 *
 * The generated model_interface.h (from the Python variable table, tcpa_fmi/fmu/fmi2.py) defines
 * MODEL_IDENTIFIER, the Variables struct with one field per FMU variable, the value references VR_<name>,
 * N_STATES and N_EVENT_INDICATORS; model_interface.c holds the variable table and the start values (the FMUs).
 */
#ifndef TCPA_RUNTIME_H
#define TCPA_RUNTIME_H

#include "prefix.h" /* first: the names below carry the FMI function prefix, if any */

#include <stddef.h>

#include "clock.h"
#include "model_interface.h"
#include "tcpa_math.h"

typedef enum { TCPA_REAL, TCPA_INTEGER, TCPA_BOOLEAN, TCPA_STRING } TcpaType;
typedef enum { TCPA_INPUT, TCPA_OUTPUT, TCPA_PARAMETER, TCPA_LOCAL } TcpaCausality;

typedef struct {
    const char *name;
    TcpaType type;
    TcpaCausality causality;
    int tunable;        /* parameters: may change after initialisation */
    size_t offset;      /* offsetof(Variables, field) */
} TcpaVariable;

extern const TcpaVariable TCPA_VARIABLES[];
extern const int TCPA_N_VARIABLES;
void tcpa_set_start_values(Variables *var);

typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_EVENT, MODE_CONTINUOUS,
               MODE_TERMINATED, MODE_ERROR } TcpaMode;

typedef struct Instance Instance;

/* Everything an FMU state copies: plain data, no pointers. */
typedef struct {
    double time;            /* current time [s] */
    double next_event;      /* next time event [s] (ME), INFINITY if none */
    int outputs_stale;      /* outputs must be recomputed before they are read or used: 1, or TCPA_INPUTS_STALE
                             * (instance.h) when only Real inputs were set since they were computed */
    TcpaClock samples;      /* samples of a discrete block or a sampled sensor, started at the start time */
    Variables var;
} TcpaCore;

struct Instance {
#ifndef TCPA_FREESTANDING
    /* the FMI layer (instance.c) */
    char *name;
    int logging_on;
    void *logger;           /* the importer's fmi2CallbackLogger or fmi3LogMessageCallback */
    void *env;              /* fmi2ComponentEnvironment or fmi3InstanceEnvironment */
    void *external;         /* MODEL_HAS_INSTANCE_HOOKS: the model's data outside the FMU state (not plain
                             * data: pointers, loaded libraries), owned by model_instantiate / model_free */
    /* the FMI face's call of logger with a formatted message (status: fmi2Status = fmi3Status) */
    void (*emit)(Instance *inst, int status, const char *category, const char *message);
    void (*free_memory)(void *);
    int quiet;              /* logs nothing and keeps the mode (initialisation outputs from unchecked values) */
    char first_error[512];  /* MODE_ERROR: the message of the error that entered it */
    /* a discrete block's last accepted communication step h [s] at sample period ts [s] and its samples h/ts
     * (found once, not by a division and a rounding every step) */
    double step_h, step_ts, step_samples;
#else
    /* a deployed package: the problems of the last configure or step, the format of the first as its message */
    int problems;
    const char *problem;
#endif
    /* the core: what model.c reads */
    int is_me;
    TcpaMode mode;
    TcpaCore core;
    void *model;            /* model.c's private data (ModelData), MODEL_STATE_SIZE bytes, plain data */
};

/* ---- hooks each model.c implements ------------------------------------------------ */

extern const size_t MODEL_STATE_SIZE;

/* Check the parameters (log each problem with tcpa_invalid_parameter, naming the parameter and its value
 * as the Python model's problems() does) and precompute what the equations need.  Returns the number of
 * problems; with problems the model state must stay as it was (the runtime keeps the old
 * parameters).  Called at fmi2ExitInitializationMode and after every accepted set of a tunable
 * parameter; in ME a block whose time events depend on a parameter (Reference) may move
 * inst->core.next_event here. */
int model_configure(Instance *inst);
/* Initial state from the parameters (and inst->core.time, the start time). */
void model_restart(Instance *inst);
/* Outputs (and local variables) from the state and the inputs. */
void model_outputs(Instance *inst);
#ifdef MODEL_FEEDTHROUGH_OUTPUTS
/* Optional (model_interface.h defines MODEL_FEEDTHROUGH_OUTPUTS when model.c defines it): what model_outputs
 * computes from the inputs, the same way; everything else model_outputs computes must not depend on the inputs
 * (TcpaPlant: u = v^2 + d, while y depends on the state only).  The runtime calls it instead of model_outputs
 * when only inputs were set since the outputs were computed. */
void model_feedthrough_outputs(Instance *inst);
#endif
/* Co-simulation: advance the state from t to t + h with the inputs held; outputs are current.  A discrete
 * block is only called with h = its sample period (the runtime runs k samples for a step of k Ts). */
int model_advance(Instance *inst, double t, double h);
/* The sample period Ts [s] of a discrete block (its CS step h = k Ts runs k samples with the inputs held,
 * another h is refused; ME samples at time events t0 + k Ts), or 0 for a continuous model (any h). */
double model_sample_period(Instance *inst);

/* Model exchange (N_STATES may be 0: then only the event hooks matter, the four below come from
 * TCPA_NO_CONTINUOUS_STATES; a model with states but no event indicators uses TCPA_NO_EVENT_INDICATORS).
 * The runtime copies the states (model_get_states) into their variables after every change and the
 * derivatives into der(..) after model_derivatives: model.c does not publish them. */
void model_get_states(Instance *inst, double *x);
void model_set_states(Instance *inst, const double *x);
void model_derivatives(Instance *inst, double *dx);
void model_event_indicators(Instance *inst, double *z);
/* An event at inst->core.time: the initial event, a due time event, and, for a model with event
 * indicators, every event of the importer's event iteration (state events included), so such a
 * model checks itself whether its own time event is due.  Update the discrete state; return the
 * next time event [s] or INFINITY. */
double model_event(Instance *inst);
/* Outputs in ME continuous-time mode: continuous models compute them as model_outputs does;
 * discrete blocks keep the values of their last sample. */
void model_me_outputs(Instance *inst);

/* The empty hooks of a model without event indicators, and of one without continuous states (at file
 * scope in model.c, no semicolon after). */
#define TCPA_NO_EVENT_INDICATORS \
    void model_event_indicators(Instance *inst, double *z) { (void)inst; (void)z; }
#define TCPA_NO_CONTINUOUS_STATES \
    void model_get_states(Instance *inst, double *x) { (void)inst; (void)x; } \
    void model_set_states(Instance *inst, const double *x) { (void)inst; (void)x; } \
    void model_derivatives(Instance *inst, double *dx) { (void)inst; (void)dx; } \
    TCPA_NO_EVENT_INDICATORS

/* The ME hooks of a discrete block without continuous states (model_sample_period > 0): each time event
 * t0 + k Ts is one sample (model_outputs, then model_advance over Ts, as a CS step of h = Ts), the outputs
 * held in between. */
#define TCPA_DISCRETE_BLOCK \
    TCPA_NO_CONTINUOUS_STATES \
    double model_event(Instance *inst) { return tcpa_sample_event(inst); } \
    void model_me_outputs(Instance *inst) { (void)inst; }

/* model_sample_period of a model that is not a discrete block: any communication step. */
#define TCPA_ANY_STEP \
    double model_sample_period(Instance *inst) { (void)inst; return 0.0; }

/* The hooks of a continuous model without time events or a sample period. */
#define TCPA_CONTINUOUS_MODEL \
    TCPA_ANY_STEP \
    double model_event(Instance *inst) { (void)inst; return INFINITY; } \
    void model_me_outputs(Instance *inst) { model_outputs(inst); }

/* Optional switches of the generated model_interface.h (the 13 FMUs define none of them):
 * MODEL_CS_ONLY            the FMU is co-simulation only: model-exchange instantiation is refused;
 * MODEL_HAS_INSTANCE_HOOKS the model keeps data outside the instance (inst->external: the loop FMU's
 *                          component FMUs), so it implements the three hooks below, the runtime refuses
 *                          the FMU state (it copies plain bytes) and computes no trial outputs in
 *                          initialisation mode (the outputs keep their values until
 *                          ExitInitializationMode); a hook that finds a call out of the instance failed
 *                          logs it and sets inst->mode = MODE_ERROR. */
#ifdef MODEL_HAS_INSTANCE_HOOKS
/* After the instance is created: resource_path is the native path of the FMU's resources/ folder
 * (NULL if the importer gave none), fmi_version 2 or 3.  Nonzero: instantiation fails (logged). */
int model_instantiate(Instance *inst, const char *resource_path, int fmi_version);
/* After fmi2Reset / fmi3Reset put the instance back to Instantiated; nonzero: the reset failed (logged). */
int model_reset(Instance *inst);
/* Before the instance is freed (also after a failed model_instantiate). */
void model_free(Instance *inst);
#endif

/* ---- services of the runtime ------------------------------------------------------ */

#ifndef TCPA_FREESTANDING
/* the FMI layer: formatted as printf, logged through the importer's callback; an error enters the error state */
void tcpa_log_error(Instance *inst, const char *format, ...);
void tcpa_log_info(Instance *inst, const char *format, ...);
/* Logs "invalid parameter: <text>" with status error (text formatted as printf). */
void tcpa_invalid_parameter(Instance *inst, const char *format, ...);
#else
/* a deployed package: a problem counted, the format of the first kept as the static message; the other
 * arguments are dropped unevaluated (nothing is formatted, so no C library is needed) */
static inline void tcpa_problem(Instance *inst, const char *message) {
    if (inst->problems++ == 0) inst->problem = message;
}
#define TCPA_FORMAT_OF(format, ...) format
#undef tcpa_log_error /* prefix.h's renames: these are macros here */
#undef tcpa_invalid_parameter
#undef tcpa_log_info
#define tcpa_log_error(inst, ...) tcpa_problem((inst), TCPA_FORMAT_OF(__VA_ARGS__, 0))
#define tcpa_invalid_parameter(inst, ...) tcpa_problem((inst), TCPA_FORMAT_OF(__VA_ARGS__, 0))
#define tcpa_log_info(inst, ...) ((void)(inst))
#endif
/* "<name> = <value> must be finite" for each of the n values that is not; returns their number (core.c). */
int tcpa_not_finite_problems(Instance *inst, const char *const names[], const double values[], int n);
/* A discrete block's sample at inst->core.time (TCPA_DISCRETE_BLOCK); returns the next sample time [s] (core.c). */
double tcpa_sample_event(Instance *inst);

/* The model's variables, and its private data (ModelData, declared in model.c). */
#define VARS(inst) (&(inst)->core.var)
#define DATA(inst) ((ModelData *)(inst)->model)
/* A number in a message: the shortest of %.15g, %.16g, %.17g that reads back as x. */
#define TCPA_NUMBER(x) tcpa_format_number((char[32]){0}, 32, (x))

#endif
