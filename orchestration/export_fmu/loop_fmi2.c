/* FMI 2.0 co-simulation face of the loop FMU (see loop.h): FMI 2.0 components, FMI 2.0 API.
 *
 * State machine (FMI 2.0 figure 7): instantiated --fmi2EnterInitializationMode--> initialization
 * --fmi2ExitInitializationMode--> step --fmi2Terminate--> terminated; fmi2Reset -> instantiated.
 * Only Real variables exist (the loop's outputs and inputs); the FMU state, directional and input
 * or output derivatives, asynchronous steps and model exchange are not provided: those calls
 * return fmi2Error with a logged message.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "loop.h"

#define CHECK(function, modes) \
    Loop *loop = (Loop *)c; \
    if (!loop_allowed(loop, function, modes)) return fmi2Error

static void emit(Loop *loop, int status, const char *category, const char *message) {
    ((fmi2CallbackLogger)loop->logger)(loop->env, loop->name, (fmi2Status)status, category, "%s", message);
}

static fmi2Status unsupported(fmi2Component c, const char *function, const char *why) {
    Loop *loop = (Loop *)c;
    if (!loop) return fmi2Error;
    loop_log_error(loop, "%s: %s is not supported (%s)", loop->name, function, why);
    return fmi2Error;
}

/* The native path of a file: URI (file:///C:/x on Windows, file:///x or file:/x elsewhere). */
static char *uri_path(const char *uri) {
    const char *p = uri;
    char *out, *in, *o;
    if (strncmp(p, "file://localhost/", 17) == 0) p += 16;
    else if (strncmp(p, "file://", 7) == 0) p += 7;
    else if (strncmp(p, "file:", 5) == 0) p += 5;
#if defined(_WIN32)
    if (p[0] == '/' && p[1] && p[2] == ':') p++;
#endif
    out = malloc(strlen(p) + 1);
    if (!out) return NULL;
    for (in = (char *)p, o = out; *in; in++) {
        if (in[0] == '%' && in[1] && in[2]) {
            char hex[3] = {in[1], in[2], 0};
            *o++ = (char)strtol(hex, NULL, 16);
            in += 2;
        } else {
            *o++ = *in;
        }
    }
    *o = '\0';
    return out;
}

/* ---- life cycle ------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    char *resources;
    Loop *loop;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!instanceName || !*instanceName) {
        functions->logger(functions->componentEnvironment, "?", fmi2Error, "logStatusError",
                          "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "%s: fmi2Instantiate: the loop FMU is co-simulation only", instanceName);
        return NULL;
    }
    if (!fmuResourceLocation || !*fmuResourceLocation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "%s: fmi2Instantiate: no fmuResourceLocation: the component FMUs are in resources/",
                          instanceName);
        return NULL;
    }
    resources = uri_path(fmuResourceLocation);
    if (!resources) return NULL;
    loop = loop_instantiate(instanceName, fmuGUID, resources, 2, loggingOn, (void *)functions->logger,
                            functions->componentEnvironment, emit);
    free(resources);
    return loop;
}

void fmi2FreeInstance(fmi2Component c) { loop_free((Loop *)c); }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK("fmi2SetDebugLogging", MASK_ANY);
    (void)nCategories;
    (void)categories;
    loop->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK("fmi2SetupExperiment", M(MODE_INSTANTIATED));
    (void)toleranceDefined;
    (void)tolerance;
    loop_setup(loop, startTime, stopTimeDefined, stopTime);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK("fmi2EnterInitializationMode", M(MODE_INSTANTIATED));
    return (fmi2Status)loop_enter_initialization(loop);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK("fmi2ExitInitializationMode", M(MODE_INITIALIZATION));
    return (fmi2Status)loop_exit_initialization(loop);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK("fmi2Terminate", M(MODE_STEP) | M(MODE_ERROR));
    return (fmi2Status)loop_terminate(loop);
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK("fmi2Reset", MASK_ANY);
    return (fmi2Status)loop_reset(loop);
}

/* ---- variables ---------------------------------------------------------------------- */

#define SET_MODES (M(MODE_INSTANTIATED) | M(MODE_INITIALIZATION) | M(MODE_STEP))
#define GET_MODES (MASK_ANY & ~M(MODE_ERROR))

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK("fmi2GetReal", GET_MODES);
    return (fmi2Status)loop_get_real(loop, "fmi2GetReal", vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK("fmi2SetReal", SET_MODES);
    return (fmi2Status)loop_set_real(loop, "fmi2SetReal", vr, nvr, value);
}

/* The loop FMU has Real variables only. */
static fmi2Status no_such_type(fmi2Component c, const char *function, int modes, const fmi2ValueReference vr[],
                               size_t nvr) {
    CHECK(function, modes);
    if (nvr == 0) return fmi2OK;
    loop_log_error(loop, "%s: %s: no variable of this type has value reference %u (the loop FMU has Real "
                   "variables only)", loop->name, function, vr ? (unsigned)vr[0] : 0u);
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)value;
    return no_such_type(c, "fmi2GetInteger", GET_MODES, vr, nvr);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)value;
    return no_such_type(c, "fmi2GetBoolean", GET_MODES, vr, nvr);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)value;
    return no_such_type(c, "fmi2GetString", GET_MODES, vr, nvr);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)value;
    return no_such_type(c, "fmi2SetInteger", SET_MODES, vr, nvr);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)value;
    return no_such_type(c, "fmi2SetBoolean", SET_MODES, vr, nvr);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)value;
    return no_such_type(c, "fmi2SetString", SET_MODES, vr, nvr);
}

/* ---- co-simulation ---------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    CHECK("fmi2DoStep", M(MODE_STEP));
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)loop_do_step(loop, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return unsupported(c, "fmi2CancelStep", "steps are synchronous, there is nothing to cancel");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Loop *loop = (Loop *)c;
    if (loop && s == fmi2LastSuccessfulTime && value) {
        *value = loop_time(loop);
        return fmi2OK;
    }
    (void)unsupported(c, "fmi2GetRealStatus", "fmi2DoStep never returns fmi2Pending");
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    (void)unsupported(c, "fmi2GetStatus", "fmi2DoStep never returns fmi2Pending");
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    (void)unsupported(c, "fmi2GetIntegerStatus", "fmi2DoStep never returns fmi2Pending");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Loop *loop = (Loop *)c;
    if (loop && s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    (void)unsupported(c, "fmi2GetBooleanStatus", "fmi2DoStep never returns fmi2Pending");
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    (void)unsupported(c, "fmi2GetStringStatus", "fmi2DoStep never returns fmi2Pending");
    return fmi2Discard;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs=false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder=0");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative=false");
}

/* ---- FMU state: not provided (canGetAndSetFMUstate=false) ------------------------------ */

#define NO_STATE "canGetAndSetFMUstate=false"

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return unsupported(c, "fmi2GetFMUstate", NO_STATE);
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    (void)state;
    return unsupported(c, "fmi2SetFMUstate", NO_STATE);
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return unsupported(c, "fmi2FreeFMUstate", NO_STATE);
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state; (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize", NO_STATE);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    (void)state; (void)bytes; (void)size;
    return unsupported(c, "fmi2SerializeFMUstate", NO_STATE);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    (void)bytes; (void)size; (void)state;
    return unsupported(c, "fmi2DeSerializeFMUstate", NO_STATE);
}

/* ---- model exchange: not provided ---------------------------------------------------------- */

#define CS_ONLY "the loop FMU is co-simulation only"

fmi2Status fmi2EnterEventMode(fmi2Component c) { return unsupported(c, "fmi2EnterEventMode", CS_ONLY); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    (void)info;
    return unsupported(c, "fmi2NewDiscreteStates", CS_ONLY);
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    return unsupported(c, "fmi2EnterContinuousTimeMode", CS_ONLY);
}
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(c, "fmi2CompletedIntegratorStep", CS_ONLY);
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    (void)time;
    return unsupported(c, "fmi2SetTime", CS_ONLY);
}
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return unsupported(c, "fmi2SetContinuousStates", CS_ONLY);
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    (void)dx; (void)nx;
    return unsupported(c, "fmi2GetDerivatives", CS_ONLY);
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    (void)z; (void)nz;
    return unsupported(c, "fmi2GetEventIndicators", CS_ONLY);
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return unsupported(c, "fmi2GetContinuousStates", CS_ONLY);
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    (void)x_nominal; (void)nx;
    return unsupported(c, "fmi2GetNominalsOfContinuousStates", CS_ONLY);
}
