/* TcpaForce: f = G_VF v, G_VF = G_VY / G_FY = (b0_vy/b0_fy) (s^2 + a1_fy s + a0_fy) / (s^2 + a1_vy s + a0_vy),
 * biproper (tcpa_fmi/models/antagonistic.py force_system).
 * CS: exact ZOH of the observable canonical form, f = x1 + D v; ME: its continuous states x1, x2. */
#include <math.h>
#include <string.h>

#include "runtime.h"

typedef struct {
    TcpaLti sys;
    double x[2];
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

static int discretize(Instance *inst, TcpaLti *sys, double dt) {
    const Variables *v = V(inst);
    const double g = v->b0_vy / v->b0_fy; /* ForceParams.numerator */
    const double num[3] = {g, g * v->a1_fy, g * v->a0_fy}, den[3] = {1.0, v->a1_vy, v->a0_vy};
    int status = tcpa_zoh_discretize(sys, num, 3, den, 3, dt);
    if (status != 0) {
        tcpa_invalid_parameter(inst, "%s", tcpa_zoh_problem(status));
        return 1;
    }
    return 0;
}

int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    const char *names[6] = {"b0_vy", "a1_vy", "a0_vy", "b0_fy", "a1_fy", "a0_fy"};
    const double values[6] = {v->b0_vy, v->a1_vy, v->a0_vy, v->b0_fy, v->a1_fy, v->a0_fy};
    int i, problems = 0;
    TcpaLti sys;
    for (i = 0; i < 6; i++) {
        if (!isfinite(values[i])) {
            tcpa_invalid_parameter(inst, "%s = %s must be finite", names[i], TCPA_REPR(values[i]));
            problems++;
        }
    }
    if (problems) return problems;
    if (v->b0_vy == 0.0) {
        tcpa_invalid_parameter(inst, "b0_vy = 0: the model has no input");
        problems++;
    }
    if (v->a1_vy <= 0.0) {
        tcpa_invalid_parameter(inst, "a1_vy = %s must be > 0 (a stable, damped model)", TCPA_REPR(v->a1_vy));
        problems++;
    }
    if (v->a0_vy <= 0.0) {
        tcpa_invalid_parameter(inst, "a0_vy = %s must be > 0 (a stable model with a static gain)",
                               TCPA_REPR(v->a0_vy));
        problems++;
    }
    if (v->b0_fy == 0.0) {
        tcpa_invalid_parameter(inst, "b0_fy = 0: G_FY has no input and G_VF = G_VY/G_FY is undefined");
        problems++;
    }
    if (v->a1_fy < 0.0 || v->a0_fy <= 0.0) {
        tcpa_invalid_parameter(inst, "a1_fy = %s, a0_fy = %s: G_FY must be stable (a1_fy >= 0, a0_fy > 0) "
                               "for G_VF to be minimum phase", TCPA_REPR(v->a1_fy), TCPA_REPR(v->a0_fy));
        problems++;
    }
    if (problems) return problems;
    if (discretize(inst, &sys, S(inst)->sys.dt > 0.0 ? S(inst)->sys.dt : 0.001)) return 1;
    S(inst)->sys = sys;
    return 0;
}

static void publish_states(Instance *inst) {
    V(inst)->x1 = S(inst)->x[0];
    V(inst)->x2 = S(inst)->x[1];
}

void model_restart(Instance *inst) {
    memset(S(inst)->x, 0, sizeof(S(inst)->x));
    publish_states(inst);
}

void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    v->f = tcpa_lti_output(&S(inst)->sys, S(inst)->x, v->v);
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
    tcpa_lti_step(&s->sys, s->x, V(inst)->v);
    return 0;
}

void model_get_states(Instance *inst, double *x) { memcpy(x, S(inst)->x, sizeof(S(inst)->x)); }

void model_set_states(Instance *inst, const double *x) {
    memcpy(S(inst)->x, x, sizeof(S(inst)->x));
    publish_states(inst);
}

void model_derivatives(Instance *inst, double *dx) {
    Variables *v = V(inst);
    tcpa_lti_derivative(&S(inst)->sys, S(inst)->x, v->v, dx);
    v->der_x1 = dx[0];
    v->der_x2 = dx[1];
}

TCPA_NO_EVENT_INDICATORS

double model_event(Instance *inst) {
    (void)inst;
    return INFINITY;
}

void model_me_outputs(Instance *inst) { model_outputs(inst); }
