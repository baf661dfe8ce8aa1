/* The tracking metrics of one window (see window_metrics.h). */
#include "window_metrics.h"

#include <math.h>

#define Y(i) y[(i) * stride]
#define R(i) r[(i) * stride]

typedef struct {
    double start, base, target;     /* the step: its time [s], y there, r at the window end */
    size_t k;                       /* its index */
} Step;

/* numpy.maximum.reduce / minimum.reduce: NaN if any value is NaN. */
static double extreme(const double *x, size_t from, size_t n, size_t stride, int largest) {
    double m = x[from * stride];
    size_t i;
    for (i = from; i < n; i++) {
        const double v = x[i * stride];
        if (isnan(v)) return v;
        if (largest ? v > m : v < m) m = v;
    }
    return m;
}

static double overshoot_pct(const Step *s, const double y[], size_t n, size_t stride) {
    const double height = s->target - s->base;
    double peak, x;
    if (height == 0) return NAN;
    peak = extreme(y, s->k, n, stride, height > 0);
    x = (peak - s->target) / height * 100.0;
    return x > 0.0 ? x : 0.0;     /* Python's max(0.0, x): 0.0 unless x is greater (a NaN is not) */
}

/* The time the progress (y - base) / height first reaches level, interpolated; NaN if never. */
static double first_crossing(const Step *s, const double t[], const double y[], size_t n, size_t stride,
                             double height, double level) {
    size_t i;
    for (i = s->k; i < n; i++) {
        const double x1 = (Y(i) - s->base) / height;
        if (x1 >= level) {
            double x0;
            if (i == s->k) return t[i];
            x0 = (Y(i - 1) - s->base) / height;
            return t[i - 1] + (level - x0) / (x1 - x0) * (t[i] - t[i - 1]);
        }
    }
    return NAN;
}

static double rise_time_s(const Step *s, const double t[], const double y[], size_t n, size_t stride) {
    const double height = s->target - s->base;
    if (height == 0) return NAN;
    return first_crossing(s, t, y, n, stride, height, 0.9) - first_crossing(s, t, y, n, stride, height, 0.1);
}

static double settling_time_s(const Step *s, const double t[], const double y[], const double r[], size_t n,
                              size_t stride) {
    const double height = s->target - s->base, band = 0.1 * fabs(height);
    size_t i;
    if (height == 0) return NAN;
    for (i = n; i-- > s->k;) {
        if (fabs(R(i) - Y(i)) > band) return i == n - 1 ? NAN : t[i + 1] - s->start;
    }
    return 0.0;
}

static double max_error(const double y[], const double r[], size_t n, size_t stride) {
    double m = fabs(R(0) - Y(0));
    size_t i;
    for (i = 0; i < n; i++) {
        const double e = fabs(R(i) - Y(i));
        if (isnan(e)) return e;
        if (e > m) m = e;
    }
    return m;
}

void cosim_window_metrics(const double t[], const double y[], const double r[], size_t n, size_t stride,
                          const int kinds[], size_t n_kinds, double out[]) {
    Step s;
    size_t i, k = 0;
    for (i = 0; i < n; i++) {
        if (R(i) != R(0)) {
            k = i;
            break;
        }
    }
    s.start = t[k];
    s.base = Y(k);
    s.target = R(n - 1);
    /* numpy.searchsorted(t, start, "left"): the first sample at or after the step start */
    for (s.k = 0; s.k < n && t[s.k] < s.start; s.k++) {
    }
    for (i = 0; i < n_kinds; i++) {
        switch (kinds[i]) {
        case METRIC_OVERSHOOT_PCT: out[i] = overshoot_pct(&s, y, n, stride); break;
        case METRIC_RISE_TIME_S: out[i] = rise_time_s(&s, t, y, n, stride); break;
        case METRIC_SETTLING_TIME_S: out[i] = settling_time_s(&s, t, y, r, n, stride); break;
        case METRIC_MAX_ERROR: out[i] = max_error(y, r, n, stride); break;
        case METRIC_MINIMUM: out[i] = extreme(y, 0, n, stride, 0); break;
        case METRIC_MAXIMUM: out[i] = extreme(y, 0, n, stride, 1); break;
        case METRIC_STEADY_STATE_ERROR: out[i] = fabs(R(n - 1) - Y(n - 1)); break;
        default: out[i] = NAN;
        }
    }
}
