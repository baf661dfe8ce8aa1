/* Rows of a result table as CSV text, every value as printf's "%.17g" (see csv_rows.h).
 *
 * "%.17g" is 17 significant digits, correctly rounded (half to even on the exact binary value), laid out
 * as %f or %e by the decimal exponent X of that rounding (%f for -4 <= X < 17), trailing zeros and a
 * trailing point removed.  The 17 digits of a double of magnitude 1e-6 .. 2^74 are found here exactly in
 * 128-bit integer arithmetic (the double is m 2^e with an integer m < 2^53, so x 10^p is an exact
 * fraction); any other finite double goes to snprintf.  NaN is written "nan" whatever its sign bit, as
 * Python's '%.17g' % x writes it (C libraries write "-nan" for some). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "csv_rows.h"

typedef unsigned __int128 u128;

#define DIGITS 17
#define LOW 10000000000000000ULL   /* 10^16: N of 17 digits is in [LOW, 10 LOW) */

static const uint64_t POW10[20] = {
    1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL, 100000000ULL, 1000000000ULL,
    10000000000ULL, 100000000000ULL, 1000000000000ULL, 10000000000000ULL, 100000000000000ULL,
    1000000000000000ULL, 10000000000000000ULL, 100000000000000000ULL, 1000000000000000000ULL,
    10000000000000000000ULL};

/* 10^p for 0 <= p <= 38 */
static u128 pow10_u128(int p) { return p < 20 ? (u128)POW10[p] : (u128)POW10[19] * POW10[p - 19]; }

/* q = round_half_even(num / 2^s) */
static u128 shift_round(u128 num, int s) {
    u128 q, rem, half;
    if (s == 0) return num;
    q = num >> s;
    rem = num & (((u128)1 << s) - 1);
    half = (u128)1 << (s - 1);
    if (rem > half || (rem == half && (q & 1))) q++;
    return q;
}

/* floor or round_half_even of x 10^p for x = m 2^e; 0 if it does not fit the 128-bit arithmetic. */
static int scaled(uint64_t m, int e, int p, int round, u128 *out) {
    if (p >= 0) {
        u128 num;
        if (p > 22) return 0;                   /* m 10^p < 2^53 2^74 */
        num = (u128)m * pow10_u128(p);
        if (e >= 0) {
            if (e > 40) return 0;
            *out = num << e;                     /* an integer: nothing to round */
        } else {
            if (-e > 127) return 0;
            *out = round ? shift_round(num, -e) : num >> -e;
        }
    } else {
        u128 num, den, q, rem;
        if (e < 0 || e > 74 || -p > 38) return 0;
        num = (u128)m << e;
        den = pow10_u128(-p);
        q = num / den;
        rem = num % den;
        if (round && (2 * rem > den || (2 * rem == den && (q & 1)))) q++;
        *out = q;
    }
    return 1;
}

/* The 17 digits N (10^16 <= N < 10^17) and the exponent X of x > 0 finite: x ~ N 10^(X - 16).
 * 0 if x is outside the range done here. */
static int digits17(double x, uint64_t *n, int *exponent) {
    uint64_t bits, m;
    int e, x10, tries;
    u128 q;
    memcpy(&bits, &x, sizeof bits);
    if (((bits >> 52) & 0x7FF) == 0) return 0; /* subnormal */
    m = (bits & ((UINT64_C(1) << 52) - 1)) | (UINT64_C(1) << 52);
    e = (int)((bits >> 52) & 0x7FF) - 1075;
    x10 = (int)floor(log10(x));                 /* an estimate, corrected below on the exact value */
    for (tries = 0; tries < 3; tries++) {
        if (!scaled(m, e, DIGITS - 1 - x10, 0, &q)) return 0;
        if (q < LOW) x10--;
        else if (q >= (u128)LOW * 10) x10++;
        else break;
    }
    if (tries == 3) return 0;
    if (!scaled(m, e, DIGITS - 1 - x10, 1, &q)) return 0;
    if (q == (u128)LOW * 10) { /* rounded up to the next power of ten */
        q = LOW;
        x10++;
    }
    *n = (uint64_t)q;
    *exponent = x10;
    return 1;
}

/* "%.17g" of x into out (room for 32 bytes); returns the length. */
static size_t format_g17(double x, char *out) {
    char d[DIGITS + 1];
    uint64_t n;
    int x10, i, last;
    size_t len = 0;
    if (isnan(x)) {
        memcpy(out, "nan", 3);
        return 3;
    }
    if (signbit(x)) out[len++] = '-';
    if (isinf(x)) {
        memcpy(out + len, "inf", 3);
        return len + 3;
    }
    if (x == 0.0) {
        out[len++] = '0';
        return len;
    }
    if (!digits17(fabs(x), &n, &x10)) {
        int written = snprintf(out, 32, "%.17g", x);
        return written > 0 ? (size_t)written : 0;
    }
    for (i = DIGITS - 1; i >= 0; i--) {
        d[i] = (char)('0' + n % 10);
        n /= 10;
    }
    for (last = DIGITS - 1; last > 0 && d[last] == '0'; last--) {} /* the last digit kept */
    if (x10 >= -4 && x10 < DIGITS) {           /* %f */
        if (x10 >= 0) {
            memcpy(out + len, d, (size_t)x10 + 1);
            len += (size_t)x10 + 1;
            if (last > x10) {
                out[len++] = '.';
                memcpy(out + len, d + x10 + 1, (size_t)(last - x10));
                len += (size_t)(last - x10);
            }
        } else {
            out[len++] = '0';
            out[len++] = '.';
            for (i = 0; i < -x10 - 1; i++) out[len++] = '0';
            memcpy(out + len, d, (size_t)last + 1);
            len += (size_t)last + 1;
        }
    } else {                                     /* %e, an exponent of at least two digits */
        int ex = x10 < 0 ? -x10 : x10;
        out[len++] = d[0];
        if (last > 0) {
            out[len++] = '.';
            memcpy(out + len, d + 1, (size_t)last);
            len += (size_t)last;
        }
        out[len++] = 'e';
        out[len++] = x10 < 0 ? '-' : '+';
        if (ex >= 100) out[len++] = (char)('0' + ex / 100);
        out[len++] = (char)('0' + ex / 10 % 10);
        out[len++] = (char)('0' + ex % 10);
    }
    return len;
}

size_t csv_format_rows(const double *table, size_t n_rows, size_t width, char *out, size_t capacity) {
    size_t r, j, len = 0;
    if (capacity < n_rows * width * CSV_VALUE_BYTES) return 0;
    for (r = 0; r < n_rows; r++) {
        const double *row = table + r * width;
        for (j = 0; j < width; j++) {
            len += format_g17(row[j], out + len);
            out[len++] = j + 1 < width ? ',' : '\n';
        }
    }
    return len;
}

size_t csv_format_value(double x, char out[CSV_VALUE_BYTES]) { return format_g17(x, out); }
