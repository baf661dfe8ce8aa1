/* A number in a message of the FMI layer (see tcpa_math.h): formatted with the C library, so not part of a
 * freestanding deployed package, whose messages are static texts (runtime.h, TCPA_FREESTANDING). */
#include "tcpa_math.h"

#include <stdio.h>
#include <stdlib.h>

const char *tcpa_format_number(char *buf, size_t size, double value) {
    int precision;
    for (precision = 15; precision < 17; precision++) {
        snprintf(buf, size, "%.*g", precision, value);
        if (strtod(buf, NULL) == value) return buf;
    }
    snprintf(buf, size, "%.17g", value);
    return buf;
}
