/* The core of the runtime the models call, shared by the FMUs and the deployed packages (runtime.h): the
 * finite-parameter check and the sample of a discrete block.  No C library beyond <math.h>: its messages go
 * through tcpa_invalid_parameter, the FMI layer's formatted log (instance.c) or a deployed package's static
 * text (runtime.h, TCPA_FREESTANDING). */
#include <math.h>

#include "runtime.h"

int tcpa_not_finite_problems(Instance *inst, const char *const names[], const double values[], int n) {
    int i, found = 0;
    for (i = 0; i < n; i++) {
        if (isfinite(values[i])) continue;
        tcpa_invalid_parameter(inst, "%s = %s must be finite", names[i], TCPA_NUMBER(values[i]));
        found++;
    }
    return found;
}

double tcpa_sample_event(Instance *inst) {
    const double ts = model_sample_period(inst);
    model_outputs(inst);
    model_advance(inst, inst->core.time, ts);
    return tcpa_clock_advance(&inst->core.samples, ts, inst->core.time);
}
