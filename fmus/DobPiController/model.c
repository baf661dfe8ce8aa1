/* DobPiController: PI + disturbance observer (tcpa_fmi/controllers/dob.py, eqs. 20-28, 30).
 *   u_fb = Kp e + Ki I,  d_hat = [Q G^-1]_d y - [Q]_d u,  u_c = u_fb - d_hat,  u = sat(u_c),  v = sqrt(u),
 * G = b/(s + a), Q = 1/(Tc s + 1), both filters ZOH-discretised for the sample period Ts.
 * A discrete block sampling r and y every Ts (CS: h = k Ts runs k samples; ME: time events). */
#include <math.h>

#include "controllers.h"
#include "lti_block.h"
#include "runtime.h"

typedef struct {
    TcpaLti q_ginv; /* Q G^-1 = (s + a)/(b (Tc s + 1)), input y */
    TcpaLti q;      /* Q = 1/(Tc s + 1), input u */
    double integral;
    double x_y[1], x_u[1];
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

/* tcpa_fmi.controllers.dob.discretize for Ts; 0, or 1 with the failure logged (the filters unchanged) */
static int discretize(Instance *inst, double ts) {
    const Variables *v = VARS(inst);
    const double num_qg[2] = {1.0, v->a}, den_qg[2] = {v->b * v->Tc, v->b};
    const double num_q[1] = {1.0}, den_q[2] = {v->Tc, 1.0};
    TcpaLti q_ginv, q;
    if (tcpa_discretize(inst, &q_ginv, num_qg, 2, den_qg, 2, ts) || tcpa_discretize(inst, &q, num_q, 1, den_q, 2, ts))
        return 1;
    DATA(inst)->q_ginv = q_ginv;
    DATA(inst)->q = q;
    return 0;
}

/* tcpa_fmi.controllers.dob.DobParams.problems(Ts), then the discretisation for Ts */
int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *const names[3] = {"a", "b", "Tc"};
    const double values[3] = {v->a, v->b, v->Tc};
    const int sample = tcpa_sample_period_problems(inst, v->Ts);
    int found = 0;
    found += tcpa_not_finite_problems(inst, names, values, 3);
    if (!found) {
        if (v->b <= 0.0) {
            tcpa_invalid_parameter(inst, "b = %s must be > 0: the nominal model G = b/(s + a) needs a positive gain",
                                   TCPA_NUMBER(v->b));
            found++;
        }
        if (v->Tc <= 0.0) {
            tcpa_invalid_parameter(inst, "Tc = %s must be > 0: Q = 1/(Tc s + 1) needs a positive time constant",
                                   TCPA_NUMBER(v->Tc));
            found++;
        }
    }
    /* the feedback PI's PiParams, with the sqrt compensator */
    found += tcpa_pi_problems(inst, v->Kp, v->Ki, v->u_min, v->u_max, v->anti_windup, 1, v->Ts);
    return found || sample ? sample + found : discretize(inst, v->Ts);
}

void model_restart(Instance *inst) {
    ModelData *data = DATA(inst);
    data->integral = 0.0;
    data->x_y[0] = 0.0;
    data->x_u[0] = 0.0;
}

/* tcpa_fmi.controllers.dob.dob_output */
void model_outputs(Instance *inst) {
    Variables *v = VARS(inst);
    const ModelData *data = DATA(inst);
    double u_fb = v->Kp * (v->r - v->y) + v->Ki * data->integral;
    double d_hat = v->observer ? tcpa_lti_output(&data->q_ginv, data->x_y, v->y) -
                                     tcpa_lti_output(&data->q, data->x_u, 0.0)
                               : 0.0;
    double u_c = u_fb - d_hat;
    double u = tcpa_saturate(u_c, v->u_min, v->u_max);
    v->u_fb = u_fb;
    v->d_hat = d_hat;
    v->u_c = u_c;
    v->u = u;
    v->v = sqrt(u);
    v->integral = data->integral;
}

/* tcpa_fmi.controllers.dob.dob_update with this sample's outputs */
int model_advance(Instance *inst, double t, double h) {
    const Variables *v = VARS(inst);
    ModelData *data = DATA(inst);
    (void)t;
    data->integral = tcpa_pi_integrate(data->integral, v->r - v->y, v->u_c, v->u, v->Kp, v->anti_windup, h);
    tcpa_lti_step(&data->q_ginv, data->x_y, v->y);
    tcpa_lti_step(&data->q, data->x_u, v->u);
    return 0;
}

double model_sample_period(Instance *inst) { return VARS(inst)->Ts; }

TCPA_DISCRETE_BLOCK
