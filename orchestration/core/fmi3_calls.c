/* FMI 3.0 co-simulation instances behind the core's FMI 2.0-shaped calls (cosim.h), for the master's C loop.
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
