/* PiController: u_c = Kp e + Ki I, u = sat(u_c), v = sqrt(u) or u, I <- I + h z with
 * z = e - (u_c - u)/Kp (anti-windup) or z = e (tcpa_fmi/controllers/pi.py, eqs. 13-16).
 * CS: one sample per communication step h; ME: a discrete block sampling r and y every Ts,
 * holding its outputs in between. */
#include <math.h>
#include <string.h>

#include "pi_checks.h"
#include "runtime.h"

typedef struct {
    double integral;    /* integrator state I [% s] */
    TcpaClock clock;    /* ME samples */
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

/* the slave's check of Ts, then tcpa_fmi.controllers.pi.PiParams.problems(Ts) */
int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    int problems = 0;
    if (!(isfinite(v->Ts) && v->Ts > 0.0)) {
        tcpa_invalid_parameter(inst, "Ts = %s must be finite and > 0", TCPA_REPR(v->Ts));
        problems++;
    }
    return problems + tcpa_pi_problems(inst, v->Kp, v->Ki, v->u_min, v->u_max, v->anti_windup, v->sqrt_compensation,
                                       v->Ts);
}

void model_restart(Instance *inst) {
    ModelState *s = S(inst);
    s->integral = 0.0;
    tcpa_clock_start(&s->clock, inst->core.time);
    V(inst)->integral = 0.0;
}

/* tcpa_fmi.controllers.pi.pi_output */
void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    double u_c = v->Kp * (v->r - v->y) + v->Ki * S(inst)->integral;
    double u = tcpa_saturate(u_c, v->u_min, v->u_max);
    v->u_c = u_c;
    v->u = u;
    v->v = v->sqrt_compensation ? sqrt(u) : u;
    v->integral = S(inst)->integral;
}

/* tcpa_fmi.controllers.pi.pi_update with this sample's outputs */
int model_advance(Instance *inst, double t, double h) {
    const Variables *v = V(inst);
    ModelState *s = S(inst);
    double z = v->r - v->y;
    (void)t;
    if (v->anti_windup) z -= (v->u_c - v->u) / v->Kp;
    s->integral = s->integral + h * z;
    return 0;
}

TCPA_NO_CONTINUOUS_STATES

/* A sample: outputs from the inputs of this instant (held until the next sample), then the
 * integrator update over Ts; the next sample is t0 + k Ts (counted, not accumulated). */
double model_event(Instance *inst) {
    model_outputs(inst);
    model_advance(inst, inst->core.time, V(inst)->Ts);
    return tcpa_clock_advance(&S(inst)->clock, V(inst)->Ts, inst->core.time);
}

void model_me_outputs(Instance *inst) { (void)inst; }
