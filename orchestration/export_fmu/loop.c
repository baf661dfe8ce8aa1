/* The loop FMU: one case of a tcpa-fmi scenario as a single co-simulation FMU, a model on the hooks
 * of fmus/runtime (runtime.h), which gives it its FMI 2.0 and FMI 3.0 faces, state machine and
 * logging.  The generated model_interface.h declares its variables (the scenario's recorded signals
 * as outputs, value reference i, then the loop inputs) and MODEL_HAS_INSTANCE_HOOKS / MODEL_CS_ONLY.
 *
 * At instantiation (model_instantiate) it reads resources/loop.cfg (the plan, written by
 * orchestration/export_fmu/config.py from orchestration/plan.py), loads the component FMUs
 * extracted under resources/ with dlopen / LoadLibrary and instantiates them (FMI 2.0 or FMI 3.0
 * co-simulation, the loop's own version).  The communication step is the co-simulation core
 * (orchestration/core/cosim.c, the one the master's C loop runs):
 *
 *   ExitInitializationMode (model_configure): the components' start values and initialisation at
 *     t0 = the start time, then point 0;
 *   a point k (t_k = t0 + k h, from k): the scenario's events due at k, then cosim_point;
 *   a step of the loop FMU from t_k by m h (model_advance): m times cosim_step, k += 1, point k;
 *   reading the outputs after a loop input changed (model_outputs): cosim_flow again.
 *
 * A failing component call logs the component, the call, the time and the status and puts the
 * instance in the error state.
 *
 * resources/loop.cfg, one item a line, words separated by one space, strings percent-encoded:
 *
 *   tcpa-loop-fmu 2
 *   token <instantiation token of the loop FMU, = MODEL_GUID>
 *   step <h [s]>
 *   sizes <fmus> <components> <slots> <outputs> <inputs> <events>
 *   fmu <FMI major version> <modelIdentifier> <GUID or instantiationToken> <folder under resources/>
 *   component <name> <fmu index> <start values> <state outputs> <inputs> <feedthrough outputs>
 *     start <R|I|B|S> <vr> <value>        start values of the component above, in the order they are set
 *                                         (a String value is "=" and the percent-encoded text)
 *     state <vr> <slot>                   state-only outputs, into consecutive slots
 *     input <vr> <slot>                   inputs, from a slot
 *     feedthrough <vr> <slot>             feedthrough outputs, into consecutive slots
 *   output <slot>                         loop output i (value reference i)
 *   loop-input <slot>                     loop input j (value reference <outputs> + j)
 *   event <k> <component index> <R|I|B|S> <vr> <value>
 *
 * Components come in signal-flow order, events sorted by k.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(_WIN32)
#include <windows.h>
#else
#include <dlfcn.h>
#endif

#include "cosim.h"
#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"
#include "runtime.h"

#if defined(_WIN32)
#define FMI2_PLATFORM "win64"
#define FMI3_PLATFORM "x86_64-windows"
#define LIBRARY_SUFFIX ".dll"
#elif defined(__APPLE__)
#define FMI2_PLATFORM "darwin64"
#if defined(__aarch64__)
#define FMI3_PLATFORM "aarch64-darwin"
#else
#define FMI3_PLATFORM "x86_64-darwin"
#endif
#define LIBRARY_SUFFIX ".dylib"
#else
#define FMI2_PLATFORM "linux64"
#if defined(__aarch64__)
#define FMI3_PLATFORM "aarch64-linux"
#else
#define FMI3_PLATFORM "x86_64-linux"
#endif
#define LIBRARY_SUFFIX ".so"
#endif

#define CONFIG_FILE "loop.cfg"
#define CONFIG_FORMAT "2"
#define MAX_WORDS 8

const size_t MODEL_STATE_SIZE = 0; /* everything is in inst->external: the Loop below */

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

/* A component FMU: its library and functions. */
typedef struct {
    int fmi_version;
    char *identifier;
    char *token;
    char *folder;
    void *library;
    struct {
        fmi2InstantiateTYPE *instantiate;
        fmi2FreeInstanceTYPE *free_instance;
        fmi2SetupExperimentTYPE *setup_experiment;
        fmi2EnterInitializationModeTYPE *enter_initialization;
        fmi2ExitInitializationModeTYPE *exit_initialization;
        fmi2ResetTYPE *reset;
        fmi2GetRealTYPE *get_real;
        fmi2SetRealTYPE *set_real;
        fmi2SetIntegerTYPE *set_integer;
        fmi2SetBooleanTYPE *set_boolean;
        fmi2SetStringTYPE *set_string;
        fmi2DoStepTYPE *do_step;
    } v2;
    struct {
        fmi3InstantiateCoSimulationTYPE *instantiate;
        fmi3FreeInstanceTYPE *free_instance;
        fmi3EnterInitializationModeTYPE *enter_initialization;
        fmi3ExitInitializationModeTYPE *exit_initialization;
        fmi3ResetTYPE *reset;
        fmi3GetFloat64TYPE *get_float64;
        fmi3SetFloat64TYPE *set_float64;
        fmi3SetInt32TYPE *set_int32;
        fmi3SetBooleanTYPE *set_boolean;
        fmi3SetStringTYPE *set_string;
        fmi3DoStepTYPE *do_step;
    } v3;
} Fmu;

typedef struct Loop Loop;

/* A component: its FMU, instance and start values; its part of the plan is the CosimComponent
 * of the same index, whose instance is this Component (the adapters below call the FMU). */
typedef struct {
    Loop *loop;
    char *name;
    Fmu *fmu;
    void *instance;
    void *callbacks;        /* FMI 2.0: its fmi2CallbackFunctions (componentEnvironment = this component) */
    size_t n_start;
    Setting *start;
} Component;

struct Loop {
    Instance *inst;
    char *resources;        /* native path of resources/, with a trailing separator */
    char *token;
    long long k;            /* current communication point */
    size_t n_fmus, n_components, n_slots, n_outputs, n_inputs, n_events, next_event;
    Fmu *fmus;
    Component *components;  /* in signal-flow order */
    CosimComponent *cosim;  /* the plan's entries of the components */
    CosimPlan plan;
    double *slots;
    size_t *output_slot;    /* output i (value reference i) */
    size_t *input_slot;     /* input j (value reference n_outputs + j) */
    Event *events;          /* sorted by k */
};

static const char *STATUS_NAMES[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};

static const char *status_name(int status) {
    return status >= 0 && status <= 5 ? STATUS_NAMES[status] : "unknown";
}

/* ---- logging ------------------------------------------------------------------------ */

/* A component's message, forwarded under the loop's instance name as "[component] message". */
static void forward(Component *c, int status, const char *category, const char *text) {
    char line[2300];
    Instance *inst = c->loop->inst;
    if (!inst->logger || !inst->emit || (status == 0 && !inst->logging_on)) return;
    snprintf(line, sizeof(line), "[%s] %s", c->name, text ? text : "");
    inst->emit(inst, status, category ? category : "logAll", line);
}

static void component_logger2(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                              fmi2String category, fmi2String message, ...) {
    char text[2048];
    va_list args;
    (void)instance;
    va_start(args, message);
    vsnprintf(text, sizeof(text), message ? message : "", args);
    va_end(args);
    forward((Component *)env, (int)status, category, text);
}

static void component_logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                              fmi3String message) {
    forward((Component *)env, (int)status, category, message);
}

/* ---- strings and paths -------------------------------------------------------------- */

static char *copy(const char *text) {
    size_t n = strlen(text) + 1;
    char *out = malloc(n);
    if (out) memcpy(out, text, n);
    return out;
}

static char *join(const char *a, const char *b, const char *c, const char *d, const char *e) {
    size_t n = strlen(a) + strlen(b) + strlen(c) + strlen(d) + strlen(e) + 1;
    char *out = malloc(n);
    if (out) snprintf(out, n, "%s%s%s%s%s", a, b, c, d, e);
    return out;
}

static int hex(char ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* Percent-decode text in place; 0, or -1 for a malformed escape. */
static int decode(char *text) {
    char *in = text, *out = text;
    while (*in) {
        if (*in == '%') {
            int hi = in[1] ? hex(in[1]) : -1, lo = (hi >= 0 && in[2]) ? hex(in[2]) : -1;
            if (hi < 0 || lo < 0) return -1;
            *out++ = (char)(hi * 16 + lo);
            in += 3;
        } else {
            *out++ = *in++;
        }
    }
    *out = '\0';
    return 0;
}

/* A file: URI of a native path (FMI 2.0 fmuResourceLocation of a component). */
static char *file_uri(const char *path) {
    static const char *keep = "-._~/:";
    size_t n = strlen(path), i;
    char *out = malloc(3 * n + 9), *p;
    if (!out) return NULL;
    p = out + sprintf(out, "file://%s", path[0] == '/' ? "" : "/");
    for (i = 0; i < n; i++) {
        unsigned char ch = (unsigned char)path[i];
        if (ch == '\\') ch = '/';
        if ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || strchr(keep, ch))
            *p++ = (char)ch;
        else
            p += sprintf(p, "%%%02X", ch);
    }
    *p = '\0';
    return out;
}

static char *read_text(const char *path) {
    FILE *file = fopen(path, "rb");
    long size;
    char *text;
    if (!file) return NULL;
    if (fseek(file, 0, SEEK_END) != 0 || (size = ftell(file)) < 0 || fseek(file, 0, SEEK_SET) != 0) {
        fclose(file);
        return NULL;
    }
    text = malloc((size_t)size + 1);
    if (text && fread(text, 1, (size_t)size, file) != (size_t)size) {
        free(text);
        text = NULL;
    }
    if (text) text[size] = '\0';
    fclose(file);
    return text;
}

/* ---- the configuration -------------------------------------------------------------- */

typedef struct {
    Loop *loop;
    const char *path;
    int line;
    size_t fmus, components, outputs, inputs, events;   /* filled so far */
    size_t start, state, in, ft;                        /* of the current component */
} Parser;

static int bad(Parser *p, const char *what) {
    tcpa_log_error(p->loop->inst, "%s: %s line %d: %s", p->loop->inst->name, p->path, p->line, what);
    return -1;
}

static int parse_size(Parser *p, const char *word, size_t *out) {
    char *end;
    unsigned long long value = strtoull(word, &end, 10);
    if (*word == '\0' || *end != '\0' || word[0] == '-') return bad(p, "expected a count");
    *out = (size_t)value;
    return 0;
}

static int parse_real(Parser *p, const char *word, double *out) {
    char *end;
    *out = strtod(word, &end);
    if (*word == '\0' || *end != '\0') return bad(p, "expected a number");
    return 0;
}

static int parse_slot(Parser *p, const char *word, size_t *out) {
    if (parse_size(p, word, out) != 0) return -1;
    if (*out >= p->loop->n_slots) return bad(p, "slot out of range");
    return 0;
}

static int parse_setting(Parser *p, char **w, Setting *s) {
    size_t vr;
    char *end;
    if (strlen(w[0]) != 1 || !strchr("RIBS", w[0][0])) return bad(p, "type must be R, I, B or S");
    s->type = w[0][0];
    if (parse_size(p, w[1], &vr) != 0) return -1;
    s->vr = (unsigned int)vr;
    switch (s->type) {
    case 'R':
        return parse_real(p, w[2], &s->real);
    case 'I':
    case 'B':
        s->integer = (int)strtol(w[2], &end, 10);
        if (*w[2] == '\0' || *end != '\0') return bad(p, "expected an integer");
        return 0;
    default:
        if (w[2][0] != '=') return bad(p, "a String value starts with '='");
        if (decode(w[2] + 1) != 0) return bad(p, "malformed percent escape");
        s->string = copy(w[2] + 1);
        return s->string ? 0 : bad(p, "out of memory");
    }
}

static int component_complete(Parser *p) {
    const Component *c;
    const CosimComponent *e;
    if (p->components == 0) return 0;
    c = &p->loop->components[p->components - 1];
    e = &p->loop->cosim[p->components - 1];
    if (p->start != c->n_start || p->state != e->n_state || p->in != e->n_inputs || p->ft != e->n_feedthrough)
        return bad(p, "fewer start/state/input/feedthrough lines than the component declares");
    return 0;
}

#define ALLOC(ptr, n) (((ptr) = calloc((n) ? (n) : 1, sizeof(*(ptr)))) == NULL)

/* A state or feedthrough output: vr into vrs[*count], its slot the one after the previous one. */
static int parse_output_port(Parser *p, char **w, unsigned int *vrs, size_t *first_slot, size_t *count,
                             size_t declared) {
    size_t vr, slot;
    if (*count >= declared) return bad(p, "more outputs of this kind than the component declares");
    if (parse_size(p, w[1], &vr) != 0 || parse_slot(p, w[2], &slot) != 0) return -1;
    if (*count == 0) *first_slot = slot;
    else if (slot != *first_slot + *count) return bad(p, "a component's outputs of one kind need consecutive slots");
    vrs[(*count)++] = (unsigned int)vr;
    return 0;
}

static int parse_line(Parser *p, char **w, int n) {
    Loop *loop = p->loop;
    const char *key = w[0];
    Component *c = p->components ? &loop->components[p->components - 1] : NULL;
    CosimComponent *e = p->components ? &loop->cosim[p->components - 1] : NULL;
    size_t a, b;
#define WORDS(count) if (n != (count)) return bad(p, "wrong number of words")
    if (p->line == 1) {
        if (n != 2 || strcmp(key, "tcpa-loop-fmu") != 0 || strcmp(w[1], CONFIG_FORMAT) != 0)
            return bad(p, "not a loop configuration of format " CONFIG_FORMAT);
        return 0;
    }
    if (strcmp(key, "token") == 0) {
        WORDS(2);
        if (decode(w[1]) != 0) return bad(p, "malformed percent escape");
        return (loop->token = copy(w[1])) ? 0 : bad(p, "out of memory");
    }
    if (strcmp(key, "step") == 0) {
        WORDS(2);
        if (parse_real(p, w[1], &loop->plan.step) != 0) return -1;
        return loop->plan.step > 0 && isfinite(loop->plan.step) ? 0 : bad(p, "the step must be positive");
    }
    if (strcmp(key, "sizes") == 0) {
        WORDS(7);
        if (loop->fmus) return bad(p, "sizes given twice");
        if (parse_size(p, w[1], &loop->n_fmus) || parse_size(p, w[2], &loop->n_components) ||
            parse_size(p, w[3], &loop->n_slots) || parse_size(p, w[4], &loop->n_outputs) ||
            parse_size(p, w[5], &loop->n_inputs) || parse_size(p, w[6], &loop->n_events))
            return -1;
        if (ALLOC(loop->fmus, loop->n_fmus) || ALLOC(loop->components, loop->n_components) ||
            ALLOC(loop->cosim, loop->n_components) || ALLOC(loop->slots, loop->n_slots) ||
            ALLOC(loop->output_slot, loop->n_outputs) || ALLOC(loop->input_slot, loop->n_inputs) ||
            ALLOC(loop->events, loop->n_events))
            return bad(p, "out of memory");
        return 0;
    }
    if (!loop->fmus) return bad(p, "item before the sizes line");
    if (strcmp(key, "fmu") == 0) {
        Fmu *f;
        WORDS(5);
        if (p->fmus >= loop->n_fmus) return bad(p, "more FMUs than declared");
        f = &loop->fmus[p->fmus++];
        f->fmi_version = atoi(w[1]);
        if (f->fmi_version != 2 && f->fmi_version != 3) return bad(p, "FMI version must be 2 or 3");
        if (decode(w[2]) || decode(w[3]) || decode(w[4])) return bad(p, "malformed percent escape");
        f->identifier = copy(w[2]);
        f->token = copy(w[3]);
        f->folder = copy(w[4]);
        return f->identifier && f->token && f->folder ? 0 : bad(p, "out of memory");
    }
    if (strcmp(key, "component") == 0) {
        unsigned int *state_vr, *feedthrough_vr, *input_vr;
        size_t *input_slot;
        WORDS(7);
        if (component_complete(p) != 0) return -1;
        if (p->components >= loop->n_components) return bad(p, "more components than declared");
        c = &loop->components[p->components];
        e = &loop->cosim[p->components++];
        p->start = p->state = p->in = p->ft = 0;
        c->loop = loop;
        if (decode(w[1]) != 0) return bad(p, "malformed percent escape");
        if (!(c->name = copy(w[1]))) return bad(p, "out of memory");
        if (parse_size(p, w[2], &a) != 0) return -1;
        if (a >= p->fmus) return bad(p, "FMU index out of range");
        c->fmu = &loop->fmus[a];
        if (parse_size(p, w[3], &c->n_start) || parse_size(p, w[4], &e->n_state) ||
            parse_size(p, w[5], &e->n_inputs) || parse_size(p, w[6], &e->n_feedthrough))
            return -1;
        if (ALLOC(c->start, c->n_start) || ALLOC(state_vr, e->n_state) || ALLOC(feedthrough_vr, e->n_feedthrough) ||
            ALLOC(input_vr, e->n_inputs) || ALLOC(input_slot, e->n_inputs) || ALLOC(e->input, e->n_inputs))
            return bad(p, "out of memory");
        e->state_vr = state_vr;
        e->feedthrough_vr = feedthrough_vr;
        e->input_vr = input_vr;
        e->input_slot = input_slot;
        e->instance = c;
        return 0;
    }
    if (strcmp(key, "start") == 0) {
        WORDS(4);
        if (!c || p->start >= c->n_start) return bad(p, "start value outside a component's declared count");
        return parse_setting(p, &w[1], &c->start[p->start++]);
    }
    if (strcmp(key, "state") == 0 || strcmp(key, "feedthrough") == 0) {
        WORDS(3);
        if (!e) return bad(p, "port outside a component");
        if (key[0] == 's')
            return parse_output_port(p, w, (unsigned int *)e->state_vr, &e->state_slot, &p->state, e->n_state);
        return parse_output_port(p, w, (unsigned int *)e->feedthrough_vr, &e->feedthrough_slot, &p->ft,
                                 e->n_feedthrough);
    }
    if (strcmp(key, "input") == 0) {
        WORDS(3);
        if (!e) return bad(p, "port outside a component");
        if (p->in >= e->n_inputs) return bad(p, "more inputs than declared");
        if (parse_size(p, w[1], &a) != 0 || parse_slot(p, w[2], (size_t *)&e->input_slot[p->in]) != 0) return -1;
        ((unsigned int *)e->input_vr)[p->in++] = (unsigned int)a;
        return 0;
    }
    if (strcmp(key, "output") == 0) {
        WORDS(2);
        if (p->outputs >= loop->n_outputs) return bad(p, "more outputs than declared");
        return parse_slot(p, w[1], &loop->output_slot[p->outputs++]);
    }
    if (strcmp(key, "loop-input") == 0) {
        WORDS(2);
        if (p->inputs >= loop->n_inputs) return bad(p, "more inputs than declared");
        return parse_slot(p, w[1], &loop->input_slot[p->inputs++]);
    }
    if (strcmp(key, "event") == 0) {
        Event *ev;
        long long k;
        char *end;
        WORDS(6);
        if (p->events >= loop->n_events) return bad(p, "more events than declared");
        ev = &loop->events[p->events];
        k = strtoll(w[1], &end, 10);
        if (*w[1] == '\0' || *end != '\0' || k < 0) return bad(p, "expected a communication point k >= 0");
        if (p->events > 0 && k < loop->events[p->events - 1].k) return bad(p, "events out of order");
        ev->k = k;
        if (parse_size(p, w[2], &b) != 0) return -1;
        if (b >= loop->n_components) return bad(p, "component index out of range");
        ev->component = b;
        p->events++;
        return parse_setting(p, &w[3], &ev->value);
    }
    return bad(p, "unknown item");
#undef WORDS
}

static int parse_config(Loop *loop, char *text, const char *path) {
    Parser p;
    char *line = text;
    memset(&p, 0, sizeof(p));
    p.loop = loop;
    p.path = path;
    while (line && *line) {
        char *next = strchr(line, '\n'), *w[MAX_WORDS], *s;
        int n = 0;
        if (next) *next++ = '\0';
        p.line++;
        if (*line && line[strlen(line) - 1] == '\r') line[strlen(line) - 1] = '\0';
        for (s = line; *s;) { /* split at spaces (not strtok: its state is shared by every thread) */
            if (*s == ' ') {
                *s++ = '\0';
                continue;
            }
            if (n == MAX_WORDS) return bad(&p, "too many words");
            w[n++] = s;
            while (*s && *s != ' ') s++;
        }
        if (n > 0 && parse_line(&p, w, n) != 0) return -1;
        line = next;
    }
    if (component_complete(&p) != 0) return -1;
    if (!loop->token || loop->plan.step <= 0 || !loop->fmus) return bad(&p, "token, step or sizes missing");
    if (p.fmus != loop->n_fmus || p.components != loop->n_components || p.outputs != loop->n_outputs ||
        p.inputs != loop->n_inputs || p.events != loop->n_events)
        return bad(&p, "fewer items than the sizes line declares");
    return 0;
}

/* ---- component FMUs ----------------------------------------------------------------- */

static void *library_open(const char *path) {
#if defined(_WIN32)
    char native[4096];
    size_t i;
    snprintf(native, sizeof(native), "%s", path);
    for (i = 0; native[i]; i++)
        if (native[i] == '/') native[i] = '\\';
    return (void *)LoadLibraryA(native);
#else
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
#endif
}

static void *library_symbol(void *library, const char *name) {
#if defined(_WIN32)
    return (void *)GetProcAddress((HMODULE)library, name);
#else
    return dlsym(library, name);
#endif
}

static void library_close(void *library) {
#if defined(_WIN32)
    FreeLibrary((HMODULE)library);
#else
    dlclose(library);
#endif
}

static int load_function(Loop *loop, Fmu *f, const char *name, void *target) {
    void *p = library_symbol(f->library, name);
    if (!p) {
        tcpa_log_error(loop->inst, "%s: the FMU %s has no function %s", loop->inst->name, f->identifier, name);
        return -1;
    }
    memcpy(target, &p, sizeof(p));
    return 0;
}

#define LOAD(field, name) if (load_function(loop, f, name, &f->field) != 0) return -1

static int load_fmu(Loop *loop, Fmu *f) {
    const char *platform = f->fmi_version == 2 ? FMI2_PLATFORM : FMI3_PLATFORM;
    char *path = join(loop->resources, f->folder, "/binaries/", platform, "/");
    char *file = path ? join(path, f->identifier, LIBRARY_SUFFIX, "", "") : NULL;
    free(path);
    if (!file) return -1;
    f->library = library_open(file);
    if (!f->library) {
#if defined(_WIN32)
        tcpa_log_error(loop->inst, "%s: cannot load %s (error %lu)", loop->inst->name, file,
                       (unsigned long)GetLastError());
#else
        tcpa_log_error(loop->inst, "%s: cannot load %s: %s", loop->inst->name, file, dlerror());
#endif
        free(file);
        return -1;
    }
    free(file);
    if (f->fmi_version == 2) {
        LOAD(v2.instantiate, "fmi2Instantiate");
        LOAD(v2.free_instance, "fmi2FreeInstance");
        LOAD(v2.setup_experiment, "fmi2SetupExperiment");
        LOAD(v2.enter_initialization, "fmi2EnterInitializationMode");
        LOAD(v2.exit_initialization, "fmi2ExitInitializationMode");
        LOAD(v2.reset, "fmi2Reset");
        LOAD(v2.get_real, "fmi2GetReal");
        LOAD(v2.set_real, "fmi2SetReal");
        LOAD(v2.set_integer, "fmi2SetInteger");
        LOAD(v2.set_boolean, "fmi2SetBoolean");
        LOAD(v2.set_string, "fmi2SetString");
        LOAD(v2.do_step, "fmi2DoStep");
    } else {
        LOAD(v3.instantiate, "fmi3InstantiateCoSimulation");
        LOAD(v3.free_instance, "fmi3FreeInstance");
        LOAD(v3.enter_initialization, "fmi3EnterInitializationMode");
        LOAD(v3.exit_initialization, "fmi3ExitInitializationMode");
        LOAD(v3.reset, "fmi3Reset");
        LOAD(v3.get_float64, "fmi3GetFloat64");
        LOAD(v3.set_float64, "fmi3SetFloat64");
        LOAD(v3.set_int32, "fmi3SetInt32");
        LOAD(v3.set_boolean, "fmi3SetBoolean");
        LOAD(v3.set_string, "fmi3SetString");
        LOAD(v3.do_step, "fmi3DoStep");
    }
    return 0;
}

static int instantiate_component(Loop *loop, Component *c) {
    Fmu *f = c->fmu;
    const int logging_on = loop->inst->logging_on;
    char *resources = join(loop->resources, f->folder, "/resources/", "", "");
    if (!resources) return -1;
    if (f->fmi_version == 2) {
        fmi2CallbackFunctions *callbacks = calloc(1, sizeof(fmi2CallbackFunctions));
        char *uri = file_uri(resources);
        if (callbacks && uri) {
            callbacks->logger = component_logger2;
            callbacks->allocateMemory = calloc;
            callbacks->freeMemory = free;
            callbacks->componentEnvironment = c;
            c->callbacks = callbacks;
            c->instance = f->v2.instantiate(c->name, fmi2CoSimulation, f->token, uri, callbacks, fmi2False,
                                            logging_on ? fmi2True : fmi2False);
        } else {
            free(callbacks);
        }
        free(uri);
    } else {
#if defined(_WIN32)
        char *native = join(resources, "", "", "", "");
        size_t i;
        for (i = 0; native && native[i]; i++)
            if (native[i] == '/') native[i] = '\\';
#else
        char *native = copy(resources);
#endif
        if (native)
            c->instance = f->v3.instantiate(c->name, f->token, native, fmi3False, logging_on ? fmi3True : fmi3False,
                                            fmi3False, fmi3False, NULL, 0, c, component_logger3, NULL);
        free(native);
    }
    free(resources);
    if (!c->instance) {
        tcpa_log_error(loop->inst, "%s: component %s: instantiating the FMU %s (FMI %d.0) failed", loop->inst->name,
                       c->name, f->identifier, f->fmi_version);
        return -1;
    }
    return 0;
}

/* ---- calls on the components ------------------------------------------------------------ */

/* The core's FMI 2.0-shaped calls, on a Component of either version. */
static int get_real(void *component, const unsigned int vr[], size_t n, double values[]) {
    Component *c = (Component *)component;
    if (c->fmu->fmi_version == 2) return (int)c->fmu->v2.get_real(c->instance, vr, n, values);
    return (int)c->fmu->v3.get_float64(c->instance, (const fmi3ValueReference *)vr, n, values, n);
}

static int set_real(void *component, const unsigned int vr[], size_t n, const double values[]) {
    Component *c = (Component *)component;
    if (c->fmu->fmi_version == 2) return (int)c->fmu->v2.set_real(c->instance, vr, n, values);
    return (int)c->fmu->v3.set_float64(c->instance, (const fmi3ValueReference *)vr, n, values, n);
}

static int do_step(void *component, double t, double h, int no_set_state_prior) {
    Component *c = (Component *)component;
    fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
    fmi3Float64 last = t;
    int status;
    if (c->fmu->fmi_version == 2) return (int)c->fmu->v2.do_step(c->instance, t, h, no_set_state_prior);
    status = (int)c->fmu->v3.do_step(c->instance, t, h, no_set_state_prior ? fmi3True : fmi3False, &event,
                                     &terminate, &early, &last);
    if (status <= 1 && (early || terminate)) {
        tcpa_log_error(c->loop->inst, "%s: component %s: fmi3DoStep(%.17g, %.17g) %s", c->loop->inst->name, c->name,
                       t, h, early ? "returned early" : "asked to terminate the simulation");
        return 3;
    }
    return status;
}

/* status of a component call: above Warning, log it and put the instance in the error state. */
static int check(Component *c, const char *call, int status) {
    Loop *loop = c->loop;
    if (status <= 1) return 0;
    tcpa_log_error(loop->inst, "%s: component %s: %s failed at t = %.17g s with status %s", loop->inst->name,
                   c->name, call, cosim_time(&loop->plan, loop->k), status_name(status));
    return -1;
}

#define CALL(c, name2, name3, call2, call3) \
    check((c), (c)->fmu->fmi_version == 2 ? name2 : name3, (c)->fmu->fmi_version == 2 ? (int)(call2) : (int)(call3))

/* A failure of the core, logged as check() logs a call. */
static int core_failed(Loop *loop, int status, const CosimFailure *failure) {
    static const char *CALLS[2][3] = {{"fmi2GetReal", "fmi2SetReal", "fmi2DoStep"},
                                      {"fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep"}};
    Component *c;
    if (status <= 1) return 0;
    c = &loop->components[failure->component];
    return check(c, CALLS[c->fmu->fmi_version == 2 ? 0 : 1][failure->call], status);
}

/* One value set on a component (one call per value, as the master sets them). */
static int set_setting(Component *c, const Setting *s) {
    Fmu *f = c->fmu;
    const fmi3ValueReference vr3 = s->vr;
    switch (s->type) {
    case 'R':
        return CALL(c, "fmi2SetReal", "fmi3SetFloat64", f->v2.set_real(c->instance, &s->vr, 1, &s->real),
                    f->v3.set_float64(c->instance, &vr3, 1, &s->real, 1));
    case 'I': {
        const fmi2Integer v2 = s->integer;
        const fmi3Int32 v3 = s->integer;
        return CALL(c, "fmi2SetInteger", "fmi3SetInt32", f->v2.set_integer(c->instance, &s->vr, 1, &v2),
                    f->v3.set_int32(c->instance, &vr3, 1, &v3, 1));
    }
    case 'B': {
        const fmi2Boolean v2 = s->integer ? fmi2True : fmi2False;
        const fmi3Boolean v3 = s->integer ? fmi3True : fmi3False;
        return CALL(c, "fmi2SetBoolean", "fmi3SetBoolean", f->v2.set_boolean(c->instance, &s->vr, 1, &v2),
                    f->v3.set_boolean(c->instance, &vr3, 1, &v3, 1));
    }
    default: {
        const fmi2String v2 = s->string;
        const fmi3String v3 = s->string;
        return CALL(c, "fmi2SetString", "fmi3SetString", f->v2.set_string(c->instance, &s->vr, 1, &v2),
                    f->v3.set_string(c->instance, &vr3, 1, &v3, 1));
    }
    }
}

/* ---- the communication point ------------------------------------------------------------ */

static double *variable(Instance *inst, size_t vr) {
    return (double *)((char *)&inst->core.var + TCPA_VARIABLES[vr].offset);
}

/* The loop inputs (variables n_outputs ..) into their slots; 1 if one changed. */
static int take_inputs(Loop *loop) {
    int changed = 0;
    size_t j;
    for (j = 0; j < loop->n_inputs; j++) {
        const double *value = variable(loop->inst, loop->n_outputs + j);
        double *slot = &loop->slots[loop->input_slot[j]];
        if (memcmp(slot, value, sizeof(double)) != 0) {
            *slot = *value;
            changed = 1;
        }
    }
    return changed;
}

/* The events due at the current point k, then the core's point. */
static int point(Loop *loop) {
    CosimFailure failure;
    while (loop->next_event < loop->n_events && loop->events[loop->next_event].k <= loop->k) {
        const Event *e = &loop->events[loop->next_event++];
        Component *c = &loop->components[e->component];
        if (e->k < loop->k) continue; /* not reached: points are visited one by one from 0 */
        tcpa_log_info(loop->inst, "%s: event at t = %.17g s: %s value reference %u", loop->inst->name,
                      cosim_time(&loop->plan, loop->k), c->name, e->value.vr);
        if (set_setting(c, &e->value) != 0) return -1;
    }
    return core_failed(loop, cosim_point(&loop->plan, loop->k, &failure), &failure);
}

/* ---- the model's hooks (runtime.h) ---------------------------------------------------------- */

static void free_setting(Setting *s) { free(s->string); }

void model_free(Instance *inst) {
    Loop *loop = (Loop *)inst->external;
    size_t i, j;
    if (!loop) return;
    for (i = 0; loop->components && i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        CosimComponent *e = &loop->cosim[i];
        if (c->instance) {
            if (c->fmu->fmi_version == 2) c->fmu->v2.free_instance(c->instance);
            else c->fmu->v3.free_instance(c->instance);
        }
        for (j = 0; c->start && j < c->n_start; j++) free_setting(&c->start[j]);
        free(c->callbacks);
        free(c->name);
        free(c->start);
        free((void *)e->state_vr);
        free((void *)e->feedthrough_vr);
        free((void *)e->input_vr);
        free((void *)e->input_slot);
        free(e->input);
    }
    for (i = 0; loop->fmus && i < loop->n_fmus; i++) {
        Fmu *f = &loop->fmus[i];
        if (f->library) library_close(f->library);
        free(f->identifier);
        free(f->token);
        free(f->folder);
    }
    for (i = 0; loop->events && i < loop->n_events; i++) free_setting(&loop->events[i].value);
    free(loop->fmus);
    free(loop->components);
    free(loop->cosim);
    free(loop->slots);
    free(loop->output_slot);
    free(loop->input_slot);
    free(loop->events);
    free(loop->token);
    free(loop->resources);
    free(loop);
    inst->external = NULL;
}

int model_instantiate(Instance *inst, const char *resources, int fmi_version) {
    Loop *loop = calloc(1, sizeof(Loop));
    char *path = NULL, *text = NULL;
    size_t i, n;
    if (!loop) return -1;
    inst->external = loop;
    loop->inst = inst;
    if (!resources || !*resources) {
        tcpa_log_error(inst, "%s: no resource location: the component FMUs are in resources/", inst->name);
        return -1;
    }
    n = strlen(resources);
    loop->resources = join(resources, n && resources[n - 1] != '/' && resources[n - 1] != '\\' ? "/" : "", "", "", "");
    path = loop->resources ? join(loop->resources, CONFIG_FILE, "", "", "") : NULL;
    text = path ? read_text(path) : NULL;
    if (!text) {
        tcpa_log_error(inst, "%s: cannot read the loop configuration %s", inst->name, path ? path : CONFIG_FILE);
        goto fail;
    }
    if (parse_config(loop, text, path) != 0) goto fail;
    if (strcmp(loop->token, MODEL_GUID) != 0 || loop->n_outputs + loop->n_inputs != (size_t)TCPA_N_VARIABLES) {
        tcpa_log_error(inst, "%s: %s belongs to another loop FMU (token %s, this binary's %s)", inst->name, path,
                       loop->token, MODEL_GUID);
        goto fail;
    }
    for (i = 0; i < loop->n_fmus; i++)
        if (loop->fmus[i].fmi_version != fmi_version) {
            tcpa_log_error(inst, "%s: the component FMU %s is FMI %d.0, the loop FMU FMI %d.0", inst->name,
                           loop->fmus[i].identifier, loop->fmus[i].fmi_version, fmi_version);
            goto fail;
        }
    for (i = 0; i < loop->n_fmus; i++)
        if (load_fmu(loop, &loop->fmus[i]) != 0) goto fail;
    for (i = 0; i < loop->n_components; i++) {
        CosimComponent *e = &loop->cosim[i];
        if (instantiate_component(loop, &loop->components[i]) != 0) goto fail;
        e->get_real = get_real;
        e->set_real = set_real;
        e->do_step = do_step;
    }
    loop->plan.components = loop->cosim;
    loop->plan.n_components = loop->n_components;
    loop->plan.slots = loop->slots;
    free(path);
    free(text);
    tcpa_log_info(inst, "%s: %u components, step %.17g s, %u outputs, %u inputs, %u events", inst->name,
                  (unsigned)loop->n_components, loop->plan.step, (unsigned)loop->n_outputs, (unsigned)loop->n_inputs,
                  (unsigned)loop->n_events);
    return 0;
fail:
    free(path);
    free(text);
    return -1;
}

int model_reset(Instance *inst) {
    Loop *loop = (Loop *)inst->external;
    size_t i;
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        if (CALL(c, "fmi2Reset", "fmi3Reset", c->fmu->v2.reset(c->instance), c->fmu->v3.reset(c->instance)) != 0)
            return -1;
    }
    memset(loop->slots, 0, loop->n_slots * sizeof(double));
    loop->k = 0;
    loop->next_event = 0;
    return 0;
}

/* ExitInitializationMode: the components' start values and initialisation at the start time, then point 0. */
int model_configure(Instance *inst) {
    Loop *loop = (Loop *)inst->external;
    const double t0 = inst->core.time;
    size_t i, j;
    loop->plan.start_time = t0;
    loop->k = 0;
    loop->next_event = 0;
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        Fmu *f = c->fmu;
        if (f->fmi_version == 2 &&
            check(c, "fmi2SetupExperiment", (int)f->v2.setup_experiment(c->instance, fmi2False, 0.0, t0, fmi2False, 0.0)))
            return 1;
        for (j = 0; j < c->n_start; j++)
            if (set_setting(c, &c->start[j]) != 0) return 1;
        if (CALL(c, "fmi2EnterInitializationMode", "fmi3EnterInitializationMode", f->v2.enter_initialization(c->instance),
                 f->v3.enter_initialization(c->instance, fmi3False, 0.0, t0, fmi3False, 0.0)) != 0)
            return 1;
    }
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        if (CALL(c, "fmi2ExitInitializationMode", "fmi3ExitInitializationMode",
                 c->fmu->v2.exit_initialization(c->instance), c->fmu->v3.exit_initialization(c->instance)) != 0)
            return 1;
    }
    take_inputs(loop);
    return point(loop) != 0;
}

void model_restart(Instance *inst) { (void)inst; /* model_configure started the components */ }

/* The outputs from the slots, after the flow again if a loop input changed since it last ran. */
void model_outputs(Instance *inst) {
    Loop *loop = (Loop *)inst->external;
    CosimFailure failure;
    size_t i;
    if (inst->mode == MODE_STEP && take_inputs(loop) &&
        core_failed(loop, cosim_flow(&loop->plan, loop->k, &failure), &failure) != 0)
        return;
    for (i = 0; i < loop->n_outputs; i++) *variable(inst, i) = loop->slots[loop->output_slot[i]];
}

/* From t by h, a whole number m of scenario steps: m times the components' steps and the next point. */
int model_advance(Instance *inst, double t, double h) {
    Loop *loop = (Loop *)inst->external;
    const double expected = cosim_time(&loop->plan, loop->k), steps = h / loop->plan.step;
    const long long m = (long long)floor(steps + 0.5);
    CosimFailure failure;
    long long i;
    if (fabs(t - expected) > 1e-9 * fmax(1.0, fabs(expected))) {
        tcpa_log_error(inst, "%s: currentCommunicationPoint = %.17g s, but the loop is at %.17g s", inst->name, t,
                       expected);
        return -1;
    }
    if (m < 1 || fabs(steps - (double)m) > 1e-6) {
        tcpa_log_error(inst, "%s: communicationStepSize = %.17g s is not a whole multiple of the scenario's "
                       "communication step %.17g s", inst->name, h, loop->plan.step);
        return -1;
    }
    for (i = 0; i < m; i++) {
        if (core_failed(loop, cosim_step(&loop->plan, loop->k, &failure), &failure) != 0) return -1;
        loop->k++;
        if (point(loop) != 0) return -1;
    }
    return 0;
}

/* No sample period of its own: a step h is checked against the scenario's step by model_advance. */
double model_sample_period(Instance *inst) { (void)inst; return 0.0; }

/* Co-simulation only (MODEL_CS_ONLY): no states, no events. */
TCPA_NO_CONTINUOUS_STATES
double model_event(Instance *inst) { (void)inst; return INFINITY; }
void model_me_outputs(Instance *inst) { model_outputs(inst); }
