/* The co-simulation core (see cosim.h). */
#include "cosim.h"

#include <stdlib.h>

#define FAILED(status) ((status) > 1)

static int fail(CosimFailure *failure, size_t component, int call, long long k, int status) {
    failure->component = component;
    failure->call = call;
    failure->k = k;
    failure->status = status;
    return status;
}

static double time_of(const CosimPlan *plan, long long k) { return plan->start_time + (double)k * plan->step; }

/* The plan's fields are read into locals once per call: the components' calls could change any memory the
 * compiler cannot see, so it would read them again after every call otherwise. */
static int flow(const CosimPlan *plan, long long k, CosimFailure *failure) {
    const CosimComponent *const components = plan->components;
    const size_t n = plan->n_components;
    double *const slots = plan->slots;
    int worst = 0, status;
    size_t i, j;
    for (i = 0; i < n; i++) {
        const CosimComponent *c = &components[i];
        if (c->n_inputs) {
            for (j = 0; j < c->n_inputs; j++) c->input[j] = slots[c->input_slot[j]];
            status = c->set_real(c->instance, c->input_vr, c->n_inputs, c->input);
            if (FAILED(status)) return fail(failure, i, COSIM_SET_REAL, k, status);
            if (status > worst) worst = status;
        }
        if (c->n_feedthrough) {
            status = c->get_real(c->instance, c->feedthrough_vr, c->n_feedthrough, slots + c->feedthrough_slot);
            if (FAILED(status)) return fail(failure, i, COSIM_GET_REAL, k, status);
            if (status > worst) worst = status;
        }
    }
    return worst;
}

static int point(const CosimPlan *plan, long long k, CosimFailure *failure) {
    const CosimComponent *const components = plan->components;
    const size_t n = plan->n_components;
    double *const slots = plan->slots;
    int worst = 0, status;
    size_t i;
    for (i = 0; i < n; i++) {
        const CosimComponent *c = &components[i];
        if (!c->n_state) continue;
        status = c->get_real(c->instance, c->state_vr, c->n_state, slots + c->state_slot);
        if (FAILED(status)) return fail(failure, i, COSIM_GET_REAL, k, status);
        if (status > worst) worst = status;
    }
    status = flow(plan, k, failure);
    return status > worst ? status : worst;
}

static int step(const CosimPlan *plan, long long k, CosimFailure *failure) {
    const CosimComponent *const components = plan->components;
    const size_t n = plan->n_components;
    const double t = time_of(plan, k), h = plan->step;
    int worst = 0, status;
    size_t i;
    for (i = 0; i < n; i++) {
        const CosimComponent *c = &components[i];
        status = c->do_step(c->instance, t, h, 1);
        if (FAILED(status)) return fail(failure, i, COSIM_DO_STEP, k, status);
        if (status > worst) worst = status;
    }
    return worst;
}

/* The public calls and the segment loop share the static functions above, which the compiler inlines. */
double cosim_time(const CosimPlan *plan, long long k) { return time_of(plan, k); }
int cosim_flow(const CosimPlan *plan, long long k, CosimFailure *failure) { return flow(plan, k, failure); }
int cosim_point(const CosimPlan *plan, long long k, CosimFailure *failure) { return point(plan, k, failure); }
int cosim_step(const CosimPlan *plan, long long k, CosimFailure *failure) { return step(plan, k, failure); }

/* ---- the segment loop ---------------------------------------------------------------- */

/* One call of a point, found once per cosim_run from the plan: the same calls in the same order as point(), with
 * the tests of what a component has done once, not at every point. */
typedef struct {
    int call;                       /* COSIM_GET_REAL or COSIM_SET_REAL */
    size_t component;
    void *function;                 /* CosimGetReal or CosimSetReal */
    void *instance;
    const unsigned int *vr;
    size_t n;
    double *values;                 /* GetReal: its slots; SetReal: its consecutive input slots, or c->input */
    const size_t *gather;           /* SetReal of inputs in slots that are not consecutive: input_slot, else NULL */
    const double *slots;
} Call;

/* 1 if slot[j] = slot[0] + j for the n slots. */
static int consecutive_slots(const size_t slot[], size_t n) {
    size_t j;
    for (j = 1; j < n; j++)
        if (slot[j] != slot[0] + j) return 0;
    return 1;
}

/* A component's inputs in consecutive slots are handed to SetReal from the slots themselves (the same doubles). */
static double *consecutive_inputs(const CosimComponent *c, double *slots) {
    return consecutive_slots(c->input_slot, c->n_inputs) ? slots + c->input_slot[0] : NULL;
}

/* One call of a point: `n` values of `vr` got into, or set from, `values` (SetReal: gathered by `gather`). */
static Call make_call(int call, size_t component, void *function, const CosimComponent *c, const unsigned int *vr,
                      size_t n, double *values, const size_t *gather, const double *slots) {
    Call made;
    made.call = call;
    made.component = component;
    made.function = function;
    made.instance = c->instance;
    made.vr = vr;
    made.n = n;
    made.values = values;
    made.gather = gather;
    made.slots = slots;
    return made;
}

/* The calls of a point into calls[], at most 3 per component; their number. */
static size_t point_calls(const CosimPlan *plan, Call calls[]) {
    double *const slots = plan->slots;
    size_t i, n = 0;
    for (i = 0; i < plan->n_components; i++) {
        const CosimComponent *c = &plan->components[i];
        if (c->n_state)
            calls[n++] = make_call(COSIM_GET_REAL, i, (void *)c->get_real, c, c->state_vr, c->n_state,
                                   slots + c->state_slot, NULL, slots);
    }
    for (i = 0; i < plan->n_components; i++) {
        const CosimComponent *c = &plan->components[i];
        if (c->n_inputs) {
            double *direct = consecutive_inputs(c, slots);
            calls[n++] = make_call(COSIM_SET_REAL, i, (void *)c->set_real, c, c->input_vr, c->n_inputs,
                                   direct ? direct : c->input, direct ? NULL : c->input_slot, slots);
        }
        if (c->n_feedthrough)
            calls[n++] = make_call(COSIM_GET_REAL, i, (void *)c->get_real, c, c->feedthrough_vr, c->n_feedthrough,
                                   slots + c->feedthrough_slot, NULL, slots);
    }
    return n;
}

static int run_calls(const CosimPlan *plan, const Call *calls, size_t n_calls, long long k_begin, long long k_end,
                     long long n_steps, const size_t record[], size_t width, double rows[], CosimFailure *failure) {
    const CosimComponent *const components = plan->components, *const components_end = components + plan->n_components;
    const Call *const calls_end = calls + n_calls;
    const double *const slots = plan->slots;
    const double t0 = plan->start_time, h = plan->step;
    /* recorded slots that are consecutive (the plan lays them out so when it can): copied without their indices */
    const double *const consecutive = consecutive_slots(record, width) ? slots + (width ? record[0] : 0) : NULL;
    double t;
    int worst = 0, status;
    long long k;
    size_t j;
    for (k = k_begin; k < k_end; k++) {
        double *const row = rows + (size_t)k * width;
        const Call *call;
        const CosimComponent *c;
        for (call = calls; call != calls_end; call++) {
            if (call->call == COSIM_GET_REAL) {
                status = ((CosimGetReal)call->function)(call->instance, call->vr, call->n, call->values);
            } else {
                if (call->gather)
                    for (j = 0; j < call->n; j++) call->values[j] = call->slots[call->gather[j]];
                status = ((CosimSetReal)call->function)(call->instance, call->vr, call->n, call->values);
            }
            if (FAILED(status)) return fail(failure, call->component, call->call, k, status);
            if (status > worst) worst = status;
        }
        if (consecutive)
            for (j = 0; j < width; j++) row[j] = consecutive[j];
        else
            for (j = 0; j < width; j++) row[j] = slots[record[j]];
        if (k == n_steps) break;
        t = t0 + (double)k * h; /* time_of */
        for (c = components; c != components_end; c++) {
            status = c->do_step(c->instance, t, h, 1);
            if (FAILED(status)) return fail(failure, (size_t)(c - components), COSIM_DO_STEP, k, status);
            if (status > worst) worst = status;
        }
    }
    return worst;
}

int cosim_run(const CosimPlan *plan, long long k_begin, long long k_end, long long n_steps, const size_t record[],
              size_t width, double rows[], CosimFailure *failure) {
    Call *calls = (Call *)malloc((3 * plan->n_components + 1) * sizeof(Call));
    const double *const slots = plan->slots;
    int worst = 0, status;
    long long k;
    size_t j;
    if (calls) {
        status = run_calls(plan, calls, point_calls(plan, calls), k_begin, k_end, n_steps, record, width, rows,
                           failure);
        free(calls);
        return status;
    }
    for (k = k_begin; k < k_end; k++) { /* no memory for the calls: the same calls from the plan at each point */
        double *row = rows + (size_t)k * width;
        status = point(plan, k, failure);
        if (FAILED(status)) return status;
        if (status > worst) worst = status;
        for (j = 0; j < width; j++) row[j] = slots[record[j]];
        if (k == n_steps) break;
        status = step(plan, k, failure);
        if (FAILED(status)) return status;
        if (status > worst) worst = status;
    }
    return worst;
}
