/* The parameter checks of the PI controllers (PiController, ArmPiAw, DobPiController), the same messages
 * as tcpa_fmi/controllers/pi.py.  Each logs its problems with tcpa_invalid_parameter and returns their
 * number. */
#ifndef TCPA_PI_CHECKS_H
#define TCPA_PI_CHECKS_H

#include <math.h>

#include "runtime.h"

/* tcpa_fmi.controllers.pi.anti_windup_problems: while u saturates the eq. 16 loop is
 * I <- I + Ts (u - Ki I)/Kp (the DOB's u_c = u_fb - d_hat adds d_hat to u, independent of I), with the pole
 * 1 - Ts Ki/Kp; refused for Ts Ki/Kp >= 2 (values other checks refuse give no problem here). */
static inline int tcpa_anti_windup_problems(Instance *inst, double kp, double ki, double ts) {
    double ratio;
    char ki_text[40], kp_text[40], ts_text[40], ratio_text[40];
    if (!(isfinite(kp) && kp > 0.0 && isfinite(ki) && ki >= 0.0 && isfinite(ts) && ts > 0.0)) return 0;
    ratio = ts * ki / kp;
    if (!(ratio >= 2.0)) return 0;
    tcpa_invalid_parameter(inst, "Ki = %s, Kp = %s, Ts = %s with anti_windup = true: Ts Ki/Kp = %s must be < 2, "
                           "or the anti-windup loop of eq. 16 (pole 1 - Ts Ki/Kp while u saturates) diverges",
                           tcpa_repr(ki_text, sizeof(ki_text), ki), tcpa_repr(kp_text, sizeof(kp_text), kp),
                           tcpa_repr(ts_text, sizeof(ts_text), ts), tcpa_repr(ratio_text, sizeof(ratio_text), ratio));
    return 1;
}

/* tcpa_fmi.controllers.pi.PiParams.problems(Ts), message for message. */
static inline int tcpa_pi_problems(Instance *inst, double kp, double ki, double u_min, double u_max, int anti_windup,
                                   int sqrt_compensation, double ts) {
    const char *names[4] = {"Kp", "Ki", "u_min", "u_max"};
    const double values[4] = {kp, ki, u_min, u_max};
    int i, found = 0;
    for (i = 0; i < 4; i++) {
        if (isnan(values[i]) || (i < 2 && !isfinite(values[i]))) {
            tcpa_invalid_parameter(inst, "%s = %s must be a finite number", names[i], TCPA_REPR(values[i]));
            found++;
        }
    }
    if (found) return found;
    if (kp < 0.0) {
        tcpa_invalid_parameter(inst, "Kp = %s must be >= 0", TCPA_REPR(kp));
        found++;
    }
    if (ki < 0.0) {
        tcpa_invalid_parameter(inst, "Ki = %s must be >= 0", TCPA_REPR(ki));
        found++;
    }
    if (anti_windup && kp == 0.0) {
        tcpa_invalid_parameter(inst, "Kp = 0 with anti_windup = true: eq. 16 divides by Kp");
        found++;
    }
    if (!(u_max > u_min)) {
        tcpa_invalid_parameter(inst, "u_max = %s must be greater than u_min = %s", TCPA_REPR(u_max), TCPA_REPR(u_min));
        found++;
    }
    if (sqrt_compensation && u_min < 0.0) {
        tcpa_invalid_parameter(inst, "u_min = %s must be >= 0 with sqrt_compensation = true", TCPA_REPR(u_min));
        found++;
    }
    if (anti_windup) found += tcpa_anti_windup_problems(inst, kp, ki, ts);
    return found;
}

#endif
