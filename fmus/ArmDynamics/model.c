/* ArmDynamics: J_eq theta'' + c_eq theta' + k_eq theta + m g l sin(theta) = r_p (f1 - f2)
 * (tcpa_fmi/models/arm.py).  CS: classical RK4 with f1, f2 held, internal steps <= MAX_STEP and
 * h |lambda| <= 0.25 for ArmParams.rate, exactly as arm.arm_step; ME: the continuous states
 * x_theta = theta, x_omega = omega of the same equations. */
#include <math.h>
#include <string.h>

#include "runtime.h"

#define MAX_STEP 2.5e-4    /* arm.MAX_STEP [s] */
#define MAX_SUBSTEPS 10000 /* arm.MAX_SUBSTEPS: most RK4 steps per 1 ms step */
#define RK4_RATE_STEP 0.25 /* largest h |lambda| per RK4 step */
#define CAP_STEP 0.001     /* the step [s] MAX_SUBSTEPS refers to */

typedef struct {
    /* derived parameters (arm.ArmParams properties), as Python computes them */
    double r_p, inertia, damping, stiffness, gravity_torque, rate;
    double theta, omega;
} ModelData;

const size_t MODEL_STATE_SIZE = sizeof(ModelData);

int model_configure(Instance *inst) {
    const Variables *v = VARS(inst);
    const char *const finite_names[10] = {"J", "m", "l", "c", "g", "r_p", "m_a", "d", "k", "theta0"};
    const double finite_values[10] = {v->J, v->m, v->l, v->c, v->g, v->r_p, v->m_a, v->d, v->k, v->theta0};
    const char *const nonneg_names[8] = {"J", "m", "l", "c", "g", "m_a", "d", "k"};
    const double nonneg_values[8] = {v->J, v->m, v->l, v->c, v->g, v->m_a, v->d, v->k};
    ModelData *s = DATA(inst);
    double inertia, damping, stiffness, gravity_torque, rate;
    int i, problems = 0;
    problems += tcpa_not_finite_problems(inst, finite_names, finite_values, 10);
    if (problems) return problems;
    for (i = 0; i < 8; i++) {
        if (nonneg_values[i] < 0) {
            tcpa_invalid_parameter(inst, "%s = %s must be >= 0", nonneg_names[i], TCPA_NUMBER(nonneg_values[i]));
            problems++;
        }
    }
    if (v->r_p <= 0) {
        tcpa_invalid_parameter(inst, "r_p = %s must be > 0 (the pulley transmits the actuator forces)",
                               TCPA_NUMBER(v->r_p));
        problems++;
    }
    inertia = v->J + v->m * pow(v->l, 2.0) + 2.0 * v->m_a * pow(v->r_p, 2.0);
    if (!problems && inertia <= 0) {
        tcpa_invalid_parameter(inst, "J = %s, m = %s, l = %s, m_a = %s: "
                               "the equivalent inertia J + m l^2 + 2 m_a r_p^2 must be > 0",
                               TCPA_NUMBER(v->J), TCPA_NUMBER(v->m), TCPA_NUMBER(v->l), TCPA_NUMBER(v->m_a));
        problems++;
    }
    if (problems) return problems;
    damping = v->c + 2.0 * v->d * pow(v->r_p, 2.0);
    stiffness = 2.0 * v->k * pow(v->r_p, 2.0);
    gravity_torque = v->m * v->g * v->l;
    rate = damping / inertia + sqrt((stiffness + gravity_torque) / inertia); /* ArmParams.rate */
    if (!(CAP_STEP * rate / RK4_RATE_STEP <= MAX_SUBSTEPS)) { /* nan (inf/inf) too */
        tcpa_invalid_parameter(inst, "c = %s, d = %s, k = %s, g = %s, J = %s, m = %s, l = %s, m_a = %s, r_p = %s: "
                               "the rate c_eq/J_eq + sqrt((k_eq + m g l)/J_eq) = %s 1/s needs more than %d RK4 "
                               "steps per 1 ms step",
                               TCPA_NUMBER(v->c), TCPA_NUMBER(v->d),
                               TCPA_NUMBER(v->k), TCPA_NUMBER(v->g),
                               TCPA_NUMBER(v->J), TCPA_NUMBER(v->m),
                               TCPA_NUMBER(v->l), TCPA_NUMBER(v->m_a),
                               TCPA_NUMBER(v->r_p), TCPA_NUMBER(rate), MAX_SUBSTEPS);
        return 1;
    }
    s->r_p = v->r_p;
    s->inertia = inertia;
    s->damping = damping;
    s->stiffness = stiffness;
    s->gravity_torque = gravity_torque;
    s->rate = rate;
    return 0;
}

void model_restart(Instance *inst) {
    DATA(inst)->theta = VARS(inst)->theta0;
    DATA(inst)->omega = 0.0;
}

void model_outputs(Instance *inst) {
    Variables *v = VARS(inst);
    const ModelData *s = DATA(inst);
    v->theta = s->theta;
    v->omega = s->omega;
    v->y1 = s->r_p * 1000.0 * v->theta; /* arm.displacements */
    v->y2 = -v->y1;
}

/* arm.acceleration: theta'' [rad/s^2] */
static double acceleration(const ModelData *s, double theta, double omega, double f1, double f2) {
    double torque = s->r_p * (f1 - f2);
    return (torque - s->damping * omega - s->stiffness * theta - s->gravity_torque * sin(theta)) / s->inertia;
}

int model_advance(Instance *inst, double t, double h) {
    ModelData *s = DATA(inst);
    const double f1 = VARS(inst)->f1, f2 = VARS(inst)->f2;
    double n_steps = ceil(h / MAX_STEP - 1e-9), n_rate = ceil(h * s->rate / RK4_RATE_STEP), dt;
    double theta = s->theta, omega = s->omega, i;
    (void)t;
    if (n_rate > n_steps) n_steps = n_rate; /* arm_step: also h |lambda| <= 0.25 for ArmParams.rate */
    if (n_steps < 1.0) n_steps = 1.0;
    dt = h / n_steps;
    for (i = 0.0; i < n_steps; i += 1.0) {
        double k1t, k1w, k2t, k2w, k3t, k3w, k4t, k4w, t2, w2, t3, w3, t4, w4;
        k1t = omega;
        k1w = acceleration(s, theta, omega, f1, f2);
        t2 = theta + 0.5 * dt * k1t;
        w2 = omega + 0.5 * dt * k1w;
        k2t = w2;
        k2w = acceleration(s, t2, w2, f1, f2);
        t3 = theta + 0.5 * dt * k2t;
        w3 = omega + 0.5 * dt * k2w;
        k3t = w3;
        k3w = acceleration(s, t3, w3, f1, f2);
        t4 = theta + dt * k3t;
        w4 = omega + dt * k3w;
        k4t = w4;
        k4w = acceleration(s, t4, w4, f1, f2);
        theta += dt / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
        omega += dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
    }
    s->theta = theta;
    s->omega = omega;
    return 0;
}

void model_get_states(Instance *inst, double *x) {
    x[0] = DATA(inst)->theta;
    x[1] = DATA(inst)->omega;
}

void model_set_states(Instance *inst, const double *x) {
    DATA(inst)->theta = x[0];
    DATA(inst)->omega = x[1];
}

void model_derivatives(Instance *inst, double *dx) {
    const Variables *v = VARS(inst);
    const ModelData *s = DATA(inst);
    dx[0] = s->omega;
    dx[1] = acceleration(s, s->theta, s->omega, v->f1, v->f2);
}

TCPA_NO_EVENT_INDICATORS
TCPA_CONTINUOUS_MODEL
