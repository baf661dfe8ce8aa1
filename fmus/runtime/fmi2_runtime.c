/* FMI 2.0 API of the native tcpa-fmi FMUs, written once for all of them (see runtime.h).
 *
 * State machine (FMI 2.0 figures 3 and 7):
 *   instantiated --fmi2EnterInitializationMode--> initialization --fmi2ExitInitializationMode-->
 *   step (CS) | event (ME) <--> continuous (ME) --fmi2Terminate--> terminated; fmi2Reset -> instantiated.
 * Every call checks the mode it is allowed in and returns fmi2Error with a logged message
 * otherwise; nothing here aborts the importer.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "runtime.h"

#define MASK_ANY 0x7F
#define M(mode) (1 << (mode))

static const char *MODE_NAMES[] = {"Instantiated", "InitializationMode", "StepMode", "EventMode",
                                   "ContinuousTimeMode", "Terminated", "Error"};

/* ---- logging ---------------------------------------------------------------------- */

static void vlog(Instance *inst, fmi2Status status, const char *category, const char *format, va_list args) {
    char message[1024];
    fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->logger;
    if (!logger) return;
    if (status == fmi2OK && !inst->logging_on) return;
    vsnprintf(message, sizeof(message), format, args);
    logger(inst->env, inst->name, status, category, "%s", message);
}

void tcpa_log_error(Instance *inst, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(inst, fmi2Error, "logStatusError", format, args);
    va_end(args);
}

void tcpa_log_info(Instance *inst, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(inst, fmi2OK, "logAll", format, args);
    va_end(args);
}

void tcpa_invalid_parameter(Instance *inst, const char *format, ...) {
    char text[900];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof(text), format, args);
    va_end(args);
    tcpa_log_error(inst, "%s: invalid parameter: %s", inst->name, text);
}

static int allowed(Instance *inst, const char *function, int modes) {
    if (!inst) return 0;
    if (modes & M(inst->mode)) return 1;
    tcpa_log_error(inst, "%s: %s must not be called in %s", inst->name, function, MODE_NAMES[inst->mode]);
    return 0;
}

#define CHECK(function, modes) \
    Instance *inst = (Instance *)c; \
    if (!allowed(inst, function, modes)) return fmi2Error

/* ---- variables ---------------------------------------------------------------------- */

static void *field(Instance *inst, fmi2ValueReference vr) {
    return (char *)&inst->core.var + TCPA_VARIABLES[vr].offset;
}

static int valid_vr(Instance *inst, const char *function, fmi2ValueReference vr, TcpaType type) {
    if (vr < (fmi2ValueReference)TCPA_N_VARIABLES && TCPA_VARIABLES[vr].type == type) return 1;
    tcpa_log_error(inst, "%s: %s: no variable of this type has value reference %u", inst->name, function,
                   (unsigned)vr);
    return 0;
}

static fmi2Status refresh_outputs(Instance *inst) {
    int i;
    if (!inst->core.outputs_stale) return fmi2OK;
    if (inst->mode == MODE_CONTINUOUS || (inst->is_me && inst->mode == MODE_EVENT)) model_me_outputs(inst);
    else model_outputs(inst);
    inst->core.outputs_stale = 0;
    for (i = 0; i < TCPA_N_VARIABLES; i++) {
        const TcpaVariable *v = &TCPA_VARIABLES[i];
        if (v->type == TCPA_REAL && v->causality == TCPA_OUTPUT && !isfinite(*(double *)field(inst, i))) {
            tcpa_log_error(inst, "%s: output %s = %s is not finite at t = %s", inst->name, v->name,
                           TCPA_REPR(*(double *)field(inst, i)), TCPA_REPR(inst->core.time));
            return fmi2Error;
        }
    }
    return fmi2OK;
}

static int live(Instance *inst) {
    return inst->mode == MODE_STEP || inst->mode == MODE_EVENT || inst->mode == MODE_CONTINUOUS;
}

static int initializing(Instance *inst) { return inst->mode == MODE_INITIALIZATION; }

/* Outputs readable in initialisation mode: from the values set so far, if they are valid. */
static void initial_outputs(Instance *inst) {
    void *saved = malloc(MODEL_STATE_SIZE ? MODEL_STATE_SIZE : 1);
    fmi2CallbackLogger logger = (fmi2CallbackLogger)inst->logger;
    if (!saved) return;
    memcpy(saved, inst->model, MODEL_STATE_SIZE);
    inst->logger = NULL; /* problems are reported by fmi2ExitInitializationMode */
    if (model_configure(inst) == 0) {
        model_restart(inst);
        model_outputs(inst);
    } else {
        memcpy(inst->model, saved, MODEL_STATE_SIZE);
    }
    inst->logger = (void *)logger;
    free(saved);
}

/* Checks a value before it is stored; returns 0 to refuse it. */
static int accept(Instance *inst, fmi2ValueReference vr, double value) {
    const TcpaVariable *v = &TCPA_VARIABLES[vr];
    if (v->causality == TCPA_OUTPUT) {
        tcpa_log_error(inst, "%s: output %s cannot be set", inst->name, v->name);
        return 0;
    }
    if (live(inst) && v->causality == TCPA_PARAMETER && !v->tunable) {
        tcpa_log_error(inst, "%s: parameter %s is fixed: it cannot change after initialisation", inst->name,
                       v->name);
        return 0;
    }
    if (live(inst) && v->causality == TCPA_LOCAL) {
        tcpa_log_error(inst, "%s: local variable %s cannot be set", inst->name, v->name);
        return 0;
    }
    if (v->type == TCPA_REAL && v->causality == TCPA_INPUT && !isfinite(value)) {
        tcpa_log_error(inst, "%s: input %s = %s is not finite", inst->name, v->name, TCPA_REPR(value));
        return 0;
    }
    return 1;
}

/* After parameters changed in a live instance: reconfigure or restore the previous values. */
static fmi2Status apply_parameters(Instance *inst, const Variables *before) {
    if (model_configure(inst) != 0) {
        inst->core.var = *before;
        return fmi2Error;
    }
    inst->core.outputs_stale = 1;
    return fmi2OK;
}

#define SETTER(NAME, CTYPE, TYPE, STORE, AS_DOUBLE)                                                           \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const CTYPE value[]) { \
        Variables before;                                                                            \
        int parameters = 0;                                                                          \
        size_t i;                                                                                    \
        CHECK(#NAME, M(MODE_INSTANTIATED) | M(MODE_INITIALIZATION) | M(MODE_STEP) | M(MODE_EVENT) |  \
                         M(MODE_CONTINUOUS));                                                         \
        if (nvr > 0 && (!vr || !value)) return fmi2Error;                                            \
        before = inst->core.var;                                                                     \
        for (i = 0; i < nvr; i++) {                                                                  \
            if (!valid_vr(inst, #NAME, vr[i], TYPE)) goto refuse;                                   \
            if (!accept(inst, vr[i], AS_DOUBLE)) goto refuse;                                       \
            STORE(vr[i], value[i]);                                                                  \
            if (TCPA_VARIABLES[vr[i]].causality == TCPA_PARAMETER) parameters = 1;                   \
        }                                                                                            \
        inst->core.outputs_stale = 1;                                                                \
        if (live(inst) && parameters) return apply_parameters(inst, &before);                        \
        return fmi2OK;                                                                               \
    refuse:                                                                                          \
        inst->core.var = before;                                                                     \
        return fmi2Error;                                                                            \
    }

#define STORE_REAL(r, x) (*(double *)field(inst, (r)) = (x))
#define STORE_INTEGER(r, x) (*(int *)field(inst, (r)) = (x))
#define STORE_BOOLEAN(r, x) (*(int *)field(inst, (r)) = (x) != fmi2False)
#define STORE_STRING(r, x) store_string(inst, (r), (x))

static void store_string(Instance *inst, fmi2ValueReference vr, fmi2String text) {
    char *dest = (char *)field(inst, vr);
    snprintf(dest, TCPA_STRING_SIZE, "%s", text ? text : "");
}

SETTER(fmi2SetReal, fmi2Real, TCPA_REAL, STORE_REAL, value[i])
SETTER(fmi2SetInteger, fmi2Integer, TCPA_INTEGER, STORE_INTEGER, 0.0)
SETTER(fmi2SetBoolean, fmi2Boolean, TCPA_BOOLEAN, STORE_BOOLEAN, 0.0)
SETTER(fmi2SetString, fmi2String, TCPA_STRING, STORE_STRING, 0.0)

static fmi2Status prepare_get(Instance *inst) {
    if (initializing(inst)) {
        initial_outputs(inst);
        return fmi2OK;
    }
    return refresh_outputs(inst);
}

#define GETTER(NAME, CTYPE, TYPE, LOAD)                                                              \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, CTYPE value[]) {     \
        size_t i;                                                                                    \
        fmi2Status status;                                                                           \
        CHECK(#NAME, MASK_ANY & ~M(MODE_ERROR));                                                     \
        if (nvr > 0 && (!vr || !value)) return fmi2Error;                                            \
        status = prepare_get(inst);                                                                  \
        for (i = 0; i < nvr; i++) {                                                                  \
            if (!valid_vr(inst, #NAME, vr[i], TYPE)) return fmi2Error;                              \
            value[i] = LOAD(vr[i]);                                                                  \
        }                                                                                            \
        return status;                                                                               \
    }

#define LOAD_REAL(r) (*(double *)field(inst, (r)))
#define LOAD_INTEGER(r) (*(int *)field(inst, (r)))
#define LOAD_BOOLEAN(r) (*(int *)field(inst, (r)) ? fmi2True : fmi2False)
#define LOAD_STRING(r) ((fmi2String)field(inst, (r)))

GETTER(fmi2GetReal, fmi2Real, TCPA_REAL, LOAD_REAL)
GETTER(fmi2GetInteger, fmi2Integer, TCPA_INTEGER, LOAD_INTEGER)
GETTER(fmi2GetBoolean, fmi2Boolean, TCPA_BOOLEAN, LOAD_BOOLEAN)
GETTER(fmi2GetString, fmi2String, TCPA_STRING, LOAD_STRING)

/* ---- life cycle ------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static void reset_instance(Instance *inst) {
    memset(&inst->core, 0, sizeof(inst->core));
    memset(inst->model, 0, MODEL_STATE_SIZE);
    tcpa_set_start_values(&inst->core.var);
    inst->core.next_event = INFINITY;
    inst->core.outputs_stale = 1;
    inst->mode = MODE_INSTANTIATED;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance *inst;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!instanceName || !*instanceName) {
        functions->logger(functions->componentEnvironment, "?", fmi2Error, "logStatusError",
                          "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuGUID && strcmp(fmuGUID, MODEL_GUID) != 0) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "fmi2Instantiate: wrong GUID %s, expected %s", fmuGUID, MODEL_GUID);
        return NULL;
    }
    inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->model = calloc(1, MODEL_STATE_SIZE ? MODEL_STATE_SIZE : 1);
    inst->name = (char *)malloc(strlen(instanceName) + 1);
    if (!inst->model || !inst->name) {
        free(inst->model);
        free(inst->name);
        free(inst);
        return NULL;
    }
    strcpy(inst->name, instanceName);
    inst->is_me = fmuType == fmi2ModelExchange;
    inst->logging_on = loggingOn;
    inst->logger = (void *)functions->logger;
    inst->env = functions->componentEnvironment;
    reset_instance(inst);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return;
    free(inst->model);
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK("fmi2SetDebugLogging", MASK_ANY);
    (void)nCategories;
    (void)categories;
    inst->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK("fmi2SetupExperiment", M(MODE_INSTANTIATED));
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!isfinite(startTime)) {
        tcpa_log_error(inst, "%s: start time %s is not finite", inst->name, TCPA_REPR(startTime));
        return fmi2Error;
    }
    inst->core.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK("fmi2EnterInitializationMode", M(MODE_INSTANTIATED));
    inst->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK("fmi2ExitInitializationMode", M(MODE_INITIALIZATION));
    if (model_configure(inst) != 0) return fmi2Error; /* stays in initialisation mode */
    model_restart(inst);
    model_outputs(inst);
    inst->core.outputs_stale = 0;
    inst->core.next_event = inst->core.time; /* ME: the initial event samples the discrete blocks */
    inst->mode = inst->is_me ? MODE_EVENT : MODE_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK("fmi2Terminate", M(MODE_STEP) | M(MODE_EVENT) | M(MODE_CONTINUOUS) | M(MODE_ERROR));
    inst->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return fmi2Error;
    reset_instance(inst);
    return fmi2OK;
}

/* ---- FMU state -------------------------------------------------------------------- */

typedef struct {
    TcpaMode mode;
    TcpaCore core;
    /* followed by MODEL_STATE_SIZE bytes of model state */
} Snapshot;

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    Snapshot *snap;
    CHECK("fmi2GetFMUstate", MASK_ANY & ~M(MODE_ERROR));
    if (!state) return fmi2Error;
    snap = (Snapshot *)(*state ? *state : malloc(sizeof(Snapshot) + MODEL_STATE_SIZE));
    if (!snap) return fmi2Error;
    snap->mode = inst->mode;
    snap->core = inst->core;
    memcpy(snap + 1, inst->model, MODEL_STATE_SIZE);
    *state = snap;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    const Snapshot *snap = (const Snapshot *)state;
    CHECK("fmi2SetFMUstate", MASK_ANY & ~M(MODE_ERROR));
    if (!snap) return fmi2Error;
    inst->mode = snap->mode;
    inst->core = snap->core;
    memcpy(inst->model, snap + 1, MODEL_STATE_SIZE);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK("fmi2FreeFMUstate", MASK_ANY);
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    CHECK("fmi2SerializedFMUstateSize", MASK_ANY);
    (void)state;
    if (!size) return fmi2Error;
    *size = sizeof(Snapshot) + MODEL_STATE_SIZE;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    CHECK("fmi2SerializeFMUstate", MASK_ANY);
    if (!state || !bytes || size < sizeof(Snapshot) + MODEL_STATE_SIZE) return fmi2Error;
    memcpy(bytes, state, sizeof(Snapshot) + MODEL_STATE_SIZE);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    CHECK("fmi2DeSerializeFMUstate", MASK_ANY);
    if (!bytes || !state || size != sizeof(Snapshot) + MODEL_STATE_SIZE) {
        tcpa_log_error(inst, "%s: serialized FMU state has %u bytes, expected %u", inst->name, (unsigned)size,
                       (unsigned)(sizeof(Snapshot) + MODEL_STATE_SIZE));
        return fmi2Error;
    }
    *state = malloc(size);
    if (!*state) return fmi2Error;
    memcpy(*state, bytes, size);
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    CHECK("fmi2GetDirectionalDerivative", MASK_ANY);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    tcpa_log_error(inst, "%s: fmi2GetDirectionalDerivative is not supported (providesDirectionalDerivative=false)",
                   inst->name);
    return fmi2Error;
}

/* ---- co-simulation ---------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    fmi2Status status;
    CHECK("fmi2DoStep", M(MODE_STEP));
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst->is_me) {
        tcpa_log_error(inst, "%s: fmi2DoStep on a model-exchange instance", inst->name);
        return fmi2Error;
    }
    if (!(communicationStepSize > 0.0) || !isfinite(communicationStepSize) || !isfinite(currentCommunicationPoint)) {
        tcpa_log_error(inst, "%s: fmi2DoStep: communication step %s at t = %s must be finite and > 0", inst->name,
                       TCPA_REPR(communicationStepSize), TCPA_REPR(currentCommunicationPoint));
        return fmi2Error;
    }
    status = refresh_outputs(inst);
    if (status != fmi2OK) return status;
    if (model_advance(inst, currentCommunicationPoint, communicationStepSize) != 0) return fmi2Error;
    inst->core.time = currentCommunicationPoint + communicationStepSize;
    inst->core.outputs_stale = 1;
    return fmi2OK;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    CHECK("fmi2SetRealInputDerivatives", MASK_ANY);
    (void)vr; (void)nvr; (void)order; (void)value;
    tcpa_log_error(inst, "%s: input derivatives are not supported (canInterpolateInputs=false)", inst->name);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    CHECK("fmi2GetRealOutputDerivatives", MASK_ANY);
    (void)vr; (void)nvr; (void)order; (void)value;
    tcpa_log_error(inst, "%s: output derivatives are not supported (maxOutputDerivativeOrder=0)", inst->name);
    return fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK("fmi2CancelStep", M(MODE_STEP));
    tcpa_log_error(inst, "%s: fmi2CancelStep: steps are synchronous, there is nothing to cancel", inst->name);
    return fmi2Error;
}

static fmi2Status no_async_status(fmi2Component c, const char *function) {
    Instance *inst = (Instance *)c;
    if (!inst) return fmi2Error;
    tcpa_log_error(inst, "%s: %s: fmi2DoStep never returns fmi2Pending, no status to ask for", inst->name, function);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return no_async_status(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *inst = (Instance *)c;
    if (inst && s == fmi2LastSuccessfulTime && value) {
        *value = inst->core.time;
        return fmi2OK;
    }
    return no_async_status(c, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return no_async_status(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s; (void)value;
    return no_async_status(c, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return no_async_status(c, "fmi2GetStringStatus");
}

/* ---- model exchange --------------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    CHECK("fmi2EnterEventMode", M(MODE_EVENT) | M(MODE_CONTINUOUS));
    inst->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    double t;
    CHECK("fmi2NewDiscreteStates", M(MODE_EVENT));
    if (!info) return fmi2Error;
    t = inst->core.time;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    /* a time event is due when t reaches it up to rounding of the importer's time arithmetic */
    if (t >= inst->core.next_event - 1e-12 * (1.0 + fabs(t)) || N_EVENT_INDICATORS > 0) {
        double before[N_STATES > 0 ? N_STATES : 1], after[N_STATES > 0 ? N_STATES : 1];
        int i;
        if (N_STATES > 0) model_get_states(inst, before);
        inst->core.next_event = model_event(inst);
        if (N_STATES > 0) {
            model_get_states(inst, after);
            for (i = 0; i < N_STATES; i++)
                if (after[i] != before[i]) info->valuesOfContinuousStatesChanged = fmi2True;
        }
    }
    inst->core.outputs_stale = 1;
    info->nextEventTimeDefined = isfinite(inst->core.next_event) ? fmi2True : fmi2False;
    info->nextEventTime = isfinite(inst->core.next_event) ? inst->core.next_event : 0.0;
    return refresh_outputs(inst);
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK("fmi2EnterContinuousTimeMode", M(MODE_EVENT));
    inst->mode = MODE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    CHECK("fmi2CompletedIntegratorStep", M(MODE_CONTINUOUS));
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK("fmi2SetTime", M(MODE_EVENT) | M(MODE_CONTINUOUS));
    if (!isfinite(time)) {
        tcpa_log_error(inst, "%s: fmi2SetTime: time %s is not finite", inst->name, TCPA_REPR(time));
        return fmi2Error;
    }
    inst->core.time = time;
    inst->core.outputs_stale = 1;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    size_t i;
    CHECK("fmi2SetContinuousStates", M(MODE_CONTINUOUS));
    if (nx != (size_t)N_STATES || (nx > 0 && !x)) {
        tcpa_log_error(inst, "%s: fmi2SetContinuousStates: %u states given, the model has %d", inst->name,
                       (unsigned)nx, N_STATES);
        return fmi2Error;
    }
    for (i = 0; i < nx; i++) {
        if (!isfinite(x[i])) {
            tcpa_log_error(inst, "%s: continuous state %u = %s is not finite", inst->name, (unsigned)i,
                           TCPA_REPR(x[i]));
            return fmi2Error;
        }
    }
    if (nx > 0) model_set_states(inst, x);
    inst->core.outputs_stale = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    size_t i;
    CHECK("fmi2GetDerivatives", M(MODE_INITIALIZATION) | M(MODE_EVENT) | M(MODE_CONTINUOUS) | M(MODE_TERMINATED));
    if (nx != (size_t)N_STATES || (nx > 0 && !dx)) {
        tcpa_log_error(inst, "%s: fmi2GetDerivatives: %u derivatives asked for, the model has %d", inst->name,
                       (unsigned)nx, N_STATES);
        return fmi2Error;
    }
    if (nx == 0) return fmi2OK;
    model_derivatives(inst, dx);
    for (i = 0; i < nx; i++) {
        if (!isfinite(dx[i])) {
            tcpa_log_error(inst, "%s: derivative %u = %s is not finite at t = %s", inst->name, (unsigned)i,
                           TCPA_REPR(dx[i]), TCPA_REPR(inst->core.time));
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    CHECK("fmi2GetEventIndicators", M(MODE_INITIALIZATION) | M(MODE_EVENT) | M(MODE_CONTINUOUS) | M(MODE_TERMINATED));
    if (nz != (size_t)N_EVENT_INDICATORS || (nz > 0 && !z)) {
        tcpa_log_error(inst, "%s: fmi2GetEventIndicators: %u indicators asked for, the model has %d", inst->name,
                       (unsigned)nz, N_EVENT_INDICATORS);
        return fmi2Error;
    }
    if (nz > 0) model_event_indicators(inst, z);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CHECK("fmi2GetContinuousStates", MASK_ANY & ~M(MODE_ERROR));
    if (nx != (size_t)N_STATES || (nx > 0 && !x)) {
        tcpa_log_error(inst, "%s: fmi2GetContinuousStates: %u states asked for, the model has %d", inst->name,
                       (unsigned)nx, N_STATES);
        return fmi2Error;
    }
    if (nx > 0) model_get_states(inst, x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    size_t i;
    CHECK("fmi2GetNominalsOfContinuousStates", MASK_ANY & ~M(MODE_ERROR));
    if (nx != (size_t)N_STATES || (nx > 0 && !x_nominal)) return fmi2Error;
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}
