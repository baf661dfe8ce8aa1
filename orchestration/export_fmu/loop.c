/* The loop FMU: one case of a tcpa-fmi scenario as a single co-simulation FMU, a model on the hooks
 * of fmus/runtime (runtime.h), which gives it its FMI 2.0 and FMI 3.0 faces, state machine and
 * logging.  The generated model_interface.h declares its variables (the scenario's recorded signals
 * as outputs, value reference i, then the loop inputs) and MODEL_HAS_INSTANCE_HOOKS / MODEL_CS_ONLY;
 * the generated loop_plan.c holds its plan as the constant LOOP_PLAN (loop_plan.h), compiled in.
 *
 * At instantiation (model_instantiate) it loads the plan's component FMUs, extracted under
 * resources/, with dlopen / LoadLibrary and instantiates them (FMI 2.0 or FMI 3.0 co-simulation, the
 * loop's own version).  The communication step is the co-simulation core (orchestration/core/cosim.c,
 * the one the master's C loop runs):
 *
 *   ExitInitializationMode (model_configure): the components' start values and initialisation at
 *     t0 = the start time, then point 0;
 *   a point k (t_k = t0 + k h, from k): the scenario's events due at k, then cosim_point;
 *   a step of the loop FMU from t_k by m h (model_advance): m times cosim_step, k += 1, point k;
 *   reading the outputs after a loop input changed (model_outputs): cosim_flow again.
 *
 * A failing component call logs the component, the call, the time and the status and puts the
 * instance in the error state.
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
#include "loop_plan.h"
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

const size_t MODEL_STATE_SIZE = 0; /* everything is in inst->external: the Loop below */

/* A component FMU of the plan: its library and functions. */
typedef struct {
    const LoopFmu *plan;
    int fmi_version;        /* the plan's */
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

/* A component of the plan: its FMU and instance; its ports are the CosimComponent of the same
 * index, whose instance is this Component (the adapters below call the FMU). */
typedef struct {
    Loop *loop;
    const LoopComponent *plan;
    const char *name;       /* the plan's */
    Fmu *fmu;
    void *instance;
    void *callbacks;        /* FMI 2.0: its fmi2CallbackFunctions (componentEnvironment = this component) */
} Component;

struct Loop {
    Instance *inst;
    char *resources;        /* native path of resources/, with a trailing separator */
    long long k;            /* current communication point */
    size_t next_event;      /* index into LOOP_PLAN.events */
    Fmu *fmus;
    Component *components;  /* in signal-flow order */
    CosimComponent *cosim;  /* their ports, with this instance's calls */
    CosimPlan plan;
    double *slots;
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
        tcpa_log_error(loop->inst, "%s: the FMU %s has no function %s", loop->inst->name, f->plan->identifier, name);
        return -1;
    }
    memcpy(target, &p, sizeof(p));
    return 0;
}

#define LOAD(field, name) if (load_function(loop, f, name, &f->field) != 0) return -1

static int load_fmu(Loop *loop, Fmu *f) {
    const char *platform = f->fmi_version == 2 ? FMI2_PLATFORM : FMI3_PLATFORM;
    char *path = join(loop->resources, f->plan->folder, "/binaries/", platform, "/");
    char *file = path ? join(path, f->plan->identifier, LIBRARY_SUFFIX, "", "") : NULL;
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
    char *resources = join(loop->resources, f->plan->folder, "/resources/", "", "");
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
            c->instance = f->v2.instantiate(c->name, fmi2CoSimulation, f->plan->token, uri, callbacks, fmi2False,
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
            c->instance = f->v3.instantiate(c->name, f->plan->token, native, fmi3False,
                                            logging_on ? fmi3True : fmi3False, fmi3False, fmi3False, NULL, 0, c,
                                            component_logger3, NULL);
        free(native);
    }
    free(resources);
    if (!c->instance) {
        tcpa_log_error(loop->inst, "%s: component %s: instantiating the FMU %s (FMI %d.0) failed", loop->inst->name,
                       c->name, f->plan->identifier, f->fmi_version);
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
static int set_setting(Component *c, const LoopSetting *s) {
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
    for (j = 0; j < LOOP_PLAN.n_inputs; j++) {
        const double *value = variable(loop->inst, LOOP_PLAN.n_outputs + j);
        double *slot = &loop->slots[LOOP_PLAN.input_slot[j]];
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
    while (loop->next_event < LOOP_PLAN.n_events && LOOP_PLAN.events[loop->next_event].k <= loop->k) {
        const LoopEvent *e = &LOOP_PLAN.events[loop->next_event++];
        Component *c = &loop->components[e->component];
        if (e->k < loop->k) continue; /* not reached: points are visited one by one from 0 */
        tcpa_log_info(loop->inst, "%s: event at t = %.17g s: %s value reference %u", loop->inst->name,
                      cosim_time(&loop->plan, loop->k), c->name, e->value.vr);
        if (set_setting(c, &e->value) != 0) return -1;
    }
    return core_failed(loop, cosim_point(&loop->plan, loop->k, &failure), &failure);
}

/* ---- the model's hooks (runtime.h) ---------------------------------------------------------- */

#define ALLOC(ptr, n) (((ptr) = calloc((n) ? (n) : 1, sizeof(*(ptr)))) == NULL)

void model_free(Instance *inst) {
    Loop *loop = (Loop *)inst->external;
    size_t i;
    if (!loop) return;
    for (i = 0; loop->components && i < LOOP_PLAN.n_components; i++) {
        Component *c = &loop->components[i];
        if (c->instance) {
            if (c->fmu->fmi_version == 2) c->fmu->v2.free_instance(c->instance);
            else c->fmu->v3.free_instance(c->instance);
        }
        free(c->callbacks);
        if (loop->cosim) free(loop->cosim[i].input);
    }
    for (i = 0; loop->fmus && i < LOOP_PLAN.n_fmus; i++)
        if (loop->fmus[i].library) library_close(loop->fmus[i].library);
    free(loop->fmus);
    free(loop->components);
    free(loop->cosim);
    free(loop->slots);
    free(loop->resources);
    free(loop);
    inst->external = NULL;
}

/* The plan's component FMUs loaded and instantiated; the export made them of the loop's FMI version. */
int model_instantiate(Instance *inst, const char *resources, int fmi_version) {
    Loop *loop = calloc(1, sizeof(Loop));
    size_t i, n;
    (void)fmi_version;
    if (!loop) return -1;
    inst->external = loop;
    loop->inst = inst;
    if (!resources || !*resources) {
        tcpa_log_error(inst, "%s: no resource location: the component FMUs are in resources/", inst->name);
        return -1;
    }
    n = strlen(resources);
    loop->resources = join(resources, n && resources[n - 1] != '/' && resources[n - 1] != '\\' ? "/" : "", "", "", "");
    if (!loop->resources || ALLOC(loop->fmus, LOOP_PLAN.n_fmus) || ALLOC(loop->components, LOOP_PLAN.n_components) ||
        ALLOC(loop->cosim, LOOP_PLAN.n_components) || ALLOC(loop->slots, LOOP_PLAN.n_slots)) {
        tcpa_log_error(inst, "%s: out of memory", inst->name);
        return -1;
    }
    for (i = 0; i < LOOP_PLAN.n_fmus; i++) {
        loop->fmus[i].plan = &LOOP_PLAN.fmus[i];
        loop->fmus[i].fmi_version = LOOP_PLAN.fmus[i].fmi_version;
        if (load_fmu(loop, &loop->fmus[i]) != 0) return -1;
    }
    for (i = 0; i < LOOP_PLAN.n_components; i++) {
        Component *c = &loop->components[i];
        CosimComponent *e = &loop->cosim[i];
        c->loop = loop;
        c->plan = &LOOP_PLAN.components[i];
        c->name = c->plan->name;
        c->fmu = &loop->fmus[c->plan->fmu];
        *e = c->plan->ports;
        e->instance = c;
        e->get_real = get_real;
        e->set_real = set_real;
        e->do_step = do_step;
        if (ALLOC(e->input, e->n_inputs)) {
            tcpa_log_error(inst, "%s: out of memory", inst->name);
            return -1;
        }
        if (instantiate_component(loop, c) != 0) return -1;
    }
    loop->plan.components = loop->cosim;
    loop->plan.n_components = LOOP_PLAN.n_components;
    loop->plan.slots = loop->slots;
    loop->plan.step = LOOP_PLAN.step;
    tcpa_log_info(inst, "%s: %u components, step %.17g s, %u outputs, %u inputs, %u events", inst->name,
                  (unsigned)LOOP_PLAN.n_components, LOOP_PLAN.step, (unsigned)LOOP_PLAN.n_outputs,
                  (unsigned)LOOP_PLAN.n_inputs, (unsigned)LOOP_PLAN.n_events);
    return 0;
}

int model_reset(Instance *inst) {
    Loop *loop = (Loop *)inst->external;
    size_t i;
    for (i = 0; i < LOOP_PLAN.n_components; i++) {
        Component *c = &loop->components[i];
        if (CALL(c, "fmi2Reset", "fmi3Reset", c->fmu->v2.reset(c->instance), c->fmu->v3.reset(c->instance)) != 0)
            return -1;
    }
    memset(loop->slots, 0, LOOP_PLAN.n_slots * sizeof(double));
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
    for (i = 0; i < LOOP_PLAN.n_components; i++) {
        Component *c = &loop->components[i];
        Fmu *f = c->fmu;
        if (f->fmi_version == 2 &&
            check(c, "fmi2SetupExperiment", (int)f->v2.setup_experiment(c->instance, fmi2False, 0.0, t0, fmi2False, 0.0)))
            return 1;
        for (j = 0; j < c->plan->n_start; j++)
            if (set_setting(c, &c->plan->start[j]) != 0) return 1;
        if (CALL(c, "fmi2EnterInitializationMode", "fmi3EnterInitializationMode", f->v2.enter_initialization(c->instance),
                 f->v3.enter_initialization(c->instance, fmi3False, 0.0, t0, fmi3False, 0.0)) != 0)
            return 1;
    }
    for (i = 0; i < LOOP_PLAN.n_components; i++) {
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
    for (i = 0; i < LOOP_PLAN.n_outputs; i++) *variable(inst, i) = loop->slots[LOOP_PLAN.output_slot[i]];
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
