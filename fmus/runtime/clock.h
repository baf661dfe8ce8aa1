/* The sample clock of the discrete blocks and sampled sensors: sample k at t0 + k Ts, k counted, never
 * accumulated (no drift over a long run).  Plain data, inst->core.samples (copied by FMU state get/set),
 * started at the start time.  Sample 0 is at the start: a discrete block takes it at the initial event, a
 * sampled sensor at its restart. */
#ifndef TCPA_CLOCK_H
#define TCPA_CLOCK_H

#include <math.h>

/* A time event at te is due at t, up to the rounding of the importer's time arithmetic. */
static inline int tcpa_time_reached(double t, double te) { return t >= te - 1e-12 * (1.0 + fabs(t)); }

typedef struct {
    double t0;      /* time of sample 0 [s] */
    long long k;    /* index of the last sample taken */
} TcpaClock;

static inline void tcpa_clock_start(TcpaClock *c, double t0) {
    c->t0 = t0;
    c->k = 0;
}

/* Time of the next sample [s]. */
static inline double tcpa_clock_next(const TcpaClock *c, double ts) { return c->t0 + (double)(c->k + 1) * ts; }

/* A block sampled at its own time events, after taking the sample at t: moves on to the first sample after
 * t (samples an importer skipped are not replayed) and returns its time [s]. */
static inline double tcpa_clock_advance(TcpaClock *c, double ts, double t) {
    double next;
    do {
        c->k++;
        next = c->t0 + (double)c->k * ts;
    } while (next <= t);
    return next;
}

/* A sampled sensor (CS at the end of a step, ME at every event, state events too): takes the next sample if it
 * is due at t, up to 1e-6 Ts of rounding in the importer's time, and returns 1, else returns 0.  Loop on it to
 * take every sample due. */
static inline int tcpa_clock_take_due(TcpaClock *c, double ts, double t) {
    if (!(t >= tcpa_clock_next(c, ts) - 1e-6 * ts)) return 0;
    c->k++;
    return 1;
}

#endif
