/* DobPiController: PI + disturbance observer (tcpa_fmi/controllers/dob.py, eqs. 20-28, 30).
 *   u_fb = Kp e + Ki I,  d_hat = [Q G^-1]_d y - [Q]_d u,  u_c = u_fb - d_hat,  u = sat(u_c),  v = sqrt(u),
 * G = b/(s + a), Q = 1/(Tc s + 1), both filters ZOH-discretised for the sample time.
 * CS: one sample per communication step h (rediscretised when h changes, as the Python slave);
 * ME: a discrete block sampling r and y every Ts, holding its outputs in between. */
#include <math.h>
#include <string.h>

#include "pi_checks.h"
#include "runtime.h"

typedef struct {
    TcpaLti q_ginv; /* Q G^-1 = (s + a)/(b (Tc s + 1)), input y */
    TcpaLti q;      /* Q = 1/(Tc s + 1), input u */
    double dt;      /* sample time the filters are discretised for [s]; 0 before the first configure */
    double integral;
    double x_y[1], x_u[1];
    TcpaClock clock;    /* ME samples */
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

/* tcpa_fmi.controllers.dob.discretize; 0, or 1 with the failure logged */
static int discretize(Instance *inst, ModelState *s, double dt) {
    const Variables *v = V(inst);
    const double num_qg[2] = {1.0, v->a}, den_qg[2] = {v->b * v->Tc, v->b};
    const double num_q[1] = {1.0}, den_q[2] = {v->Tc, 1.0};
    TcpaLti q_ginv, q;
    int status = tcpa_zoh_discretize(&q_ginv, num_qg, 2, den_qg, 2, dt);
    if (status == 0) status = tcpa_zoh_discretize(&q, num_q, 1, den_q, 2, dt);
    if (status != 0) {
        tcpa_invalid_parameter(inst, "%s", tcpa_zoh_problem(status));
        return 1;
    }
    s->q_ginv = q_ginv;
    s->q = q;
    s->dt = dt;
    return 0;
}

/* tcpa_fmi.controllers.dob.DobParams.problems(Ts), then the discretisation of the slave's configure */
int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    ModelState *s = S(inst), next;
    const char *names[3] = {"a", "b", "Tc"};
    const double values[3] = {v->a, v->b, v->Tc};
    double dt;
    int i, sample = 0, found = 0;
    if (!(isfinite(v->Ts) && v->Ts > 0.0)) {
        tcpa_invalid_parameter(inst, "Ts = %s must be finite and > 0", TCPA_REPR(v->Ts));
        sample = 1;
    }
    for (i = 0; i < 3; i++) {
        if (!isfinite(values[i])) {
            tcpa_invalid_parameter(inst, "%s = %s must be finite", names[i], TCPA_REPR(values[i]));
            found++;
        }
    }
    if (!found) {
        if (v->b <= 0.0) {
            tcpa_invalid_parameter(inst, "b = %s must be > 0: the nominal model G = b/(s + a) needs a positive gain",
                                   TCPA_REPR(v->b));
            found++;
        }
        if (v->Tc <= 0.0) {
            tcpa_invalid_parameter(inst, "Tc = %s must be > 0: Q = 1/(Tc s + 1) needs a positive time constant",
                                   TCPA_REPR(v->Tc));
            found++;
        }
    }
    /* the feedback PI's PiParams, with the sqrt compensator */
    found += tcpa_pi_problems(inst, v->Kp, v->Ki, v->u_min, v->u_max, v->anti_windup, 1, v->Ts);
    if (found) return sample + found;
    /* the Python slave discretises for its current step (1 ms before the first); ME samples every Ts */
    dt = s->dt > 0.0 ? s->dt : (inst->is_me ? v->Ts : 0.001);
    if (!(isfinite(dt) && dt > 0.0)) return sample;
    next = *s;
    if (discretize(inst, &next, dt)) return sample + 1;
    if (sample) return sample;
    *s = next;
    return 0;
}

void model_restart(Instance *inst) {
    ModelState *s = S(inst);
    s->integral = 0.0;
    s->x_y[0] = 0.0;
    s->x_u[0] = 0.0;
    tcpa_clock_start(&s->clock, inst->core.time);
}

/* tcpa_fmi.controllers.dob.dob_output */
void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    const ModelState *s = S(inst);
    double u_fb = v->Kp * (v->r - v->y) + v->Ki * s->integral;
    double d_hat = v->observer ? tcpa_lti_output(&s->q_ginv, s->x_y, v->y) - tcpa_lti_output(&s->q, s->x_u, 0.0)
                               : 0.0;
    double u_c = u_fb - d_hat;
    double u = tcpa_saturate(u_c, v->u_min, v->u_max);
    v->u_fb = u_fb;
    v->d_hat = d_hat;
    v->u_c = u_c;
    v->u = u;
    v->v = sqrt(u);
    v->integral = s->integral;
}

/* tcpa_fmi.controllers.dob.dob_update with this sample's outputs (the slave rediscretises first
 * if the step differs from the one the filters were computed for) */
int model_advance(Instance *inst, double t, double h) {
    const Variables *v = V(inst);
    ModelState *s = S(inst);
    double z = v->r - v->y;
    (void)t;
    if (h != s->dt) {
        ModelState next = *s;
        if (discretize(inst, &next, h)) return 1;
        *s = next;
    }
    if (v->anti_windup) z -= (v->u_c - v->u) / v->Kp;
    s->integral = s->integral + h * z;
    tcpa_lti_step(&s->q_ginv, s->x_y, v->y);
    tcpa_lti_step(&s->q, s->x_u, v->u);
    return 0;
}

TCPA_NO_CONTINUOUS_STATES

/* A sample: outputs from the inputs of this instant (held until the next sample), then the
 * state update over Ts; the next sample is t0 + k Ts (counted, not accumulated). */
double model_event(Instance *inst) {
    model_outputs(inst);
    model_advance(inst, inst->core.time, V(inst)->Ts);
    return tcpa_clock_advance(&S(inst)->clock, V(inst)->Ts, inst->core.time);
}

void model_me_outputs(Instance *inst) { (void)inst; }
