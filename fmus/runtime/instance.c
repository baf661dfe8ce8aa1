/* The FMI-version-independent part of the native tcpa-fmi runtime (see instance.h, runtime.h).
 *
 * State machine (FMI 2.0 figures 3 and 7, FMI 3.0 figures 22 and 23):
 *   instantiated --enter initialisation--> initialization --exit initialisation-->
 *   step (CS) | event (ME) <--> continuous (ME) --terminate--> terminated; reset -> instantiated.
 * The faces check the mode of every call; nothing here aborts the importer.
 */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"

/* COLD: kept out of line, so that the callers on the hot path inline their fast checks and stay small (rarely
 * called, also optimised for size). */
#if defined(__GNUC__) || defined(__clang__)
#define COLD __attribute__((noinline, cold))
#else
#define COLD
#endif

static const char *MODE_NAMES[] = {"Instantiated", "InitializationMode", "StepMode", "EventMode",
                                   "ContinuousTimeMode", "Terminated", "Error"};

/* ---- logging ---------------------------------------------------------------------- */

/* An error enters the error state (FMI 2.0 section 2.1.5, FMI 3.0 section 4.2.4): every error status of the
 * runtime is logged here first, and its message kept for the refusals that follow. */
static void vlog(Instance *inst, TcpaStatus status, const char *category, const char *format, va_list args) {
    char message[1024];
    if (inst->quiet) return;
    if (status == TCPA_OK && !inst->logging_on) return;
    vsnprintf(message, sizeof(message), format, args);
    if (status == TCPA_ERROR && inst->mode != MODE_ERROR) {
        snprintf(inst->first_error, sizeof(inst->first_error), "%s", message);
        inst->mode = MODE_ERROR;
    }
    if (inst->logger && inst->emit) inst->emit(inst, status, category, message);
}

void tcpa_log_error(Instance *inst, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(inst, TCPA_ERROR, "logStatusError", format, args);
    va_end(args);
}

void tcpa_log_info(Instance *inst, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(inst, TCPA_OK, "logAll", format, args);
    va_end(args);
}

void tcpa_invalid_parameter(Instance *inst, const char *format, ...) {
    char text[900];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof(text), format, args);
    va_end(args);
    tcpa_log_error(inst, "%s: invalid parameter: %s", inst->name, text);
}

int tcpa_refuse(Instance *inst, const char *function) {
    if (!inst) return 0;
    if (inst->mode == MODE_ERROR)
        tcpa_log_error(inst, "%s: %s: instance is in the error state after: %s", inst->name, function,
                       inst->first_error);
    else
        tcpa_log_error(inst, "%s: %s must not be called in %s", inst->name, function, MODE_NAMES[inst->mode]);
    return 0;
}

/* An argument the importer passed as NULL: an error. */
static COLD TcpaStatus missing(Instance *inst, const char *what) {
    tcpa_log_error(inst, "%s: %s is NULL", inst->name, what);
    return TCPA_ERROR;
}

/* ---- variables ---------------------------------------------------------------------- */

static int valid_vr(Instance *inst, const char *function, uint32_t vr, TcpaType type) {
    if (vr < (uint32_t)TCPA_N_VARIABLES && TCPA_VARIABLES[vr].type == type) return 1;
    tcpa_log_error(inst, "%s: %s: no variable of this type has value reference %u", inst->name, function,
                   (unsigned)vr);
    return 0;
}

/* The continuous states (and derivatives) into their variables x.. (der(x..)), VR_FIRST_STATE on. */
static void publish(Instance *inst, const double *values, int first) {
    int i;
    for (i = 0; i < N_STATES; i++) *(double *)tcpa_field(inst, (uint32_t)(first + i)) = values[i];
}

static void publish_states(Instance *inst) {
    double x[N_STATES > 0 ? N_STATES : 1];
    if (N_STATES == 0) return;
    model_get_states(inst, x);
    publish(inst, x, VR_FIRST_STATE);
}

/* The first Real output that is not finite, logged. */
static COLD TcpaStatus not_finite_output(Instance *inst) {
    int vr;
    for (vr = 0; vr < TCPA_N_VARIABLES; vr++) {
        const double *value = (const double *)tcpa_field(inst, (uint32_t)vr);
        if (TCPA_VARIABLES[vr].type != TCPA_REAL || TCPA_VARIABLES[vr].causality != TCPA_OUTPUT || isfinite(*value))
            continue;
        tcpa_log_error(inst, "%s: output %s = %s is not finite at t = %s", inst->name, TCPA_VARIABLES[vr].name,
                       TCPA_NUMBER(*value), TCPA_NUMBER(inst->core.time));
        return TCPA_ERROR;
    }
    return TCPA_OK;
}

TCPA_HOT TcpaStatus tcpa_recompute_outputs(Instance *inst) {
    const char *const var = (const char *)&inst->core.var;
    double check = 0.0;
    size_t i;
    if (inst->mode == MODE_CONTINUOUS || (inst->is_me && inst->mode == MODE_EVENT)) {
        model_me_outputs(inst);
        publish_states(inst);
#ifdef MODEL_FEEDTHROUGH_OUTPUTS
    } else if (inst->core.outputs_stale == TCPA_INPUTS_STALE) {
        model_feedthrough_outputs(inst); /* only inputs were set: the state and the other outputs are as computed */
#endif
    } else {
        model_outputs(inst);
        publish_states(inst);
    }
    inst->core.outputs_stale = 0;
#ifdef MODEL_HAS_INSTANCE_HOOKS
    if (inst->mode == MODE_ERROR) return TCPA_ERROR; /* a call out of the instance failed (logged) */
#endif
    /* x * 0 is 0 for a finite x, NaN for an infinite or NaN one: one test for all the outputs.  The loop runs over
     * the variable table, a constant the compiler folds into the outputs' loads when it sees the table (in the
     * binaries' single translation unit). */
#if defined(__clang__)
#pragma clang loop unroll(full)
#endif
    for (i = 0; i < (size_t)TCPA_N_VARIABLES; i++)
        if (TCPA_VARIABLES[i].type == TCPA_REAL && TCPA_VARIABLES[i].causality == TCPA_OUTPUT)
            check += *(const double *)(var + TCPA_VARIABLES[i].offset) * 0.0;
    return check == 0.0 ? TCPA_OK : not_finite_output(inst);
}

static TcpaStatus refresh_outputs(Instance *inst) {
    return inst->core.outputs_stale ? tcpa_recompute_outputs(inst) : TCPA_OK;
}

static int live(Instance *inst) {
    return inst->mode == MODE_STEP || inst->mode == MODE_EVENT || inst->mode == MODE_CONTINUOUS;
}

/* Outputs readable in initialisation mode: from the values set so far, if they are valid. */
static COLD void initial_outputs(Instance *inst) {
#ifdef MODEL_HAS_INSTANCE_HOOKS
    (void)inst; /* the hooks call out of the instance: no trial run, the outputs keep their values */
}
#else
    void *saved = malloc(MODEL_STATE_SIZE ? MODEL_STATE_SIZE : 1);
    if (!saved) return;
    memcpy(saved, inst->model, MODEL_STATE_SIZE);
    inst->quiet = 1; /* problems are reported by the exit from initialisation mode */
    if (model_configure(inst) == 0) {
        model_restart(inst);
        model_outputs(inst);
        publish_states(inst);
    } else {
        memcpy(inst->model, saved, MODEL_STATE_SIZE);
    }
    inst->quiet = 0;
    free(saved);
}
#endif

/* Checks the variable a value is for before it is stored; returns 0 to refuse it. */
static int accept(Instance *inst, uint32_t vr) {
    const TcpaVariable *v = &TCPA_VARIABLES[vr];
    if (v->causality == TCPA_OUTPUT) {
        tcpa_log_error(inst, "%s: output %s cannot be set", inst->name, v->name);
        return 0;
    }
    if (live(inst) && v->causality == TCPA_PARAMETER && !v->tunable) {
        tcpa_log_error(inst, "%s: parameter %s is fixed: it cannot change after initialisation", inst->name,
                       v->name);
        return 0;
    }
    if (live(inst) && v->causality == TCPA_LOCAL) {
        tcpa_log_error(inst, "%s: local variable %s cannot be set", inst->name, v->name);
        return 0;
    }
    return 1;
}

/* Checks a stored value; returns 0 to refuse it. */
static int finite_input(Instance *inst, uint32_t vr) {
    const TcpaVariable *v = &TCPA_VARIABLES[vr];
    double value;
    if (v->type != TCPA_REAL || v->causality != TCPA_INPUT) return 1;
    value = *(double *)tcpa_field(inst, vr);
    if (isfinite(value)) return 1;
    tcpa_log_error(inst, "%s: input %s = %s is not finite", inst->name, v->name, TCPA_NUMBER(value));
    return 0;
}

/* After parameters changed in a live instance: reconfigure or restore the previous values. */
static TcpaStatus apply_parameters(Instance *inst, const Variables *before) {
    if (model_configure(inst) != 0) {
        inst->core.var = *before;
        return TCPA_ERROR;
    }
    inst->core.outputs_stale = 1;
    return TCPA_OK;
}

TcpaStatus tcpa_set(Instance *inst, const char *function, const uint32_t vr[], size_t nvr, TcpaType type,
                    const void *values, TcpaStore store) {
    Variables before;
    int parameters = 0;
    size_t i;
    if (nvr > 0 && (!vr || !values)) return missing(inst, "the value reference or value array");
    if (type == TCPA_REAL && tcpa_set_real_inputs(inst, vr, nvr, (const double *)values)) return TCPA_OK;
    before = inst->core.var;
    for (i = 0; i < nvr; i++) {
        if (!valid_vr(inst, function, vr[i], type) || !accept(inst, vr[i])) goto refuse;
        store(tcpa_field(inst, vr[i]), values, i);
        if (!finite_input(inst, vr[i])) goto refuse;
        if (TCPA_VARIABLES[vr[i]].causality == TCPA_PARAMETER) parameters = 1;
    }
    inst->core.outputs_stale = 1;
    if (live(inst) && parameters) return apply_parameters(inst, &before);
    return TCPA_OK;
refuse:
    inst->core.var = before;
    return TCPA_ERROR;
}

TcpaStatus tcpa_get(Instance *inst, const char *function, const uint32_t vr[], size_t nvr, TcpaType type,
                    void *values, TcpaLoad load) {
    TcpaStatus status = TCPA_OK;
    size_t i;
    if (nvr > 0 && (!vr || !values)) return missing(inst, "the value reference or value array");
    if (inst->mode == MODE_INITIALIZATION) initial_outputs(inst);
    else if (inst->mode != MODE_ERROR) status = refresh_outputs(inst); /* the error state: values as they are */
    if (type == TCPA_REAL) { /* the call of every co-simulation step: copied here, not through load */
        double *out = (double *)values;
        for (i = 0; i < nvr; i++) {
            if (!valid_vr(inst, function, vr[i], type)) return TCPA_ERROR;
            out[i] = *(const double *)tcpa_field(inst, vr[i]);
        }
        return status;
    }
    for (i = 0; i < nvr; i++) {
        if (!valid_vr(inst, function, vr[i], type)) return TCPA_ERROR;
        load(values, i, tcpa_field(inst, vr[i]));
    }
    return status;
}

void tcpa_store_string(void *field, const char *text) {
    snprintf((char *)field, TCPA_STRING_SIZE, "%s", text ? text : "");
}

/* ---- life cycle ------------------------------------------------------------------- */

void tcpa_reset(Instance *inst) {
    memset(&inst->core, 0, sizeof(inst->core));
    memset(inst->model, 0, MODEL_STATE_SIZE);
    tcpa_set_start_values(&inst->core.var);
    inst->core.next_event = INFINITY;
    inst->core.outputs_stale = 1;
    inst->mode = MODE_INSTANTIATED;
    inst->first_error[0] = '\0';
}

Instance *tcpa_instantiate(const char *name, int is_me, int logging_on, void *logger, void *env,
                           void (*emit)(Instance *, int, const char *, const char *)) {
    Instance *inst = (Instance *)calloc(1, sizeof(Instance));
    if (!inst) return NULL;
    inst->model = calloc(1, MODEL_STATE_SIZE ? MODEL_STATE_SIZE : 1);
    inst->name = (char *)malloc(strlen(name) + 1);
    if (!inst->model || !inst->name) {
        free(inst->model);
        free(inst->name);
        free(inst);
        return NULL;
    }
    strcpy(inst->name, name);
    inst->is_me = is_me;
    inst->logging_on = logging_on;
    inst->logger = logger;
    inst->env = env;
    inst->emit = emit;
    tcpa_reset(inst);
    return inst;
}

void tcpa_free_instance(Instance *inst) {
    if (!inst) return;
#ifdef MODEL_HAS_INSTANCE_HOOKS
    model_free(inst);
#endif
    free(inst->model);
    free(inst->name);
    free(inst);
}

TcpaStatus tcpa_set_start_time(Instance *inst, double start_time) {
    if (!isfinite(start_time)) {
        tcpa_log_error(inst, "%s: start time %s is not finite", inst->name, TCPA_NUMBER(start_time));
        return TCPA_ERROR;
    }
    inst->core.time = start_time;
    return TCPA_OK;
}

TcpaStatus tcpa_exit_initialization(Instance *inst) {
    if (model_configure(inst) != 0) return TCPA_ERROR; /* the error state: the importer resets */
    tcpa_clock_start(&inst->core.samples, inst->core.time);
    model_restart(inst);
    model_outputs(inst);
    publish_states(inst);
    inst->core.outputs_stale = 0;
    inst->core.next_event = inst->core.time; /* ME: the initial event samples the discrete blocks */
    inst->mode = inst->is_me ? MODE_EVENT : MODE_STEP;
    return TCPA_OK;
}

/* ---- co-simulation ---------------------------------------------------------------- */

/* The refusals of a step, out of line: the step's fast path keeps no buffers for their messages. */
static COLD TcpaStatus refuse_step(Instance *inst, const char *function, double t, double h) {
    if (inst->is_me) tcpa_log_error(inst, "%s: %s on a model-exchange instance", inst->name, function);
    else
        tcpa_log_error(inst, "%s: %s: communication step %s at t = %s must be finite and > 0", inst->name, function,
                       TCPA_NUMBER(h), TCPA_NUMBER(t));
    return TCPA_ERROR;
}

static COLD TcpaStatus refuse_samples(Instance *inst, double h, double ts) {
    tcpa_log_error(inst, "%s: communication step h = %s is not a multiple of the sample period Ts = %s", inst->name,
                   TCPA_NUMBER(h), TCPA_NUMBER(ts));
    return TCPA_ERROR;
}

TCPA_HOT TcpaStatus tcpa_do_step(Instance *inst, const char *function, double t, double h) {
    const double ts = model_sample_period(inst);
    TcpaStatus status;
    /* h > 0 and finite: two comparisons, NaN fails both */
    if (inst->is_me || !(h > 0.0 && h <= DBL_MAX) || !isfinite(t)) return refuse_step(inst, function, t, h);
    status = inst->core.outputs_stale ? refresh_outputs(inst) : TCPA_OK; /* the test inline, the refresh a call */
    if (status != TCPA_OK) return status;
    if (ts > 0.0) { /* a discrete block: k samples of Ts with the inputs held, as k time events in ME */
        double samples, k;
        if (h == inst->step_h && ts == inst->step_ts) {
            samples = inst->step_samples; /* the step of the last call, accepted then */
        } else {
            samples = nearbyint(h / ts);
            if (!(samples >= 1.0 && fabs(h / ts - samples) <= 1e-9)) return refuse_samples(inst, h, ts);
            inst->step_h = h;
            inst->step_ts = ts;
            inst->step_samples = samples;
        }
        for (k = 0.0; k < samples; k += 1.0) {
            if (k > 0.0) model_outputs(inst);
            if (model_advance(inst, t + k * ts, ts) != 0) return TCPA_ERROR;
        }
    } else if (model_advance(inst, t, h) != 0) {
        return TCPA_ERROR;
    }
    inst->core.time = t + h;
    inst->core.outputs_stale = 1;
    return TCPA_OK;
}

/* ---- model exchange --------------------------------------------------------------- */

TcpaStatus tcpa_update_discrete_states(Instance *inst, int *states_changed, int *next_defined, double *next_time) {
    const double t = inst->core.time;
    *states_changed = 0;
    /* a time event is due when t reaches it up to rounding of the importer's time arithmetic */
    if (tcpa_time_reached(t, inst->core.next_event) || N_EVENT_INDICATORS > 0) {
        double before[N_STATES > 0 ? N_STATES : 1], after[N_STATES > 0 ? N_STATES : 1];
        int i;
        if (N_STATES > 0) model_get_states(inst, before);
        inst->core.next_event = model_event(inst);
        if (N_STATES > 0) {
            model_get_states(inst, after);
            for (i = 0; i < N_STATES; i++)
                if (after[i] != before[i]) *states_changed = 1;
        }
    }
    inst->core.outputs_stale = 1;
    *next_defined = isfinite(inst->core.next_event) ? 1 : 0;
    *next_time = isfinite(inst->core.next_event) ? inst->core.next_event : 0.0;
    return refresh_outputs(inst);
}

TcpaStatus tcpa_set_time(Instance *inst, const char *function, double time) {
    if (!isfinite(time)) {
        tcpa_log_error(inst, "%s: %s: time %s is not finite", inst->name, function, TCPA_NUMBER(time));
        return TCPA_ERROR;
    }
    inst->core.time = time;
    inst->core.outputs_stale = 1;
    return TCPA_OK;
}

TcpaStatus tcpa_set_states(Instance *inst, const char *function, const double x[], size_t nx) {
    size_t i;
    if (nx != (size_t)N_STATES || (nx > 0 && !x)) {
        tcpa_log_error(inst, "%s: %s: %u states given, the model has %d", inst->name, function, (unsigned)nx,
                       N_STATES);
        return TCPA_ERROR;
    }
    for (i = 0; i < nx; i++) {
        if (!isfinite(x[i])) {
            tcpa_log_error(inst, "%s: continuous state %u = %s is not finite", inst->name, (unsigned)i,
                           TCPA_NUMBER(x[i]));
            return TCPA_ERROR;
        }
    }
    if (nx > 0) model_set_states(inst, x);
    publish_states(inst);
    inst->core.outputs_stale = 1;
    return TCPA_OK;
}

TcpaStatus tcpa_get_states(Instance *inst, const char *function, double x[], size_t nx) {
    if (nx != (size_t)N_STATES || (nx > 0 && !x)) {
        tcpa_log_error(inst, "%s: %s: %u states asked for, the model has %d", inst->name, function, (unsigned)nx,
                       N_STATES);
        return TCPA_ERROR;
    }
    if (nx > 0) model_get_states(inst, x);
    return TCPA_OK;
}

TcpaStatus tcpa_get_nominals(Instance *inst, double x_nominal[], size_t nx) {
    size_t i;
    (void)inst;
    if (nx != (size_t)N_STATES || (nx > 0 && !x_nominal)) return TCPA_ERROR;
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return TCPA_OK;
}

TcpaStatus tcpa_get_derivatives(Instance *inst, const char *function, double dx[], size_t nx) {
    size_t i;
    if (nx != (size_t)N_STATES || (nx > 0 && !dx)) {
        tcpa_log_error(inst, "%s: %s: %u derivatives asked for, the model has %d", inst->name, function,
                       (unsigned)nx, N_STATES);
        return TCPA_ERROR;
    }
    if (nx == 0) return TCPA_OK;
    model_derivatives(inst, dx);
    publish(inst, dx, VR_FIRST_STATE + N_STATES);
    for (i = 0; i < nx; i++) {
        if (!isfinite(dx[i])) {
            tcpa_log_error(inst, "%s: derivative %u = %s is not finite at t = %s", inst->name, (unsigned)i,
                           TCPA_NUMBER(dx[i]), TCPA_NUMBER(inst->core.time));
            return TCPA_ERROR;
        }
    }
    return TCPA_OK;
}

TcpaStatus tcpa_get_event_indicators(Instance *inst, const char *function, double z[], size_t nz) {
    if (nz != (size_t)N_EVENT_INDICATORS || (nz > 0 && !z)) {
        tcpa_log_error(inst, "%s: %s: %u indicators asked for, the model has %d", inst->name, function,
                       (unsigned)nz, N_EVENT_INDICATORS);
        return TCPA_ERROR;
    }
    if (nz > 0) model_event_indicators(inst, z);
    return TCPA_OK;
}

/* ---- FMU state -------------------------------------------------------------------- */

typedef struct {
    TcpaMode mode;
    TcpaCore core;
    /* followed by MODEL_STATE_SIZE bytes of model state */
} Snapshot;

size_t tcpa_fmu_state_size(void) { return sizeof(Snapshot) + MODEL_STATE_SIZE; }

#ifdef MODEL_HAS_INSTANCE_HOOKS
/* The model's data outside the instance cannot be copied as bytes (canGetAndSetFMUstate=false). */
#define REFUSE_FMU_STATE(inst)                                                                        \
    do {                                                                                              \
        tcpa_log_error((inst), "%s: the FMU state is not supported (canGetAndSetFMUstate=false)",     \
                       (inst)->name);                                                                 \
        return TCPA_ERROR;                                                                            \
    } while (0)
#else
#define REFUSE_FMU_STATE(inst) (void)(inst)
#endif

TcpaStatus tcpa_get_fmu_state(Instance *inst, void **state) {
    Snapshot *snap;
    REFUSE_FMU_STATE(inst);
    if (!state) return missing(inst, "the FMU state pointer");
    snap = (Snapshot *)(*state ? *state : malloc(tcpa_fmu_state_size()));
    if (!snap) return missing(inst, "the memory for an FMU state");
    snap->mode = inst->mode;
    snap->core = inst->core;
    memcpy(snap + 1, inst->model, MODEL_STATE_SIZE);
    *state = snap;
    return TCPA_OK;
}

TcpaStatus tcpa_set_fmu_state(Instance *inst, const void *state) {
    const Snapshot *snap = (const Snapshot *)state;
    REFUSE_FMU_STATE(inst);
    if (!snap) return missing(inst, "the FMU state");
    inst->mode = snap->mode;
    inst->core = snap->core;
    memcpy(inst->model, snap + 1, MODEL_STATE_SIZE);
    return TCPA_OK;
}

void tcpa_free_fmu_state(void **state) {
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
}

TcpaStatus tcpa_serialize_fmu_state(const void *state, unsigned char bytes[], size_t size) {
    if (!state || !bytes || size < tcpa_fmu_state_size()) return TCPA_ERROR;
    memcpy(bytes, state, tcpa_fmu_state_size());
    return TCPA_OK;
}

TcpaStatus tcpa_deserialize_fmu_state(Instance *inst, const unsigned char bytes[], size_t size, void **state) {
    REFUSE_FMU_STATE(inst);
    if (!bytes || !state || size != tcpa_fmu_state_size()) {
        tcpa_log_error(inst, "%s: serialized FMU state has %u bytes, expected %u", inst->name, (unsigned)size,
                       (unsigned)tcpa_fmu_state_size());
        return TCPA_ERROR;
    }
    *state = malloc(size);
    if (!*state) return TCPA_ERROR;
    memcpy(*state, bytes, size);
    return TCPA_OK;
}
