/* ArmActuator: tau_th f' + f = K_f p, p = v^2 (tcpa_fmi/models/arm.py, ActuatorParams / actuator_system).
 * CS: exact ZOH of the observable canonical form of K_f / (tau_th s + 1); ME: its state x1 (f = x1). */
#include <math.h>
#include <string.h>

#include "runtime.h"

typedef struct {
    TcpaLti sys;
    double x[1];
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

/* arm.actuator_system: zoh_discretize((K_f,), (tau_th, 1.0), dt), with lti.expm's two messages. */
static int discretize(Instance *inst, TcpaLti *sys, double dt) {
    const double num[1] = {V(inst)->K_f}, den[2] = {V(inst)->tau_th, 1.0};
    int status = tcpa_zoh_discretize(sys, num, 1, den, 2, dt);
    if (status != 0) {
        tcpa_invalid_parameter(inst, "%s", tcpa_zoh_problem(status));
        return 1;
    }
    return 0;
}

int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    const char *names[2] = {"K_f", "tau_th"};
    const double values[2] = {v->K_f, v->tau_th};
    int i, problems = 0;
    TcpaLti sys;
    for (i = 0; i < 2; i++) {
        if (!(isfinite(values[i]) && values[i] > 0)) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number > 0", names[i], TCPA_REPR(values[i]));
            problems++;
        }
    }
    if (problems) return problems;
    if (discretize(inst, &sys, S(inst)->sys.dt > 0.0 ? S(inst)->sys.dt : 0.001)) return 1;
    S(inst)->sys = sys;
    return 0;
}

void model_restart(Instance *inst) {
    S(inst)->x[0] = 0.0;
    V(inst)->x1 = 0.0;
}

void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    v->p = v->v * v->v;
    v->f = tcpa_lti_output(&S(inst)->sys, S(inst)->x, 0.0);
    v->x1 = S(inst)->x[0];
}

int model_advance(Instance *inst, double t, double h) {
    ModelState *s = S(inst);
    (void)t;
    if (h != s->sys.dt) {
        TcpaLti sys;
        if (discretize(inst, &sys, h)) return 1;
        s->sys = sys;
    }
    tcpa_lti_step(&s->sys, s->x, V(inst)->p);
    return 0;
}

void model_get_states(Instance *inst, double *x) { x[0] = S(inst)->x[0]; }

void model_set_states(Instance *inst, const double *x) {
    S(inst)->x[0] = x[0];
    V(inst)->x1 = x[0];
}

void model_derivatives(Instance *inst, double *dx) {
    Variables *v = V(inst);
    tcpa_lti_derivative(&S(inst)->sys, S(inst)->x, v->v * v->v, dx);
    v->der_x1 = dx[0];
}

TCPA_NO_EVENT_INDICATORS

double model_event(Instance *inst) {
    (void)inst;
    return INFINITY;
}

void model_me_outputs(Instance *inst) { model_outputs(inst); }
