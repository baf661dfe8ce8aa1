/* The tracking metrics of tcpa_fmi/metrics.py on one evaluation window, in C, for a sweep's runs.
 *
 * The same definitions in the same floating-point operations, so that every value equals the Python
 * metric's bit for bit (tests/orchestration/test_native_metrics.py): the step is read off the reference
 * (its first sample differing from r[0], or the window start), its target is r at the window end and its
 * base y at the step start.  The root-mean-square error is not here: NumPy's sum of the squared error
 * (a pairwise summation) is what the Python metric computes, so the caller keeps it.
 *
 * t is contiguous; y and r are columns of the loop's rows (every stride-th double).  A result NaN is
 * what the Python metric returns as NaN (no step, no crossing, not settled, a NaN in a reduction).
 */
#ifndef TCPA_WINDOW_METRICS_H
#define TCPA_WINDOW_METRICS_H

#include <stddef.h>

#include "cosim.h"

enum {
    METRIC_OVERSHOOT_PCT = 0,
    METRIC_RISE_TIME_S = 1,
    METRIC_SETTLING_TIME_S = 2,
    METRIC_MAX_ERROR = 3,
    METRIC_MINIMUM = 4,
    METRIC_MAXIMUM = 5,
    METRIC_STEADY_STATE_ERROR = 6
};

/* The metrics kinds[0 .. n_kinds - 1] (METRIC_*) of the window t[0 .. n - 1], y[i * stride],
 * r[i * stride] (n >= 1) into out[0 .. n_kinds - 1]. */
COSIM_API void cosim_window_metrics(const double t[], const double y[], const double r[], size_t n, size_t stride,
                                    const int kinds[], size_t n_kinds, double out[]);

#endif
