/* Pid2Dof: feedforward plus pole-placement PID of the antagonistic actuator (eqs. 44-53),
 * tcpa_fmi/controllers/pid2dof.py and tcpa_fmi/synthesis/pole_placement.py:
 *   y_ref = G_r r,  G_r = 1/(Ts_r s + 1)^2                         ZOH
 *   u_ff  = G_FF r, G_FF = (s^2 + a1 s + a0)/(b0 (Ts_r s + 1)^2)    step average (mean output over the step)
 *   e = y_ref - y,  u_fb = Kp e + Ki I + Kd s/(Tf s + 1) [e]        D filter ZOH, I <- I + h e
 *   u = sat(u_ff + u_fb) in [-v_max, v_max], v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max)
 * Kp, Ki, Kd in closed form from the model and the poles (eqs. 49-51), the filters discretised for Ts.
 * A discrete block sampling r and y every Ts (CS: h = k Ts runs k samples; ME: time events). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "controllers.h"
#include "lti_block.h"
#include "runtime.h"

typedef struct {
    double kp, ki, kd;      /* gains (eqs. 49-51) */
    TcpaLti ref;            /* G_r, ZOH */
    TcpaLti ff;             /* G_FF, ZOH state update, step-averaged output row */
    TcpaLti deriv;          /* Kd s/(Tf s + 1), ZOH */
} Design;

typedef struct {
    Design d;
    double x_ref[2], x_ff[2], integral, x_d[1];
    double e;               /* tracking error of the current outputs, used by the update */
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

typedef struct {
    double re, im;
} Complex;

/* pole_placement._label: "p1 = re+imj (p1_re, p1_im)" for the pole of 0-based index i */
static const char *label(char *buf, size_t size, int i, Complex p) {
    snprintf(buf, size, "p%d = %.6g%+.6gj (p%d_re, p%d_im)", i + 1, p.re, p.im, i + 1, i + 1);
    return buf;
}

/* pid2dof.step_average_discretize: ZOH state update, output = mean of the continuous output over the step. */
static int step_average(Instance *inst, TcpaLti *sys, const double *num, int n_num, const double *den, int n_den,
                        double dt) {
    double a[TCPA_MAX_ORDER][TCPA_MAX_ORDER], b[TCPA_MAX_ORDER], d, acc;
    double block[TCPA_MAX_MATRIX * TCPA_MAX_MATRIX], e[TCPA_MAX_MATRIX * TCPA_MAX_MATRIX];
    int n, size, i, j, k, status;
    if (tcpa_discretize(inst, sys, num, n_num, den, n_den, dt)) return 1;
    while (n_num > 1 && num[0] == 0.0) {
        num++;
        n_num--;
    }
    tcpa_realize(num, n_num, den, n_den, a, b, &d, &n);
    size = 3 * n;
    for (i = 0; i < size * size; i++) block[i] = 0.0;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) block[i * size + j] = a[i][j] * dt;
        block[i * size + n + i] = dt;
        block[(n + i) * size + 2 * n + i] = dt;
    }
    status = tcpa_expm(block, size, e);
    if (status != 0) {
        tcpa_invalid_parameter(inst, "%s", tcpa_zoh_problem(status));
        return 1;
    }
    for (j = 0; j < n; j++) sys->c[j] = e[n + j] / dt;
    acc = 0.0;
    for (k = 0; k < n; k++) acc += e[2 * n + k] * b[k];
    sys->d = d + acc / dt;
    return 0;
}

/* ---- design ------------------------------------------------------------------------ */

static Complex pole(double re, double im) {
    Complex p;
    p.re = re;
    p.im = im;
    return p;
}

static Complex cmul(Complex a, Complex b) {
    return pole(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re);
}

static double magnitude(Complex p) { return hypot(p.re, p.im); }

/* The poles p1..p3 from the parameters, as complex(p_re, p_im). */
static void poles_of(const Variables *v, Complex p[3]) {
    p[0] = pole(v->p1_re, v->p1_im);
    p[1] = pole(v->p2_re, v->p2_im);
    p[2] = pole(v->p3_re, v->p3_im);
}

/* OpenLoopModel.problems + pole_placement.pole_problems, logged; returns their number. */
static int design_problems(Instance *inst, const Variables *v) {
    const char *const names[3] = {"b0", "a1", "a0"};
    const double values[3] = {v->b0, v->a1, v->a0};
    const double tol = 1e-9;
    char text[96];
    Complex p[3];
    int remaining[3] = {0, 1, 2};
    int i, n_bad = 0, n_remaining = 3, found = 0;
    found += tcpa_not_finite_problems(inst, names, values, 3);
    if (!found && v->b0 == 0.0) {
        tcpa_invalid_parameter(inst, "b0 = 0: the model has no input, the gains divide by b0");
        found++;
    }
    poles_of(v, p);
    for (i = 0; i < 3; i++) {
        if (!(isfinite(p[i].re) && isfinite(p[i].im))) {
            tcpa_invalid_parameter(inst, "%s must be finite", label(text, sizeof(text), i, p[i]));
            n_bad++;
        }
    }
    if (n_bad) return found + n_bad;
    for (i = 0; i < 3; i++) {
        if (p[i].re >= 0.0) {
            tcpa_invalid_parameter(inst, "%s is not in the open left half plane (Re >= 0): "
                                   "the closed loop would be unstable", label(text, sizeof(text), i, p[i]));
            found++;
        }
    }
    while (n_remaining > 0) {  /* remaining: indices of the poles not yet paired */
        int k = remaining[0], match = -1;
        Complex q = p[k];
        double limit, best = 0.0;
        for (i = 1; i < n_remaining; i++) remaining[i - 1] = remaining[i];
        n_remaining--;
        limit = tol * fmax(1.0, magnitude(q));
        if (fabs(q.im) <= limit) continue;
        for (i = 0; i < n_remaining; i++) {
            /* abs(poles[remaining[i]] - q.conjugate()) */
            double distance = magnitude(pole(p[remaining[i]].re - q.re, p[remaining[i]].im - -q.im));
            if (match < 0 || distance < best) {
                match = i;
                best = distance;
            }
        }
        if (match < 0 || best > limit) {
            char l1[96], l2[96], l3[96];
            tcpa_invalid_parameter(inst, "poles %s, %s, %s are not closed under complex conjugation: "
                                   "p%d has no conjugate partner, the gains would not be real",
                                   label(l1, sizeof(l1), 0, p[0]), label(l2, sizeof(l2), 1, p[1]),
                                   label(l3, sizeof(l3), 2, p[2]), k + 1);
            found++;
            break;
        }
        for (i = match + 1; i < n_remaining; i++) remaining[i - 1] = remaining[i];
        n_remaining--;
    }
    return found;
}

/* pid2dof.design: the gains (pole_placement.pid_gains) and G_r, G_FF, D filter for dt; 0 or 1 (logged). */
static int design(Instance *inst, const Variables *v, double dt, Design *out) {
    Complex p[3], p12;
    double gr_num[1], gr_den[3], ff_num[3], ff_den[3], d_num[2], d_den[2];
    Design d;
    memset(&d, 0, sizeof(d));
    poles_of(v, p);
    p12 = cmul(p[0], p[1]);
    d.kp = (((p12.re + cmul(p[1], p[2]).re) + cmul(p[0], p[2]).re) - v->a0) / v->b0;
    d.kd = (-((p[0].re + p[1].re) + p[2].re) - v->a1) / v->b0;
    d.ki = -cmul(p12, p[2]).re / v->b0;
    /* reference_model(Ts_r), feedforward(model, Ts_r) */
    gr_num[0] = 1.0;
    gr_den[0] = v->Ts_r * v->Ts_r;
    gr_den[1] = 2.0 * v->Ts_r;
    gr_den[2] = 1.0;
    ff_num[0] = 1.0;
    ff_num[1] = v->a1;
    ff_num[2] = v->a0;
    ff_den[0] = v->b0 * gr_den[0];
    ff_den[1] = v->b0 * gr_den[1];
    ff_den[2] = v->b0 * gr_den[2];
    d_num[0] = d.kd;
    d_num[1] = 0.0;
    d_den[0] = v->Tf;
    d_den[1] = 1.0;
    if (tcpa_discretize(inst, &d.ref, gr_num, 1, gr_den, 3, dt)) return 1;
    if (step_average(inst, &d.ff, ff_num, 3, ff_den, 3, dt)) return 1;
    if (tcpa_discretize(inst, &d.deriv, d_num, 2, d_den, 2, dt)) return 1;
    *out = d;
    return 0;
}

static void publish_gains(Instance *inst) {
    Variables *v = VARS(inst);
    v->Kp = DATA(inst)->d.kp;
    v->Ki = DATA(inst)->d.ki;
    v->Kd = DATA(inst)->d.kd;
}

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *const names[3] = {"Ts_r", "Tf", "v_max"};
    const double values[3] = {v->Ts_r, v->Tf, v->v_max};
    const int sample = tcpa_sample_period_problems(inst, v->Ts);
    Design d;
    int i, found = design_problems(inst, v);
    for (i = 0; i < 3; i++) {
        if (!(isfinite(values[i]) && values[i] > 0.0)) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number > 0", names[i], TCPA_NUMBER(values[i]));
            found++;
        }
    }
    if (found || sample) return sample + found;
    if (design(inst, v, v->Ts, &d)) return 1;
    DATA(inst)->d = d;
    publish_gains(inst);
    return 0;
}

void model_restart(Instance *inst) {
    ModelData *data = DATA(inst);
    memset(data->x_ref, 0, sizeof(data->x_ref));
    memset(data->x_ff, 0, sizeof(data->x_ff));
    memset(data->x_d, 0, sizeof(data->x_d));
    data->integral = 0.0;
    data->e = 0.0;
}

/* pid2dof.pid2dof_output */
void model_outputs(Instance *inst) {
    ModelData *s = DATA(inst);
    Variables *v = VARS(inst);
    double y_ref = tcpa_lti_output(&s->d.ref, s->x_ref, 0.0);
    double u_ff = tcpa_lti_output(&s->d.ff, s->x_ff, v->r);
    double e = y_ref - v->y;
    double u_fb = 0.0, u;
    if (v->feedback) u_fb = s->d.kp * e + s->d.ki * s->integral + tcpa_lti_output(&s->d.deriv, s->x_d, e);
    u = tcpa_saturate(u_ff + u_fb, -v->v_max, v->v_max);
    s->e = e;
    v->y_ref = y_ref;
    v->u_ff = u_ff;
    v->u_fb = u_fb;
    v->u = u;
    tcpa_split_pair(u, &v->v1, &v->v2);
    publish_gains(inst);
}

/* pid2dof.pid2dof_update with this sample's tracking error */
int model_advance(Instance *inst, double t, double h) {
    ModelData *data = DATA(inst);
    const Variables *v = VARS(inst);
    (void)t;
    tcpa_lti_step(&data->d.ref, data->x_ref, v->r);
    tcpa_lti_step(&data->d.ff, data->x_ff, v->r);
    data->integral = data->integral + h * data->e;
    tcpa_lti_step(&data->d.deriv, data->x_d, data->e);
    return 0;
}

double model_sample_period(Instance *inst) { return VARS(inst)->Ts; }

TCPA_DISCRETE_BLOCK
