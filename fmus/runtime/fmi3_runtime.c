/* FMI 3.0 API of the native tcpa-fmi FMUs (ModelExchange and CoSimulation): the FMI 3.0 face of
 * instance.c, beside fmi2_runtime.c (see runtime.h).
 *
 * State machine (FMI 3.0 figures 22 and 23):
 *   instantiated --fmi3EnterInitializationMode--> initialization --fmi3ExitInitializationMode-->
 *   step (CS) | event (ME) <--> continuous (ME) --fmi3Terminate--> terminated; fmi3Reset -> instantiated;
 *   any fmi3Error -> the error state (instance.h).
 * Discrete blocks sample at time events (fmi3UpdateDiscreteStates returns the next one); clocks,
 * scheduled execution, CS event mode, intermediate update, array variables, configuration mode
 * and partial derivatives are not provided: those calls return fmi3Error with a logged message.
 *
 * Variables: Real -> Float64, Integer -> Int32, Boolean, String, with the value references of the
 * variable table.  Two kinds of variables exist only in FMI 3.0 (tcpa_fmi/fmu/fmi3.py
 * declares them after the table): the independent variable time (value reference
 * TCPA_N_VARIABLES) and the event indicators z1..zN (TCPA_N_VARIABLES + 1 ...), which FMI 3.0
 * lists in ModelStructure.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi3Functions.h"
#include "instance.h"

#define CHECK(function, modes) \
    Instance *inst = (Instance *)instance; \
    if (!tcpa_allowed(inst, function, modes)) return fmi3Error

#define VR_TIME ((fmi3ValueReference)TCPA_N_VARIABLES)

static void emit(Instance *inst, int status, const char *category, const char *message) {
    ((fmi3LogMessageCallback)inst->logger)(inst->env, (fmi3Status)status, category, message);
}

static fmi3Status unsupported(fmi3Instance instance, const char *function, const char *why) {
    Instance *inst = (Instance *)instance;
    if (!inst) return fmi3Error;
    tcpa_log_error(inst, "%s: %s is not supported (%s)", inst->name, function, why);
    return fmi3Error;
}

/* ---- variables ---------------------------------------------------------------------- */

static void store_float64(void *field, const void *values, size_t i) {
    *(double *)field = ((const fmi3Float64 *)values)[i];
}
static void store_int32(void *field, const void *values, size_t i) { *(int *)field = ((const fmi3Int32 *)values)[i]; }
static void store_boolean(void *field, const void *values, size_t i) {
    *(int *)field = ((const fmi3Boolean *)values)[i] ? 1 : 0;
}
static void store_string(void *field, const void *values, size_t i) {
    tcpa_store_string(field, ((const fmi3String *)values)[i]);
}

static void load_float64(void *values, size_t i, const void *field) {
    ((fmi3Float64 *)values)[i] = *(const double *)field;
}
static void load_int32(void *values, size_t i, const void *field) { ((fmi3Int32 *)values)[i] = *(const int *)field; }
static void load_boolean(void *values, size_t i, const void *field) {
    ((fmi3Boolean *)values)[i] = *(const int *)field ? fmi3True : fmi3False;
}
static void load_string(void *values, size_t i, const void *field) { ((fmi3String *)values)[i] = (fmi3String)field; }

/* All variables are scalars: one value per value reference. */
static int scalars(Instance *inst, const char *function, size_t nvr, size_t nValues) {
    if (nValues == nvr) return 1;
    tcpa_log_error(inst, "%s: %s: %u values for %u value references (all variables are scalars)", inst->name,
                   function, (unsigned)nValues, (unsigned)nvr);
    return 0;
}

/* Time or an event indicator: the Float64 variables outside the variable table. */
static int beyond_table(fmi3ValueReference vr) {
    return vr >= VR_TIME && vr <= VR_TIME + (fmi3ValueReference)N_EVENT_INDICATORS;
}

static fmi3Status get_beyond_table(Instance *inst, fmi3ValueReference vr, fmi3Float64 *value) {
    double z[N_EVENT_INDICATORS > 0 ? N_EVENT_INDICATORS : 1];
    if (vr == VR_TIME) {
        *value = inst->core.time;
        return fmi3OK;
    }
    if (tcpa_get_event_indicators(inst, "fmi3GetFloat64", z, N_EVENT_INDICATORS) != TCPA_OK) return fmi3Error;
    *value = z[vr - VR_TIME - 1];
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    size_t i;
    CHECK("fmi3SetFloat64", SET_MODES);
    if (!scalars(inst, "fmi3SetFloat64", nvr, nValues)) return fmi3Error;
    for (i = 0; vr && i < nvr; i++) {
        if (beyond_table(vr[i])) {
            tcpa_log_error(inst, "%s: %s cannot be set", inst->name,
                           vr[i] == VR_TIME ? "the independent variable time" : "an event indicator");
            return fmi3Error;
        }
    }
    return (fmi3Status)tcpa_set(inst, "fmi3SetFloat64", vr, nvr, TCPA_REAL, values, store_float64);
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    size_t i;
    fmi3Status status = fmi3OK, s;
    CHECK("fmi3GetFloat64", ANY_MODE);
    if (!scalars(inst, "fmi3GetFloat64", nvr, nValues)) return fmi3Error;
    for (i = 0; vr && i < nvr; i++)
        if (beyond_table(vr[i])) break;
    if (!vr || i == nvr) return (fmi3Status)tcpa_get(inst, "fmi3GetFloat64", vr, nvr, TCPA_REAL, values, load_float64);
    /* time or event indicators among them: one by one */
    for (i = 0; i < nvr; i++) {
        if (beyond_table(vr[i])) s = get_beyond_table(inst, vr[i], &values[i]);
        else s = (fmi3Status)tcpa_get(inst, "fmi3GetFloat64", &vr[i], 1, TCPA_REAL, &values[i], load_float64);
        if (s > status) status = s;
        if (status == fmi3Error) return status;
    }
    return status;
}

#define SETTER(NAME, CTYPE, TYPE, STORE)                                                                   \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const CTYPE values[], \
                    size_t nValues) {                                                                      \
        CHECK(#NAME, SET_MODES);                                                                           \
        if (!scalars(inst, #NAME, nvr, nValues)) return fmi3Error;                                         \
        return (fmi3Status)tcpa_set(inst, #NAME, vr, nvr, TYPE, values, STORE);                            \
    }

#define GETTER(NAME, CTYPE, TYPE, LOAD)                                                                     \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, CTYPE values[],       \
                    size_t nValues) {                                                                       \
        CHECK(#NAME, ANY_MODE);                                                                             \
        if (!scalars(inst, #NAME, nvr, nValues)) return fmi3Error;                                          \
        return (fmi3Status)tcpa_get(inst, #NAME, vr, nvr, TYPE, values, LOAD);                              \
    }

SETTER(fmi3SetInt32, fmi3Int32, TCPA_INTEGER, store_int32)
SETTER(fmi3SetBoolean, fmi3Boolean, TCPA_BOOLEAN, store_boolean)
GETTER(fmi3GetInt32, fmi3Int32, TCPA_INTEGER, load_int32)
GETTER(fmi3GetBoolean, fmi3Boolean, TCPA_BOOLEAN, load_boolean)

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues) {
    CHECK("fmi3SetString", SET_MODES);
    if (!scalars(inst, "fmi3SetString", nvr, nValues)) return fmi3Error;
    return (fmi3Status)tcpa_set(inst, "fmi3SetString", vr, nvr, TCPA_STRING, values, store_string);
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues) {
    CHECK("fmi3GetString", ANY_MODE);
    if (!scalars(inst, "fmi3GetString", nvr, nValues)) return fmi3Error;
    return (fmi3Status)tcpa_get(inst, "fmi3GetString", vr, nvr, TCPA_STRING, values, load_string);
}

/* The types the FMUs have no variables of: any value reference is wrong. */
static fmi3Status no_such_type(fmi3Instance instance, const char *function, int modes, const fmi3ValueReference vr[],
                               size_t nvr) {
    CHECK(function, modes);
    if (nvr == 0) return fmi3OK;
    tcpa_log_error(inst, "%s: %s: no variable of this type has value reference %u", inst->name, function,
                   vr ? (unsigned)vr[0] : 0u);
    return fmi3Error;
}

#define NO_SUCH_TYPE(TYPE)                                                                                   \
    fmi3Status fmi3Get##TYPE(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,              \
                             fmi3##TYPE values[], size_t nValues) {                                         \
        (void)values; (void)nValues;                                                                         \
        return no_such_type(instance, "fmi3Get" #TYPE, ANY_MODE, vr, nvr);                                  \
    }                                                                                                        \
    fmi3Status fmi3Set##TYPE(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,              \
                             const fmi3##TYPE values[], size_t nValues) {                                   \
        (void)values; (void)nValues;                                                                         \
        return no_such_type(instance, "fmi3Set" #TYPE, SET_MODES, vr, nvr);                                  \
    }

NO_SUCH_TYPE(Float32)
NO_SUCH_TYPE(Int8)
NO_SUCH_TYPE(UInt8)
NO_SUCH_TYPE(Int16)
NO_SUCH_TYPE(UInt16)
NO_SUCH_TYPE(UInt32)
NO_SUCH_TYPE(Int64)
NO_SUCH_TYPE(UInt64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    return no_such_type(instance, "fmi3GetBinary", ANY_MODE, vr, nvr);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    return no_such_type(instance, "fmi3SetBinary", SET_MODES, vr, nvr);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr; (void)nvr; (void)values;
    return unsupported(instance, "fmi3GetClock", "the FMU has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr; (void)nvr; (void)values;
    return unsupported(instance, "fmi3SetClock", "the FMU has no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies",
                       "the dependencies are in modelDescription.xml, ModelStructure");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies",
                       "the dependencies are in modelDescription.xml, ModelStructure");
}

/* ---- life cycle ------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    CHECK("fmi3SetDebugLogging", ANY_MODE);
    (void)nCategories;
    (void)categories;
    inst->logging_on = loggingOn;
    return fmi3OK;
}

static fmi3Instance instantiate(const char *function, fmi3String instanceName, fmi3String instantiationToken,
                                int is_me, fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                fmi3LogMessageCallback logMessage) {
    char message[512];
    if (!instanceName || !*instanceName) {
        snprintf(message, sizeof(message), "%s: missing instance name", function);
        if (logMessage) logMessage(env, fmi3Error, "logStatusError", message);
        return NULL;
    }
    if (instantiationToken && strcmp(instantiationToken, MODEL_GUID) != 0) {
        snprintf(message, sizeof(message), "%s: %s: wrong instantiationToken %s, expected %s", instanceName, function,
                 instantiationToken, MODEL_GUID);
        if (logMessage) logMessage(env, fmi3Error, "logStatusError", message);
        return NULL;
    }
    return tcpa_instantiate(instanceName, is_me, loggingOn, (void *)logMessage, env, emit);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath;
    (void)visible;
    return instantiate("fmi3InstantiateModelExchange", instanceName, instantiationToken, 1, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    const char *refused = NULL;
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed; /* steps never return early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate; /* never called: providesIntermediateUpdate=false */
    if (eventModeUsed) refused = "event mode is not supported (hasEventMode=false)";
    else if (nRequiredIntermediateVariables > 0)
        refused = "intermediate update is not supported (providesIntermediateUpdate=false)";
    if (refused) {
        char message[512];
        snprintf(message, sizeof(message), "%s: fmi3InstantiateCoSimulation: %s",
                 instanceName ? instanceName : "?", refused);
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", message);
        return NULL;
    }
    return instantiate("fmi3InstantiateCoSimulation", instanceName, instantiationToken, 0, loggingOn,
                       instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    char message[512];
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    snprintf(message, sizeof(message),
             "%s: fmi3InstantiateScheduledExecution is not supported (the FMU provides ModelExchange and "
             "CoSimulation)", instanceName ? instanceName : "?");
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", message);
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { tcpa_free_instance((Instance *)instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    CHECK("fmi3EnterInitializationMode", MODE_MASK(MODE_INSTANTIATED));
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (tcpa_set_start_time(inst, startTime) != TCPA_OK) return fmi3Error;
    inst->mode = MODE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK("fmi3ExitInitializationMode", MODE_MASK(MODE_INITIALIZATION));
    return (fmi3Status)tcpa_exit_initialization(inst);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    CHECK("fmi3EnterEventMode", MODE_MASK(MODE_EVENT) | MODE_MASK(MODE_CONTINUOUS));
    inst->mode = MODE_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK("fmi3Terminate", MODE_MASK(MODE_STEP) | MODE_MASK(MODE_EVENT) | MODE_MASK(MODE_CONTINUOUS));
    inst->mode = MODE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *inst = (Instance *)instance;
    if (!inst) return fmi3Error;
    tcpa_reset(inst);
    return fmi3OK;
}

/* ---- FMU state -------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK("fmi3GetFMUState", ANY_MODE);
    return (fmi3Status)tcpa_get_fmu_state(inst, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK("fmi3SetFMUState", ANY_MODE);
    return (fmi3Status)tcpa_set_fmu_state(inst, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK("fmi3FreeFMUState", ANY_MODE);
    tcpa_free_fmu_state(FMUState);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    CHECK("fmi3SerializedFMUStateSize", ANY_MODE);
    (void)FMUState;
    if (!size) return fmi3Error;
    *size = tcpa_fmu_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    CHECK("fmi3SerializeFMUState", ANY_MODE);
    return (fmi3Status)tcpa_serialize_fmu_state(FMUState, serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    CHECK("fmi3DeserializeFMUState", ANY_MODE);
    return (fmi3Status)tcpa_deserialize_fmu_state(inst, serializedState, size, FMUState);
}

/* ---- not provided ------------------------------------------------------------------- */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives=false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative", "providesAdjointDerivatives=false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterConfigurationMode", "the FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3ExitConfigurationMode", "the FMU has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal", "the FMU has no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction", "the FMU has no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal", "the FMU has no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction", "the FMU has no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal", "the FMU has no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction", "the FMU has no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal", "the FMU has no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction", "the FMU has no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return unsupported(instance, "fmi3EvaluateDiscreteStates", "the FMU has no clocks");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition", "no scheduled execution");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder=0");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterStepMode", "hasEventMode=false: a co-simulation is always in step mode");
}

/* ---- co-simulation ---------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    fmi3Status status;
    CHECK("fmi3DoStep", MODE_MASK(MODE_STEP));
    (void)noSetFMUStatePriorToCurrentPoint;
    status = (fmi3Status)tcpa_do_step(inst, "fmi3DoStep", currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->core.time;
    return status;
}

/* ---- model exchange --------------------------------------------------------------- */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    int states_changed, next_defined;
    double next_time;
    fmi3Status status;
    CHECK("fmi3UpdateDiscreteStates", MODE_MASK(MODE_EVENT));
    status = (fmi3Status)tcpa_update_discrete_states(inst, &states_changed, &next_defined, &next_time);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = fmi3False;
    if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = states_changed ? fmi3True : fmi3False;
    if (nextEventTimeDefined) *nextEventTimeDefined = next_defined ? fmi3True : fmi3False;
    if (nextEventTime) *nextEventTime = next_time;
    return status;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    CHECK("fmi3EnterContinuousTimeMode", MODE_MASK(MODE_EVENT));
    inst->mode = MODE_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    CHECK("fmi3CompletedIntegratorStep", MODE_MASK(MODE_CONTINUOUS));
    (void)noSetFMUStatePriorToCurrentPoint;
    if (enterEventMode) *enterEventMode = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    CHECK("fmi3SetTime", MODE_MASK(MODE_EVENT) | MODE_MASK(MODE_CONTINUOUS));
    return (fmi3Status)tcpa_set_time(inst, "fmi3SetTime", time);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    CHECK("fmi3SetContinuousStates", MODE_MASK(MODE_CONTINUOUS));
    return (fmi3Status)tcpa_set_states(inst, "fmi3SetContinuousStates", continuousStates, nContinuousStates);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    CHECK("fmi3GetContinuousStateDerivatives", DERIVATIVE_MODES);
    return (fmi3Status)tcpa_get_derivatives(inst, "fmi3GetContinuousStateDerivatives", derivatives,
                                            nContinuousStates);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    CHECK("fmi3GetEventIndicators", DERIVATIVE_MODES);
    return (fmi3Status)tcpa_get_event_indicators(inst, "fmi3GetEventIndicators", eventIndicators, nEventIndicators);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    CHECK("fmi3GetContinuousStates", ANY_MODE);
    return (fmi3Status)tcpa_get_states(inst, "fmi3GetContinuousStates", continuousStates, nContinuousStates);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) {
    CHECK("fmi3GetNominalsOfContinuousStates", ANY_MODE);
    return (fmi3Status)tcpa_get_nominals(inst, nominals, nContinuousStates);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    CHECK("fmi3GetNumberOfEventIndicators", ANY_MODE);
    if (!nEventIndicators) return fmi3Error;
    *nEventIndicators = N_EVENT_INDICATORS;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    CHECK("fmi3GetNumberOfContinuousStates", ANY_MODE);
    if (!nContinuousStates) return fmi3Error;
    *nContinuousStates = N_STATES;
    return fmi3OK;
}
