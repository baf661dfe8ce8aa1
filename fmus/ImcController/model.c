/* ImcController: internal model control / feedforward (tcpa_fmi/controllers/imc.py, eqs. 34-39).
 *   G_D = b0/(s^3 + a2 s^2 + a1 s + a0), F = 1/(lambda s + 1)^3, G_C = F G_D^-1 = den(s)/(b0 (lambda s + 1)^3);
 *   a2 = 0 selects the order 2, b0/(s^2 + a1 s + a0), a2 = a1 = 0 the order 1, b0/(s + a0), F of the same order
 *   e_M = y - G_D,d u (0 with feedforward),  u_c = G_C,d (r - e_M),  u = sat(u_c),  v = sqrt(u),
 *   y_desired = G_D,d G_C,d r (two feedforward copies),
 * G_C and G_D ZOH-discretised for the sample period Ts (tcpa_fmi/synthesis/imc.py: design_imc).
 * A discrete block sampling r and y every Ts (CS: h = k Ts runs k samples; ME: time events). */
#include <math.h>
#include <string.h>

#include "controllers.h"
#include "lti_block.h"
#include "runtime.h"

typedef struct {
    TcpaLti g_c; /* G_C = F G_D^-1, input r - e_M (biproper) */
    TcpaLti g_d; /* G_D, input u (strictly proper) */
    double x_c[3], x_m[3], x_ff[3], x_yd[3];
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

/* order n of G_D (tcpa_fmi.controllers.imc.ImcParams.order) */
static int model_order(const Variables *v) { return v->a2 != 0.0 ? 3 : v->a1 != 0.0 ? 2 : 1; }

/* G_D stable: the Routh-Hurwitz inequalities of its order (n = 3: a2 > 0, a0 > 0, a2 a1 > a0; n = 2:
 * a1 > 0, a0 > 0; n = 1: a0 > 0), one problem per violated inequality (tcpa_fmi.models.lti.routh_hurwitz_problems) */
static int stability_problems(Instance *inst) {
    const Variables *v = VARS(inst);
    const int n = model_order(v);
    int found = 0;
    if (n == 2 && !(v->a1 > 0.0)) {
        tcpa_invalid_parameter(inst, "a1 = %s: the model is unstable (Routh-Hurwitz: a1 > 0)", TCPA_NUMBER(v->a1));
        found++;
    }
    if (!(v->a0 > 0.0)) {
        tcpa_invalid_parameter(inst, "a0 = %s: the model is unstable (Routh-Hurwitz: a0 > 0)", TCPA_NUMBER(v->a0));
        found++;
    }
    if (n < 3) return found;
    if (!(v->a2 > 0.0)) {
        tcpa_invalid_parameter(inst, "a2 = %s: the model is unstable (Routh-Hurwitz: a2 > 0)", TCPA_NUMBER(v->a2));
        found++;
    }
    if (!(v->a2 * v->a1 > v->a0)) {
        tcpa_invalid_parameter(inst, "a2 a1 = %s <= a0 = %s: the model is unstable (Routh-Hurwitz: a2 a1 > a0)",
                               TCPA_NUMBER(v->a2 * v->a1), TCPA_NUMBER(v->a0));
        found++;
    }
    return found;
}

/* tcpa_fmi.controllers.imc.discretize for Ts: design_imc (F = 1/(lambda s + 1)^n by numpy.polymul,
 * G_C = den / (b0 F_den)), then the ZOH of G_C and G_D; 0, or 1 with the failure logged (the blocks unchanged) */
static int discretize(Instance *inst, double ts) {
    const Variables *v = VARS(inst);
    const double lam = v->lambda;
    const int n = model_order(v);
    const double coefficients[3] = {v->a2, v->a1, v->a0};
    const double f3[4] = {(lam * lam) * lam, lam * lam + (2.0 * lam) * lam, 2.0 * lam + lam, 1.0};
    const double f2[3] = {lam * lam, lam + lam, 1.0}, f1[2] = {lam, 1.0};
    const double *f_den = n == 3 ? f3 : n == 2 ? f2 : f1;
    const double plant_num[1] = {v->b0};
    double plant_den[4] = {1.0, 0.0, 0.0, 0.0}, c_den[4];
    TcpaLti g_c, g_d;
    int i;
    for (i = 1; i <= n; i++) plant_den[i] = coefficients[3 - n + i - 1];
    for (i = 0; i <= n; i++) c_den[i] = v->b0 * f_den[i];
    if (tcpa_discretize(inst, &g_c, plant_den, n + 1, c_den, n + 1, ts) ||
        tcpa_discretize(inst, &g_d, plant_num, 1, plant_den, n + 1, ts))
        return 1;
    DATA(inst)->g_c = g_c;
    DATA(inst)->g_d = g_d;
    return 0;
}

/* tcpa_fmi.controllers.imc.ImcParams.problems, then the discretisation for Ts */
int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *const names[7] = {"lambda", "a0", "a1", "a2", "b0", "u_min", "u_max"};
    const double values[7] = {v->lambda, v->a0, v->a1, v->a2, v->b0, v->u_min, v->u_max};
    const int sample = tcpa_sample_period_problems(inst, v->Ts);
    int found = 0;
    found += tcpa_not_finite_problems(inst, names, values, 7);
    if (found) return sample + found;
    if (v->lambda <= 0.0) {
        tcpa_invalid_parameter(inst, "lambda = %s must be > 0 (time constant of F = 1/(lambda s + 1)^n)",
                               TCPA_NUMBER(v->lambda));
        found++;
    }
    if (v->b0 == 0.0) {
        tcpa_invalid_parameter(inst, "b0 = 0: the model G_D has no input");
        found++;
    } else {
        found += stability_problems(inst);
    }
    if (!(v->u_max > v->u_min)) {
        tcpa_invalid_parameter(inst, "u_max = %s must be greater than u_min = %s", TCPA_NUMBER(v->u_max),
                               TCPA_NUMBER(v->u_min));
        found++;
    }
    if (v->u_min < 0.0) {
        tcpa_invalid_parameter(inst, "u_min = %s must be >= 0 (v = sqrt(u))", TCPA_NUMBER(v->u_min));
        found++;
    }
    return found || sample ? sample + found : discretize(inst, v->Ts);
}

void model_restart(Instance *inst) {
    ModelData *data = DATA(inst);
    memset(data->x_c, 0, sizeof(data->x_c));
    memset(data->x_m, 0, sizeof(data->x_m));
    memset(data->x_ff, 0, sizeof(data->x_ff));
    memset(data->x_yd, 0, sizeof(data->x_yd));
}

/* tcpa_fmi.controllers.imc.imc_output */
void model_outputs(Instance *inst) {
    Variables *v = VARS(inst);
    const ModelData *data = DATA(inst);
    double e_m = v->feedforward ? 0.0 : v->y - tcpa_lti_output(&data->g_d, data->x_m, 0.0);
    double u_c = tcpa_lti_output(&data->g_c, data->x_c, v->r - e_m);
    double u = tcpa_saturate(u_c, v->u_min, v->u_max);
    v->e_M = e_m;
    v->u_c = u_c;
    v->u = u;
    v->v = sqrt(u);
    v->y_desired = tcpa_lti_output(&data->g_d, data->x_yd, 0.0);
}

/* tcpa_fmi.controllers.imc.imc_update with this sample's outputs */
int model_advance(Instance *inst, double t, double h) {
    const Variables *v = VARS(inst);
    ModelData *data = DATA(inst);
    double u_ff = tcpa_lti_output(&data->g_c, data->x_ff, v->r);
    (void)t;
    (void)h; /* the sample period the blocks are discretised for */
    tcpa_lti_step(&data->g_c, data->x_c, v->r - v->e_M);
    tcpa_lti_step(&data->g_d, data->x_m, v->u);
    tcpa_lti_step(&data->g_c, data->x_ff, v->r);
    tcpa_lti_step(&data->g_d, data->x_yd, u_ff);
    return 0;
}

double model_sample_period(Instance *inst) { return VARS(inst)->Ts; }

TCPA_DISCRETE_BLOCK
