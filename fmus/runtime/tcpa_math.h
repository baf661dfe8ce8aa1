/* Numerics shared by the native tcpa-fmi FMUs:
 *   tcpa_zoh_discretize  exact zero-order-hold discretisation of num(s)/den(s) (observable canonical form,
 *                        scaling-and-squaring Taylor expm), the model's numerics (tcpa_fmi.models.lti)
 *   tcpa_noise_*         the documented sensor-noise generator (tcpa_fmi.models.noise)
 *   tcpa_format_number   a double in a message (message.c: the FMI layer's, it formats with the C library)
 * tcpa_math.c needs no C library beyond <math.h> and <string.h> (memcpy, memset): a deployed package
 * (tcpa_fmi.orchestration.deploy) compiles it freestanding. */
#ifndef TCPA_MATH_H
#define TCPA_MATH_H

#include "prefix.h" /* first: the names below carry the FMI function prefix, if any */

#include <stdint.h>
#include <stddef.h>

/* TCPA_HOT: a function of every step that clang inlines into its callers of the same translation unit (the
 * binaries' single one; an importer's separate files call it). */
#if defined(__clang__)
#define TCPA_HOT __attribute__((always_inline))
#else
#define TCPA_HOT
#endif

#define TCPA_MAX_ORDER 6            /* largest realisation order (step-average blocks: 3 n = 6 with n = 2) */
#define TCPA_MAX_MATRIX 9           /* largest matrix expm is asked for */

/* x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]; plain data (copied by FMU state get/set). */
typedef struct {
    int n;                                      /* number of states */
    double a[TCPA_MAX_ORDER][TCPA_MAX_ORDER];
    double b[TCPA_MAX_ORDER];
    double c[TCPA_MAX_ORDER];
    double d;
    double dt;                                  /* sample time [s] */
    int has_rest;                               /* 0: pole at s = 0, no rest state */
    double rest[TCPA_MAX_ORDER];                /* state at rest per unit input */
    /* continuous observable realisation (model exchange): dx = Ac x + Bc u, y = x[0] + D u */
    double ac[TCPA_MAX_ORDER][TCPA_MAX_ORDER];
    double bc[TCPA_MAX_ORDER];
} TcpaLti;

/* Why a discretisation failed, the two errors of tcpa_fmi.models.lti.expm. */
#define TCPA_ZOH_NOT_FINITE (-1)    /* the infinity norm of the matrix is not finite */
#define TCPA_ZOH_OVERFLOW (-2)      /* e^(A dt) is not finite: the coefficients are too large for the step */

/* The message of a failure code of tcpa_expm or tcpa_zoh_discretize; NULL for any other code. */
const char *tcpa_zoh_problem(int code);

/* Discretise num(s)/den(s) (descending powers, len(num) <= len(den), den[0] != 0) for a held
 * input over dt [s]: tcpa_lti_realize, then tcpa_lti_discretize. */
int tcpa_zoh_discretize(TcpaLti *sys, const double *num, int n_num, const double *den, int n_den, double dt);
/* The continuous part of sys: the realisation of num/den (n, ac, bc, c = e1, d), its rest state;
 * sys->dt = 0 (not discretised yet). */
void tcpa_lti_realize(TcpaLti *sys, const double *num, int n_num, const double *den, int n_den);
/* a, b of the continuous part for a held input over dt [s]: 0, TCPA_ZOH_NOT_FINITE or TCPA_ZOH_OVERFLOW
 * (then sys is not changed). */
int tcpa_lti_discretize(TcpaLti *sys, double dt);

/* Observable canonical form of num/den: A (n x n, row-major in a[][]), B, D; C = e1. */
void tcpa_realize(const double *num, int n_num, const double *den, int n_den,
                  double a[TCPA_MAX_ORDER][TCPA_MAX_ORDER], double *b, double *d, int *n);

/* Matrix exponential of the n x n matrix m (row-major, n <= TCPA_MAX_MATRIX) into out.
 * Returns 0, TCPA_ZOH_NOT_FINITE if the input's infinity norm is not finite, or TCPA_ZOH_OVERFLOW if the
 * result is not. */
int tcpa_expm(const double *m, int n, double *out);

double tcpa_lti_output(const TcpaLti *sys, const double *x, double u);
void tcpa_lti_step(const TcpaLti *sys, double *x, double u);          /* x <- A x + B u */
void tcpa_lti_derivative(const TcpaLti *sys, const double *x, double u, double *dx);

/* SplitMix64 + Box-Muller (cosine branch), see tcpa_fmi/models/noise.py. */
typedef struct { uint64_t state; } TcpaNoise;
void tcpa_noise_seed(TcpaNoise *g, int64_t seed);
double tcpa_noise_gauss(TcpaNoise *g, double sigma);

/* value as the shortest of "%.15g", "%.16g", "%.17g" that reads back as value ("0.001", "nan", "-inf"),
 * into buf (>= 32 chars). */
const char *tcpa_format_number(char *buf, size_t size, double value);

#endif
