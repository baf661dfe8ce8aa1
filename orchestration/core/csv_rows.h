/* Result rows as CSV text in FMPy's layout: values separated by ',', rows ended by '\n', each value as
 * C's printf("%.17g") and Python's '%.17g' % x write it ("nan" for every NaN, "inf", "-inf", "-0").
 * Part of the loop library (orchestration/native_loop), called through ctypes by
 * orchestration/results.py; not compiled into the loop FMU. */
#ifndef TCPA_CSV_ROWS_H
#define TCPA_CSV_ROWS_H

#include <stddef.h>

#include "cosim.h"

/* Bytes one value takes at most, its separator included ("-1.2345678901234567e-308,"). */
#define CSV_VALUE_BYTES 32

/* The rows table[r * width + j], r < n_rows, as text into out; returns the bytes written, or 0 if
 * capacity < n_rows * width * CSV_VALUE_BYTES. */
COSIM_API size_t csv_format_rows(const double *table, size_t n_rows, size_t width, char *out, size_t capacity);
/* One value as "%.17g" (no separator); returns its length. */
COSIM_API size_t csv_format_value(double x, char out[CSV_VALUE_BYTES]);

#endif
