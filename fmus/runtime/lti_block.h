/* A continuous linear block G(s) = num(s)/den(s) with its input held over each step, shared by the linear
 * FMUs (TcpaPlant, TcpaForce, ArmActuator, AntagonisticMechanics), and the checks and the discretisation
 * the linear blocks of the controllers share: exact (ZOH) in CS for any communication
 * step h, rediscretised when h changes; its states x1..xn (observable canonical form, y = x1 + D u) in ME.
 * Plain data, part of a model's ModelData (copied by FMU state get/set). */
#ifndef TCPA_LTI_BLOCK_H
#define TCPA_LTI_BLOCK_H

#include "runtime.h"

typedef struct {
    TcpaLti sys;                /* sys.dt: the step a, b are for, 0 until the first step */
    double x[TCPA_MAX_ORDER];
} TcpaLtiBlock;

/* The ModelData of a model that is one block g (typedef TcpaLtiData ModelData;). */
typedef struct {
    TcpaLtiBlock g;
} TcpaLtiData;

/* The stability of a second-order denominator s^2 + a1 s + a0 (a1 > 0: damped, a0 > 0: a static gain), one
 * problem per violated inequality, each naming its coefficient; returns their number. */
int tcpa_damped_problems(Instance *inst, const char *a1_name, double a1, const char *a0_name, double a0);
/* ZOH of num/den for dt (tcpa_zoh_discretize) in a discrete block's configure: 0, or 1 with the failure logged
 * as an invalid parameter. */
int tcpa_discretize(Instance *inst, TcpaLti *sys, const double *num, int n_num, const double *den, int n_den,
                    double dt);

/* G(s) = num/den (descending powers, den[0] != 0) from the checked parameters; keeps the states. */
void tcpa_lti_block_configure(TcpaLtiBlock *block, const double *num, int n_num, const double *den, int n_den);
/* States at rest for the held input u (0 if G has a pole at s = 0). */
void tcpa_lti_block_rest(TcpaLtiBlock *block, double u);
double tcpa_lti_block_output(const TcpaLtiBlock *block, double u);
/* x over h [s] with u held: 0, or 1 with the reason logged (the coefficients are too large for h). */
int tcpa_lti_block_advance(Instance *inst, TcpaLtiBlock *block, double h, double u);
void tcpa_lti_block_derivatives(const TcpaLtiBlock *block, double u, double *dx); /* N_STATES of them */
/* The model's N_STATES states (the block's n, then zeros), to and from the importer's array. */
void tcpa_lti_block_get_states(const TcpaLtiBlock *block, double *x);
void tcpa_lti_block_set_states(TcpaLtiBlock *block, const double *x);

/* The ME state hooks of a model whose continuous states are those of the block DATA(inst)->g, driven by
 * block_input(inst) (a function model.c defines before; model_advance uses it too). */
#define TCPA_LTI_BLOCK_STATES \
    void model_get_states(Instance *inst, double *x) { tcpa_lti_block_get_states(&DATA(inst)->g, x); } \
    void model_set_states(Instance *inst, const double *x) { tcpa_lti_block_set_states(&DATA(inst)->g, x); } \
    void model_derivatives(Instance *inst, double *dx) { \
        tcpa_lti_block_derivatives(&DATA(inst)->g, block_input(inst), dx); \
    } \
    TCPA_NO_EVENT_INDICATORS

/* All the hooks but configure, restart and outputs of a continuous linear model made of the block
 * DATA(inst)->g driven by block_input(inst): CS steps exact over any h, ME states, no events. */
#define TCPA_LTI_MODEL \
    int model_advance(Instance *inst, double t, double h) { \
        (void)t; \
        return tcpa_lti_block_advance(inst, &DATA(inst)->g, h, block_input(inst)); \
    } \
    TCPA_LTI_BLOCK_STATES \
    TCPA_CONTINUOUS_MODEL

#endif
