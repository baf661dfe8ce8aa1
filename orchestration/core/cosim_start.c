/* The start of a co-simulation run (see cosim_start.h). */
#include "cosim_start.h"

#define FAILED(status) ((status) > 1)

static int set_start(const CosimStartCall *call, void *instance) {
    switch (call->type) {
    case COSIM_START_REAL:
        return ((CosimSetReals)call->function)(instance, call->vr, call->n, (const double *)call->values);
    case COSIM_START_INT:
        return ((CosimSetInts)call->function)(instance, call->vr, call->n, (const int *)call->values);
    default:
        return ((CosimSetStrings)call->function)(instance, call->vr, call->n, (const char *const *)call->values);
    }
}

static int fail(CosimFailure *failure, size_t component, int call, size_t start, int status) {
    failure->component = component;
    failure->call = call;
    failure->k = (long long)start;
    failure->status = status;
    return status;
}

int cosim_start(const CosimStart instances[], size_t n, double t0, double stop, CosimFailure *failure) {
    int worst = 0, status;
    size_t i, j;
    for (i = 0; i < n; i++) {
        const CosimStart *c = &instances[i];
        if (c->reset) {
            status = c->reset_call(c->instance);
            if (FAILED(status)) return fail(failure, i, COSIM_RESET, 0, status);
            if (status > worst) worst = status;
        }
        status = c->setup_experiment(c->instance, 0, 0.0, t0, 1, stop);
        if (FAILED(status)) return fail(failure, i, COSIM_SETUP_EXPERIMENT, 0, status);
        if (status > worst) worst = status;
        for (j = 0; j < c->n_starts; j++) {
            status = set_start(&c->starts[j], c->instance);
            if (FAILED(status)) return fail(failure, i, COSIM_SET_START, j, status);
            if (status > worst) worst = status;
        }
        status = c->enter_initialization(c->instance);
        if (FAILED(status)) return fail(failure, i, COSIM_ENTER_INITIALIZATION, 0, status);
        if (status > worst) worst = status;
        status = c->exit_initialization(c->instance);
        if (FAILED(status)) return fail(failure, i, COSIM_EXIT_INITIALIZATION, 0, status);
        if (status > worst) worst = status;
    }
    return worst;
}
