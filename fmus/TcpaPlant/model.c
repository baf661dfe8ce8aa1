/* TcpaPlant: y = G(s)[v^2 + d], G strictly proper of order 1..3 (tcpa_fmi/models/hammerstein.py).
 * CS: exact ZOH of the observable canonical form over any h; ME: its continuous states x1..x3 (y = x1). */
#include <math.h>

#include "lti_block.h"
#include "runtime.h"

typedef TcpaLtiData ModelData;
const size_t MODEL_STATE_SIZE = sizeof(ModelData);

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *const names[7] = {"a0", "a1", "a2", "b0", "b1", "b2", "y0"};
    const double values[7] = {v->a0, v->a1, v->a2, v->b0, v->b1, v->b2, v->y0};
    const double b[3] = {v->b2, v->b1, v->b0}, a[3] = {v->a2, v->a1, v->a0};
    double num[3], den[4] = {1.0};
    int i, problems, all_zero = 1;
    const int n = v->order;
    if (n < 1 || n > 3) {
        tcpa_invalid_parameter(inst, "order = %d must be 1, 2 or 3", n);
        return 1;
    }
    problems = tcpa_not_finite_problems(inst, names, values, 7);
    if (problems) return problems;
    for (i = 0; i < n; i++) {
        num[i] = b[3 - n + i];
        den[i + 1] = a[3 - n + i];
        if (num[i] != 0.0) all_zero = 0;
    }
    if (all_zero) {
        tcpa_invalid_parameter(inst, "b0..b%d are all 0: the model has no input", n - 1);
        problems++;
    }
    if (v->a0 == 0.0 && v->y0 != 0.0) {
        tcpa_invalid_parameter(inst, "y0 = %s needs a0 != 0 (a pure integrator has no equilibrium)",
                               TCPA_NUMBER(v->y0));
        problems++;
    }
    if (problems) return problems;
    tcpa_lti_block_configure(&DATA(inst)->g, num, n, den, n + 1);
    return 0;
}

/* u = v^2 + d: the heating power and the disturbance */
static double block_input(Instance *inst) { return VARS(inst)->v * VARS(inst)->v + VARS(inst)->d; }

void model_restart(Instance *inst) {
    const Variables *v = VARS(inst);
    tcpa_lti_block_rest(&DATA(inst)->g, v->y0 != 0.0 ? v->y0 / (v->b0 / v->a0) : 0.0); /* y0 / dc_gain */
}

/* The output that depends on the inputs (y depends on the state only: G is strictly proper). */
void model_feedthrough_outputs(Instance *inst) { VARS(inst)->u = block_input(inst); }

void model_outputs(Instance *inst) {
    model_feedthrough_outputs(inst);
    VARS(inst)->y = tcpa_lti_block_output(&DATA(inst)->g, 0.0);
}

TCPA_LTI_MODEL
