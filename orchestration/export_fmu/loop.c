/* The version-independent part of the loop FMU (see loop.h): configuration, component FMUs,
 * the Gauss-Seidel communication step.
 *
 * resources/loop.cfg, one item a line, words separated by one space, strings percent-encoded:
 *
 *   tcpa-loop-fmu 1
 *   token <instantiation token of the loop FMU>
 *   step <h [s]>
 *   sizes <fmus> <components> <slots> <outputs> <inputs> <events>
 *   fmu <FMI major version> <modelIdentifier> <GUID or instantiationToken> <folder under resources/>
 *   component <name> <fmu index> <start values> <state outputs> <inputs> <feedthrough outputs>
 *     start <R|I|B|S> <vr> <value>        start values of the component above, in the order they are set
 *                                         (a String value is "=" and the percent-encoded text)
 *     state <vr> <slot>                   outputs read in step 2, into a slot
 *     input <vr> <slot>                   inputs set in step 3, from a slot
 *     feedthrough <vr> <slot>             outputs read in step 3, after the inputs
 *   output <slot>                         loop output i has value reference i
 *   loop-input <slot> <start>             loop input j has value reference <outputs> + j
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

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"
#include "loop.h"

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
#define CONFIG_FORMAT "1"
#define MAX_WORDS 8

struct Fmu {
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
        fmi2TerminateTYPE *terminate;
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
        fmi3TerminateTYPE *terminate;
        fmi3ResetTYPE *reset;
        fmi3GetFloat64TYPE *get_float64;
        fmi3SetFloat64TYPE *set_float64;
        fmi3SetInt32TYPE *set_int32;
        fmi3SetBooleanTYPE *set_boolean;
        fmi3SetStringTYPE *set_string;
        fmi3DoStepTYPE *do_step;
    } v3;
};

static const char *STATUS_NAMES[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
static const char *MODE_NAMES[] = {"instantiated mode", "initialization mode", "step mode", "terminated state",
                                   "error state"};

static const char *status_name(int status) {
    return status >= 0 && status <= 5 ? STATUS_NAMES[status] : "unknown";
}

/* ---- logging ------------------------------------------------------------------------ */

static void vlog(Loop *loop, int status, const char *category, const char *format, va_list args) {
    char message[2048];
    if (!loop || !loop->emit) return;
    if (status == LOOP_OK && !loop->logging_on) return;
    vsnprintf(message, sizeof(message), format, args);
    loop->emit(loop, status, category, message);
}

void loop_log_error(Loop *loop, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(loop, LOOP_ERROR, "logStatusError", format, args);
    va_end(args);
}

void loop_log_info(Loop *loop, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(loop, LOOP_OK, "logAll", format, args);
    va_end(args);
}

int loop_allowed(Loop *loop, const char *function, int modes) {
    if (!loop) return 0;
    if (modes & M(loop->mode)) return 1;
    loop_log_error(loop, "%s: %s must not be called in %s", loop->name, function, MODE_NAMES[loop->mode]);
    return 0;
}

/* A component's message, forwarded under the loop's instance name as "[component] message". */
static void forward(Component *c, int status, const char *category, const char *text) {
    char line[2300];
    Loop *loop = c->loop;
    if (status == LOOP_OK && !loop->logging_on) return;
    snprintf(line, sizeof(line), "[%s] %s", c->name, text ? text : "");
    loop->emit(loop, status, category ? category : "logAll", line);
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
    loop_log_error(p->loop, "%s: %s line %d: %s", p->loop->name, p->path, p->line, what);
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
    Component *c;
    if (p->components == 0) return 0;
    c = &p->loop->components[p->components - 1];
    if (p->start != c->n_start || p->state != c->n_state || p->in != c->n_in || p->ft != c->n_ft)
        return bad(p, "fewer start/state/input/feedthrough lines than the component declares");
    return 0;
}

static Component *current(Parser *p) {
    return p->components ? &p->loop->components[p->components - 1] : NULL;
}

#define ALLOC(ptr, n) (((ptr) = calloc((n) ? (n) : 1, sizeof(*(ptr)))) == NULL)

static int parse_line(Parser *p, char **w, int n) {
    Loop *loop = p->loop;
    const char *key = w[0];
    Component *c = current(p);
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
        if (parse_real(p, w[1], &loop->h) != 0) return -1;
        return loop->h > 0 && isfinite(loop->h) ? 0 : bad(p, "the step must be positive");
    }
    if (strcmp(key, "sizes") == 0) {
        WORDS(7);
        if (loop->fmus) return bad(p, "sizes given twice");
        if (parse_size(p, w[1], &loop->n_fmus) || parse_size(p, w[2], &loop->n_components) ||
            parse_size(p, w[3], &loop->n_slots) || parse_size(p, w[4], &loop->n_outputs) ||
            parse_size(p, w[5], &loop->n_inputs) || parse_size(p, w[6], &loop->n_events))
            return -1;
        if (ALLOC(loop->fmus, loop->n_fmus) || ALLOC(loop->components, loop->n_components) ||
            ALLOC(loop->slots, loop->n_slots) || ALLOC(loop->output_slot, loop->n_outputs) ||
            ALLOC(loop->input_slot, loop->n_inputs) || ALLOC(loop->input_start, loop->n_inputs) ||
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
        WORDS(7);
        if (component_complete(p) != 0) return -1;
        if (p->components >= loop->n_components) return bad(p, "more components than declared");
        c = &loop->components[p->components++];
        p->start = p->state = p->in = p->ft = 0;
        c->loop = loop;
        if (decode(w[1]) != 0) return bad(p, "malformed percent escape");
        if (!(c->name = copy(w[1]))) return bad(p, "out of memory");
        if (parse_size(p, w[2], &a) != 0) return -1;
        if (a >= p->fmus) return bad(p, "FMU index out of range");
        c->fmu = &loop->fmus[a];
        if (parse_size(p, w[3], &c->n_start) || parse_size(p, w[4], &c->n_state) || parse_size(p, w[5], &c->n_in) ||
            parse_size(p, w[6], &c->n_ft))
            return -1;
        if (ALLOC(c->start, c->n_start) || ALLOC(c->state_vr, c->n_state) || ALLOC(c->state_slot, c->n_state) ||
            ALLOC(c->state_val, c->n_state) || ALLOC(c->in_vr, c->n_in) || ALLOC(c->in_slot, c->n_in) ||
            ALLOC(c->in_val, c->n_in) || ALLOC(c->ft_vr, c->n_ft) || ALLOC(c->ft_slot, c->n_ft) ||
            ALLOC(c->ft_val, c->n_ft))
            return bad(p, "out of memory");
        return 0;
    }
    if (strcmp(key, "start") == 0) {
        WORDS(4);
        if (!c || p->start >= c->n_start) return bad(p, "start value outside a component's declared count");
        return parse_setting(p, &w[1], &c->start[p->start++]);
    }
    if (strcmp(key, "state") == 0 || strcmp(key, "input") == 0 || strcmp(key, "feedthrough") == 0) {
        unsigned int *vr;
        size_t *slot;
        WORDS(3);
        if (!c) return bad(p, "port outside a component");
        if (key[0] == 's') {
            if (p->state >= c->n_state) return bad(p, "more state outputs than declared");
            vr = &c->state_vr[p->state];
            slot = &c->state_slot[p->state++];
        } else if (key[0] == 'i') {
            if (p->in >= c->n_in) return bad(p, "more inputs than declared");
            vr = &c->in_vr[p->in];
            slot = &c->in_slot[p->in++];
        } else {
            if (p->ft >= c->n_ft) return bad(p, "more feedthrough outputs than declared");
            vr = &c->ft_vr[p->ft];
            slot = &c->ft_slot[p->ft++];
        }
        if (parse_size(p, w[1], &a) != 0 || parse_slot(p, w[2], slot) != 0) return -1;
        *vr = (unsigned int)a;
        return 0;
    }
    if (strcmp(key, "output") == 0) {
        WORDS(2);
        if (p->outputs >= loop->n_outputs) return bad(p, "more outputs than declared");
        return parse_slot(p, w[1], &loop->output_slot[p->outputs++]);
    }
    if (strcmp(key, "loop-input") == 0) {
        WORDS(3);
        if (p->inputs >= loop->n_inputs) return bad(p, "more inputs than declared");
        if (parse_slot(p, w[1], &loop->input_slot[p->inputs]) != 0) return -1;
        return parse_real(p, w[2], &loop->input_start[p->inputs++]);
    }
    if (strcmp(key, "event") == 0) {
        Event *e;
        long long k;
        char *end;
        WORDS(6);
        if (p->events >= loop->n_events) return bad(p, "more events than declared");
        e = &loop->events[p->events];
        k = strtoll(w[1], &end, 10);
        if (*w[1] == '\0' || *end != '\0' || k < 0) return bad(p, "expected a communication point k >= 0");
        if (p->events > 0 && k < loop->events[p->events - 1].k) return bad(p, "events out of order");
        e->k = k;
        if (parse_size(p, w[2], &b) != 0) return -1;
        if (b >= loop->n_components) return bad(p, "component index out of range");
        e->component = b;
        p->events++;
        return parse_setting(p, &w[3], &e->value);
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
    if (!loop->token || loop->h <= 0 || !loop->fmus) return bad(&p, "token, step or sizes missing");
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
        loop_log_error(loop, "%s: the FMU %s has no function %s", loop->name, f->identifier, name);
        return -1;
    }
    memcpy(target, &p, sizeof(p));
    return 0;
}

#define LOAD(field, name) if (load_function(loop, f, name, &f->field) != 0) return -1

static int load_fmu(Loop *loop, Fmu *f) {
    const char *platform = f->fmi_version == 2 ? FMI2_PLATFORM : FMI3_PLATFORM;
    char *path = join(loop->resources, f->folder, "/binaries/" , platform, "/");
    char *file = path ? join(path, f->identifier, LIBRARY_SUFFIX, "", "") : NULL;
    free(path);
    if (!file) return -1;
    f->library = library_open(file);
    if (!f->library) {
#if defined(_WIN32)
        loop_log_error(loop, "%s: cannot load %s (error %lu)", loop->name, file, (unsigned long)GetLastError());
#else
        loop_log_error(loop, "%s: cannot load %s: %s", loop->name, file, dlerror());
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
        LOAD(v2.terminate, "fmi2Terminate");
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
        LOAD(v3.terminate, "fmi3Terminate");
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
                                            loop->logging_on ? fmi2True : fmi2False);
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
            c->instance = f->v3.instantiate(c->name, f->token, native, fmi3False, loop->logging_on ? fmi3True : fmi3False,
                                            fmi3False, fmi3False, NULL, 0, c, component_logger3, NULL);
        free(native);
    }
    free(resources);
    if (!c->instance) {
        loop_log_error(loop, "%s: component %s: instantiating the FMU %s (FMI %d.0) failed", loop->name, c->name,
                       f->identifier, f->fmi_version);
        return -1;
    }
    return 0;
}

/* ---- calls on the components ------------------------------------------------------------ */

/* status of a component call: above Warning, log it and put the loop in the error state. */
static LoopStatus check(Component *c, const char *call, int status) {
    Loop *loop = c->loop;
    if (status <= LOOP_WARNING) return (LoopStatus)status;
    loop_log_error(loop, "%s: component %s: %s failed at t = %.17g s with status %s", loop->name, c->name, call,
                   loop_time(loop), status_name(status));
    loop->mode = MODE_ERROR;
    return LOOP_ERROR;
}

#define CALL(c, name2, name3, call2, call3) \
    check((c), (c)->fmu->fmi_version == 2 ? name2 : name3, (c)->fmu->fmi_version == 2 ? (int)(call2) : (int)(call3))

static LoopStatus get_real(Component *c, const unsigned int vr[], size_t n, double value[]) {
    Fmu *f = c->fmu;
    return CALL(c, "fmi2GetReal", "fmi3GetFloat64", f->v2.get_real(c->instance, vr, n, value),
                f->v3.get_float64(c->instance, (const fmi3ValueReference *)vr, n, value, n));
}

static LoopStatus set_real(Component *c, const unsigned int vr[], size_t n, const double value[]) {
    Fmu *f = c->fmu;
    return CALL(c, "fmi2SetReal", "fmi3SetFloat64", f->v2.set_real(c->instance, vr, n, value),
                f->v3.set_float64(c->instance, (const fmi3ValueReference *)vr, n, value, n));
}

static int do_step3(Component *c, double t, double h) {
    fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
    fmi3Float64 last = t;
    int status = (int)c->fmu->v3.do_step(c->instance, t, h, fmi3True, &event, &terminate, &early, &last);
    if (status <= LOOP_WARNING && (early || terminate)) {
        loop_log_error(c->loop, "%s: component %s: fmi3DoStep(%.17g, %.17g) %s", c->loop->name, c->name, t, h,
                       early ? "returned early" : "asked to terminate the simulation");
        return LOOP_ERROR;
    }
    return status;
}

static LoopStatus do_step(Component *c, double t, double h) {
    return CALL(c, "fmi2DoStep", "fmi3DoStep", c->fmu->v2.do_step(c->instance, t, h, fmi2True), do_step3(c, t, h));
}

/* One value set on a component (one call per value, as the master's _set_values). */
static LoopStatus set_setting(Component *c, const Setting *s) {
    Fmu *f = c->fmu;
    const fmi3ValueReference vr3 = s->vr;
    switch (s->type) {
    case 'R':
        return set_real(c, &s->vr, 1, &s->real);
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

static LoopStatus worst(LoopStatus a, LoopStatus b) { return a > b ? a : b; }

/* ---- the communication point ------------------------------------------------------------ */

double loop_time(const Loop *loop) { return loop->t0 + (double)loop->k * loop->h; }

/* Step 3: inputs from the slots, feedthrough outputs into them, per component in signal-flow order. */
static LoopStatus flow(Loop *loop) {
    LoopStatus status = LOOP_OK;
    size_t i, j;
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        if (c->n_in) {
            for (j = 0; j < c->n_in; j++) c->in_val[j] = loop->slots[c->in_slot[j]];
            status = worst(status, set_real(c, c->in_vr, c->n_in, c->in_val));
            if (status > LOOP_WARNING) return status;
        }
        if (c->n_ft) {
            status = worst(status, get_real(c, c->ft_vr, c->n_ft, c->ft_val));
            if (status > LOOP_WARNING) return status;
            for (j = 0; j < c->n_ft; j++) loop->slots[c->ft_slot[j]] = c->ft_val[j];
        }
    }
    loop->stale = 0;
    return status;
}

/* Steps 1-3 at the current point k. */
static LoopStatus point(Loop *loop) {
    LoopStatus status = LOOP_OK;
    size_t i, j;
    while (loop->next_event < loop->n_events && loop->events[loop->next_event].k <= loop->k) {
        const Event *e = &loop->events[loop->next_event++];
        Component *c = &loop->components[e->component];
        if (e->k < loop->k) continue; /* not reached: points are visited one by one from 0 */
        loop_log_info(loop, "%s: event at t = %.17g s: %s value reference %u", loop->name, loop_time(loop), c->name,
                      e->value.vr);
        status = worst(status, set_setting(c, &e->value));
        if (status > LOOP_WARNING) return status;
    }
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        if (!c->n_state) continue;
        status = worst(status, get_real(c, c->state_vr, c->n_state, c->state_val));
        if (status > LOOP_WARNING) return status;
        for (j = 0; j < c->n_state; j++) loop->slots[c->state_slot[j]] = c->state_val[j];
    }
    return worst(status, flow(loop));
}

/* ---- life cycle --------------------------------------------------------------------------- */

Loop *loop_instantiate(const char *name, const char *token, const char *resources, int fmi_version,
                       int logging_on, void *logger, void *env,
                       void (*emit)(Loop *, int, const char *, const char *)) {
    Loop *loop = calloc(1, sizeof(Loop));
    char *path = NULL, *text = NULL;
    size_t i, n;
    if (!loop) return NULL;
    loop->logging_on = logging_on;
    loop->logger = logger;
    loop->env = env;
    loop->emit = emit;
    loop->mode = MODE_INSTANTIATED;
    loop->name = copy(name);
    n = strlen(resources);
    loop->resources = join(resources, n && resources[n - 1] != '/' && resources[n - 1] != '\\' ? "/" : "", "", "", "");
    if (!loop->name || !loop->resources) goto fail;
    path = join(loop->resources, CONFIG_FILE, "", "", "");
    text = path ? read_text(path) : NULL;
    if (!text) {
        loop_log_error(loop, "%s: cannot read the loop configuration %s", loop->name, path ? path : CONFIG_FILE);
        goto fail;
    }
    if (parse_config(loop, text, path) != 0) goto fail;
    if (token && strcmp(token, loop->token) != 0) {
        loop_log_error(loop, "%s: wrong %s %s, expected %s", loop->name, fmi_version == 2 ? "GUID" : "instantiationToken",
                       token, loop->token);
        goto fail;
    }
    for (i = 0; i < loop->n_fmus; i++)
        if (loop->fmus[i].fmi_version != fmi_version) {
            loop_log_error(loop, "%s: the component FMU %s is FMI %d.0, the loop FMU FMI %d.0", loop->name,
                           loop->fmus[i].identifier, loop->fmus[i].fmi_version, fmi_version);
            goto fail;
        }
    for (i = 0; i < loop->n_fmus; i++)
        if (load_fmu(loop, &loop->fmus[i]) != 0) goto fail;
    for (i = 0; i < loop->n_components; i++)
        if (instantiate_component(loop, &loop->components[i]) != 0) goto fail;
    for (i = 0; i < loop->n_inputs; i++) loop->slots[loop->input_slot[i]] = loop->input_start[i];
    free(path);
    free(text);
    loop_log_info(loop, "%s: %u components, step %.17g s, %u outputs, %u inputs, %u events", loop->name,
                  (unsigned)loop->n_components, loop->h, (unsigned)loop->n_outputs, (unsigned)loop->n_inputs,
                  (unsigned)loop->n_events);
    return loop;
fail:
    free(path);
    free(text);
    loop_free(loop);
    return NULL;
}

static void free_setting(Setting *s) { free(s->string); }

void loop_free(Loop *loop) {
    size_t i, j;
    if (!loop) return;
    for (i = 0; loop->components && i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        if (c->instance) {
            if (c->fmu->fmi_version == 2) c->fmu->v2.free_instance(c->instance);
            else c->fmu->v3.free_instance(c->instance);
        }
        for (j = 0; c->start && j < c->n_start; j++) free_setting(&c->start[j]);
        free(c->callbacks);
        free(c->name);
        free(c->start);
        free(c->state_vr); free(c->state_slot); free(c->state_val);
        free(c->in_vr); free(c->in_slot); free(c->in_val);
        free(c->ft_vr); free(c->ft_slot); free(c->ft_val);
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
    free(loop->slots);
    free(loop->output_slot);
    free(loop->input_slot);
    free(loop->input_start);
    free(loop->events);
    free(loop->token);
    free(loop->resources);
    free(loop->name);
    free(loop);
}

LoopStatus loop_reset(Loop *loop) {
    LoopStatus status = LOOP_OK;
    size_t i;
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        status = worst(status, CALL(c, "fmi2Reset", "fmi3Reset", c->fmu->v2.reset(c->instance),
                                    c->fmu->v3.reset(c->instance)));
        c->initialized = 0;
        if (status > LOOP_WARNING) return status;
    }
    memset(loop->slots, 0, loop->n_slots * sizeof(double));
    for (i = 0; i < loop->n_inputs; i++) loop->slots[loop->input_slot[i]] = loop->input_start[i];
    loop->k = 0;
    loop->next_event = 0;
    loop->stale = 0;
    loop->t0 = 0.0;
    loop->stop_defined = 0;
    loop->mode = MODE_INSTANTIATED;
    return status;
}

void loop_setup(Loop *loop, double t0, int stop_defined, double stop) {
    loop->t0 = t0;
    loop->stop_defined = stop_defined;
    loop->stop = stop;
}

LoopStatus loop_enter_initialization(Loop *loop) {
    LoopStatus status = LOOP_OK;
    size_t i, j;
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        Fmu *f = c->fmu;
        if (f->fmi_version == 2) {
            status = worst(status, check(c, "fmi2SetupExperiment",
                                         f->v2.setup_experiment(c->instance, fmi2False, 0.0, loop->t0,
                                                                loop->stop_defined ? fmi2True : fmi2False, loop->stop)));
            if (status > LOOP_WARNING) return status;
        }
        for (j = 0; j < c->n_start; j++) {
            status = worst(status, set_setting(c, &c->start[j]));
            if (status > LOOP_WARNING) return status;
        }
        status = worst(status, CALL(c, "fmi2EnterInitializationMode", "fmi3EnterInitializationMode",
                                    f->v2.enter_initialization(c->instance),
                                    f->v3.enter_initialization(c->instance, fmi3False, 0.0, loop->t0,
                                                               loop->stop_defined ? fmi3True : fmi3False, loop->stop)));
        if (status > LOOP_WARNING) return status;
        c->initialized = 1;
    }
    loop->mode = MODE_INITIALIZATION;
    return status;
}

LoopStatus loop_exit_initialization(Loop *loop) {
    LoopStatus status = LOOP_OK;
    size_t i;
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        status = worst(status, CALL(c, "fmi2ExitInitializationMode", "fmi3ExitInitializationMode",
                                    c->fmu->v2.exit_initialization(c->instance),
                                    c->fmu->v3.exit_initialization(c->instance)));
        if (status > LOOP_WARNING) return status;
    }
    loop->mode = MODE_STEP;
    loop->k = 0;
    loop->next_event = 0;
    return worst(status, point(loop));
}

LoopStatus loop_terminate(Loop *loop) {
    LoopStatus status = LOOP_OK;
    size_t i;
    for (i = 0; i < loop->n_components; i++) {
        Component *c = &loop->components[i];
        if (!c->initialized) continue;
        status = worst(status, CALL(c, "fmi2Terminate", "fmi3Terminate", c->fmu->v2.terminate(c->instance),
                                    c->fmu->v3.terminate(c->instance)));
        c->initialized = 0;
    }
    if (loop->mode != MODE_ERROR) loop->mode = MODE_TERMINATED;
    return status;
}

/* ---- variables and stepping ---------------------------------------------------------------- */

LoopStatus loop_set_real(Loop *loop, const char *function, const unsigned int vr[], size_t nvr, const double value[]) {
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] < loop->n_outputs || vr[i] >= loop->n_outputs + loop->n_inputs) {
            loop_log_error(loop, "%s: %s: value reference %u is not an input (inputs: %u..%u)", loop->name, function,
                           vr[i], (unsigned)loop->n_outputs, (unsigned)(loop->n_outputs + loop->n_inputs) - 1u);
            return LOOP_ERROR;
        }
    }
    for (i = 0; i < nvr; i++) loop->slots[loop->input_slot[vr[i] - loop->n_outputs]] = value[i];
    if (nvr) loop->stale = 1;
    return LOOP_OK;
}

LoopStatus loop_get_real(Loop *loop, const char *function, const unsigned int vr[], size_t nvr, double value[]) {
    LoopStatus status = LOOP_OK;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= loop->n_outputs + loop->n_inputs) {
            loop_log_error(loop, "%s: %s: no Real variable has value reference %u", loop->name, function, vr[i]);
            return LOOP_ERROR;
        }
    }
    if (loop->mode == MODE_STEP && loop->stale) status = flow(loop);
    if (status > LOOP_WARNING) return status;
    for (i = 0; i < nvr; i++)
        value[i] = vr[i] < loop->n_outputs ? loop->slots[loop->output_slot[vr[i]]]
                                           : loop->slots[loop->input_slot[vr[i] - loop->n_outputs]];
    return status;
}

LoopStatus loop_do_step(Loop *loop, const char *function, double t, double H) {
    LoopStatus status = LOOP_OK;
    double expected = loop_time(loop), steps = H / loop->h;
    long long m = (long long)floor(steps + 0.5), i;
    size_t j;
    if (fabs(t - expected) > 1e-9 * fmax(1.0, fabs(expected))) {
        loop_log_error(loop, "%s: %s: currentCommunicationPoint = %.17g s, but the loop is at %.17g s", loop->name,
                       function, t, expected);
        return LOOP_ERROR;
    }
    if (m < 1 || fabs(steps - (double)m) > 1e-6) {
        loop_log_error(loop, "%s: %s: communicationStepSize = %.17g s is not a whole multiple of the scenario's "
                       "communication step %.17g s", loop->name, function, H, loop->h);
        return LOOP_ERROR;
    }
    for (i = 0; i < m; i++) {
        const double tk = loop_time(loop);
        if (loop->stale) {
            status = worst(status, flow(loop));
            if (status > LOOP_WARNING) return status;
        }
        for (j = 0; j < loop->n_components; j++) {
            status = worst(status, do_step(&loop->components[j], tk, loop->h));
            if (status > LOOP_WARNING) return status;
        }
        loop->k++;
        status = worst(status, point(loop));
        if (status > LOOP_WARNING) return status;
    }
    return status;
}
