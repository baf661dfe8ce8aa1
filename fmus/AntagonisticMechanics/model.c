/* AntagonisticMechanics: y_true = G_FY/elements [f1 - f2 + f_load] (pair) or G_FY [f1 + f_load] (one element),
 * y = y_true + seeded sensor noise (tcpa_fmi/models/antagonistic.py mechanics_system, sensor_noise).
 * CS: exact ZOH of the observable canonical form, one noise sample at the restart and one per step (none
 * while noise_sigma = 0); ME: its continuous states x1, x2 (y_true = x1), the noise sampled at time events
 * start + k Ts. */
#include <math.h>
#include <string.h>

#include "runtime.h"

typedef struct {
    TcpaLti sys;
    double x[2];
    TcpaNoise rng;
    double noise;       /* sensor noise of this sample [%] */
    TcpaClock clock;    /* ME: the noise samples */
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

static int discretize(Instance *inst, TcpaLti *sys, double dt) {
    const Variables *v = V(inst);
    const double num[1] = {v->b0_fy / v->elements}, den[3] = {1.0, v->a1_fy, v->a0_fy}; /* MechanicsParams */
    int status = tcpa_zoh_discretize(sys, num, 1, den, 3, dt);
    if (status != 0) {
        tcpa_invalid_parameter(inst, "%s", tcpa_zoh_problem(status));
        return 1;
    }
    return 0;
}

int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    const char *names[4] = {"b0_fy", "a1_fy", "a0_fy", "noise_sigma"};
    const double values[4] = {v->b0_fy, v->a1_fy, v->a0_fy, v->noise_sigma};
    int i, problems = 0, found = 0;
    TcpaLti sys;
    if (!(isfinite(v->Ts) && v->Ts > 0.0)) {  /* the slave base class checks Ts first */
        tcpa_invalid_parameter(inst, "Ts = %s must be finite and > 0", TCPA_REPR(v->Ts));
        problems++;
    }
    for (i = 0; i < 4; i++) {
        if (!isfinite(values[i])) {
            tcpa_invalid_parameter(inst, "%s = %s must be finite", names[i], TCPA_REPR(values[i]));
            found++;
        }
    }
    if (v->elements != 1 && v->elements != 2) {
        tcpa_invalid_parameter(inst, "elements = %d must be 1 (single actuator) or 2 (antagonistic pair)",
                               v->elements);
        found++;
    }
    if (found) return problems + found;
    if (v->b0_fy == 0.0) {
        tcpa_invalid_parameter(inst, "b0_fy = 0: the model has no input");
        problems++;
    }
    if (v->a1_fy <= 0.0) {
        tcpa_invalid_parameter(inst, "a1_fy = %s must be > 0 (a stable, damped model)", TCPA_REPR(v->a1_fy));
        problems++;
    }
    if (v->a0_fy <= 0.0) {
        tcpa_invalid_parameter(inst, "a0_fy = %s must be > 0 (a stable model with a static gain)",
                               TCPA_REPR(v->a0_fy));
        problems++;
    }
    if (v->noise_sigma < 0.0) {
        tcpa_invalid_parameter(inst, "noise_sigma = %s must be >= 0", TCPA_REPR(v->noise_sigma));
        problems++;
    }
    if (problems) return problems;
    if (discretize(inst, &sys, S(inst)->sys.dt > 0.0 ? S(inst)->sys.dt : 0.001)) return 1;
    S(inst)->sys = sys;
    return 0;
}

/* antagonistic.sensor_noise: no draw while sigma = 0. */
static double sensor_noise(TcpaNoise *rng, double sigma) {
    return sigma > 0.0 ? tcpa_noise_gauss(rng, sigma) : 0.0;
}

static void publish_states(Instance *inst) {
    V(inst)->x1 = S(inst)->x[0];
    V(inst)->x2 = S(inst)->x[1];
}

void model_restart(Instance *inst) {
    ModelState *s = S(inst);
    memset(s->x, 0, sizeof(s->x));
    tcpa_noise_seed(&s->rng, V(inst)->seed);
    s->noise = sensor_noise(&s->rng, V(inst)->noise_sigma);  /* sample 0 */
    tcpa_clock_start(&s->clock, inst->core.time);
    publish_states(inst);
}

void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    v->y_true = tcpa_lti_output(&S(inst)->sys, S(inst)->x, 0.0);
    v->y = v->y_true + S(inst)->noise;
    publish_states(inst);
}

/* antagonistic.net_force */
static double net_force(const Variables *v) {
    return v->elements == 2 ? v->f1 - v->f2 + v->f_load : v->f1 + v->f_load;
}

int model_advance(Instance *inst, double t, double h) {
    ModelState *s = S(inst);
    (void)t;
    if (h != s->sys.dt) {
        TcpaLti sys;
        if (discretize(inst, &sys, h)) return 1;
        s->sys = sys;
    }
    tcpa_lti_step(&s->sys, s->x, net_force(V(inst)));
    s->noise = sensor_noise(&s->rng, V(inst)->noise_sigma);
    return 0;
}

void model_get_states(Instance *inst, double *x) { memcpy(x, S(inst)->x, sizeof(S(inst)->x)); }

void model_set_states(Instance *inst, const double *x) {
    memcpy(S(inst)->x, x, sizeof(S(inst)->x));
    publish_states(inst);
}

void model_derivatives(Instance *inst, double *dx) {
    Variables *v = V(inst);
    tcpa_lti_derivative(&S(inst)->sys, S(inst)->x, net_force(v), dx);
    v->der_x1 = dx[0];
    v->der_x2 = dx[1];
}

TCPA_NO_EVENT_INDICATORS

/* Time events: one noise sample at start + k Ts, k = 1, 2, ... (the restart drew the one at start). */
double model_event(Instance *inst) {
    ModelState *s = S(inst);
    while (tcpa_clock_take_due(&s->clock, V(inst)->Ts, inst->core.time))
        s->noise = sensor_noise(&s->rng, V(inst)->noise_sigma);
    return tcpa_clock_next(&s->clock, V(inst)->Ts);
}

void model_me_outputs(Instance *inst) { model_outputs(inst); }
