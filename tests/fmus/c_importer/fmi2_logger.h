/* The FMI 2.0 logger of the test importers (importer.c, linked_loop.c): each message on stderr, one line,
 * after its category, instance name and status. Include after fmi2FunctionTypes.h. */
#ifndef TCPA_TEST_FMI2_LOGGER_H
#define TCPA_TEST_FMI2_LOGGER_H

#include <stdarg.h>
#include <stdio.h>

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s (status %d): ", category ? category : "", instance ? instance : "", (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

#endif
