/* A closed loop of source FMUs linked into this one program through their prefixed FMI 2.0 functions.
 *
 * Each FMU's sources/ is compiled with -DFMI2_FUNCTION_PREFIX=<Name>_ and linked with this file, which is
 * compiled with -DLINKED_FMUS='X(Name1) X(Name2) ...' naming them: it calls <Name>_fmi2Instantiate, ...
 * directly, no dlopen.  It runs one communication step after the other as the master's C loop does
 * (orchestration/core/cosim.h: at point k the state-only outputs, then per component in signal-flow order
 * its inputs and its feedthrough outputs, the recorded values, then DoStep(t0 + k h, h) of every component),
 * and prints the recorded values of every point, one line per point, "%.17g" separated by spaces.
 *
 *   linked_loop PLAN
 *
 * PLAN is the case's plan (orchestration/plan.py) as lines of words:
 *   time T0 H N                        start time [s], step [s], number of steps
 *   slots N                            number of value slots
 *   component NAME FMU GUID            a component (FMU: one of LINKED_FMUS), in signal-flow order; the lines
 *     start R|I|B|S VR VALUE           below belong to the last component (a String VALUE is the rest of
 *     state VR SLOT                    the line); start values are set before initialisation
 *     input VR SLOT
 *     feedthrough VR SLOT
 *   event K COMPONENT R|I|B|S VR VALUE a value set before point K on the component of that index
 *   record SLOT                        a recorded value (a column of the output)
 *
 * Exit status 0 on success, 1 if an FMI call returns more than fmi2Warning, 2 for a bad plan.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi2_logger.h"

#ifndef LINKED_FMUS
#error "compile with -DLINKED_FMUS='X(Name1) X(Name2) ...'"
#endif

#define MAX_COMPONENTS 8
#define MAX_PORTS 32
#define MAX_SETTINGS 64
#define MAX_SLOTS 256
#define MAX_EVENTS 64
#define MAX_LINE 1024

/* The FMI functions of one linked FMU. */
typedef struct {
    const char *name;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization;
    fmi2ExitInitializationModeTYPE *exit_initialization;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2SetStringTYPE *set_string;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
} Fmu;

#define X(P)                                                                                                 \
    extern fmi2InstantiateTYPE P##_fmi2Instantiate;                                                          \
    extern fmi2SetupExperimentTYPE P##_fmi2SetupExperiment;                                                  \
    extern fmi2EnterInitializationModeTYPE P##_fmi2EnterInitializationMode;                                  \
    extern fmi2ExitInitializationModeTYPE P##_fmi2ExitInitializationMode;                                    \
    extern fmi2SetRealTYPE P##_fmi2SetReal;                                                                  \
    extern fmi2SetIntegerTYPE P##_fmi2SetInteger;                                                            \
    extern fmi2SetBooleanTYPE P##_fmi2SetBoolean;                                                            \
    extern fmi2SetStringTYPE P##_fmi2SetString;                                                              \
    extern fmi2GetRealTYPE P##_fmi2GetReal;                                                                  \
    extern fmi2DoStepTYPE P##_fmi2DoStep;                                                                    \
    extern fmi2TerminateTYPE P##_fmi2Terminate;                                                              \
    extern fmi2FreeInstanceTYPE P##_fmi2FreeInstance;
LINKED_FMUS
#undef X

#define X(P)                                                                                                 \
    {#P, P##_fmi2Instantiate, P##_fmi2SetupExperiment, P##_fmi2EnterInitializationMode,                      \
     P##_fmi2ExitInitializationMode, P##_fmi2SetReal, P##_fmi2SetInteger, P##_fmi2SetBoolean, P##_fmi2SetString, \
     P##_fmi2GetReal, P##_fmi2DoStep, P##_fmi2Terminate, P##_fmi2FreeInstance},
static const Fmu FMUS[] = {LINKED_FMUS};
#undef X

typedef struct {
    fmi2ValueReference vr;
    size_t slot;
} Port;

typedef struct {
    char type;                  /* R, I, B or S */
    fmi2ValueReference vr;
    double real;
    int integer;
    char string[MAX_LINE];
} Setting;

typedef struct {
    char name[64];
    const Fmu *fmu;
    fmi2Component instance;
    size_t n_starts, n_state, n_inputs, n_feedthrough;
    Setting starts[MAX_SETTINGS];
    Port state[MAX_PORTS], inputs[MAX_PORTS], feedthrough[MAX_PORTS];
} Component;

typedef struct {
    long long k;
    size_t component;
    Setting setting;
} Event;

static void check(fmi2Status status, const Component *c, const char *call) {
    if (status > fmi2Warning) {
        fprintf(stderr, "linked_loop: %s %s returned status %d\n", c->name, call, (int)status);
        exit(1);
    }
}

#if defined(__GNUC__)
__attribute__((noreturn))
#endif
static void bad_plan(const char *line, const char *why) {
    fprintf(stderr, "linked_loop: bad plan line '%s': %s\n", line, why);
    exit(2);
}

/* "TYPE VR VALUE" into s; returns 0 on success. */
static int parse_setting(const char *text, Setting *s) {
    int used = 0;
    unsigned long vr;
    if (sscanf(text, " %c %lu %n", &s->type, &vr, &used) != 2 || used == 0) return -1;
    s->vr = (fmi2ValueReference)vr;
    text += used;
    switch (s->type) {
    case 'R': return sscanf(text, "%lf", &s->real) == 1 ? 0 : -1;
    case 'I':
    case 'B': return sscanf(text, "%d", &s->integer) == 1 ? 0 : -1;
    case 'S':
        snprintf(s->string, sizeof(s->string), "%s", text);
        return 0;
    default: return -1;
    }
}

static void apply(const Component *c, const Setting *s) {
    fmi2Integer integer = s->integer;
    fmi2Boolean boolean = s->integer ? fmi2True : fmi2False;
    fmi2String string = s->string;
    switch (s->type) {
    case 'R': check(c->fmu->set_real(c->instance, &s->vr, 1, &s->real), c, "fmi2SetReal"); break;
    case 'I': check(c->fmu->set_integer(c->instance, &s->vr, 1, &integer), c, "fmi2SetInteger"); break;
    case 'B': check(c->fmu->set_boolean(c->instance, &s->vr, 1, &boolean), c, "fmi2SetBoolean"); break;
    default: check(c->fmu->set_string(c->instance, &s->vr, 1, &string), c, "fmi2SetString"); break;
    }
}

static const Fmu *find_fmu(const char *name) {
    size_t i;
    for (i = 0; i < sizeof(FMUS) / sizeof(FMUS[0]); i++)
        if (strcmp(FMUS[i].name, name) == 0) return &FMUS[i];
    return NULL;
}

static void get_outputs(const Component *c, const Port *ports, size_t n, double *slots) {
    size_t i;
    for (i = 0; i < n; i++) check(c->fmu->get_real(c->instance, &ports[i].vr, 1, &slots[ports[i].slot]), c,
                                  "fmi2GetReal");
}

int main(int argc, char **argv) {
    static Component components[MAX_COMPONENTS];
    static Event events[MAX_EVENTS];
    static char line[MAX_LINE], guids[MAX_COMPONENTS][128];
    double slots[MAX_SLOTS] = {0}, t0 = 0.0, h = 0.0;
    size_t n_components = 0, n_events = 0, n_record = 0, n_slots = 0, record[MAX_SLOTS], i, j, e = 0;
    long long k, n_steps = -1;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    FILE *f;

    if (argc != 2) {
        fprintf(stderr, "usage: %s PLAN\n", argv[0]);
        return 2;
    }
    f = fopen(argv[1], "r");
    if (!f) {
        fprintf(stderr, "linked_loop: cannot open %s\n", argv[1]);
        return 2;
    }
    while (fgets(line, sizeof(line), f)) {
        char word[32], fmu[64];
        unsigned long vr, slot, index;
        int used = 0;
        Component *c = n_components ? &components[n_components - 1] : NULL;
        line[strcspn(line, "\r\n")] = '\0';
        if (sscanf(line, "%31s %n", word, &used) != 1) continue;
        if (strcmp(word, "time") == 0) {
            if (sscanf(line + used, "%lf %lf %lld", &t0, &h, &n_steps) != 3 || !(h > 0.0) || n_steps < 0)
                bad_plan(line, "expected time T0 H N");
        } else if (strcmp(word, "slots") == 0) {
            if (sscanf(line + used, "%zu", &n_slots) != 1 || n_slots > MAX_SLOTS) bad_plan(line, "too many slots");
        } else if (strcmp(word, "component") == 0) {
            if (n_components == MAX_COMPONENTS) bad_plan(line, "too many components");
            c = &components[n_components];
            if (sscanf(line + used, "%63s %63s %127s", c->name, fmu, guids[n_components]) != 3)
                bad_plan(line, "expected component NAME FMU GUID");
            if (!(c->fmu = find_fmu(fmu))) bad_plan(line, "FMU not linked into this program (LINKED_FMUS)");
            n_components++;
        } else if (strcmp(word, "start") == 0) {
            if (!c || c->n_starts == MAX_SETTINGS || parse_setting(line + used, &c->starts[c->n_starts]) != 0)
                bad_plan(line, "expected start TYPE VR VALUE after a component");
            c->n_starts++;
        } else if (strcmp(word, "state") == 0 || strcmp(word, "input") == 0 || strcmp(word, "feedthrough") == 0) {
            Port *ports;
            size_t *n;
            if (!c) bad_plan(line, "a port before the first component");
            ports = word[0] == 's' ? c->state : word[0] == 'i' ? c->inputs : c->feedthrough;
            n = word[0] == 's' ? &c->n_state : word[0] == 'i' ? &c->n_inputs : &c->n_feedthrough;
            if (*n == MAX_PORTS || sscanf(line + used, "%lu %lu", &vr, &slot) != 2 || slot >= n_slots)
                bad_plan(line, "expected VR SLOT (a slot below the slots line's number) after a component");
            ports[*n].vr = (fmi2ValueReference)vr;
            ports[*n].slot = slot;
            (*n)++;
        } else if (strcmp(word, "event") == 0) {
            int more = 0;
            if (n_events == MAX_EVENTS || sscanf(line + used, "%lld %lu %n", &events[n_events].k, &index, &more) != 2
                || index >= n_components || parse_setting(line + used + more, &events[n_events].setting) != 0)
                bad_plan(line, "expected event K COMPONENT TYPE VR VALUE, events in order of K");
            events[n_events++].component = index;
        } else if (strcmp(word, "record") == 0) {
            if (sscanf(line + used, "%lu", &slot) != 1 || slot >= n_slots) bad_plan(line, "expected record SLOT");
            record[n_record++] = slot;
        } else {
            bad_plan(line, "unknown keyword");
        }
    }
    fclose(f);
    if (n_steps < 0 || n_components == 0) bad_plan("", "no time line or no component");

    for (i = 0; i < n_components; i++) {
        Component *c = &components[i];
        c->instance = c->fmu->instantiate(c->name, fmi2CoSimulation, guids[i], "", &callbacks, fmi2False, fmi2False);
        if (!c->instance) {
            fprintf(stderr, "linked_loop: %s_fmi2Instantiate failed\n", c->fmu->name);
            return 1;
        }
        check(c->fmu->setup_experiment(c->instance, fmi2False, 0.0, t0, fmi2True, t0 + (double)n_steps * h), c,
              "fmi2SetupExperiment");
        for (j = 0; j < c->n_starts; j++) apply(c, &c->starts[j]);
        check(c->fmu->enter_initialization(c->instance), c, "fmi2EnterInitializationMode");
        check(c->fmu->exit_initialization(c->instance), c, "fmi2ExitInitializationMode");
    }
    for (k = 0; k <= n_steps; k++) {
        for (; e < n_events && events[e].k <= k; e++) apply(&components[events[e].component], &events[e].setting);
        for (i = 0; i < n_components; i++) get_outputs(&components[i], components[i].state, components[i].n_state,
                                                       slots);
        for (i = 0; i < n_components; i++) {
            const Component *c = &components[i];
            double values[MAX_PORTS];
            fmi2ValueReference vrs[MAX_PORTS];
            for (j = 0; j < c->n_inputs; j++) {
                vrs[j] = c->inputs[j].vr;
                values[j] = slots[c->inputs[j].slot];
            }
            if (c->n_inputs) check(c->fmu->set_real(c->instance, vrs, c->n_inputs, values), c, "fmi2SetReal");
            get_outputs(c, c->feedthrough, c->n_feedthrough, slots);
        }
        for (j = 0; j < n_record; j++) printf(j ? " %.17g" : "%.17g", slots[record[j]]);
        putchar('\n');
        if (k == n_steps) break;
        for (i = 0; i < n_components; i++)
            check(components[i].fmu->do_step(components[i].instance, t0 + (double)k * h, h, fmi2True), &components[i],
                  "fmi2DoStep");
    }
    for (i = 0; i < n_components; i++) {
        check(components[i].fmu->terminate(components[i].instance), &components[i], "fmi2Terminate");
        components[i].fmu->free_instance(components[i].instance);
    }
    return 0;
}
