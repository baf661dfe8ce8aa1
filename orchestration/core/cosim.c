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
 * the tests of what a component has done once, not at every point.  Its values are at an offset from the point's
 * slots (see cosim_run): no pointer of a call changes from point to point. */
typedef struct {
    int call;                       /* COSIM_GET_REAL or COSIM_SET_REAL */
    size_t component;
    union {
        CosimGetReal get;
        CosimSetReal set;
    } function;
    void *instance;
    const unsigned int *vr;
    size_t n;
    size_t slot;                    /* GetReal: its first slot; SetReal: its first input's, when they are consecutive */
    const size_t *gather;           /* SetReal of inputs in slots that are not consecutive: input_slot, else NULL */
    double *input;                  /* and then the buffer they are gathered into (c->input) */
} Call;

/* 1 if slot[j] = slot[0] + j for the n slots. */
static int consecutive_slots(const size_t slot[], size_t n) {
    size_t j;
    for (j = 1; j < n; j++)
        if (slot[j] != slot[0] + j) return 0;
    return 1;
}

/* A call of component c: n values of vr got into, or set from, the point's slots slot .. slot + n - 1. */
static Call make_call(int call, size_t component, const CosimComponent *c, const unsigned int *vr, size_t n,
                      size_t slot) {
    Call made;
    made.call = call;
    made.component = component;
    if (call == COSIM_GET_REAL) made.function.get = c->get_real;
    else made.function.set = c->set_real;
    made.instance = c->instance;
    made.vr = vr;
    made.n = n;
    made.slot = slot;
    made.gather = NULL;
    made.input = NULL;
    return made;
}

/* A component's SetReal: from its consecutive slots as they are, else gathered into c->input. */
static Call set_call(size_t component, const CosimComponent *c) {
    Call made = make_call(COSIM_SET_REAL, component, c, c->input_vr, c->n_inputs, c->input_slot[0]);
    if (!consecutive_slots(c->input_slot, c->n_inputs)) {
        made.slot = 0;
        made.gather = c->input_slot;
        made.input = c->input;
    }
    return made;
}

/* The calls of a point into calls[], at most 3 per component; their number. */
static size_t point_calls(const CosimPlan *plan, Call calls[]) {
    size_t i, n = 0;
    for (i = 0; i < plan->n_components; i++) {
        const CosimComponent *c = &plan->components[i];
        if (c->n_state) calls[n++] = make_call(COSIM_GET_REAL, i, c, c->state_vr, c->n_state, c->state_slot);
    }
    for (i = 0; i < plan->n_components; i++) {
        const CosimComponent *c = &plan->components[i];
        if (c->n_inputs) calls[n++] = set_call(i, c);
        if (c->n_feedthrough)
            calls[n++] = make_call(COSIM_GET_REAL, i, c, c->feedthrough_vr, c->n_feedthrough, c->feedthrough_slot);
    }
    return n;
}

/* 1 if the point's calls can use its row as their slots: the row records slots 0 .. width - 1 in order, the calls
 * use no other, and each slot is got by a call of the point, before any call sets from it, so that no slot carries
 * a value from one point to the next (a row is filled afresh at each point). */
static int row_is_slots(const Call *calls, size_t n_calls, const size_t record[], size_t width) {
    unsigned char *got = (unsigned char *)calloc(width ? width : 1, 1);
    int fits = got != NULL;
    size_t i, j;
    for (j = 0; fits && j < width; j++) fits = record[j] == j;
    for (i = 0; fits && i < n_calls; i++) {
        const Call *call = &calls[i];
        for (j = 0; fits && j < call->n; j++) {
            const size_t slot = call->gather ? call->gather[j] : call->slot + j;
            fits = slot < width && (call->call == COSIM_GET_REAL || got[slot]);
            if (fits && call->call == COSIM_GET_REAL) got[slot] = 1;
        }
    }
    for (j = 0; fits && j < width; j++) fits = got[j];
    free(got);
    return fits;
}

#if defined(__GNUC__) || defined(__clang__)
#define NOINLINE __attribute__((noinline))
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define NOINLINE
#define ALWAYS_INLINE
#endif

/* Row k of a point whose slots are the plan's: the recorded slots copied into it (consecutive ones without their
 * indices: the plan lays them out so when it can).  Out of line, as gather(): the loop around the calls keeps its
 * registers. */
static NOINLINE void record_row(double row[], const double slots[], const size_t record[], size_t width) {
    size_t j;
    if (width && consecutive_slots(record, width))
        for (j = 0; j < width; j++) row[j] = slots[record[0] + j];
    else
        for (j = 0; j < width; j++) row[j] = slots[record[j]];
}

/* The inputs of a SetReal whose slots are not consecutive, gathered into its buffer. */
static NOINLINE double *gather(const Call *call, const double slots[]) {
    size_t j;
    for (j = 0; j < call->n; j++) call->input[j] = slots[call->gather[j]];
    return call->input;
}

/* 1 if a call's status is above Warning; a Warning goes into *worst.  A call that returned OK, nearly every one,
 * costs the loop one test (worst then stays out of the registers the loop needs across the calls). */
static ALWAYS_INLINE int failed(int status, int *worst) {
    if (status == 0) return 0;
    if (FAILED(status)) return 1;
    if (status > *worst) *worst = status;
    return 0;
}

/* The points k_begin .. k_end - 1 (see cosim_run); in_row: the point's slots are its row (row_is_slots), a constant
 * each call site gives, so that each has its own loop without the test. */
static ALWAYS_INLINE int run_points(const CosimPlan *plan, const Call *calls, const Call *calls_end, long long k_begin,
                                    long long k_end, long long n_steps, const size_t record[], size_t width,
                                    double rows[], CosimFailure *failure, const int in_row) {
    const CosimComponent *const components = plan->components, *const components_end = components + plan->n_components;
    double *const slots = plan->slots;
    const double t0 = plan->start_time, h = plan->step;
    double *point_slots = in_row ? rows + (size_t)k_begin * width : slots;
    const double *complete = NULL;
    int worst = 0, status;
    long long k;
    size_t j;
    for (k = k_begin; k < k_end; k++) {
        const Call *call;
        const CosimComponent *c;
        double t;
        for (call = calls; call != calls_end; call++) {
            if (call->call == COSIM_GET_REAL) {
                status = call->function.get(call->instance, call->vr, call->n, point_slots + call->slot);
            } else {
                const double *values = call->gather ? gather(call, point_slots) : point_slots + call->slot;
                status = call->function.set(call->instance, call->vr, call->n, values);
            }
            if (failed(status, &worst)) {
                worst = fail(failure, call->component, call->call, k, status);
                goto done;
            }
        }
        if (in_row) {
            complete = point_slots;
            point_slots += width;
        } else {
            record_row(rows + (size_t)k * width, slots, record, width);
        }
        if (k == n_steps) break;
        t = t0 + (double)k * h; /* time_of */
        for (c = components; c != components_end; c++) {
            status = c->do_step(c->instance, t, h, 1);
            if (failed(status, &worst)) {
                worst = fail(failure, (size_t)(c - components), COSIM_DO_STEP, k, status);
                goto done;
            }
        }
    }
done:
    if (in_row && complete) /* the plan's slots as the last point whose calls all returned left them */
        for (j = 0; j < width; j++) slots[j] = complete[j];
    return worst;
}

static int run_calls(const CosimPlan *plan, const Call *calls, size_t n_calls, long long k_begin, long long k_end,
                     long long n_steps, const size_t record[], size_t width, double rows[], CosimFailure *failure) {
    /* The slots of point k: row k itself when it can be (nothing to copy into the row), else the plan's slots and
     * the recorded ones copied into the row. */
    if (row_is_slots(calls, n_calls, record, width))
        return run_points(plan, calls, calls + n_calls, k_begin, k_end, n_steps, record, width, rows, failure, 1);
    return run_points(plan, calls, calls + n_calls, k_begin, k_end, n_steps, record, width, rows, failure, 0);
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
