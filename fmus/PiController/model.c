/* PiController: u_c = Kp e + Ki I, u = sat(u_c), v = sqrt(u) or u, I <- I + Ts z with
 * z = e - (u_c - u)/Kp (anti-windup) or z = e (tcpa_fmi/controllers/pi.py, eqs. 13-16).
 * A discrete block sampling r and y every Ts (CS: h = k Ts runs k samples; ME: time events). */
#include <math.h>

#include "controllers.h"
#include "runtime.h"

typedef struct {
    double integral;    /* integrator state I [% s] */
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    return tcpa_sample_period_problems(inst, v->Ts) +
           tcpa_pi_problems(inst, v->Kp, v->Ki, v->u_min, v->u_max, v->anti_windup, v->sqrt_compensation, v->Ts);
}

void model_restart(Instance *inst) {
    DATA(inst)->integral = 0.0;
    VARS(inst)->integral = 0.0;
}

/* tcpa_fmi.controllers.pi.pi_output */
void model_outputs(Instance *inst) {
    Variables *v = VARS(inst);
    double u_c = v->Kp * (v->r - v->y) + v->Ki * DATA(inst)->integral;
    double u = tcpa_saturate(u_c, v->u_min, v->u_max);
    v->u_c = u_c;
    v->u = u;
    v->v = v->sqrt_compensation ? sqrt(u) : u;
    v->integral = DATA(inst)->integral;
}

/* tcpa_fmi.controllers.pi.pi_update with this sample's outputs */
int model_advance(Instance *inst, double t, double h) {
    const Variables *v = VARS(inst);
    (void)t;
    DATA(inst)->integral = tcpa_pi_integrate(DATA(inst)->integral, v->r - v->y, v->u_c, v->u, v->Kp, v->anti_windup, h);
    return 0;
}

double model_sample_period(Instance *inst) { return VARS(inst)->Ts; }

TCPA_DISCRETE_BLOCK
