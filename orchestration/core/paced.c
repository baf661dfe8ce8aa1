/* Real-time pacing of the co-simulation core (tcpa_fmi.orchestration.native_loop.realtime): each communication
 * point k starts at its absolute deadline epoch + k period on the monotonic clock (computed from k, never
 * accumulated: no drift), and the lateness of its start is recorded.  The point itself is cosim_run of the one
 * point k, the unpaced loop's own code: the rows are bit-identical to an unpaced run's, and the unpaced path is
 * untouched. */
#if !defined(_WIN32)
#define _POSIX_C_SOURCE 200809L
#endif

#include "cosim.h"

#if defined(_WIN32)

COSIM_API long long cosim_clock_ns(void) { return -1; }

/* Not on Windows (no absolute-deadline sleep of nanosecond resolution): returns -1, nothing run. */
COSIM_API int cosim_run_paced(const CosimPlan *plan, long long k_begin, long long k_end, long long n_steps,
                              const size_t record[], size_t width, double rows[], CosimFailure *failure,
                              long long epoch_ns, double period_ns, long long lateness_ns[]) {
    (void)plan; (void)k_begin; (void)k_end; (void)n_steps; (void)record; (void)width; (void)rows; (void)failure;
    (void)epoch_ns; (void)period_ns; (void)lateness_ns;
    return -1;
}

#else

#include <errno.h>
#include <time.h>

/* CLOCK_MONOTONIC [ns]. */
COSIM_API long long cosim_clock_ns(void) {
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (long long)now.tv_sec * 1000000000LL + now.tv_nsec;
}

static void sleep_until(long long deadline_ns) {
#if defined(__APPLE__) /* no clock_nanosleep: a relative sleep to the absolute deadline, again if woken early */
    long long left;
    while ((left = deadline_ns - cosim_clock_ns()) > 0) {
        struct timespec span;
        span.tv_sec = (time_t)(left / 1000000000LL);
        span.tv_nsec = (long)(left % 1000000000LL);
        nanosleep(&span, NULL);
    }
#else
    struct timespec at;
    at.tv_sec = (time_t)(deadline_ns / 1000000000LL);
    at.tv_nsec = (long)(deadline_ns % 1000000000LL);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, NULL) == EINTR) {
    }
#endif
}

/* The points k_begin .. k_end - 1 as cosim_run runs them, point k started at epoch_ns + k period_ns (CLOCK_MONOTONIC
 * [ns]); lateness_ns[k]: how late it started [ns]. */
COSIM_API int cosim_run_paced(const CosimPlan *plan, long long k_begin, long long k_end, long long n_steps,
                              const size_t record[], size_t width, double rows[], CosimFailure *failure,
                              long long epoch_ns, double period_ns, long long lateness_ns[]) {
    int worst = 0, status;
    long long k;
    for (k = k_begin; k < k_end; k++) {
        const long long deadline = epoch_ns + (long long)((double)k * period_ns);
        sleep_until(deadline);
        lateness_ns[k] = cosim_clock_ns() - deadline;
        status = cosim_run(plan, k, k + 1, n_steps, record, width, rows, failure);
        if (status > 1) return status;
        if (status > worst) worst = status;
    }
    return worst;
}

#endif
