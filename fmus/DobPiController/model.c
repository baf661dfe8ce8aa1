/* DobPiController: PI + disturbance observer (tcpa_fmi/controllers/dob.py, eqs. 20-28, 30).
 *   u_fb = Kp e + Ki I,  d_hat = [Q G^-1]_d y - [Q]_d u,  u_c = u_fb - d_hat,  u = sat(u_c),  v = sqrt(u),
 * G = b/(s + a), Q = 1/(Tc s + 1), both filters ZOH-discretised for the sample time.
 * CS: one sample per communication step h (rediscretised when h changes, as the Python slave);
 * ME: a discrete block sampling r and y every Ts, holding its outputs in between. */
#include <math.h>
#include <string.h>

#include "runtime.h"

typedef struct {
    TcpaLti q_ginv; /* Q G^-1 = (s + a)/(b (Tc s + 1)), input y */
    TcpaLti q;      /* Q = 1/(Tc s + 1), input u */
    double dt;      /* sample time the filters are discretised for [s]; 0 before the first configure */
    double integral;
    double x_y[1], x_u[1];
    double t0; /* start time [s]: ME samples at t0 + k Ts */
    long k;    /* index of the last ME sample */
} ModelState;

const size_t MODEL_STATE_SIZE = sizeof(ModelState);

#define S(inst) ((ModelState *)(inst)->model)

/* The text tcpa_fmi.models.lti.expm raises for a discretisation of num/den over dt that fails:
 * the largest absolute row sum of the augmented matrix (Python's max() over the rows, which
 * keeps the first of them if it is nan) is not finite, or e^(A dt) is not. */
static const char *zoh_failure(const double *num, int n_num, const double *den, int n_den, double dt) {
    double a[TCPA_MAX_ORDER][TCPA_MAX_ORDER], b[TCPA_MAX_ORDER], d, norm = 0.0;
    int n, i, j;
    tcpa_realize(num, n_num, den, n_den, a, b, &d, &n);
    for (i = 0; i <= n; i++) {
        double row = 0.0;
        for (j = 0; j < n && i < n; j++) row += fabs(a[i][j] * dt);
        if (i < n) row += fabs(b[i] * dt);
        if (i == 0 || row > norm) norm = row;
    }
    return isfinite(norm) ? "e^(A dt) overflows: the model's coefficients are too large for this step"
                          : "the system matrix is not finite: no discretisation";
}

/* tcpa_fmi.controllers.dob.discretize; 0, or 1 with the failure logged */
static int discretize(Instance *inst, ModelState *s, double dt) {
    const Variables *v = V(inst);
    const double num_qg[2] = {1.0, v->a}, den_qg[2] = {v->b * v->Tc, v->b};
    const double num_q[1] = {1.0}, den_q[2] = {v->Tc, 1.0};
    TcpaLti q_ginv, q;
    if (tcpa_zoh_discretize(&q_ginv, num_qg, 2, den_qg, 2, dt) != 0) {
        tcpa_invalid_parameter(inst, "%s", zoh_failure(num_qg, 2, den_qg, 2, dt));
        return 1;
    }
    if (tcpa_zoh_discretize(&q, num_q, 1, den_q, 2, dt) != 0) {
        tcpa_invalid_parameter(inst, "%s", zoh_failure(num_q, 1, den_q, 2, dt));
        return 1;
    }
    s->q_ginv = q_ginv;
    s->q = q;
    s->dt = dt;
    return 0;
}

/* tcpa_fmi.controllers.pi.anti_windup_problems: while u saturates the eq. 16 loop on the total signal
 * u_c = u_fb - d_hat is I <- I + Ts (u + d_hat - Ki I)/Kp, d_hat independent of I, with the pole
 * 1 - Ts Ki/Kp; refused for Ts Ki/Kp >= 2 (values other checks refuse give no problem here).
 * Returns the number of problems logged. */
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

/* tcpa_fmi.controllers.pi.PiParams.problems(Ts) with sqrt_compensation = true */
static int pi_problems(Instance *inst) {
    const Variables *v = V(inst);
    const char *names[4] = {"Kp", "Ki", "u_min", "u_max"};
    const double values[4] = {v->Kp, v->Ki, v->u_min, v->u_max};
    int i, found = 0;
    for (i = 0; i < 4; i++) {
        if (isnan(values[i]) || (i < 2 && !isfinite(values[i]))) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number", names[i], TCPA_REPR(values[i]));
            found++;
        }
    }
    if (found) return found;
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
    if (v->u_min < 0.0) {
        tcpa_invalid_parameter(inst, "u_min = %s must be >= 0 with sqrt_compensation = true", TCPA_REPR(v->u_min));
        found++;
    }
    if (v->anti_windup) found += anti_windup_problems(inst, v->Kp, v->Ki, v->Ts);
    return found;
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
    found += pi_problems(inst);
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
    s->t0 = inst->core.time;
    s->k = 0;
}

/* tcpa_fmi.controllers.saturation.saturate: the same comparisons in the same order */
static double saturate(double u_c, double u_min, double u_max) {
    return u_c > u_max ? u_max : (u_c < u_min ? u_min : u_c);
}

/* tcpa_fmi.controllers.dob.dob_output */
void model_outputs(Instance *inst) {
    Variables *v = V(inst);
    const ModelState *s = S(inst);
    double u_fb = v->Kp * (v->r - v->y) + v->Ki * s->integral;
    double d_hat = v->observer ? tcpa_lti_output(&s->q_ginv, s->x_y, v->y) - tcpa_lti_output(&s->q, s->x_u, 0.0)
                               : 0.0;
    double u_c = u_fb - d_hat;
    double u = saturate(u_c, v->u_min, v->u_max);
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

void model_get_states(Instance *inst, double *x) { (void)inst; (void)x; }
void model_set_states(Instance *inst, const double *x) { (void)inst; (void)x; }
void model_derivatives(Instance *inst, double *dx) { (void)inst; (void)dx; }
void model_event_indicators(Instance *inst, double *z) { (void)inst; (void)z; }

/* A sample: outputs from the inputs of this instant (held until the next sample), then the
 * state update over Ts; the next sample is t0 + k Ts (counted, not accumulated). */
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
