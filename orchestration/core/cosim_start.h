/* The start of a co-simulation run, in C, once: per FMI 2.0 co-simulation instance, in order,
 *
 *   fmi2Reset (where asked: an instance that ran before),
 *   fmi2SetupExperiment(no tolerance, t0, stop time defined),
 *   its start values: one fmi2SetReal / fmi2SetInteger / fmi2SetBoolean / fmi2SetString call per run
 *   of consecutive values of one type (orchestration/start_calls.py builds the arrays),
 *   fmi2EnterInitializationMode, fmi2ExitInitializationMode:
 *
 * the calls the master makes through FMPy (orchestration/master.py), in its order, on the functions
 * FMPy loaded.  A call returning a status above Warning stops it: the instance, the call and the status
 * go to *failure (its k: the index of the setter call, for COSIM_SET_START) and that status is returned; otherwise the worst status seen (OK or Warning).
 */
#ifndef TCPA_COSIM_START_H
#define TCPA_COSIM_START_H

#include <stddef.h>

#include "cosim.h"

typedef int (*CosimInstanceCall)(void *instance);
typedef int (*CosimSetupExperiment)(void *instance, int tolerance_defined, double tolerance, double start_time,
                                    int stop_time_defined, double stop_time);
typedef int (*CosimSetReals)(void *instance, const unsigned int vr[], size_t n, const double values[]);
typedef int (*CosimSetInts)(void *instance, const unsigned int vr[], size_t n, const int values[]);
typedef int (*CosimSetStrings)(void *instance, const unsigned int vr[], size_t n, const char *const values[]);

/* The type of a setter: fmi2SetInteger and fmi2SetBoolean both take int values (fmi2Boolean is int). */
enum { COSIM_START_REAL = 0, COSIM_START_INT = 1, COSIM_START_STRING = 2 };

/* One setter call: the function is stored as a generic function pointer and called as its type. */
typedef struct {
    int type;                       /* COSIM_START_* */
    void (*function)(void);
    const unsigned int *vr;
    size_t n;
    const void *values;             /* n doubles, ints or const char pointers */
} CosimStartCall;

typedef struct {
    void *instance;
    int reset;                      /* call fmi2Reset first */
    CosimInstanceCall reset_call;
    CosimSetupExperiment setup_experiment;
    CosimInstanceCall enter_initialization;
    CosimInstanceCall exit_initialization;
    const CosimStartCall *starts;
    size_t n_starts;
} CosimStart;

enum { COSIM_RESET = 0, COSIM_SETUP_EXPERIMENT = 1, COSIM_SET_START = 2, COSIM_ENTER_INITIALIZATION = 3,
       COSIM_EXIT_INITIALIZATION = 4 };

/* Reset (where asked) and initialise instances[0 .. n - 1] for a run from t0 to stop [s]. */
COSIM_API int cosim_start(const CosimStart instances[], size_t n, double t0, double stop, CosimFailure *failure);

#endif
