/* ForeignPlant's FMI 3.0 face: model exchange and co-simulation in one binary (see plant.h). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "plant.h"

typedef enum { ME, CS } Kind;

typedef struct {
    Plant plant;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    char name[128];
    Kind kind;
    int logging, initialized;
} Component;

static void say(Component *c, fmi3Status status, const char *category, const char *message) {
    if (c->log && (status != fmi3OK || c->logging)) c->log(c->environment, status, category, message);
}

static fmi3Status fail(Component *c, const char *call, const char *why) {
    char message[256];
    snprintf(message, sizeof(message), "%s: %s", call, why);
    say(c, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static void say_contact(Component *c) {
    char message[128];
    snprintf(message, sizeof(message), "t = %.17g s: contact %s", c->plant.time, c->plant.contact ? "made" : "released");
    say(c, fmi3OK, "logEvents", message);
}

#define TOKEN "{9a3e07c4-6c2d-4b1f-8e55-2f0d7b6a1c93}"

static Component *make(fmi3String name, fmi3String token, fmi3Boolean logging, fmi3InstanceEnvironment environment,
                       fmi3LogMessageCallback log, Kind kind) {
    Component *c;
    if (!token || strcmp(token, TOKEN) != 0) return NULL;
    c = (Component *)calloc(1, sizeof(Component));
    if (!c) return NULL;
    snprintf(c->name, sizeof(c->name), "%s", name ? name : "ForeignPlant");
    c->environment = environment;
    c->log = log;
    c->logging = logging;
    c->kind = kind;
    plant_defaults(&c->plant);
    return c;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    ((Component *)instance)->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    return make(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, ME);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    if (eventModeUsed) return NULL; /* hasEventMode = false */
    return make(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, CS);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Component *c = (Component *)instance;
    const char *why;
    c->plant.time = startTime;
    if (plant_check(&c->plant, &why)) return fail(c, "fmi3EnterInitializationMode", why);
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Component *c = (Component *)instance;
    plant_update_contact(&c->plant);
    c->plant.halted = 0;
    c->initialized = 1;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance instance) { return fmi3OK; }

fmi3Status fmi3Reset(fmi3Instance instance) {
    Component *c = (Component *)instance;
    plant_defaults(&c->plant);
    c->initialized = 0;
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    Component *c = (Component *)instance;
    size_t i;
    if (nValues != nvr) return fail(c, "fmi3GetFloat64", "ForeignPlant has scalars only");
    for (i = 0; i < nvr; i++)
        if (plant_get_real(&c->plant, vr[i], &values[i])) return fail(c, "fmi3GetFloat64", "no such Float64");
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    Component *c = (Component *)instance;
    size_t i;
    if (nValues != nvr) return fail(c, "fmi3SetFloat64", "ForeignPlant has scalars only");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_VOLTAGE && c->initialized) return fail(c, "fmi3SetFloat64", "the parameters are fixed");
        if (plant_set_real(&c->plant, vr[i], values[i])) return fail(c, "fmi3SetFloat64", "no such settable Float64");
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    Component *c = (Component *)instance;
    size_t i;
    if (nValues != nvr) return fail(c, "fmi3GetBoolean", "ForeignPlant has scalars only");
    for (i = 0; i < nvr; i++) {
        if (vr[i] == VR_CONTACT) values[i] = c->plant.contact;
        else if (vr[i] == VR_HALT_ON_CONTACT) values[i] = c->plant.halt_on_contact;
        else return fail(c, "fmi3GetBoolean", "no such Boolean");
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues) {
    Component *c = (Component *)instance;
    size_t i;
    if (nValues != nvr) return fail(c, "fmi3SetBoolean", "ForeignPlant has scalars only");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_HALT_ON_CONTACT || c->initialized) return fail(c, "fmi3SetBoolean", "not settable");
        c->plant.halt_on_contact = values[i] != fmi3False;
    }
    return fmi3OK;
}

/* The variable types ForeignPlant has none of: any access to one fails. */
#define NO_GET(T, type)                                                                                      \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, type values[],   \
                          size_t nValues) {                                                                  \
        return nvr ? fail((Component *)instance, "fmi3Get" #T, "ForeignPlant has no " #T) : fmi3OK;          \
    }
#define NO_SET(T, type)                                                                                      \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,                  \
                          const type values[], size_t nValues) {                                             \
        return nvr ? fail((Component *)instance, "fmi3Set" #T, "ForeignPlant has no " #T) : fmi3OK;          \
    }
#define NO_TYPE(T, type) NO_GET(T, type) NO_SET(T, type)
NO_TYPE(Float32, fmi3Float32)
NO_TYPE(Int8, fmi3Int8)
NO_TYPE(UInt8, fmi3UInt8)
NO_TYPE(Int16, fmi3Int16)
NO_TYPE(UInt16, fmi3UInt16)
NO_TYPE(Int32, fmi3Int32)
NO_TYPE(UInt32, fmi3UInt32)
NO_TYPE(Int64, fmi3Int64)
NO_TYPE(UInt64, fmi3UInt64)
NO_TYPE(String, fmi3String)

#define UNSUPPORTED(call) return fail((Component *)instance, #call, "not supported by ForeignPlant")

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) { UNSUPPORTED(fmi3GetBinary); }
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) { UNSUPPORTED(fmi3SetBinary); }
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    UNSUPPORTED(fmi3GetClock);
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    UNSUPPORTED(fmi3SetClock);
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) { UNSUPPORTED(fmi3GetNumberOfVariableDependencies); }
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) { UNSUPPORTED(fmi3GetVariableDependencies); }
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) { UNSUPPORTED(fmi3GetFMUState); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) { UNSUPPORTED(fmi3SetFMUState); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) { UNSUPPORTED(fmi3FreeFMUState); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    UNSUPPORTED(fmi3SerializedFMUStateSize);
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) { UNSUPPORTED(fmi3SerializeFMUState); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) { UNSUPPORTED(fmi3DeserializeFMUState); }
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    UNSUPPORTED(fmi3GetDirectionalDerivative);
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    UNSUPPORTED(fmi3GetAdjointDerivative);
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { UNSUPPORTED(fmi3EnterConfigurationMode); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { UNSUPPORTED(fmi3ExitConfigurationMode); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    UNSUPPORTED(fmi3GetIntervalDecimal);
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    UNSUPPORTED(fmi3GetIntervalFraction);
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) { UNSUPPORTED(fmi3GetShiftDecimal); }
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) { UNSUPPORTED(fmi3GetShiftFraction); }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) { UNSUPPORTED(fmi3SetIntervalDecimal); }
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    UNSUPPORTED(fmi3SetIntervalFraction);
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) { UNSUPPORTED(fmi3SetShiftDecimal); }
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    UNSUPPORTED(fmi3SetShiftFraction);
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { return fmi3OK; }
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) { UNSUPPORTED(fmi3ActivateModelPartition); }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    UNSUPPORTED(fmi3GetOutputDerivatives);
}

/* Model exchange */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    Component *c = (Component *)instance;
    int was = c->plant.contact;
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = plant_update_contact(&c->plant) ? fmi3True : fmi3False;
    if (c->plant.contact != was) say_contact(c);
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { return fmi3OK; }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    ((Component *)instance)->plant.time = time;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx) {
    Component *c = (Component *)instance;
    if (nx != PLANT_STATES) return fail(c, "fmi3SetContinuousStates", "ForeignPlant has 3 states");
    memcpy(c->plant.x, x, sizeof(c->plant.x));
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[], size_t nx) {
    Component *c = (Component *)instance;
    if (nx != PLANT_STATES) return fail(c, "fmi3GetContinuousStateDerivatives", "ForeignPlant has 3 states");
    plant_derivatives(&c->plant, dx);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 z[], size_t nz) {
    Component *c = (Component *)instance;
    if (nz != PLANT_INDICATORS) return fail(c, "fmi3GetEventIndicators", "ForeignPlant has 1 event indicator");
    z[0] = plant_indicator(&c->plant);
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx) {
    Component *c = (Component *)instance;
    if (nx != PLANT_STATES) return fail(c, "fmi3GetContinuousStates", "ForeignPlant has 3 states");
    memcpy(x, c->plant.x, sizeof(c->plant.x));
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx) {
    size_t i;
    for (i = 0; i < nx; i++) nominals[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) {
    *n = PLANT_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) {
    *n = PLANT_STATES;
    return fmi3OK;
}

/* Co-simulation */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) { return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    Component *c = (Component *)instance;
    int was;
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    c->plant.time = currentCommunicationPoint;
    if (plant_advance(&c->plant, communicationStepSize))
        return fail(c, "fmi3DoStep", "e^(A h) is not finite for this step and these coefficients");
    was = c->plant.contact;
    *terminateSimulation = plant_update_contact(&c->plant) ? fmi3True : fmi3False;
    if (c->plant.contact != was) say_contact(c);
    *lastSuccessfulTime = c->plant.time;
    return fmi3OK;
}
