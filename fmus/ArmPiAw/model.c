/* ArmPiAw: PI with anti-windup of the arm angle, tcpa_fmi/controllers/arm_pi_aw.py.
 *   u_c = Kp (r - theta) + Ki I,  u = sat(u_c) in [-v_max, v_max],  v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max)
 *   I <- I + h z,  z = e - (u_c - u)/Kp with anti-windup (eq. 16), z = e without.
 * In ME a discrete block: every Ts it samples r and theta, holds its outputs and updates I with h = Ts. */
#include <math.h>
#include <string.h>

#include "pi_checks.h"
#include "runtime.h"

typedef struct {
    double integral;    /* integrator state I [rad s] */
    TcpaClock clock;    /* ME samples */
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

/* tcpa_fmi.controllers.arm_pi_aw.ArmPiAwParams.problems(Ts), message for message */
int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    const char *names[2] = {"Kp", "Ki"};
    const double values[2] = {v->Kp, v->Ki};
    int i, problems = 0, found = 0;
    if (!(isfinite(v->Ts) && v->Ts > 0.0)) {
        tcpa_invalid_parameter(inst, "Ts = %s must be finite and > 0", TCPA_REPR(v->Ts));
        problems++;
    }
    for (i = 0; i < 2; i++) {
        if (!(isfinite(values[i]) && values[i] >= 0.0)) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number >= 0", names[i], TCPA_REPR(values[i]));
            found++;
        }
    }
    if (!(isfinite(v->v_max) && v->v_max > 0.0)) {
        tcpa_invalid_parameter(inst, "v_max = %s must be a finite number > 0", TCPA_REPR(v->v_max));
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
    ModelState *s = S(inst);
    s->integral = 0.0;
    tcpa_clock_start(&s->clock, inst->core.time);
    V(inst)->integral = 0.0;
}

void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    double u_c = v->Kp * (v->r - v->theta) + v->Ki * S(inst)->integral;
    double u = tcpa_saturate(u_c, -v->v_max, v->v_max);
    v->integral = S(inst)->integral;
    v->u_c = u_c;
    v->u = u;
    v->v1 = u > 0.0 ? u : 0.0;
    v->v2 = u < 0.0 ? -u : 0.0;
}

/* arm_pi_aw_update, with the outputs of this sample in the variables */
int model_advance(Instance *inst, double t, double h) {
    const Variables *v = V(inst);
    double z = v->r - v->theta;
    (void)t;
    if (v->anti_windup) z -= (v->u_c - v->u) / v->Kp;
    S(inst)->integral = S(inst)->integral + h * z;
    return 0;
}

TCPA_NO_CONTINUOUS_STATES

/* A sample: outputs (and the published I) of this sample held until the next, then I advances by Ts. */
double model_event(Instance *inst) {
    model_outputs(inst);
    model_advance(inst, inst->core.time, V(inst)->Ts);
    return tcpa_clock_advance(&S(inst)->clock, V(inst)->Ts, inst->core.time);
}

void model_me_outputs(Instance *inst) { (void)inst; }
