/* FMI 2.0 API of the native tcpa-fmi FMUs, written once for all of them: the FMI 2.0 face of
 * instance.c (see runtime.h).
 *
 * State machine (FMI 2.0 figures 3 and 7):
 *   instantiated --fmi2EnterInitializationMode--> initialization --fmi2ExitInitializationMode-->
 *   step (CS) | event (ME) <--> continuous (ME) --fmi2Terminate--> terminated; fmi2Reset -> instantiated.
 * Every call checks the mode it is allowed in and returns fmi2Error with a logged message
 * otherwise; any fmi2Error enters the error state (instance.h); nothing here aborts the importer.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

#if defined(__GNUC__) || defined(__clang__)
#define NOINLINE __attribute__((noinline))
#else
#define NOINLINE
#endif

#define CHECK(function, modes) \
    Instance *inst = (Instance *)c; \
    if (!tcpa_allowed(inst, function, modes)) return fmi2Error

static void emit(Instance *inst, int status, const char *category, const char *message) {
    ((fmi2CallbackLogger)inst->logger)(inst->env, inst->name, (fmi2Status)status, category, "%s", message);
}

/* ---- variables ---------------------------------------------------------------------- */

static void store_real(void *field, const void *values, size_t i) { *(double *)field = ((const fmi2Real *)values)[i]; }
static void store_integer(void *field, const void *values, size_t i) { *(int *)field = ((const fmi2Integer *)values)[i]; }
static void store_boolean(void *field, const void *values, size_t i) {
    *(int *)field = ((const fmi2Boolean *)values)[i] != fmi2False;
}
static void store_string(void *field, const void *values, size_t i) {
    tcpa_store_string(field, ((const fmi2String *)values)[i]);
}

static void load_real(void *values, size_t i, const void *field) { ((fmi2Real *)values)[i] = *(const double *)field; }
static void load_integer(void *values, size_t i, const void *field) { ((fmi2Integer *)values)[i] = *(const int *)field; }
static void load_boolean(void *values, size_t i, const void *field) {
    ((fmi2Boolean *)values)[i] = *(const int *)field ? fmi2True : fmi2False;
}
static void load_string(void *values, size_t i, const void *field) { ((fmi2String *)values)[i] = (fmi2String)field; }

#define SETTER_OF(FUNCTION, NAME, CTYPE, TYPE, STORE)                                                     \
    fmi2Status FUNCTION(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const CTYPE value[]) { \
        CHECK(NAME, SET_MODES);                                                                           \
        return (fmi2Status)tcpa_set(inst, NAME, vr, nvr, TYPE, value, STORE);                             \
    }
#define SETTER(NAME, CTYPE, TYPE, STORE) SETTER_OF(NAME, #NAME, CTYPE, TYPE, STORE)

/* The general paths of fmi2SetReal and fmi2GetReal, out of line: the fast paths below stay leaf functions. */
static NOINLINE SETTER_OF(set_real, "fmi2SetReal", fmi2Real, TCPA_REAL, store_real)
SETTER(fmi2SetInteger, fmi2Integer, TCPA_INTEGER, store_integer)
SETTER(fmi2SetBoolean, fmi2Boolean, TCPA_BOOLEAN, store_boolean)
SETTER(fmi2SetString, fmi2String, TCPA_STRING, store_string)

#define GETTER_OF(FUNCTION, NAME, CTYPE, TYPE, LOAD)                                                \
    fmi2Status FUNCTION(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, CTYPE value[]) { \
        CHECK(NAME, ANY_MODE);                                                                       \
        return (fmi2Status)tcpa_get(inst, NAME, vr, nvr, TYPE, value, LOAD);                         \
    }
#define GETTER(NAME, CTYPE, TYPE, LOAD) GETTER_OF(NAME, #NAME, CTYPE, TYPE, LOAD)

static NOINLINE GETTER_OF(get_real, "fmi2GetReal", fmi2Real, TCPA_REAL, load_real)
GETTER(fmi2GetInteger, fmi2Integer, TCPA_INTEGER, load_integer)
GETTER(fmi2GetBoolean, fmi2Boolean, TCPA_BOOLEAN, load_boolean)
GETTER(fmi2GetString, fmi2String, TCPA_STRING, load_string)

/* The calls of every co-simulation step: Real inputs set, Real values got in step mode, without the general
 * path's checks when there is nothing to refuse (the general path takes every other call, and logs). */
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    if (inst && (SET_MODES & MODE_MASK(inst->mode)) && vr && value && tcpa_set_real_inputs(inst, vr, nvr, value))
        return fmi2OK;
    return set_real(c, vr, nvr, value);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *inst = (Instance *)c;
    if (inst && inst->mode == MODE_STEP && vr && value) {
        const fmi2Status status = inst->core.outputs_stale ? (fmi2Status)tcpa_recompute_outputs(inst) : fmi2OK;
        if (tcpa_get_reals(inst, vr, nvr, value)) return status;
    }
    return get_real(c, vr, nvr, value);
}

/* ---- life cycle ------------------------------------------------------------------- */

#ifdef MODEL_HAS_INSTANCE_HOOKS
#include <stdlib.h>

/* The native path of a file: URI (file:///C:/x on Windows, file:///x or file:/x elsewhere); NULL for
 * no URI or no memory. */
static char *uri_path(const char *uri) {
    const char *p = uri;
    char *out, *o;
    if (!uri || !*uri) return NULL;
    if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
    else if (strncmp(p, "file://", 7) == 0) p += 7;
    else if (strncmp(p, "file:", 5) == 0) p += 5;
#if defined(_WIN32)
    if (p[0] == '/' && p[1] && p[2] == ':') p++;
#endif
    out = malloc(strlen(p) + 1);
    for (o = out; out && *p; p++) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            *o++ = (char)strtol(hex, NULL, 16);
            p += 2;
        } else {
            *o++ = *p;
        }
    }
    if (out) *o = '\0';
    return out;
}

/* model_instantiate with the resources of fmuResourceLocation; NULL (inst freed) if it fails. */
static Instance *with_instance_hooks(Instance *inst, const char *resource_location) {
    char *path = uri_path(resource_location);
    int failed = inst && model_instantiate(inst, path, 2) != 0;
    free(path);
    if (failed) {
        tcpa_free_instance(inst);
        return NULL;
    }
    return inst;
}
#else
#define with_instance_hooks(inst, resource_location) (inst)
#endif

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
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
#ifdef MODEL_CS_ONLY
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "%s: fmi2Instantiate: the FMU is co-simulation only", instanceName);
        return NULL;
    }
#endif
    return with_instance_hooks(tcpa_instantiate(instanceName, fmuType == fmi2ModelExchange, loggingOn,
                                                (void *)functions->logger, functions->componentEnvironment, emit),
                               fmuResourceLocation);
}

void fmi2FreeInstance(fmi2Component c) { tcpa_free_instance((Instance *)c); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK("fmi2SetDebugLogging", ANY_MODE);
    (void)nCategories;
    (void)categories;
    inst->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK("fmi2SetupExperiment", MODE_MASK(MODE_INSTANTIATED));
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    return (fmi2Status)tcpa_set_start_time(inst, startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK("fmi2EnterInitializationMode", MODE_MASK(MODE_INSTANTIATED));
    inst->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK("fmi2ExitInitializationMode", MODE_MASK(MODE_INITIALIZATION));
    return (fmi2Status)tcpa_exit_initialization(inst);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK("fmi2Terminate", MODE_MASK(MODE_STEP) | MODE_MASK(MODE_EVENT) | MODE_MASK(MODE_CONTINUOUS));
    inst->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return fmi2Error;
    tcpa_reset(inst);
#ifdef MODEL_HAS_INSTANCE_HOOKS
    if (model_reset(inst) != 0) return fmi2Error;
#endif
    return fmi2OK;
}

/* ---- FMU state -------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK("fmi2GetFMUstate", ANY_MODE);
    return (fmi2Status)tcpa_get_fmu_state(inst, state);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    CHECK("fmi2SetFMUstate", ANY_MODE);
    return (fmi2Status)tcpa_set_fmu_state(inst, state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    CHECK("fmi2FreeFMUstate", ANY_MODE);
    tcpa_free_fmu_state(state);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    CHECK("fmi2SerializedFMUstateSize", ANY_MODE);
    (void)state;
    if (!size) return fmi2Error;
    *size = tcpa_fmu_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    CHECK("fmi2SerializeFMUstate", ANY_MODE);
    return (fmi2Status)tcpa_serialize_fmu_state(state, (unsigned char *)bytes, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    CHECK("fmi2DeSerializeFMUstate", ANY_MODE);
    return (fmi2Status)tcpa_deserialize_fmu_state(inst, (const unsigned char *)bytes, size, state);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    CHECK("fmi2GetDirectionalDerivative", ANY_MODE);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    tcpa_log_error(inst, "%s: fmi2GetDirectionalDerivative is not supported (providesDirectionalDerivative=false)",
                   inst->name);
    return fmi2Error;
}

/* ---- co-simulation ---------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    CHECK("fmi2DoStep", MODE_MASK(MODE_STEP));
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)tcpa_do_step(inst, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    CHECK("fmi2SetRealInputDerivatives", ANY_MODE);
    (void)vr; (void)nvr; (void)order; (void)value;
    tcpa_log_error(inst, "%s: input derivatives are not supported (canInterpolateInputs=false)", inst->name);
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    CHECK("fmi2GetRealOutputDerivatives", ANY_MODE);
    (void)vr; (void)nvr; (void)order; (void)value;
    tcpa_log_error(inst, "%s: output derivatives are not supported (maxOutputDerivativeOrder=0)", inst->name);
    return fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK("fmi2CancelStep", MODE_MASK(MODE_STEP));
    tcpa_log_error(inst, "%s: fmi2CancelStep: steps are synchronous, there is nothing to cancel", inst->name);
    return fmi2Error;
}

static fmi2Status no_async_status(fmi2Component c, const char *function) {
    Instance *inst = (Instance *)c;
    if (!inst) return fmi2Error;
    tcpa_log_info(inst, "%s: %s: fmi2DoStep never returns fmi2Pending, no status to ask for", inst->name, function);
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
    CHECK("fmi2EnterEventMode", MODE_MASK(MODE_EVENT) | MODE_MASK(MODE_CONTINUOUS));
    inst->mode = MODE_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    int states_changed, next_defined;
    double next_time;
    fmi2Status status;
    CHECK("fmi2NewDiscreteStates", MODE_MASK(MODE_EVENT));
    if (!info) return fmi2Error;
    status = (fmi2Status)tcpa_update_discrete_states(inst, &states_changed, &next_defined, &next_time);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = states_changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = next_defined ? fmi2True : fmi2False;
    info->nextEventTime = next_time;
    return status;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    CHECK("fmi2EnterContinuousTimeMode", MODE_MASK(MODE_EVENT));
    inst->mode = MODE_CONTINUOUS;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    CHECK("fmi2CompletedIntegratorStep", MODE_MASK(MODE_CONTINUOUS));
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode) *enterEventMode = fmi2False;
    if (terminateSimulation) *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    CHECK("fmi2SetTime", MODE_MASK(MODE_EVENT) | MODE_MASK(MODE_CONTINUOUS));
    return (fmi2Status)tcpa_set_time(inst, "fmi2SetTime", time);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CHECK("fmi2SetContinuousStates", MODE_MASK(MODE_CONTINUOUS));
    return (fmi2Status)tcpa_set_states(inst, "fmi2SetContinuousStates", x, nx);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    CHECK("fmi2GetDerivatives", DERIVATIVE_MODES);
    return (fmi2Status)tcpa_get_derivatives(inst, "fmi2GetDerivatives", dx, nx);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    CHECK("fmi2GetEventIndicators", DERIVATIVE_MODES);
    return (fmi2Status)tcpa_get_event_indicators(inst, "fmi2GetEventIndicators", z, nz);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CHECK("fmi2GetContinuousStates", ANY_MODE);
    return (fmi2Status)tcpa_get_states(inst, "fmi2GetContinuousStates", x, nx);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    CHECK("fmi2GetNominalsOfContinuousStates", ANY_MODE);
    return (fmi2Status)tcpa_get_nominals(inst, x_nominal, nx);
}
