/* <stdio.h> for a freestanding target (see math.h): a deployed package formats nothing, so only the declaration a
 * model's message helper names (its calls sit in the arguments a deployed package's messages drop unevaluated;
 * libc.c defines no snprintf: a call would fail to link). */
#ifndef TCPA_FREESTANDING_STDIO_H
#define TCPA_FREESTANDING_STDIO_H

#include <stddef.h>

int snprintf(char *buf, size_t size, const char *format, ...);

#endif
