/* The loop FMU's plan (orchestration/plan.py) as C data: loop_plan.c, generated for each export by
 * orchestration/export_fmu/plan_source.py and compiled into the loop FMU's library, defines LOOP_PLAN;
 * loop.c reads it.  Components come in signal-flow order, events sorted by k; an empty array is NULL. */
#ifndef TCPA_LOOP_PLAN_H
#define TCPA_LOOP_PLAN_H

#include <stddef.h>

#include "cosim.h"

/* A value set on a component: start value or event.  type is 'R', 'I', 'B' or 'S'. */
typedef struct {
    char type;
    unsigned int vr;
    double real;
    int integer;                    /* Integer and Boolean */
    const char *string;
} LoopSetting;

typedef struct {
    long long k;                    /* communication point, counted from the start time */
    size_t component;
    LoopSetting value;
} LoopEvent;

/* A component FMU, extracted into resources/<folder>/. */
typedef struct {
    int fmi_version;
    const char *identifier;
    const char *token;              /* its GUID or instantiationToken */
    const char *folder;
} LoopFmu;

/* A component: its FMU (an index into the plan's fmus), its start values in the order they are set
 * and its ports (the core's calls and instance and its SetReal buffer are filled per instance). */
typedef struct {
    const char *name;
    size_t fmu;
    size_t n_start;
    const LoopSetting *start;
    CosimComponent ports;
} LoopComponent;

typedef struct {
    double step;                    /* h [s] */
    size_t n_fmus, n_components, n_slots, n_outputs, n_inputs, n_events;
    const LoopFmu *fmus;
    const LoopComponent *components;
    const size_t *output_slot;      /* output i (value reference i) */
    const size_t *input_slot;       /* input j (value reference n_outputs + j) */
    const LoopEvent *events;
} LoopPlan;

extern const LoopPlan LOOP_PLAN;

#endif
