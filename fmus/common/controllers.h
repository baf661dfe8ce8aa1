/* What the controllers' model.c share (tcpa_fmi/controllers): the saturation of eq. 14, the PI parameter
 * checks of PiController, ArmPiAw and DobPiController (each logs its problems with tcpa_invalid_parameter
 * and returns their number), the split of u into the two actuators of an antagonistic pair, and the check
 * of the sample period. */
#ifndef TCPA_CONTROLLERS_H
#define TCPA_CONTROLLERS_H

#include <math.h>

#include "runtime.h"

/* u_c clamped to [u_min, u_max] (eq. 14, tcpa_fmi.controllers.saturation.saturate). */
static inline double tcpa_saturate(double u_c, double u_min, double u_max) {
    return u_c > u_max ? u_max : (u_c < u_min ? u_min : u_c);
}

/* The sample period: 1 problem if Ts is not finite and > 0. */
static inline int tcpa_sample_period_problems(Instance *inst, double ts) {
    if (isfinite(ts) && ts > 0.0) return 0;
    tcpa_invalid_parameter(inst, "Ts = %s must be finite and > 0", TCPA_NUMBER(ts));
    return 1;
}

/* tcpa_fmi.controllers.pi.anti_windup_problems: while u saturates the eq. 16 loop is
 * I <- I + Ts (u - Ki I)/Kp (the DOB's u_c = u_fb - d_hat adds d_hat to u, independent of I), with the pole
 * 1 - Ts Ki/Kp; refused for Ts Ki/Kp >= 2 (values other checks refuse give no problem here). */
static inline int tcpa_anti_windup_problems(Instance *inst, double kp, double ki, double ts) {
    double ratio;
    if (!(isfinite(kp) && kp > 0.0 && isfinite(ki) && ki >= 0.0 && isfinite(ts) && ts > 0.0)) return 0;
    ratio = ts * ki / kp;
    if (!(ratio >= 2.0)) return 0;
    tcpa_invalid_parameter(inst, "Ki = %s, Kp = %s, Ts = %s with anti_windup = true: Ts Ki/Kp = %s must be < 2, "
                           "or the anti-windup loop of eq. 16 (pole 1 - Ts Ki/Kp while u saturates) diverges",
                           TCPA_NUMBER(ki), TCPA_NUMBER(kp), TCPA_NUMBER(ts), TCPA_NUMBER(ratio));
    return 1;
}

/* tcpa_fmi.controllers.pi.PiParams.problems(Ts). */
static inline int tcpa_pi_problems(Instance *inst, double kp, double ki, double u_min, double u_max, int anti_windup,
                                   int sqrt_compensation, double ts) {
    const char *names[4] = {"Kp", "Ki", "u_min", "u_max"};
    const double values[4] = {kp, ki, u_min, u_max};
    int i, found = 0;
    for (i = 0; i < 4; i++) {
        if (isnan(values[i]) || (i < 2 && !isfinite(values[i]))) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number", names[i], TCPA_NUMBER(values[i]));
            found++;
        }
    }
    if (found) return found;
    if (kp < 0.0) {
        tcpa_invalid_parameter(inst, "Kp = %s must be >= 0", TCPA_NUMBER(kp));
        found++;
    }
    if (ki < 0.0) {
        tcpa_invalid_parameter(inst, "Ki = %s must be >= 0", TCPA_NUMBER(ki));
        found++;
    }
    if (anti_windup && kp == 0.0) {
        tcpa_invalid_parameter(inst, "Kp = 0 with anti_windup = true: eq. 16 divides by Kp");
        found++;
    }
    if (!(u_max > u_min)) {
        tcpa_invalid_parameter(inst, "u_max = %s must be greater than u_min = %s", TCPA_NUMBER(u_max),
                               TCPA_NUMBER(u_min));
        found++;
    }
    if (sqrt_compensation && u_min < 0.0) {
        tcpa_invalid_parameter(inst, "u_min = %s must be >= 0 with sqrt_compensation = true", TCPA_NUMBER(u_min));
        found++;
    }
    if (anti_windup) found += tcpa_anti_windup_problems(inst, kp, ki, ts);
    return found;
}

/* The PI integrator over one sample h [s] (eqs. 15-16): I + h z, z = e - (u_c - u)/Kp with anti-windup, else e. */
static inline double tcpa_pi_integrate(double integral, double e, double u_c, double u, double kp, int anti_windup,
                                       double h) {
    double z = e;
    if (anti_windup) z -= (u_c - u) / kp;
    return integral + h * z;
}

/* The actuator pair of an antagonistic controller: v1 = clamp(u, 0, v_max), v2 = clamp(-u, 0, v_max) for a
 * saturated u (eq. 40). */
static inline void tcpa_split_pair(double u, double *v1, double *v2) {
    *v1 = u > 0.0 ? u : 0.0;
    *v2 = u < 0.0 ? -u : 0.0;
}

#endif
