/* ForeignPlant's FMI 2.0 face: model exchange and co-simulation in one binary (see plant.h). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "plant.h"

typedef struct {
    Plant plant;
    fmi2CallbackFunctions callbacks;
    char name[128];
    fmi2Type type;
    int logging, initialized, failed;
} Component;

static void say(Component *c, fmi2Status status, const char *category, const char *format, ...) {
    char message[512];
    va_list args;
    if (!c->callbacks.logger || (status == fmi2OK && !c->logging)) return;
    va_start(args, format);
    vsnprintf(message, sizeof(message), format, args);
    va_end(args);
    c->callbacks.logger(c->callbacks.componentEnvironment, c->name, status, category, message); /* no % in it */
}

static fmi2Status fail(Component *c, const char *call, const char *why) {
    say(c, fmi2Error, "logStatusError", "%s: %s", call, why);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    ((Component *)comp)->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Component *c;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || strcmp(fmuGUID, "{5f1c1a52-0b6e-4f0e-9d38-7a1f0c2b9e41}") != 0) return NULL;
    c = (Component *)calloc(1, sizeof(Component));
    if (!c) return NULL;
    c->callbacks = *functions;
    snprintf(c->name, sizeof(c->name), "%s", instanceName ? instanceName : "ForeignPlant");
    c->type = fmuType;
    c->logging = loggingOn;
    plant_defaults(&c->plant);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) { free(comp); }

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    ((Component *)comp)->plant.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Component *c = (Component *)comp;
    const char *why;
    if (plant_check(&c->plant, &why)) {
        c->failed = 1;
        return fail(c, "fmi2EnterInitializationMode", why);
    }
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Component *c = (Component *)comp;
    plant_update_contact(&c->plant);
    c->plant.halted = 0;
    c->initialized = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    (void)comp;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Component *c = (Component *)comp;
    double t = c->plant.time;
#ifdef FOREIGN_REFUSE_RESET /* a test build: an FMU that does not implement reset */
    (void)t;
    return fail(c, "fmi2Reset", "not supported: free the instance and instantiate it anew");
#endif
    plant_defaults(&c->plant);
    c->plant.time = t;
    c->initialized = c->failed = 0;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < nvr; i++)
        if (plant_get_real(&c->plant, vr[i], &value[i])) return fail(c, "fmi2GetReal", "no such Real");
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_VOLTAGE && c->initialized) return fail(c, "fmi2SetReal", "the parameters are fixed");
        if (plant_set_real(&c->plant, vr[i], value[i])) return fail(c, "fmi2SetReal", "no such settable Real");
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return nvr ? fail((Component *)comp, "fmi2GetInteger", "ForeignPlant has no Integer") : fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return nvr ? fail((Component *)comp, "fmi2SetInteger", "ForeignPlant has no Integer") : fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] == VR_CONTACT) value[i] = c->plant.contact;
        else if (vr[i] == VR_HALT_ON_CONTACT) value[i] = c->plant.halt_on_contact;
        else return fail(c, "fmi2GetBoolean", "no such Boolean");
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    Component *c = (Component *)comp;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_HALT_ON_CONTACT || c->initialized) return fail(c, "fmi2SetBoolean", "not settable");
        c->plant.halt_on_contact = value[i] != fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    return nvr ? fail((Component *)comp, "fmi2GetString", "ForeignPlant has no String") : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    return nvr ? fail((Component *)comp, "fmi2SetString", "ForeignPlant has no String") : fmi2OK;
}

/* Not supported (the model description says so): each fails with a message. */
#define UNSUPPORTED(call) return fail((Component *)comp, #call, "not supported by ForeignPlant")

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state) { (void)state; UNSUPPORTED(fmi2GetFMUstate); }
fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) { (void)state; UNSUPPORTED(fmi2SetFMUstate); }
fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state) { (void)state; UNSUPPORTED(fmi2FreeFMUstate); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size) {
    (void)state;
    (void)size;
    UNSUPPORTED(fmi2SerializedFMUstateSize);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    (void)state;
    (void)bytes;
    (void)size;
    UNSUPPORTED(fmi2SerializeFMUstate);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    (void)state;
    (void)bytes;
    (void)size;
    UNSUPPORTED(fmi2DeSerializeFMUstate);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference unknown[], size_t n_unknown,
                                        const fmi2ValueReference known[], size_t n_known, const fmi2Real dv_known[],
                                        fmi2Real dv_unknown[]) {
    (void)unknown;
    (void)n_unknown;
    (void)known;
    (void)n_known;
    (void)dv_known;
    (void)dv_unknown;
    UNSUPPORTED(fmi2GetDirectionalDerivative);
}

/* Model exchange */

fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    (void)comp;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    Component *c = (Component *)comp;
    int was = c->plant.contact;
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = plant_update_contact(&c->plant) ? fmi2True : fmi2False;
    if (c->plant.contact != was)
        say(c, fmi2OK, "logEvents", "t = %.17g s: contact %s", c->plant.time, c->plant.contact ? "made" : "released");
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    (void)comp;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) {
    ((Component *)comp)->plant.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    Component *c = (Component *)comp;
    if (nx != PLANT_STATES) return fail(c, "fmi2SetContinuousStates", "ForeignPlant has 3 states");
    memcpy(c->plant.x, x, sizeof(c->plant.x));
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real dx[], size_t nx) {
    Component *c = (Component *)comp;
    if (nx != PLANT_STATES) return fail(c, "fmi2GetDerivatives", "ForeignPlant has 3 states");
    plant_derivatives(&c->plant, dx);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real z[], size_t nz) {
    Component *c = (Component *)comp;
    if (nz != PLANT_INDICATORS) return fail(c, "fmi2GetEventIndicators", "ForeignPlant has 1 event indicator");
    z[0] = plant_indicator(&c->plant);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    Component *c = (Component *)comp;
    if (nx != PLANT_STATES) return fail(c, "fmi2GetContinuousStates", "ForeignPlant has 3 states");
    memcpy(x, c->plant.x, sizeof(c->plant.x));
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real nominals[], size_t nx) {
    size_t i;
    (void)comp;
    for (i = 0; i < nx; i++) nominals[i] = 1.0;
    return fmi2OK;
}

/* Co-simulation */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    UNSUPPORTED(fmi2SetRealInputDerivatives);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    UNSUPPORTED(fmi2GetRealOutputDerivatives);
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Component *c = (Component *)comp;
    int was;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c->plant.halted) return fmi2Discard; /* the contact ended the simulation in the previous step */
    c->plant.time = currentCommunicationPoint;
#ifdef FOREIGN_CRASH_AFTER
    if (currentCommunicationPoint >= FOREIGN_CRASH_AFTER) { /* a test build: an FMU that crashes its importer */
        volatile int *nowhere = NULL;
        *nowhere = 1;
    }
#endif
    if (plant_advance(&c->plant, communicationStepSize))
        return fail(c, "fmi2DoStep", "e^(A h) is not finite for this step and these coefficients");
    was = c->plant.contact;
    plant_update_contact(&c->plant);
    if (c->plant.contact != was)
        say(c, fmi2OK, "logEvents", "t = %.17g s: contact %s", c->plant.time, c->plant.contact ? "made" : "released");
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) { UNSUPPORTED(fmi2CancelStep); }

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    *value = fmi2OK;
    (void)comp;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Component *c = (Component *)comp;
    if (s != fmi2LastSuccessfulTime) return fail(c, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime");
    *value = c->plant.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    UNSUPPORTED(fmi2GetIntegerStatus);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    Component *c = (Component *)comp;
    if (s != fmi2Terminated) return fail(c, "fmi2GetBooleanStatus", "only fmi2Terminated");
    *value = c->plant.halted ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    UNSUPPORTED(fmi2GetStringStatus);
}
