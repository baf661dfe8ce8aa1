/* Numerics shared by the native tcpa-fmi FMUs (see tcpa_math.h). */
#include "tcpa_math.h"

#include <math.h>
#include <string.h>

#define TAYLOR_TERMS 18
#define MAX_SQUARINGS 1100

void tcpa_realize(const double *num, int n_num, const double *den, int n_den,
                  double a[TCPA_MAX_ORDER][TCPA_MAX_ORDER], double *b, double *d, int *n_out) {
    int n = n_den - 1, i, j;
    double lead = den[0];
    double dn[TCPA_MAX_ORDER + 1], nm[TCPA_MAX_ORDER + 1];
    for (i = 0; i <= n; i++) dn[i] = den[i] / lead;
    for (i = 0; i <= n; i++) nm[i] = 0.0;
    for (i = 0; i < n_num; i++) nm[n + 1 - n_num + i] = num[i] / lead;
    *d = nm[0];
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) a[i][j] = 0.0;
        a[i][0] = -dn[i + 1];
        if (i + 1 < n) a[i][i + 1] = 1.0;
        b[i] = nm[i + 1] - dn[i + 1] * *d;
    }
    *n_out = n;
}

static void matmul(const double *x, const double *y, double *out, int n) {
    int i, j, k;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) {
            double acc = 0.0;
            for (k = 0; k < n; k++) acc += x[i * n + k] * y[k * n + j];
            out[i * n + j] = acc;
        }
    }
}

int tcpa_expm(const double *m, int n, double *out) {
    double a[TCPA_MAX_MATRIX * TCPA_MAX_MATRIX], term[TCPA_MAX_MATRIX * TCPA_MAX_MATRIX];
    double tmp[TCPA_MAX_MATRIX * TCPA_MAX_MATRIX];
    double norm = 0.0, scale;
    int i, j, k, squarings = 0;
    for (i = 0; i < n; i++) { /* the infinity norm: the largest row sum of |m| */
        double row = 0.0;
        for (j = 0; j < n; j++) row += fabs(m[i * n + j]);
        if (i == 0 || row > norm) norm = row;
    }
    if (!isfinite(norm)) return TCPA_ZOH_NOT_FINITE;
    while (norm > 0.5 && squarings < MAX_SQUARINGS) {
        norm *= 0.5;
        squarings++;
    }
    scale = ldexp(1.0, -squarings);
    for (i = 0; i < n * n; i++) a[i] = m[i] * scale;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) out[i * n + j] = term[i * n + j] = (i == j) ? 1.0 : 0.0;
    for (k = 1; k <= TAYLOR_TERMS; k++) {
        double inv_k = 1.0 / k;
        matmul(term, a, tmp, n);
        for (i = 0; i < n * n; i++) {
            term[i] = tmp[i] * inv_k;
            out[i] += term[i];
        }
    }
    for (k = 0; k < squarings; k++) {
        matmul(out, out, tmp, n);
        memcpy(out, tmp, sizeof(double) * n * n);
    }
    for (i = 0; i < n * n; i++)
        if (!isfinite(out[i])) return TCPA_ZOH_OVERFLOW;
    return 0;
}

void tcpa_lti_realize(TcpaLti *sys, const double *num, int n_num, const double *den, int n_den) {
    int n, i;
    while (n_num > 1 && num[0] == 0.0) {
        num++;
        n_num--;
    }
    memset(sys, 0, sizeof(*sys));
    tcpa_realize(num, n_num, den, n_den, sys->ac, sys->bc, &sys->d, &n);
    sys->n = n;
    for (i = 0; i < n; i++) sys->c[i] = (i == 0) ? 1.0 : 0.0;
    /* rest state per unit input (dx = 0; tcpa_fmi.models.lti.rest_state) */
    sys->has_rest = n == 0 || sys->ac[n - 1][0] != 0.0;
    if (n > 0 && sys->has_rest) {
        double x0 = sys->bc[n - 1] / -sys->ac[n - 1][0];
        sys->rest[0] = x0;
        for (i = 0; i < n - 1; i++) sys->rest[i + 1] = -sys->ac[i][0] * x0 - sys->bc[i];
    }
}

int tcpa_lti_discretize(TcpaLti *sys, double dt) {
    double aug[TCPA_MAX_MATRIX * TCPA_MAX_MATRIX], e[TCPA_MAX_MATRIX * TCPA_MAX_MATRIX];
    int n = sys->n, m = n + 1, i, j, status;
    for (i = 0; i < m * m; i++) aug[i] = 0.0;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) aug[i * m + j] = sys->ac[i][j] * dt;
        aug[i * m + n] = sys->bc[i] * dt;
    }
    status = tcpa_expm(aug, m, e);
    if (status != 0) return status;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) sys->a[i][j] = e[i * m + j];
        sys->b[i] = e[i * m + n];
    }
    sys->dt = dt;
    return 0;
}

int tcpa_zoh_discretize(TcpaLti *sys, const double *num, int n_num, const double *den, int n_den, double dt) {
    tcpa_lti_realize(sys, num, n_num, den, n_den);
    return tcpa_lti_discretize(sys, dt);
}

const char *tcpa_zoh_problem(int code) {
    switch (code) {
    case TCPA_ZOH_NOT_FINITE:
        return "the system matrix is not finite: no discretisation";
    case TCPA_ZOH_OVERFLOW:
        return "e^(A dt) overflows: the model's coefficients are too large for this step";
    default:
        return NULL;
    }
}

/* The sums below add their terms in index order starting from 0.0, for every order: the orders 1 to 3 of
 * the plants written out (no loop counter, no temporary array), the same operations in the same order. */
static double dot(const double *a, const double *x, int n) {
    double acc = 0.0;
    int i;
    switch (n) {
    case 1: return acc + a[0] * x[0];
    case 2: return (acc + a[0] * x[0]) + a[1] * x[1];
    case 3: return ((acc + a[0] * x[0]) + a[1] * x[1]) + a[2] * x[2];
    default:
        for (i = 0; i < n; i++) acc += a[i] * x[i];
        return acc;
    }
}

double tcpa_lti_output(const TcpaLti *sys, const double *x, double u) { return dot(sys->c, x, sys->n) + sys->d * u; }

TCPA_HOT void tcpa_lti_step(const TcpaLti *sys, double *x, double u) {
    double next[TCPA_MAX_ORDER];
    int i;
    switch (sys->n) {
    case 1:
        x[0] = dot(sys->a[0], x, 1) + sys->b[0] * u;
        return;
    case 2:
        next[0] = dot(sys->a[0], x, 2) + sys->b[0] * u;
        next[1] = dot(sys->a[1], x, 2) + sys->b[1] * u;
        x[0] = next[0];
        x[1] = next[1];
        return;
    case 3:
        next[0] = dot(sys->a[0], x, 3) + sys->b[0] * u;
        next[1] = dot(sys->a[1], x, 3) + sys->b[1] * u;
        next[2] = dot(sys->a[2], x, 3) + sys->b[2] * u;
        x[0] = next[0];
        x[1] = next[1];
        x[2] = next[2];
        return;
    default:
        for (i = 0; i < sys->n; i++) next[i] = dot(sys->a[i], x, sys->n) + sys->b[i] * u;
        for (i = 0; i < sys->n; i++) x[i] = next[i];
    }
}

void tcpa_lti_derivative(const TcpaLti *sys, const double *x, double u, double *dx) {
    int i, j;
    for (i = 0; i < sys->n; i++) {
        double acc = 0.0;
        for (j = 0; j < sys->n; j++) acc += sys->ac[i][j] * x[j];
        dx[i] = acc + sys->bc[i] * u;
    }
}

void tcpa_noise_seed(TcpaNoise *g, int64_t seed) { g->state = (uint64_t)seed; }

static uint64_t splitmix64(TcpaNoise *g) {
    uint64_t z;
    g->state += UINT64_C(0x9E3779B97F4A7C15);
    z = g->state;
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

double tcpa_noise_gauss(TcpaNoise *g, double sigma) {
    const double two_pow_m53 = 1.0 / 9007199254740992.0;
    double u1 = (double)((splitmix64(g) >> 11) + 1) * two_pow_m53;
    double u2 = (double)(splitmix64(g) >> 11) * two_pow_m53;
    return sigma * (sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2));
}
