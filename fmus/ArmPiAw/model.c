/* ArmPiAw: PI with anti-windup of the arm angle, tcpa_fmi/controllers/arm_pi_aw.py.
 *   u_c = Kp (r - theta) + Ki I,  u = sat(u_c) in [-v_max, v_max],  v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max)
 *   I <- I + Ts z,  z = e - (u_c - u)/Kp with anti-windup (eq. 16), z = e without.
 * A discrete block sampling r and theta every Ts (CS: h = k Ts runs k samples; ME: time events). */
#include <math.h>

#include "controllers.h"
#include "runtime.h"

typedef struct {
    double integral;    /* integrator state I [rad s] */
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

/* tcpa_fmi.controllers.arm_pi_aw.ArmPiAwParams.problems(Ts) */
int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *names[2] = {"Kp", "Ki"};
    const double values[2] = {v->Kp, v->Ki};
    int i, found = 0;
    const int problems = tcpa_sample_period_problems(inst, v->Ts);
    for (i = 0; i < 2; i++) {
        if (!(isfinite(values[i]) && values[i] >= 0.0)) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number >= 0", names[i], TCPA_NUMBER(values[i]));
            found++;
        }
    }
    if (!(isfinite(v->v_max) && v->v_max > 0.0)) {
        tcpa_invalid_parameter(inst, "v_max = %s must be a finite number > 0", TCPA_NUMBER(v->v_max));
        found++;
    }
    if (!found && v->anti_windup && v->Kp == 0.0) {
        tcpa_invalid_parameter(inst, "Kp = 0 with anti_windup = true: eq. 16 divides by Kp");
        found++;
    }
    if (v->anti_windup) found += tcpa_anti_windup_problems(inst, v->Kp, v->Ki, v->Ts);
    return problems + found;
}

void model_restart(Instance *inst) {
    DATA(inst)->integral = 0.0;
    VARS(inst)->integral = 0.0;
}

void model_outputs(Instance *inst) {
    Variables *v = VARS(inst);
    double u_c = v->Kp * (v->r - v->theta) + v->Ki * DATA(inst)->integral;
    double u = tcpa_saturate(u_c, -v->v_max, v->v_max);
    v->integral = DATA(inst)->integral;
    v->u_c = u_c;
    v->u = u;
    tcpa_split_pair(u, &v->v1, &v->v2);
}

/* arm_pi_aw_update, with the outputs of this sample in the variables */
int model_advance(Instance *inst, double t, double h) {
    const Variables *v = VARS(inst);
    (void)t;
    DATA(inst)->integral = tcpa_pi_integrate(DATA(inst)->integral, v->r - v->theta, v->u_c, v->u, v->Kp,
                                             v->anti_windup, h);
    return 0;
}

double model_sample_period(Instance *inst) { return VARS(inst)->Ts; }

TCPA_DISCRETE_BLOCK
