/* The continuous linear block of the linear FMUs (see lti_block.h). */
#include "lti_block.h"

#include <string.h>

int tcpa_damped_problems(Instance *inst, const char *a1_name, double a1, const char *a0_name, double a0) {
    int found = 0;
    if (!(a1 > 0.0)) {
        tcpa_invalid_parameter(inst, "%s = %s must be > 0 (a stable, damped model)", a1_name, TCPA_NUMBER(a1));
        found++;
    }
    if (!(a0 > 0.0)) {
        tcpa_invalid_parameter(inst, "%s = %s must be > 0 (a stable model with a static gain)", a0_name,
                               TCPA_NUMBER(a0));
        found++;
    }
    return found;
}

int tcpa_discretize(Instance *inst, TcpaLti *sys, const double *num, int n_num, const double *den, int n_den,
                    double dt) {
    const int status = tcpa_zoh_discretize(sys, num, n_num, den, n_den, dt);
    if (status == 0) return 0;
    tcpa_invalid_parameter(inst, "%s", tcpa_zoh_problem(status));
    return 1;
}

void tcpa_lti_block_configure(TcpaLtiBlock *block, const double *num, int n_num, const double *den, int n_den) {
    tcpa_lti_realize(&block->sys, num, n_num, den, n_den);
}

void tcpa_lti_block_rest(TcpaLtiBlock *block, double u) {
    int i;
    memset(block->x, 0, sizeof(block->x));
    if (u == 0.0 || !block->sys.has_rest) return;
    for (i = 0; i < block->sys.n; i++) block->x[i] = block->sys.rest[i] * u;
}

double tcpa_lti_block_output(const TcpaLtiBlock *block, double u) { return tcpa_lti_output(&block->sys, block->x, u); }

TCPA_HOT int tcpa_lti_block_advance(Instance *inst, TcpaLtiBlock *block, double h, double u) {
    if (h != block->sys.dt) {
        int status = tcpa_lti_discretize(&block->sys, h);
        if (status != 0) {
            tcpa_log_error(inst, "%s: communication step h = %s: %s", inst->name, TCPA_NUMBER(h),
                           tcpa_zoh_problem(status));
            return 1;
        }
    }
    tcpa_lti_step(&block->sys, block->x, u);
    return 0;
}

void tcpa_lti_block_derivatives(const TcpaLtiBlock *block, double u, double *dx) {
    int i;
    for (i = 0; i < N_STATES; i++) dx[i] = 0.0;
    tcpa_lti_derivative(&block->sys, block->x, u, dx);
}

void tcpa_lti_block_get_states(const TcpaLtiBlock *block, double *x) {
    int i;
    for (i = 0; i < N_STATES; i++) x[i] = block->x[i]; /* a few doubles after every output refresh: no memcpy call */
}

void tcpa_lti_block_set_states(TcpaLtiBlock *block, const double *x) {
    memcpy(block->x, x, sizeof(double) * (size_t)N_STATES);
}
