/* FMI 3.0 instances behind the FMI 2.0-shaped calls of the master's C loop: co-simulation ones behind the core's
 * (cosim.h), model-exchange ones behind the stepper's (me_step.h, at the end of this file).
 *
 * The core (cosim.c) calls every component through CosimGetReal, CosimSetReal and CosimDoStep.  For an FMI 3.0
 * component the master's C loop (orchestration/native_loop) points them at the three functions below and the
 * component's instance at a CosimFmi3 holding the FMU's instance and its fmi3GetFloat64, fmi3SetFloat64 and
 * fmi3DoStep (as the loop FMU's loop.c adapts its FMI 3.0 components): the core is the same for both versions
 * and an FMI 2.0 component is called straight, with nothing between.  A DoStep that returns early or asks to
 * terminate the simulation is an error of the run (status 3, fmi3Error): the master runs fixed steps.
 *
 * The FMI 3.0 types are spelled out (fmi3ValueReference is uint32_t, fmi3Float64 double, fmi3Boolean bool,
 * fmi3Status an enum of int size), so that this file needs no FMI headers.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "cosim.h"
#include "me_step.h"

typedef int (*Fmi3GetFloat64)(void *instance, const uint32_t vr[], size_t n_vr, double values[], size_t n_values);
typedef int (*Fmi3SetFloat64)(void *instance, const uint32_t vr[], size_t n_vr, const double values[],
                              size_t n_values);
typedef int (*Fmi3DoStep)(void *instance, double t, double h, bool no_set_state_prior, bool *event_handling_needed,
                          bool *terminate_simulation, bool *early_return, double *last_successful_time);

typedef struct {
    void *instance;
    Fmi3GetFloat64 get_float64;
    Fmi3SetFloat64 set_float64;
    Fmi3DoStep do_step;
} CosimFmi3;

COSIM_API int cosim_fmi3_get_real(void *component, const unsigned int vr[], size_t n, double values[]) {
    const CosimFmi3 *c = (const CosimFmi3 *)component;
    return c->get_float64(c->instance, (const uint32_t *)vr, n, values, n);
}

COSIM_API int cosim_fmi3_set_real(void *component, const unsigned int vr[], size_t n, const double values[]) {
    const CosimFmi3 *c = (const CosimFmi3 *)component;
    return c->set_float64(c->instance, (const uint32_t *)vr, n, values, n);
}

COSIM_API int cosim_fmi3_do_step(void *component, double t, double h, int no_set_state_prior) {
    const CosimFmi3 *c = (const CosimFmi3 *)component;
    bool event = false, terminate = false, early = false;
    double last = t;
    const int status = c->do_step(c->instance, t, h, no_set_state_prior != 0, &event, &terminate, &early, &last);
    return status <= 1 && (early || terminate) ? 3 : status;
}

/* FMI 3.0 model-exchange instances behind the stepper's FMI 2.0-shaped calls (me_step.h).
 *
 * me_step.c calls an ME component through the function pointers of its MeState, in the shapes of the FMI 2.0
 * calls.  For an FMI 3.0 component orchestration/model_exchange.py points them at the me_fmi3_* functions below
 * and MeState.component at an MeFmi3 holding the FMU's instance and its FMI 3.0 functions, so that me_step.c is
 * the same for both versions: the adapters only convert the arguments (fmi3Boolean to int, the separate
 * out-arguments of fmi3UpdateDiscreteStates into an MeEventInfo).  The Python loop's stepper makes the same
 * calls (model_exchange._Fmi3MeCalls).
 */

typedef struct {
    void *instance;
    Fmi3GetFloat64 get_float64;
    Fmi3SetFloat64 set_float64;
    int (*set_time)(void *instance, double time);
    int (*set_continuous_states)(void *instance, const double x[], size_t nx);
    int (*get_continuous_states)(void *instance, double x[], size_t nx);
    int (*get_continuous_state_derivatives)(void *instance, double dx[], size_t nx);
    int (*get_event_indicators)(void *instance, double z[], size_t nz);
    int (*completed_integrator_step)(void *instance, bool no_set_state_prior, bool *enter_event_mode,
                                     bool *terminate_simulation);
    int (*enter_event_mode)(void *instance);
    int (*update_discrete_states)(void *instance, bool *discrete_states_need_update, bool *terminate_simulation,
                                  bool *nominals_changed, bool *values_changed, bool *next_event_time_defined,
                                  double *next_event_time);
    int (*enter_continuous_time_mode)(void *instance);
} MeFmi3;

COSIM_API int me_fmi3_get_real(void *component, const unsigned int vr[], size_t n, double values[]) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->get_float64(c->instance, (const uint32_t *)vr, n, values, n);
}

COSIM_API int me_fmi3_set_real(void *component, const unsigned int vr[], size_t n, const double values[]) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->set_float64(c->instance, (const uint32_t *)vr, n, values, n);
}

COSIM_API int me_fmi3_set_time(void *component, double time) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->set_time(c->instance, time);
}

COSIM_API int me_fmi3_set_states(void *component, const double x[], size_t nx) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->set_continuous_states(c->instance, x, nx);
}

COSIM_API int me_fmi3_get_states(void *component, double x[], size_t nx) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->get_continuous_states(c->instance, x, nx);
}

COSIM_API int me_fmi3_get_derivatives(void *component, double dx[], size_t nx) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->get_continuous_state_derivatives(c->instance, dx, nx);
}

COSIM_API int me_fmi3_get_indicators(void *component, double z[], size_t nz) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->get_event_indicators(c->instance, z, nz);
}

COSIM_API int me_fmi3_completed_step(void *component, int no_set_state_prior, int *enter_event_mode,
                                     int *terminate_simulation) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    bool enter = false, terminate = false;
    const int status = c->completed_integrator_step(c->instance, no_set_state_prior != 0, &enter, &terminate);
    *enter_event_mode = enter;
    *terminate_simulation = terminate;
    return status;
}

COSIM_API int me_fmi3_enter_event_mode(void *component) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->enter_event_mode(c->instance);
}

COSIM_API int me_fmi3_new_discrete_states(void *component, MeEventInfo *info) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    bool needed = false, terminate = false, nominals = false, values = false, defined = false;
    double next = 0.0;
    const int status = c->update_discrete_states(c->instance, &needed, &terminate, &nominals, &values, &defined,
                                                 &next);
    info->newDiscreteStatesNeeded = needed;
    info->terminateSimulation = terminate;
    info->nominalsOfContinuousStatesChanged = nominals;
    info->valuesOfContinuousStatesChanged = values;
    info->nextEventTimeDefined = defined;
    info->nextEventTime = next;
    return status;
}

COSIM_API int me_fmi3_enter_continuous_mode(void *component) {
    const MeFmi3 *c = (const MeFmi3 *)component;
    return c->enter_continuous_time_mode(c->instance);
}
