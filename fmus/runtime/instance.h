/* The part of the runtime that does not depend on the FMI version: instance life cycle, state
 * machine, variable access by value reference, CS stepping, ME states/derivatives/events and the
 * FMU state.  fmi2_runtime.c and fmi3_runtime.c are the two faces of it: each checks the mode a
 * call is allowed in (tcpa_allowed), converts its API's types and statuses, and names its function
 * in the messages; the logic and the message texts are here, once.
 */
#ifndef TCPA_INSTANCE_H
#define TCPA_INSTANCE_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "runtime.h"

/* The same numbers as fmi2Status and fmi3Status. */
typedef enum { TCPA_OK = 0, TCPA_WARNING = 1, TCPA_DISCARD = 2, TCPA_ERROR = 3 } TcpaStatus;

#define MODE_MASK(mode) (1 << (mode))
#define ANY_MODE 0x7F                                       /* the seven modes of TcpaMode */
#define SET_MODES (MODE_MASK(MODE_INSTANTIATED) | MODE_MASK(MODE_INITIALIZATION) | MODE_MASK(MODE_STEP) | \
                   MODE_MASK(MODE_EVENT) | MODE_MASK(MODE_CONTINUOUS))
/* ME derivatives and event indicators: from initialisation on (getters, so in the error state too) */
#define DERIVATIVE_MODES (MODE_MASK(MODE_INITIALIZATION) | MODE_MASK(MODE_EVENT) | MODE_MASK(MODE_CONTINUOUS) | \
                          MODE_MASK(MODE_TERMINATED) | MODE_MASK(MODE_ERROR))

/* 1 if inst is in one of modes (a mask of MODE_MASK(MODE_...)); otherwise logs
 * "<name>: <function> must not be called in <mode>" (in the error state: "<name>: <function>: instance is in
 * the error state after: <first error>") and returns 0 (also for inst == NULL): tcpa_refuse does that.
 *
 * The error state: any error logged (tcpa_log_error, tcpa_invalid_parameter), hence any fmi2Error or
 * fmi3Error returned, enters MODE_ERROR.  There only what the standard allows is allowed: free, reset,
 * get/set/free/serialize/deserialize an FMU state (a state saved before the error restores its mode),
 * debug logging and the getters (values for debugging only). */
int tcpa_refuse(Instance *inst, const char *function);
static inline int tcpa_allowed(Instance *inst, const char *function, int modes) {
    if (inst && (modes & MODE_MASK(inst->mode))) return 1; /* the fast path of every call */
    return tcpa_refuse(inst, function);
}

/* ---- life cycle ------------------------------------------------------------------- */

/* A new instance in mode Instantiated with the start values, or NULL if out of memory.
 * logger/env are the importer's callback and environment, emit the face's function calling it. */
Instance *tcpa_instantiate(const char *name, int is_me, int logging_on, void *logger, void *env,
                           void (*emit)(Instance *, int, const char *, const char *));
void tcpa_free_instance(Instance *inst);
/* Back to Instantiated with the start values (fmi2Reset, fmi3Reset). */
void tcpa_reset(Instance *inst);
TcpaStatus tcpa_set_start_time(Instance *inst, double start_time);
/* Configure, restart, compute the outputs; step mode (CS) or event mode (ME).  Invalid parameters are an
 * error (the error state). */
TcpaStatus tcpa_exit_initialization(Instance *inst);

/* ---- variables ---------------------------------------------------------------------- */

/* Copy values[i] of the API's array into a Variables field, and back. */
typedef void (*TcpaStore)(void *field, const void *values, size_t i);
typedef void (*TcpaLoad)(void *values, size_t i, const void *field);

/* Set nvr variables of one type: all or none (a refused value restores every value of the call);
 * parameters set in a live instance are applied (reconfigured) or refused as a whole. */
TcpaStatus tcpa_set(Instance *inst, const char *function, const uint32_t vr[], size_t nvr, TcpaType type,
                    const void *values, TcpaStore store);
/* Get nvr variables of one type, outputs computed first (in initialisation mode from the values set so far). */
TcpaStatus tcpa_get(Instance *inst, const char *function, const uint32_t vr[], size_t nvr, TcpaType type,
                    void *values, TcpaLoad load);
/* The outputs (and local variables) from the state and the inputs, when a call set an input, a parameter, the
 * time or the state since they were last computed (inst->core.outputs_stale), then checked finite: an error
 * (logged) if one is not. */
TcpaStatus tcpa_recompute_outputs(Instance *inst);

/* inst->core.outputs_stale after Real inputs were set: a model with model_feedthrough_outputs (runtime.h) then has
 * only its outputs that depend on inputs to recompute (TCPA_INPUTS_STALE), unless more was stale already. */
#define TCPA_INPUTS_STALE 2
#ifdef MODEL_FEEDTHROUGH_OUTPUTS
#define TCPA_STALE_AFTER_INPUTS(stale) ((stale) ? (stale) : TCPA_INPUTS_STALE)
#else
#define TCPA_STALE_AFTER_INPUTS(stale) 1
#endif

/* The fast paths of the calls of every co-simulation step, inlined into the faces: nothing to refuse and nothing
 * to log, else they return 0 having stored nothing (a set) and the face takes its general path (tcpa_set,
 * tcpa_get), which logs what it refuses.  Real inputs and finite values: stored, the outputs stale; Real
 * variables: copied into values[] (the outputs computed first by the caller). */
static inline void *tcpa_field(Instance *inst, uint32_t vr) {
    return (char *)&inst->core.var + TCPA_VARIABLES[vr].offset;
}

static inline int tcpa_set_real_inputs(Instance *inst, const uint32_t vr[], size_t nvr, const double values[]) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (uint32_t)TCPA_N_VARIABLES || TCPA_VARIABLES[vr[i]].type != TCPA_REAL ||
            TCPA_VARIABLES[vr[i]].causality != TCPA_INPUT || !isfinite(values[i]))
            return 0;
    }
    for (i = 0; i < nvr; i++) *(double *)tcpa_field(inst, vr[i]) = values[i];
    inst->core.outputs_stale = TCPA_STALE_AFTER_INPUTS(inst->core.outputs_stale);
    return 1;
}

static inline int tcpa_get_reals(Instance *inst, const uint32_t vr[], size_t nvr, double values[]) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (uint32_t)TCPA_N_VARIABLES || TCPA_VARIABLES[vr[i]].type != TCPA_REAL) return 0;
        values[i] = *(const double *)tcpa_field(inst, vr[i]);
    }
    return 1;
}

/* A String field <- text (truncated to TCPA_STRING_SIZE - 1 bytes; NULL stores ""). */
void tcpa_store_string(void *field, const char *text);

/* ---- co-simulation ---------------------------------------------------------------- */

/* Advance from t by h > 0 with the inputs held: a discrete block (model_sample_period Ts > 0) runs
 * k = h/Ts samples (h/Ts within 1e-9 of an integer k >= 1, another h is an error), a continuous model one
 * model_advance over h. */
TcpaStatus tcpa_do_step(Instance *inst, const char *function, double t, double h);

/* ---- model exchange --------------------------------------------------------------- */

/* The event iteration at inst->core.time: time event (when due) or state event (models with event
 * indicators) through model_event; *states_changed if the continuous states jumped; the next time
 * event in *next_time if *next_defined.  Outputs are recomputed. */
TcpaStatus tcpa_update_discrete_states(Instance *inst, int *states_changed, int *next_defined, double *next_time);
TcpaStatus tcpa_set_time(Instance *inst, const char *function, double time);
TcpaStatus tcpa_set_states(Instance *inst, const char *function, const double x[], size_t nx);
TcpaStatus tcpa_get_states(Instance *inst, const char *function, double x[], size_t nx);
TcpaStatus tcpa_get_nominals(Instance *inst, double x_nominal[], size_t nx);
TcpaStatus tcpa_get_derivatives(Instance *inst, const char *function, double dx[], size_t nx);
TcpaStatus tcpa_get_event_indicators(Instance *inst, const char *function, double z[], size_t nz);

/* ---- FMU state (plain bytes: mode, core and model state) --------------------------- */

size_t tcpa_fmu_state_size(void);
/* Into *state (allocated if *state is NULL, else overwritten). */
TcpaStatus tcpa_get_fmu_state(Instance *inst, void **state);
TcpaStatus tcpa_set_fmu_state(Instance *inst, const void *state);
void tcpa_free_fmu_state(void **state);
TcpaStatus tcpa_serialize_fmu_state(const void *state, unsigned char bytes[], size_t size);
TcpaStatus tcpa_deserialize_fmu_state(Instance *inst, const unsigned char bytes[], size_t size, void **state);

#endif
