/* Model exchange in the C loop (see me_step.h). */
#include "me_step.h"

#include "me_cvode.h"

#include <math.h>
#include <string.h>

#define FAILED(status) ((status) > 1)
#define KEEP(status) do { const int s_ = (status); if (s_ > worst) worst = s_; if (FAILED(s_)) return worst; } while (0)

int me_get_real(void *me, const unsigned int vr[], size_t n, double values[]) {
    MeState *m = (MeState *)me;
    return m->get_real(m->component, vr, n, values);
}

static int event_iteration(MeState *m, double t);

static int due(const MeState *m, double t, double eps) {
    return m->pending || m->in_event_mode || (m->next_defined && m->next_time <= t + eps);
}

int me_due_events(void *me) {
    MeState *m = (MeState *)me;
    return due(m, m->time, 1e-9 * m->step) ? event_iteration(m, m->time) : 0;
}

int me_set_real(void *me, const unsigned int vr[], size_t n, const double values[]) {
    MeState *m = (MeState *)me;
    int worst = m->set_real(m->component, vr, n, values), status;
    if (FAILED(worst) || m->terminated) return worst;
    status = me_due_events(me);
    return status > worst ? status : worst;
}

/* dx = f(t, x) */
static int derivatives(MeState *m, double t, const double x[], double dx[]) {
    int worst = 0;
    KEEP(m->set_time(m->component, t));
    KEEP(m->set_states(m->component, x, m->nx));
    KEEP(m->get_derivatives(m->component, dx, m->nx));
    return worst;
}

/* x1 = one step of the method from (t, x0) over dt; x1 may not alias x0.  The arithmetic of
 * PythonStepper._method_step, operation for operation. */
static int method_step(MeState *m, double t, const double x0[], double dt, double x1[]) {
    const size_t nx = m->nx;
    double *k1 = m->work, *k2 = k1 + nx, *k3 = k2 + nx, *k4 = k3 + nx, *xs = k4 + nx;
    int worst = 0;
    size_t i;
    if (m->method == ME_EULER) {
        KEEP(derivatives(m, t, x0, k1));
        for (i = 0; i < nx; i++) x1[i] = x0[i] + dt * k1[i];
        return worst;
    }
    {
        const double half = 0.5 * dt, sixth = dt / 6.0;
        KEEP(derivatives(m, t, x0, k1));
        for (i = 0; i < nx; i++) xs[i] = x0[i] + half * k1[i];
        KEEP(derivatives(m, t + half, xs, k2));
        for (i = 0; i < nx; i++) xs[i] = x0[i] + half * k2[i];
        KEEP(derivatives(m, t + half, xs, k3));
        for (i = 0; i < nx; i++) xs[i] = x0[i] + dt * k3[i];
        KEEP(derivatives(m, t + dt, xs, k4));
        for (i = 0; i < nx; i++) x1[i] = x0[i] + sixth * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]);
    }
    return worst;
}

static int set_point(MeState *m, double t, const double x[]) {
    int worst = 0;
    KEEP(m->set_time(m->component, t));
    if (m->nx) KEEP(m->set_states(m->component, x, m->nx));
    return worst;
}

static int indicators(MeState *m, double z[]) { return m->nz ? m->get_indicators(m->component, z, m->nz) : 0; }

static int sign_changed(const MeState *m, const double a[], const double b[]) {
    size_t i;
    for (i = 0; i < m->nz; i++)
        if ((a[i] > 0.0) != (b[i] > 0.0)) return 1;
    return 0;
}

/* The event iteration at t: event mode (if not in it), fmi2NewDiscreteStates until none is needed,
 * continuous-time mode, the next time event, the state read back. */
static int event_iteration(MeState *m, double t) {
    MeEventInfo info;
    int worst = 0;
    KEEP(m->set_time(m->component, t));
    if (!m->in_event_mode) {
        KEEP(m->enter_event_mode(m->component));
        m->in_event_mode = 1;
    }
    memset(&info, 0, sizeof info);
    info.newDiscreteStatesNeeded = 1;
    while (info.newDiscreteStatesNeeded) {
        KEEP(m->new_discrete_states(m->component, &info));
        if (info.terminateSimulation) {
            m->terminated = 1;
            return 2;
        }
    }
    KEEP(m->enter_continuous_mode(m->component));
    m->in_event_mode = 0;
    m->pending = 0;
    m->next_defined = info.nextEventTimeDefined ? 1 : 0;
    m->next_time = info.nextEventTime;
    if (m->nx) KEEP(m->get_states(m->component, m->x, m->nx));
    if (m->cvode != NULL && m->cvode->mem != NULL) KEEP(me_cvode_reinit(m, t));
    return worst;
}

static int completed(MeState *m, int *enter) {
    int terminate = 0, status;
    *enter = 0;
    status = m->completed_step(m->component, 1, enter, &terminate);
    if (terminate) {
        m->terminated = 1;
        return 2;
    }
    return status;
}

/* The first time b within ME_BISECTION_TOLERANCE after an indicator's sign change on (t0, *t1], with the
 * state xb there (one step of the method from (t0, x0)); z holds the indicators at t0. */
static int bisect(MeState *m, double t0, const double x0[], double *t1, double xb[], double z_probe[],
                  double xm[]) {
    double a = t0, b = *t1;
    int worst = 0;
    while (b - a > ME_BISECTION_TOLERANCE) {
        const double mid = 0.5 * (a + b);
        KEEP(method_step(m, t0, x0, mid - t0, xm));
        KEEP(set_point(m, mid, xm));
        KEEP(indicators(m, z_probe));
        if (sign_changed(m, m->z, z_probe)) {
            b = mid;
            memcpy(xb, xm, m->nx * sizeof(double));
        } else {
            a = mid;
        }
    }
    *t1 = b;
    KEEP(set_point(m, b, xb));
    return worst;
}

static void log_event(MeState *m, double t) {
    if (m->n_events < ME_MAX_LOGGED_EVENTS) m->event_times[m->n_events] = t;
    m->n_events++;
}

/* The fixed-step methods from t to t_end (PythonStepper._fixed_steps). */
static int fixed_steps(MeState *m, double t, double t_end, double eps) {
    const size_t nx = m->nx;
    /* the work buffer (me_step.h): k1..k4 and the stage state of method_step, then the step's end state x1,
     * the state x at tc, the bisection's trial state xm (nx each) and its probe indicators (nz) */
    double *const x1 = m->work + 5 * nx, *const x = x1 + nx, *const xm = x + nx, *const probe = xm + nx;
    double tc;
    int worst = 0;
    KEEP(indicators(m, m->z));
    memcpy(x, m->x, nx * sizeof(double));
    tc = t;
    while (tc < t_end) {
        const int time_event = m->next_defined && tc < m->next_time && m->next_time < t_end - eps;
        const double target = time_event ? m->next_time : t_end;
        int enter, state_event = 0, done = 1;
        if (nx == 0 && m->nz == 0) {
            KEEP(m->set_time(m->component, target));
            KEEP(completed(m, &enter));
            tc = target;
            if (time_event || enter) KEEP(event_iteration(m, tc));
            continue;
        }
        {
            double n = ceil((target - tc) / m->step - 1e-9);
            const double start = tc, span = target - tc;
            double i;
            if (n < 1.0) n = 1.0;
            for (i = 1.0; i <= n; i += 1.0) {
                double t1 = i == n ? target : start + (i / n) * span;
                KEEP(method_step(m, tc, x, t1 - tc, x1));
                KEEP(set_point(m, t1, x1));
                KEEP(indicators(m, m->z_new));
                if (m->nz && sign_changed(m, m->z, m->z_new)) {
                    KEEP(bisect(m, tc, x, &t1, x1, probe, xm));
                    state_event = 1;
                }
                KEEP(completed(m, &enter));
                tc = t1;
                memcpy(x, x1, nx * sizeof(double));
                if (state_event || enter) {
                    if (state_event) log_event(m, tc);
                    KEEP(event_iteration(m, tc));
                    memcpy(x, m->x, nx * sizeof(double));
                    KEEP(indicators(m, m->z));
                    done = 0;
                    break;
                }
                {
                    double *swap = m->z;
                    m->z = m->z_new;
                    m->z_new = swap;
                }
            }
        }
        if (done && time_event) {
            KEEP(event_iteration(m, tc));
            memcpy(x, m->x, nx * sizeof(double));
            KEEP(indicators(m, m->z));
        }
    }
    memcpy(m->x, x, nx * sizeof(double));
    return worst;
}

/* CVODE from t to t_end (PythonStepper._cvode_step): made at its first step, re-initialized where the held
 * inputs changed; CVode to each time event and to t_end, each return followed by fmi2SetTime and
 * fmi2CompletedIntegratorStep, the event iteration at a root (a state event, logged), at a time event
 * reached and where the FMU asks for it (event_iteration re-initializes CVODE there). */
static int cvode_steps(MeState *m, double t, double t_end, double eps) {
    MeCvode *c = m->cvode;
    double tc = t;
    int worst = 0, changed;
    if (c == NULL) return 3;
    KEEP(me_cvode_inputs_changed(m, &changed));
    if (c->mem == NULL) KEEP(me_cvode_start(m, t));
    else if (changed) KEEP(me_cvode_reinit(m, t));
    while (tc < t_end) {
        const int time_event = m->next_defined && tc < m->next_time && m->next_time < t_end - eps;
        const double target = time_event ? m->next_time : t_end;
        int root, enter;
        double t_ret;
        KEEP(me_cvode_advance(m, target, &root, &t_ret));
        KEEP(m->set_time(m->component, t_ret));
        tc = root ? t_ret : target;
        KEEP(completed(m, &enter));
        if (root) log_event(m, tc);
        if (root || enter || (time_event && tc == target)) KEEP(event_iteration(m, tc));
    }
    return worst;
}

int me_do_step(void *me, double t, double h, int no_set_state_prior) {
    MeState *m = (MeState *)me;
    const double t_end = t + h, eps = 1e-9 * h;
    int worst = 0;
    (void)no_set_state_prior;
    if (m->terminated) return 2;
    if (due(m, t, eps)) KEEP(event_iteration(m, t));
    if (m->nx) KEEP(m->get_states(m->component, m->x, m->nx));
    KEEP(m->method == ME_CVODE ? cvode_steps(m, t, t_end, eps) : fixed_steps(m, t, t_end, eps));
    m->time = t_end;
    if (!m->feedthrough && m->next_defined && m->next_time <= t_end + eps) KEEP(event_iteration(m, t_end));
    return worst;
}
