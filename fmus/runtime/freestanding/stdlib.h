/* The part of <stdlib.h> a deployed model's source names, for a freestanding target (see math.h). */
#ifndef TCPA_FREESTANDING_STDLIB_H
#define TCPA_FREESTANDING_STDLIB_H

#include <stddef.h>

/* libc.c: parses no number (*end = s): a deployed package bakes its parameters in, it parses nothing. */
double strtod(const char *s, char **end);

#endif
