/* Model exchange in the C loop: an FMI 2.0 ME instance stepped like a co-simulation slave.
 *
 * An MeState wraps an instantiated ME component and the FMI 2.0 functions it is reached through;
 * me_get_real, me_set_real and me_do_step have the shapes of CosimGetReal, CosimSetReal and CosimDoStep
 * (cosim.h), so the co-simulation core calls an ME component as it calls a CS one, with the MeState as
 * its instance.  me_do_step(t, h) integrates from t to t + h with the inputs held, by fixed steps of the
 * method (MeMethod) of at most `step`, equal within each event-free stretch, landing exactly on t + h
 * and on each time event (nextEventTime); an event indicator that changes sign over a step is located by
 * bisection on the method's step from the step's start to ME_BISECTION_TOLERANCE and handled there;
 * fmi2CompletedIntegratorStep follows each accepted step.  With ME_CVODE the step is SUNDIALS CVODE's
 * (me_cvode.h), to each time event and to t + h by CVode's own steps, a state event located by its root
 * finding on the event indicators, the event iteration after each event, fmi2CompletedIntegratorStep after
 * each CVode return, CVODE re-initialized after every event iteration and where the held inputs changed
 * (the right-hand side jumps there).  An event due at a communication point t_k
 * (`pending`: after initialization, or a value the master set in event mode; or a time event reached) is
 * iterated at t_k when the loop next looks at the component: for a component with a direct-feedthrough
 * output (`feedthrough`), after the inputs of t_k are set (in me_set_real, before the loop reads the
 * feedthrough outputs), so that a discrete block samples the inputs of t_k and its outputs at t_k are
 * those of that sample, as in a CS step; for a component whose outputs all depend on no input (a plant:
 * the loop reads them at t_k before it sets its inputs), at the end of the step that reaches t_k, with
 * the inputs held, as its CS step ends there (a sampled sensor's sample at t_k is in its outputs at t_k).
 * The Python loop's stepper (orchestration/model_exchange.py) is the same algorithm in the same
 * floating-point order.
 */
#ifndef TCPA_ME_STEP_H
#define TCPA_ME_STEP_H

#include <stddef.h>

#include "cosim.h"

#define ME_MAX_LOGGED_EVENTS 64
#define ME_BISECTION_TOLERANCE 1e-10

enum { ME_EULER = 0, ME_RK4 = 1, ME_CVODE = 2 };

struct MeCvode;                     /* me_cvode.h */

typedef struct {
    int newDiscreteStatesNeeded, terminateSimulation, nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged, nextEventTimeDefined;
    double nextEventTime;
} MeEventInfo;                      /* fmi2EventInfo */

typedef struct {
    void *component;                /* the fmi2Component */
    CosimGetReal get_real;
    CosimSetReal set_real;
    int (*set_time)(void *, double);
    int (*set_states)(void *, const double[], size_t);
    int (*get_states)(void *, double[], size_t);
    int (*get_derivatives)(void *, double[], size_t);
    int (*get_indicators)(void *, double[], size_t);
    int (*completed_step)(void *, int, int *, int *);
    int (*enter_event_mode)(void *);
    int (*new_discrete_states)(void *, MeEventInfo *);
    int (*enter_continuous_mode)(void *);
    int method;                     /* ME_EULER, ME_RK4, ME_CVODE */
    double step;                    /* [s] the integration step (ME_CVODE: the scale of the time tolerances) */
    size_t nx, nz;
    double *x;                      /* nx: the state */
    double *work;                   /* 8 nx + nz */
    double *z, *z_new;              /* nz each */
    int feedthrough;                /* an output depends on an input: events at t_k wait for its inputs */
    double time;                    /* [s] the instance's time: the end of the last step */
    int in_event_mode, pending, terminated;
    int next_defined;
    double next_time;               /* [s] the next time event, if next_defined */
    size_t n_events;                /* state events since the master last read event_times */
    double event_times[ME_MAX_LOGGED_EVENTS];
    struct MeCvode *cvode;          /* ME_CVODE: its solver (me_cvode.h); NULL otherwise */
} MeState;

COSIM_API int me_get_real(void *me, const unsigned int vr[], size_t n, double values[]);
COSIM_API int me_set_real(void *me, const unsigned int vr[], size_t n, const double values[]);
/* The event iteration at the instance's time now if one is due (pending, or a time event reached). */
COSIM_API int me_due_events(void *me);
COSIM_API int me_do_step(void *me, double t, double h, int no_set_state_prior);

#endif
