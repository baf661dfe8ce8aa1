/* The C library functions a deployed package calls that the compiler's runtime lacks, for a freestanding target
 * (see math.h).  Each result is exactly specified and exactly what a C99 library returns, except hypot (below):
 *   fabs, fmax, fmin (a NaN argument gives the other), ldexp, nearbyint (round to nearest, ties to even: the default rounding mode), nextafter  exact;
 *   hypot   within 1 ulp of the exact value (C99 asks no more; glibc's is correctly rounded), so a check that
 *           compares it with a bound may decide differently from the host build only when the bound is within
 *           1 ulp of the magnitude;
 *   strcmp, strspn, strchr  as C99;
 *   strtod  parses nothing (*end = s): a package bakes its parameters in and parses none (a Reference of kind
 *           multistep, whose levels are parsed, is refused by tcpa-fmi deploy for a bare-metal target).
 * Compile it once per program (several packages in one program share it). */
#include <stddef.h>
#include <stdint.h>

#include "math.h"
#include "stdlib.h"
#include "string.h"

static uint64_t bits_of(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof(u));
    return u;
}

static double double_of(uint64_t u) {
    double x;
    memcpy(&x, &u, sizeof(x));
    return x;
}

double fabs(double x) { return double_of(bits_of(x) & ~(UINT64_C(1) << 63)); }

/* musl's scalbn: at most two exact scalings by 2^1023 or 2^-969, then one multiplication by 2^n that rounds once
 * (the scalings down leave n < -53 so that a subnormal result is not rounded twice). */
double ldexp(double x, int n) {
    double y = x;
    if (n > 1023) {
        y *= 0x1p1023;
        n -= 1023;
        if (n > 1023) {
            y *= 0x1p1023;
            n -= 1023;
            if (n > 1023) n = 1023;
        }
    } else if (n < -1022) {
        y *= 0x1p-1022 * 0x1p53;
        n += 1022 - 53;
        if (n < -1022) {
            y *= 0x1p-1022 * 0x1p53;
            n += 1022 - 53;
            if (n < -1022) n = -1022;
        }
    }
    return y * double_of((uint64_t)(0x3ff + n) << 52);
}

double nearbyint(double x) {
    const double two52 = 4503599627370496.0;
    double r;
    if (!(fabs(x) < two52)) return x; /* already an integer, an infinity or NaN */
    r = x < 0.0 ? (x - two52) + two52 : (x + two52) - two52; /* the addition rounds to nearest, ties to even */
    return r == 0.0 ? (x < 0.0 ? -0.0 : 0.0) : r;
}

double nextafter(double x, double y) {
    uint64_t u;
    if (isnan(x) || isnan(y)) return x + y;
    if (x == y) return y;
    if (x == 0.0) return double_of(UINT64_C(1) | (bits_of(y) & (UINT64_C(1) << 63)));
    u = bits_of(x);
    if ((x < y) == (x > 0.0)) u++;
    else u--;
    return double_of(u);
}

double hypot(double x, double y) {
    double a = fabs(x), b = fabs(y), t, r;
    if (isinf(a) || isinf(b)) return INFINITY;
    if (isnan(a) || isnan(b)) return a + b;
    if (a < b) {
        t = a;
        a = b;
        b = t;
    }
    if (a == 0.0) return 0.0;
    r = b / a;
    return a * sqrt(1.0 + r * r);
}

double fmax(double x, double y) {
    if (isnan(x)) return y;
    if (isnan(y)) return x;
    if (x == y) return (bits_of(x) >> 63) ? y : x; /* fmax(-0, +0) = +0 */
    return x > y ? x : y;
}

double fmin(double x, double y) {
    if (isnan(x)) return y;
    if (isnan(y)) return x;
    if (x == y) return (bits_of(x) >> 63) ? x : y; /* fmin(-0, +0) = -0 */
    return x < y ? x : y;
}

int strcmp(const char *a, const char *b) {
    while (*a && *a == *b) {
        a++;
        b++;
    }
    return (int)(unsigned char)*a - (int)(unsigned char)*b;
}

size_t strspn(const char *s, const char *accept) {
    size_t n = 0;
    while (s[n] && strchr(accept, s[n])) n++;
    return n;
}

char *strchr(const char *s, int c) {
    for (;; s++) {
        if (*s == (char)c) return (char *)s;
        if (!*s) return NULL;
    }
}

double strtod(const char *s, char **end) {
    if (end) *end = (char *)s;
    return 0.0;
}
