/* PiController: u_c = Kp e + Ki I, u = sat(u_c), v = sqrt(u) or u, I <- I + h z with
 * z = e - (u_c - u)/Kp (anti-windup) or z = e (tcpa_fmi/controllers/pi.py, eqs. 13-16).
 * CS: one sample per communication step h; ME: a discrete block sampling r and y every Ts,
 * holding its outputs in between. */
#include <math.h>
#include <string.h>

#include "runtime.h"

typedef struct {
    double integral; /* integrator state I [% s] */
    double t0;       /* start time [s]: ME samples at t0 + k Ts */
    long k;          /* index of the last ME sample */
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

/* tcpa_fmi.controllers.pi.anti_windup_problems: while u saturates the eq. 16 loop is
 * I <- I + Ts (u - Ki I)/Kp with the pole 1 - Ts Ki/Kp; refused for Ts Ki/Kp >= 2 (values other checks
 * refuse give no problem here).  Returns the number of problems logged. */
static int anti_windup_problems(Instance *inst, double kp, double ki, double ts) {
    double ratio;
    char ki_text[40], kp_text[40], ts_text[40], ratio_text[40];
    if (!(isfinite(kp) && kp > 0.0 && isfinite(ki) && ki >= 0.0 && isfinite(ts) && ts > 0.0)) return 0;
    ratio = ts * ki / kp;
    if (!(ratio >= 2.0)) return 0;
    tcpa_invalid_parameter(inst, "Ki = %s, Kp = %s, Ts = %s with anti_windup = true: Ts Ki/Kp = %s must be < 2, "
                           "or the anti-windup loop of eq. 16 (pole 1 - Ts Ki/Kp while u saturates) diverges",
                           tcpa_repr(ki_text, sizeof(ki_text), ki), tcpa_repr(kp_text, sizeof(kp_text), kp),
                           tcpa_repr(ts_text, sizeof(ts_text), ts), tcpa_repr(ratio_text, sizeof(ratio_text), ratio));
    return 1;
}

/* tcpa_fmi.controllers.pi.PiParams.problems(Ts), message for message */
int model_configure(Instance *inst) {
    const Variables *v = V(inst);
    const char *names[4] = {"Kp", "Ki", "u_min", "u_max"};
    const double values[4] = {v->Kp, v->Ki, v->u_min, v->u_max};
    int i, problems = 0, found = 0;
    if (!(isfinite(v->Ts) && v->Ts > 0.0)) {
        tcpa_invalid_parameter(inst, "Ts = %s must be finite and > 0", TCPA_REPR(v->Ts));
        problems++;
    }
    for (i = 0; i < 4; i++) {
        if (isnan(values[i]) || (i < 2 && !isfinite(values[i]))) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number", names[i], TCPA_REPR(values[i]));
            found++;
        }
    }
    if (found) return problems + found;
    if (v->Kp < 0.0) {
        tcpa_invalid_parameter(inst, "Kp = %s must be >= 0", TCPA_REPR(v->Kp));
        found++;
    }
    if (v->Ki < 0.0) {
        tcpa_invalid_parameter(inst, "Ki = %s must be >= 0", TCPA_REPR(v->Ki));
        found++;
    }
    if (v->anti_windup && v->Kp == 0.0) {
        tcpa_invalid_parameter(inst, "Kp = 0 with anti_windup = true: eq. 16 divides by Kp");
        found++;
    }
    if (!(v->u_max > v->u_min)) {
        tcpa_invalid_parameter(inst, "u_max = %s must be greater than u_min = %s", TCPA_REPR(v->u_max),
                               TCPA_REPR(v->u_min));
        found++;
    }
    if (v->sqrt_compensation && v->u_min < 0.0) {
        tcpa_invalid_parameter(inst, "u_min = %s must be >= 0 with sqrt_compensation = true", TCPA_REPR(v->u_min));
        found++;
    }
    if (v->anti_windup) found += anti_windup_problems(inst, v->Kp, v->Ki, v->Ts);
    return problems + found;
}

void model_restart(Instance *inst) {
    ModelState *s = S(inst);
    s->integral = 0.0;
    s->t0 = inst->core.time;
    s->k = 0;
    V(inst)->integral = 0.0;
}

/* tcpa_fmi.controllers.saturation.saturate: the same comparisons in the same order */
static double saturate(double u_c, double u_min, double u_max) {
    return u_c > u_max ? u_max : (u_c < u_min ? u_min : u_c);
}

/* tcpa_fmi.controllers.pi.pi_output */
void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    double u_c = v->Kp * (v->r - v->y) + v->Ki * S(inst)->integral;
    double u = saturate(u_c, v->u_min, v->u_max);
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

void model_get_states(Instance *inst, double *x) { (void)inst; (void)x; }
void model_set_states(Instance *inst, const double *x) { (void)inst; (void)x; }
void model_derivatives(Instance *inst, double *dx) { (void)inst; (void)dx; }
void model_event_indicators(Instance *inst, double *z) { (void)inst; (void)z; }

/* A sample: outputs from the inputs of this instant (held until the next sample), then the
 * integrator update over Ts; the next sample is t0 + k Ts (counted, not accumulated). */
double model_event(Instance *inst) {
    ModelState *s = S(inst);
    double ts = V(inst)->Ts, next;
    model_outputs(inst);
    model_advance(inst, inst->core.time, ts);
    do {
        s->k++;
        next = s->t0 + (double)s->k * ts;
    } while (next <= inst->core.time);
    return next;
}

void model_me_outputs(Instance *inst) { (void)inst; }
