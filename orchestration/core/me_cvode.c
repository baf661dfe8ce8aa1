/* CVODE for model exchange in the C loop (see me_cvode.h): fmpy.sundials.CVodeSolver's calls, in C. */
#include "me_cvode.h"

#include <string.h>

#define FAILED(status) ((status) > 1)
#define KEEP(status) do { const int s_ = (status); if (s_ > worst) worst = s_; if (FAILED(s_)) return worst; } while (0)
#define CHECK(call) do { const int f_ = (call); if (f_ < 0) return cvode_failed(c, f_, t); } while (0)

static int cvode_failed(MeCvode *c, int flag, double t) {
    c->flag = flag;
    c->flag_time = t;
    return 3; /* fmi2Error */
}

/* CVRhsFn: dx = f(t, x), through the FMU (CVodeSolver.f); the dummy state of a stateless FMU stays put. */
static int rhs(double t, void *y, void *ydot, void *user_data) {
    MeState *m = (MeState *)user_data;
    const MeSundials *s = m->cvode->sun;
    double *dx = s->N_VGetArrayPointer(ydot);
    if (FAILED(m->set_time(m->component, t))) return -1;
    if (m->nx == 0) {
        dx[0] = 0.0;
        return 0;
    }
    if (FAILED(m->set_states(m->component, s->N_VGetArrayPointer(y), m->nx))) return -1;
    return FAILED(m->get_derivatives(m->component, dx, m->nx)) ? -1 : 0;
}

/* CVRootFn: the event indicators at (t, x) (CVodeSolver.g; the inputs are held, none to apply). */
static int indicators(double t, void *y, double *gout, void *user_data) {
    MeState *m = (MeState *)user_data;
    if (FAILED(m->set_time(m->component, t))) return -1;
    if (m->nx && FAILED(m->set_states(m->component, m->cvode->sun->N_VGetArrayPointer(y), m->nx))) return -1;
    return FAILED(m->get_indicators(m->component, gout, m->nz)) ? -1 : 0;
}

/* The FMU's states into y and rtol times their nominals into abstol (a stateless FMU: none). */
static int from_fmu(MeState *m) {
    MeCvode *c = m->cvode;
    double *abstol = c->sun->N_VGetArrayPointer(c->abstol);
    size_t i;
    int worst = 0;
    if (m->nx == 0) return 0;
    KEEP(m->get_states(m->component, c->sun->N_VGetArrayPointer(c->y), m->nx));
    KEEP(c->get_nominals(c->nominals_instance, abstol, m->nx));
    for (i = 0; i < m->nx; i++) abstol[i] *= c->rtol;
    return worst;
}

int me_cvode_start(MeState *m, double t) {
    MeCvode *c = m->cvode;
    const MeSundials *s = c->sun;
    const int64_t n = m->nx ? (int64_t)m->nx : 1;
    int worst = 0;
    CHECK(s->SUNContext_Create(0, &c->context));
    c->y = s->N_VNew_Serial(n, c->context);
    c->abstol = s->N_VNew_Serial(n, c->context);
    if (c->y == NULL || c->abstol == NULL) return cvode_failed(c, -1, t);
    if (m->nx == 0) {
        s->N_VGetArrayPointer(c->y)[0] = 1.0;
        s->N_VGetArrayPointer(c->abstol)[0] = c->rtol;
    }
    KEEP(from_fmu(m));
    c->mem = s->CVodeCreate(ME_CV_BDF, c->context);
    if (c->mem == NULL) return cvode_failed(c, -1, t);
    CHECK(s->CVodeSetUserData(c->mem, m));
    CHECK(s->CVodeInit(c->mem, rhs, t, c->y));
    CHECK(s->CVodeSVtolerances(c->mem, c->rtol, c->abstol));
    CHECK(s->CVodeRootInit(c->mem, (int)m->nz, indicators));
    c->matrix = s->SUNDenseMatrix(n, n, c->context);
    if (c->matrix == NULL) return cvode_failed(c, -1, t);
    c->solver = s->SUNLinSol_Dense(c->y, c->matrix, c->context);
    if (c->solver == NULL) return cvode_failed(c, -1, t);
    CHECK(s->CVodeSetLinearSolver(c->mem, c->solver, c->matrix));
    CHECK(s->CVodeSetMaxStep(c->mem, c->max_step));
    CHECK(s->CVodeSetMaxNumSteps(c->mem, ME_CVODE_MAX_NUM_STEPS));
    CHECK(s->CVodeSetNoInactiveRootWarn(c->mem));
    return worst;
}

int me_cvode_reinit(MeState *m, double t) {
    MeCvode *c = m->cvode;
    int worst = 0;
    KEEP(from_fmu(m));
    CHECK(c->sun->CVodeReInit(c->mem, t, c->y));
    return worst;
}

int me_cvode_advance(MeState *m, double t_next, int *root, double *t_ret) {
    MeCvode *c = m->cvode;
    const MeSundials *s = c->sun;
    double *y = s->N_VGetArrayPointer(c->y);
    const double t = t_next;
    int worst = 0, flag;
    *root = 0;
    *t_ret = 0.0;
    if (m->nx) KEEP(m->get_states(m->component, y, m->nx));
    flag = s->CVode(c->mem, t_next, c->y, t_ret, ME_CV_NORMAL);
    if (m->nx) KEEP(m->set_states(m->component, y, m->nx));
    if (flag == ME_CV_ROOT_RETURN) CHECK(s->CVodeGetRootInfo(c->mem, c->roots));
    else if (flag < 0) return cvode_failed(c, flag, *t_ret);
    *root = flag > 0;
    return worst;
}

int me_cvode_inputs_changed(MeState *m, int *changed) {
    MeCvode *c = m->cvode;
    const size_t n = c->n_inputs;
    int worst = 0;
    *changed = 0;
    if (n == 0) return 0;
    KEEP(m->get_real(m->component, c->input_vr, n, c->inputs));
    *changed = c->have_inputs && memcmp(c->inputs, c->inputs + n, n * sizeof(double)) != 0;
    memcpy(c->inputs + n, c->inputs, n * sizeof(double));
    c->have_inputs = 1;
    return worst;
}

void me_cvode_free(void *me) {
    MeState *m = (MeState *)me;
    MeCvode *c = m->cvode;
    if (c == NULL) return;
    if (c->mem != NULL) c->sun->CVodeFree(&c->mem);
    if (c->solver != NULL) c->sun->SUNLinSolFree(c->solver);
    if (c->matrix != NULL) c->sun->SUNMatDestroy(c->matrix);
    if (c->y != NULL) c->sun->N_VDestroy(c->y);
    if (c->abstol != NULL) c->sun->N_VDestroy(c->abstol);
    if (c->context != NULL) c->sun->SUNContext_Free(&c->context);
    c->mem = c->solver = c->matrix = c->y = c->abstol = c->context = NULL;
    c->have_inputs = 0;
}
