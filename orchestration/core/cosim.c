/* The co-simulation core (see cosim.h). */
#include "cosim.h"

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

int cosim_run(const CosimPlan *plan, long long k_begin, long long k_end, long long n_steps, const size_t record[],
              size_t width, double rows[], CosimFailure *failure) {
    const double *const slots = plan->slots;
    int worst = 0, status;
    long long k;
    size_t j;
    for (k = k_begin; k < k_end; k++) {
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
