/* ArmActuator: tau_th f' + f = K_f p, p = v^2 (tcpa_fmi/models/arm.py, ActuatorParams / actuator_system).
 * CS: exact ZOH of K_f / (tau_th s + 1) over any h; ME: its state x1 (f = x1). */
#include <math.h>

#include "lti_block.h"
#include "runtime.h"

typedef TcpaLtiData ModelData;
const size_t MODEL_STATE_SIZE = sizeof(ModelData);

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *names[2] = {"K_f", "tau_th"};
    const double values[2] = {v->K_f, v->tau_th};
    const double num[1] = {v->K_f}, den[2] = {v->tau_th, 1.0};
    int i, problems = 0;
    for (i = 0; i < 2; i++) {
        if (!(isfinite(values[i]) && values[i] > 0)) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number > 0", names[i], TCPA_NUMBER(values[i]));
            problems++;
        }
    }
    if (!problems) tcpa_lti_block_configure(&DATA(inst)->g, num, 1, den, 2);
    return problems;
}

/* p = v^2: the heating power */
static double block_input(Instance *inst) { return VARS(inst)->v * VARS(inst)->v; }

void model_restart(Instance *inst) { tcpa_lti_block_rest(&DATA(inst)->g, 0.0); }

void model_outputs(Instance *inst) {
    VARS(inst)->p = block_input(inst);
    VARS(inst)->f = tcpa_lti_block_output(&DATA(inst)->g, 0.0);
}

TCPA_LTI_MODEL
