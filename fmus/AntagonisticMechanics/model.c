/* AntagonisticMechanics: y_true = G_FY/elements [f1 - f2 + f_load] (pair) or G_FY [f1 + f_load] (one element),
 * y = y_true + seeded sensor noise (tcpa_fmi/models/antagonistic.py mechanics_system, sensor_noise).
 * CS: exact ZOH of the observable canonical form over any h; ME: its continuous states x1, x2 (y_true = x1).
 * The sensor samples its noise at t0 + k Ts in both (sample 0 at the restart; CS: the samples due in
 * (t, t + h], ME: time events); none is drawn while noise_sigma = 0. */
#include <math.h>

#include "controllers.h"
#include "lti_block.h"
#include "runtime.h"

typedef struct {
    TcpaLtiBlock g;
    TcpaNoise rng;
    double noise;       /* sensor noise of this sample [%] */
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *const names[4] = {"b0_fy", "a1_fy", "a0_fy", "noise_sigma"};
    const double values[4] = {v->b0_fy, v->a1_fy, v->a0_fy, v->noise_sigma};
    int problems = tcpa_sample_period_problems(inst, v->Ts), found = tcpa_not_finite_problems(inst, names, values, 4);
    if (v->elements != 1 && v->elements != 2) {
        tcpa_invalid_parameter(inst, "elements = %d must be 1 (single actuator) or 2 (antagonistic pair)",
                               v->elements);
        found++;
    }
    if (found) return problems + found;
    if (v->b0_fy == 0.0) {
        tcpa_invalid_parameter(inst, "b0_fy = 0: the model has no input");
        problems++;
    }
    problems += tcpa_damped_problems(inst, "a1_fy", v->a1_fy, "a0_fy", v->a0_fy);
    if (v->noise_sigma < 0.0) {
        tcpa_invalid_parameter(inst, "noise_sigma = %s must be >= 0", TCPA_NUMBER(v->noise_sigma));
        problems++;
    }
    if (problems) return problems;
    {
        const double num[1] = {v->b0_fy / v->elements}, den[3] = {1.0, v->a1_fy, v->a0_fy}; /* MechanicsParams */
        tcpa_lti_block_configure(&DATA(inst)->g, num, 1, den, 3);
    }
    return 0;
}

/* antagonistic.sensor_noise: no draw while sigma = 0. */
static double sensor_noise(Instance *inst) {
    const double sigma = VARS(inst)->noise_sigma;
    return sigma > 0.0 ? tcpa_noise_gauss(&DATA(inst)->rng, sigma) : 0.0;
}

/* The noise samples due at t. */
static void sample_noise(Instance *inst, double t) {
    while (tcpa_clock_take_due(&inst->core.samples, VARS(inst)->Ts, t)) DATA(inst)->noise = sensor_noise(inst);
}

void model_restart(Instance *inst) {
    tcpa_lti_block_rest(&DATA(inst)->g, 0.0);
    tcpa_noise_seed(&DATA(inst)->rng, VARS(inst)->seed);
    DATA(inst)->noise = sensor_noise(inst); /* sample 0 */
}

void model_outputs(Instance *inst) {
    Variables *v = VARS(inst);
    v->y_true = tcpa_lti_block_output(&DATA(inst)->g, 0.0);
    v->y = v->y_true + DATA(inst)->noise;
}

/* the net force (antagonistic.net_force) */
static double block_input(Instance *inst) {
    const Variables *v = VARS(inst);
    return v->elements == 2 ? v->f1 - v->f2 + v->f_load : v->f1 + v->f_load;
}

int model_advance(Instance *inst, double t, double h) {
    if (tcpa_lti_block_advance(inst, &DATA(inst)->g, h, block_input(inst))) return 1;
    sample_noise(inst, t + h);
    return 0;
}

TCPA_LTI_BLOCK_STATES

/* A continuous plant: any h in CS; its sensor's samples are time events in ME. */
TCPA_ANY_STEP

double model_event(Instance *inst) {
    sample_noise(inst, inst->core.time);
    return tcpa_clock_next(&inst->core.samples, VARS(inst)->Ts);
}

void model_me_outputs(Instance *inst) { model_outputs(inst); }
