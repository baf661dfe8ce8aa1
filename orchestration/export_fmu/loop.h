/* The loop FMU: one case of a tcpa-fmi scenario as a single co-simulation FMU.
 *
 * loop.c is the version-independent part: it reads resources/loop.cfg (written by
 * orchestration/export_fmu/config.py), loads the component FMUs extracted under resources/
 * with dlopen / LoadLibrary, instantiates them (FMI 2.0 or FMI 3.0 co-simulation) and runs the
 * scenario's Gauss-Seidel communication step (orchestration/master.py) on them.
 * loop_fmi2.c and loop_fmi3.c are its FMI 2.0 and FMI 3.0 faces, in the way fmus/runtime/
 * splits instance.c from fmi2_runtime.c and fmi3_runtime.c: each checks the mode a call is
 * allowed in, converts its API's types and names its function in the messages.
 *
 * One communication point k (t_k = t0 + k h, from k, never accumulated), as the master does it:
 *
 *   1. the scenario's events due at k: their values set on the components;
 *   2. GetReal of every component's outputs that depend on its state only;
 *   3. per component in signal-flow order: SetReal of its inputs (from the slots of the outputs
 *      feeding them or of the loop's inputs), then GetReal of its feedthrough outputs;
 *
 * and a step of the loop FMU from t_k by m h runs m times: DoStep(t_k, h) of every component in
 * order, k += 1, point k.  The loop's outputs are slots filled in 2 and 3.  Setting a loop input
 * marks the point stale: 3 runs again before the outputs are read or the components step.
 *
 * Plain C99, no globals: everything lives in the Loop.  Every failing call logs a message naming
 * the component, the call, the time and the status, and returns an error status.
 */
#ifndef TCPA_LOOP_H
#define TCPA_LOOP_H

#include <stddef.h>

/* The same numbers as fmi2Status and fmi3Status. */
typedef enum { LOOP_OK = 0, LOOP_WARNING = 1, LOOP_DISCARD = 2, LOOP_ERROR = 3, LOOP_FATAL = 4 } LoopStatus;

typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_TERMINATED, MODE_ERROR } LoopMode;

#define MASK_ANY 0x1F
#define M(mode) (1 << (mode))

/* A value set on a component: start value or event.  type is 'R', 'I', 'B' or 'S'. */
typedef struct {
    char type;
    unsigned int vr;
    double real;
    int integer;            /* Integer and Boolean */
    char *string;
} Setting;

typedef struct {
    long long k;            /* communication point, counted from the start time */
    size_t component;
    Setting value;
} Event;

typedef struct Loop Loop;

/* A component FMU: its library and functions (defined in loop.c). */
typedef struct Fmu Fmu;

typedef struct {
    Loop *loop;
    char *name;
    Fmu *fmu;
    void *instance;
    void *callbacks;        /* FMI 2.0: its fmi2CallbackFunctions (componentEnvironment = this component) */
    int initialized;        /* entered initialisation mode: must be terminated */
    size_t n_start;
    Setting *start;
    size_t n_state, n_in, n_ft;
    unsigned int *state_vr, *in_vr, *ft_vr;
    size_t *state_slot, *in_slot, *ft_slot;
    double *state_val, *in_val, *ft_val;
} Component;

struct Loop {
    char *name;
    int logging_on;
    LoopMode mode;
    void *logger;           /* the importer's fmi2CallbackLogger or fmi3LogMessageCallback */
    void *env;
    void (*emit)(Loop *loop, int status, const char *category, const char *message);
    char *resources;        /* native path of resources/, with a trailing separator */
    char *token;
    double h;               /* the scenario's communication step [s] */
    double t0;              /* start time [s] */
    double stop;            /* stop time [s], if stop_defined */
    int stop_defined;
    long long k;            /* current communication point */
    int stale;              /* a loop input changed since point k was evaluated */
    size_t n_fmus, n_components, n_slots, n_outputs, n_inputs, n_events, next_event;
    Fmu *fmus;
    Component *components;  /* in signal-flow order */
    double *slots;
    size_t *output_slot;    /* output i (value reference i) */
    size_t *input_slot;     /* input j (value reference n_outputs + j) */
    double *input_start;
    Event *events;          /* sorted by k */
};

/* 1 if loop is in one of modes (a mask of M(MODE_...)); else logs and returns 0 (also for NULL). */
int loop_allowed(Loop *loop, const char *function, int modes);
void loop_log_error(Loop *loop, const char *format, ...);
void loop_log_info(Loop *loop, const char *format, ...);

/* Read resources/loop.cfg under resources (a native path), check token, load and instantiate the
 * components; NULL (after logging through emit) on failure. */
Loop *loop_instantiate(const char *name, const char *token, const char *resources, int fmi_version,
                       int logging_on, void *logger, void *env,
                       void (*emit)(Loop *, int, const char *, const char *));
void loop_free(Loop *loop);
LoopStatus loop_reset(Loop *loop);
void loop_setup(Loop *loop, double t0, int stop_defined, double stop);
/* Components: (FMI 2.0 setup experiment,) start values, enter initialisation mode. */
LoopStatus loop_enter_initialization(Loop *loop);
/* Components: exit initialisation mode; then point 0. */
LoopStatus loop_exit_initialization(Loop *loop);
LoopStatus loop_terminate(Loop *loop);

LoopStatus loop_set_real(Loop *loop, const char *function, const unsigned int vr[], size_t nvr, const double value[]);
LoopStatus loop_get_real(Loop *loop, const char *function, const unsigned int vr[], size_t nvr, double value[]);
/* Advance from t by H, a whole number of scenario steps h. */
LoopStatus loop_do_step(Loop *loop, const char *function, double t, double H);
/* Time of the current communication point [s]. */
double loop_time(const Loop *loop);

#endif
