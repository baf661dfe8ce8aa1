/* The part of <math.h> the deployed core and models use, for a freestanding target without a C library
 * (tcpa_fmi.orchestration.deploy; on a hosted target the system's <math.h> is used instead).  sqrt, sin, fmod
 * and floor come from the compiler's runtime (zig's compiler_rt: sqrt and the basic operations exactly rounded);
 * the rest from libc.c beside this file.  The classification macros are the compiler's builtins (clang, GCC). */
#ifndef TCPA_FREESTANDING_MATH_H
#define TCPA_FREESTANDING_MATH_H

#define INFINITY (__builtin_inf())
#define NAN (__builtin_nan(""))
#define HUGE_VAL (__builtin_huge_val())
#define isfinite(x) __builtin_isfinite(x)
#define isnan(x) __builtin_isnan(x)
#define isinf(x) __builtin_isinf(x)

double sqrt(double x);
double sin(double x);
double cos(double x);
double log(double x);
double fmod(double x, double y);
double floor(double x);
double ceil(double x);
double fabs(double x);
double ldexp(double x, int e);
double nearbyint(double x);
double nextafter(double x, double y);
double hypot(double x, double y);
double fmax(double x, double y);
double fmin(double x, double y);

#endif
