/* AntagonisticP: u = sat(Kp (r - y)), v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max) (eq. 40),
 * tcpa_fmi/controllers/antagonistic_p.py.  Memoryless; a discrete block sampling r and y every Ts and
 * holding its outputs in between (CS: h = k Ts; ME: time events). */
#include <math.h>

#include "controllers.h"
#include "runtime.h"

typedef struct {
    int unused;         /* no state */
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    int problems = tcpa_sample_period_problems(inst, v->Ts);
    if (!(isfinite(v->Kp) && v->Kp >= 0.0)) {
        tcpa_invalid_parameter(inst, "Kp = %s must be a finite number >= 0", TCPA_NUMBER(v->Kp));
        problems++;
    }
    if (!(isfinite(v->v_max) && v->v_max > 0.0)) {
        tcpa_invalid_parameter(inst, "v_max = %s must be a finite number > 0", TCPA_NUMBER(v->v_max));
        problems++;
    }
    return problems;
}

void model_restart(Instance *inst) { (void)inst; }

void model_outputs(Instance *inst) {
    Variables *v = VARS(inst);
    double u = tcpa_saturate(v->Kp * (v->r - v->y), v->antagonistic ? -v->v_max : 0.0, v->v_max);
    v->u = u;
    tcpa_split_pair(u, &v->v1, &v->v2);
}

int model_advance(Instance *inst, double t, double h) {
    (void)inst;
    (void)t;
    (void)h;
    return 0;
}

double model_sample_period(Instance *inst) { return VARS(inst)->Ts; }

TCPA_DISCRETE_BLOCK
