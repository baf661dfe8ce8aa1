/* AntagonisticP: u = sat(Kp (r - y)), v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max) (eq. 40),
 * tcpa_fmi/controllers/antagonistic_p.py.  Memoryless; in ME a discrete block sampling r and y
 * every Ts and holding its outputs in between. */
#include <math.h>
#include <string.h>

#include "runtime.h"

typedef struct {
    TcpaClock clock;    /* ME samples */
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    int problems = 0;
    if (!(isfinite(v->Ts) && v->Ts > 0.0)) {
        tcpa_invalid_parameter(inst, "Ts = %s must be finite and > 0", TCPA_REPR(v->Ts));
        problems++;
    }
    if (!(isfinite(v->Kp) && v->Kp >= 0.0)) {
        tcpa_invalid_parameter(inst, "Kp = %s must be a finite number >= 0", TCPA_REPR(v->Kp));
        problems++;
    }
    if (!(isfinite(v->v_max) && v->v_max > 0.0)) {
        tcpa_invalid_parameter(inst, "v_max = %s must be a finite number > 0", TCPA_REPR(v->v_max));
        problems++;
    }
    return problems;
}

void model_restart(Instance *inst) { tcpa_clock_start(&S(inst)->clock, inst->core.time); }

void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    double u = tcpa_saturate(v->Kp * (v->r - v->y), v->antagonistic ? -v->v_max : 0.0, v->v_max);
    v->u = u;
    v->v1 = u > 0.0 ? u : 0.0;
    v->v2 = u < 0.0 ? -u : 0.0;
}

int model_advance(Instance *inst, double t, double h) {
    (void)inst;
    (void)t;
    (void)h;
    return 0;
}

TCPA_NO_CONTINUOUS_STATES

double model_event(Instance *inst) {
    model_outputs(inst);
    return tcpa_clock_advance(&S(inst)->clock, V(inst)->Ts, inst->core.time);
}

void model_me_outputs(Instance *inst) { (void)inst; }
