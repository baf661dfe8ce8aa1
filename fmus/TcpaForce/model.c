/* TcpaForce: f = G_VF v, G_VF = G_VY / G_FY = (b0_vy/b0_fy) (s^2 + a1_fy s + a0_fy) / (s^2 + a1_vy s + a0_vy),
 * biproper (tcpa_fmi/models/antagonistic.py force_system).
 * CS: exact ZOH of the observable canonical form over any h, f = x1 + D v; ME: its continuous states x1, x2. */
#include <math.h>

#include "lti_block.h"
#include "runtime.h"

typedef TcpaLtiData ModelData;
const size_t MODEL_STATE_SIZE = sizeof(ModelData);

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *const names[6] = {"b0_vy", "a1_vy", "a0_vy", "b0_fy", "a1_fy", "a0_fy"};
    const double values[6] = {v->b0_vy, v->a1_vy, v->a0_vy, v->b0_fy, v->a1_fy, v->a0_fy};
    int problems = tcpa_not_finite_problems(inst, names, values, 6);
    if (problems) return problems;
    if (v->b0_vy == 0.0) {
        tcpa_invalid_parameter(inst, "b0_vy = 0: the model has no input");
        problems++;
    }
    problems += tcpa_damped_problems(inst, "a1_vy", v->a1_vy, "a0_vy", v->a0_vy);
    if (v->b0_fy == 0.0) {
        tcpa_invalid_parameter(inst, "b0_fy = 0: G_FY has no input and G_VF = G_VY/G_FY is undefined");
        problems++;
    }
    if (v->a1_fy < 0.0 || v->a0_fy <= 0.0) {
        tcpa_invalid_parameter(inst, "a1_fy = %s, a0_fy = %s: G_FY must be stable (a1_fy >= 0, a0_fy > 0) "
                               "for G_VF to be minimum phase", TCPA_NUMBER(v->a1_fy), TCPA_NUMBER(v->a0_fy));
        problems++;
    }
    if (!problems) {
        const double g = v->b0_vy / v->b0_fy; /* ForceParams.numerator */
        const double num[3] = {g, g * v->a1_fy, g * v->a0_fy}, den[3] = {1.0, v->a1_vy, v->a0_vy};
        tcpa_lti_block_configure(&DATA(inst)->g, num, 3, den, 3);
    }
    return problems;
}

static double block_input(Instance *inst) { return VARS(inst)->v; }

void model_restart(Instance *inst) { tcpa_lti_block_rest(&DATA(inst)->g, 0.0); }

void model_outputs(Instance *inst) { VARS(inst)->f = tcpa_lti_block_output(&DATA(inst)->g, block_input(inst)); }

TCPA_LTI_MODEL
