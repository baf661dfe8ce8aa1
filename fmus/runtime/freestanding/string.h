/* The part of <string.h> the deployed core and models use, for a freestanding target (see math.h): memcpy and
 * memset from the compiler's runtime, the rest from libc.c. */
#ifndef TCPA_FREESTANDING_STRING_H
#define TCPA_FREESTANDING_STRING_H

#include <stddef.h>

void *memcpy(void *dest, const void *src, size_t n);
void *memset(void *dest, int c, size_t n);
int strcmp(const char *a, const char *b);
size_t strspn(const char *s, const char *accept);
char *strchr(const char *s, int c);

#endif
