/* Semihosting output and exit of the deployed images (startup.c). */
#ifndef TCPA_SEMIHOST_H
#define TCPA_SEMIHOST_H

#include <stdint.h>

void semihost_puts(const char *s);
void semihost_hex64(uint64_t x);    /* 16 lower-case hex digits */
void semihost_flush(void);
void semihost_exit(int code);

#endif
