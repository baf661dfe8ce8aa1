/* TcpaPlant: y = G(s)[v^2 + d], G strictly proper of order 1..3 (tcpa_fmi/models/hammerstein.py).
 * CS: exact ZOH of the observable canonical form; ME: its continuous states x1..x3 (y = x1). */
#include <math.h>
#include <string.h>

#include "runtime.h"

typedef struct {
    TcpaLti sys;
    double x[3];
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

static void coefficients(const Variables *v, double num[3], int *n_num, double den[4], int *n_den) {
    const double b[3] = {v->b2, v->b1, v->b0}, a[3] = {v->a2, v->a1, v->a0};
    int i, n = v->order;
    for (i = 0; i < n; i++) num[i] = b[3 - n + i];
    den[0] = 1.0;
    for (i = 0; i < n; i++) den[i + 1] = a[3 - n + i];
    *n_num = n;
    *n_den = n + 1;
}

static int discretize(Instance *inst, TcpaLti *sys, double dt) {
    double num[3], den[4];
    int n_num, n_den, status;
    coefficients(V(inst), num, &n_num, den, &n_den);
    status = tcpa_zoh_discretize(sys, num, n_num, den, n_den, dt);
    if (status != 0) {
        tcpa_invalid_parameter(inst, "%s", tcpa_zoh_problem(status));
        return 1;
    }
    return 0;
}

int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    const char *names[7] = {"a0", "a1", "a2", "b0", "b1", "b2", "y0"};
    const double values[7] = {v->a0, v->a1, v->a2, v->b0, v->b1, v->b2, v->y0};
    const double b[3] = {v->b0, v->b1, v->b2};
    int i, problems = 0, all_zero = 1;
    TcpaLti sys;
    if (v->order < 1 || v->order > 3) {
        tcpa_invalid_parameter(inst, "order = %d must be 1, 2 or 3", v->order);
        return 1;
    }
    for (i = 0; i < 7; i++) {
        if (!isfinite(values[i])) {
            tcpa_invalid_parameter(inst, "%s = %s must be finite", names[i], TCPA_REPR(values[i]));
            problems++;
        }
    }
    if (problems) return problems;
    for (i = 0; i < v->order; i++)
        if (b[i] != 0.0) all_zero = 0;
    if (all_zero) {
        tcpa_invalid_parameter(inst, "b0..b%d are all 0: the model has no input", v->order - 1);
        problems++;
    }
    if (v->a0 == 0.0 && v->y0 != 0.0) {
        tcpa_invalid_parameter(inst, "y0 = %s needs a0 != 0 (a pure integrator has no equilibrium)", TCPA_REPR(v->y0));
        problems++;
    }
    if (problems) return problems;
    if (discretize(inst, &sys, S(inst)->sys.dt > 0.0 ? S(inst)->sys.dt : 0.001)) return 1;
    S(inst)->sys = sys;
    return 0;
}

static void publish_states(Instance *inst) {
    Variables *v = V(inst);
    v->x1 = S(inst)->x[0];
    v->x2 = S(inst)->x[1];
    v->x3 = S(inst)->x[2];
}

void model_restart(Instance *inst) {
    ModelState *s = S(inst);
    const Variables *v = V(inst);
    int i;
    memset(s->x, 0, sizeof(s->x));
    if (v->y0 != 0.0) {
        double u = v->y0 / (v->b0 / v->a0); /* y0 / dc_gain */
        for (i = 0; i < s->sys.n; i++) s->x[i] = s->sys.rest[i] * u;
    }
    publish_states(inst);
}

void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    v->u = v->v * v->v + v->d;
    v->y = tcpa_lti_output(&S(inst)->sys, S(inst)->x, 0.0);
    publish_states(inst);
}

int model_advance(Instance *inst, double t, double h) {
    ModelState *s = S(inst);
    (void)t;
    if (h != s->sys.dt) {
        TcpaLti sys;
        if (discretize(inst, &sys, h)) return 1;
        s->sys = sys;
    }
    tcpa_lti_step(&s->sys, s->x, V(inst)->u);
    return 0;
}

void model_get_states(Instance *inst, double *x) { memcpy(x, S(inst)->x, sizeof(S(inst)->x)); }

void model_set_states(Instance *inst, const double *x) {
    memcpy(S(inst)->x, x, sizeof(S(inst)->x));
    publish_states(inst);
}

void model_derivatives(Instance *inst, double *dx) {
    Variables *v = V(inst);
    double u = v->v * v->v + v->d;
    dx[0] = dx[1] = dx[2] = 0.0;
    tcpa_lti_derivative(&S(inst)->sys, S(inst)->x, u, dx);
    v->der_x1 = dx[0];
    v->der_x2 = dx[1];
    v->der_x3 = dx[2];
}

TCPA_NO_EVENT_INDICATORS

double model_event(Instance *inst) {
    (void)inst;
    return INFINITY;
}

void model_me_outputs(Instance *inst) { model_outputs(inst); }
