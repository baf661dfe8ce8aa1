/* The co-simulation core: one communication step of a plan (orchestration/plan.py), in C, once.
 *
 * It serves the master's C loop (orchestration/native_loop, through ctypes: `tcpa-fmi run`,
 * sweeps, the FRA) and the loop FMU (orchestration/export_fmu/loop.c): both compile this file.
 * One communication point k, at t_k = t0 + k h (from k, never accumulated), runs Gauss-Seidel
 * along the signal flow:
 *
 *   cosim_point: GetReal of every component's state-only outputs into their slots, then
 *   cosim_flow:  per component in signal-flow order, SetReal of its inputs (gathered from their
 *                slots), then GetReal of its feedthrough outputs into their slots;
 *   cosim_step:  DoStep(t_k, h) of every component in order.
 *
 * The scenario's events are applied by the caller between points (they set typed values the
 * core does not know).  The components are reached through FMI 2.0-shaped function pointers
 * (the loop FMU adapts FMI 3.0 to them); values move only by copying doubles, so every caller
 * gets bit-identical results.  A call returning a status above Warning stops the core: the
 * component, the call, k and the status go to *failure and that status is returned; otherwise
 * the worst status seen (OK or Warning).
 */
#ifndef TCPA_COSIM_H
#define TCPA_COSIM_H

#include <stddef.h>

#if defined(COSIM_SHARED_LIBRARY) && defined(_WIN32)
#define COSIM_API __declspec(dllexport)
#elif defined(COSIM_SHARED_LIBRARY)
#define COSIM_API __attribute__((visibility("default")))
#else
#define COSIM_API
#endif

typedef int (*CosimGetReal)(void *instance, const unsigned int vr[], size_t n, double values[]);
typedef int (*CosimSetReal)(void *instance, const unsigned int vr[], size_t n, const double values[]);
typedef int (*CosimDoStep)(void *instance, double t, double h, int no_set_state_prior);

/* One component of the plan.  Its state-only outputs and its feedthrough outputs each occupy
 * consecutive slots (the plan lays them out so), read straight into them. */
typedef struct {
    CosimGetReal get_real;
    CosimSetReal set_real;
    CosimDoStep do_step;
    void *instance;
    size_t n_state;                 /* outputs that depend on the state only */
    const unsigned int *state_vr;
    size_t state_slot;              /* slot of the first */
    size_t n_feedthrough;           /* outputs with direct feedthrough */
    const unsigned int *feedthrough_vr;
    size_t feedthrough_slot;
    size_t n_inputs;                /* inputs, input i from slots[input_slot[i]] */
    const unsigned int *input_vr;
    const size_t *input_slot;
    double *input;                  /* n_inputs values: the SetReal buffer */
} CosimComponent;

typedef struct {
    const CosimComponent *components;   /* in signal-flow order */
    size_t n_components;
    double *slots;
    double start_time;                  /* t0 [s] */
    double step;                        /* h [s] */
} CosimPlan;

enum { COSIM_GET_REAL = 0, COSIM_SET_REAL = 1, COSIM_DO_STEP = 2 };

typedef struct {
    size_t component;               /* index into the plan's components */
    int call;                       /* COSIM_* */
    long long k;                    /* communication point of the failing call */
    int status;                     /* the status it returned */
} CosimFailure;

/* t0 + k h [s] */
double cosim_time(const CosimPlan *plan, long long k);
/* State-only outputs, then the flow, at point k. */
int cosim_point(const CosimPlan *plan, long long k, CosimFailure *failure);
/* Inputs and feedthrough outputs at point k (again, after an input of the loop changed). */
int cosim_flow(const CosimPlan *plan, long long k, CosimFailure *failure);
/* DoStep(t_k, h) of every component. */
int cosim_step(const CosimPlan *plan, long long k, CosimFailure *failure);
/* The points k_begin .. k_end - 1 of an event-free segment: each point, then its row
 * rows[k * width + j] = slots[record[j]], then (unless k == n_steps) the step.  The calls are found
 * once per call of cosim_run; when the row records every slot the calls use, in slot order, and no slot
 * is set from before it is got in the same point, the row itself serves as the point's slots (the FMUs
 * write their outputs straight into it) and the plan's slots get the values of the last point whose
 * calls all returned, at the end.  After a failure at point k, the rows from k on are not defined. */
COSIM_API int cosim_run(const CosimPlan *plan, long long k_begin, long long k_end, long long n_steps,
                        const size_t record[], size_t width, double rows[], CosimFailure *failure);

#endif
