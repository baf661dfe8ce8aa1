/* A minimal FMI 2.0 / FMI 3.0 co-simulation importer in plain C (no Python anywhere in the process).
 *
 * It loads the binary of a native tcpa-fmi FMU (dlopen on Linux, LoadLibrary on Windows, where the test
 * runs its Windows build under wine), resolves the FMI functions it calls, replays the FMU's Cross-Check
 * case and prints the final output values:
 *
 *   importer LIBRARY TOKEN RESOURCES INPUT_CSV OPT_FILE [in:NAME=VR ...] [out:NAME=VR ...] [step:H] [fmi:3]
 *            [trace:FILE]
 *   importer @JOBS
 *
 *   LIBRARY        binaries/<platform>/<Name>.so|.dll of the extracted FMU
 *   TOKEN          the guid (FMI 2.0) or instantiationToken (FMI 3.0) of its modelDescription.xml
 *   RESOURCES      FMI 2.0: file URI of its resources folder (given to fmi2Instantiate); FMI 3.0: the folder's
 *                  path (with its trailing separator), or "-" for none
 *   INPUT_CSV      <Name>_in.csv: a "time" column, then one column per input; "-" for none.
 *                  Inputs are held piecewise: at time t the last row whose time is <= t (up to a
 *                  relative 1e-9, as FMPy's math.isclose) applies, so at a repeated time the row
 *                  after the jump wins (FMPy's "after event" value).
 *   OPT_FILE       <Name>_ref.opt: StartTime and StopTime
 *   in:NAME=VR     value reference of the Real input in CSV column NAME (every column needs one)
 *   out:NAME=VR    a Real (FMI 3.0: Float64) output to print at the stop time
 *   step:H         communication step [s], default 0.001 (the controllers' Ts)
 *   fmi:3          the FMU is an FMI 3.0 FMU (default: FMI 2.0)
 *   trace:FILE     also write the outputs at every communication point (from the start time, after
 *                  initialisation) into FILE: one line per point, each value's 64 bits in hexadecimal, so that
 *                  two runs compare bit for bit without a decimal conversion in between
 *   @JOBS          one run per line of the file JOBS, its arguments separated by tabs; each run's output is
 *                  preceded by a line "== N" (N = 1, 2, ...): many FMUs in one process (one wine start-up)
 *
 * It steps with a fixed communication step h, at t_k = StartTime + k h, and prints
 * one line "NAME VALUE" (%.17g) per output.  Exit status 0 on success; any FMI call that does not
 * return OK ends it with a message on stderr and status 1 (2 for usage and file errors, 3 if
 * the library or one of its dependencies defines Py_Initialize: a Python interpreter in the process).
 */
#define _POSIX_C_SOURCE 200809L

#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"
#include "fmi2_logger.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *library_symbol(Library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static const char *library_error(void) { return "LoadLibrary/GetProcAddress failed"; }
static void close_library(Library lib) { FreeLibrary(lib); }
#define strtok_r strtok_s
#else
#include <dlfcn.h>
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
/* on the handle, dlsym searches the library and everything it loaded */
static void *library_symbol(Library lib, const char *name) { return dlsym(lib, name); }
static const char *library_error(void) { return dlerror(); }
static void close_library(Library lib) { dlclose(lib); }
#endif

#define DEFAULT_STEP 0.001
#define MAX_SIGNALS 64
#define MAX_LINE 8192
#define MAX_ARGS 256

typedef struct {
    char name[128];
    fmi2ValueReference vr;
} Signal;

typedef struct {
    int n_columns;              /* inputs, without the time column */
    Signal columns[MAX_SIGNALS];
    size_t n_rows;
    double *time;               /* n_rows */
    double *values;             /* n_rows x n_columns */
} InputTable;

static void log_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "[%s] (status %d): %s\n", category ? category : "", (int)status, message ? message : "");
}

static void *resolve(Library lib, const char *name) {
    void *f = library_symbol(lib, name);
    if (!f) {
        fprintf(stderr, "importer: %s not found: %s\n", name, library_error());
        exit(1);
    }
    return f;
}


/* "NAME=VR" into sig; returns 0 on success. */
static int parse_signal(const char *text, Signal *sig) {
    const char *eq = strrchr(text, '=');
    char *end;
    unsigned long vr;
    size_t len;
    if (!eq || eq == text) return -1;
    len = (size_t)(eq - text);
    if (len >= sizeof(sig->name)) return -1;
    memcpy(sig->name, text, len);
    sig->name[len] = '\0';
    vr = strtoul(eq + 1, &end, 10);
    if (*end != '\0' || end == eq + 1) return -1;
    sig->vr = (fmi2ValueReference)vr;
    return 0;
}

static void strip(char *s) {
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == '\r' || s[n - 1] == ' ')) s[--n] = '\0';
}

/* Header field without surrounding blanks and quotes. */
static void unquote(const char *field, char *out, size_t size) {
    size_t n;
    while (*field == ' ') field++;
    n = strlen(field);
    while (n > 0 && field[n - 1] == ' ') n--;
    if (n >= 2 && field[0] == '"' && field[n - 1] == '"') {
        field++;
        n -= 2;
    }
    if (n >= size) n = size - 1;
    memcpy(out, field, n);
    out[n] = '\0';
}

static void read_inputs(const char *path, const Signal *given, int n_given, InputTable *table) {
    char line[MAX_LINE], name[128];
    size_t capacity = 0;
    char *field, *save;
    int i, column;
    FILE *f = fopen(path, "r");
    memset(table, 0, sizeof(*table));
    if (!f) {
        fprintf(stderr, "importer: cannot open %s\n", path);
        exit(2);
    }
    if (!fgets(line, sizeof(line), f)) {
        fprintf(stderr, "importer: %s is empty\n", path);
        exit(2);
    }
    strip(line);
    column = -1;
    for (field = strtok_r(line, ",", &save); field; field = strtok_r(NULL, ",", &save), column++) {
        unquote(field, name, sizeof(name));
        if (column < 0) {
            if (strcmp(name, "time") != 0) {
                fprintf(stderr, "importer: the first column of %s is '%s', not 'time'\n", path, name);
                exit(2);
            }
            continue;
        }
        if (column >= MAX_SIGNALS) {
            fprintf(stderr, "importer: %s has more than %d inputs\n", path, MAX_SIGNALS);
            exit(2);
        }
        for (i = 0; i < n_given && strcmp(given[i].name, name) != 0; i++) {}
        if (i == n_given) {
            fprintf(stderr, "importer: no value reference given for input column '%s' (in:%s=VR)\n", name, name);
            exit(2);
        }
        table->columns[column] = given[i];
    }
    table->n_columns = column;
    while (fgets(line, sizeof(line), f)) {
        char *p = line, *end;
        strip(line);
        if (!*line) continue;
        if (table->n_rows == capacity) {
            capacity = capacity ? 2 * capacity : 64;
            table->time = (double *)realloc(table->time, capacity * sizeof(double));
            table->values = (double *)realloc(table->values,
                                              capacity * (size_t)(table->n_columns ? table->n_columns : 1) * sizeof(double));
            if (!table->time || !table->values) {
                fprintf(stderr, "importer: out of memory\n");
                exit(2);
            }
        }
        for (i = -1; i < table->n_columns; i++) {
            double value = strtod(p, &end);
            if (end == p) {
                fprintf(stderr, "importer: %s row %u: bad number in column %d\n", path,
                        (unsigned)table->n_rows + 1, i + 1);
                exit(2);
            }
            if (i < 0) table->time[table->n_rows] = value;
            else table->values[table->n_rows * (size_t)table->n_columns + (size_t)i] = value;
            p = end;
            while (*p == ' ') p++;
            if (*p == ',') p++;
        }
        table->n_rows++;
    }
    fclose(f);
    if (table->n_rows == 0) {
        fprintf(stderr, "importer: %s has no rows\n", path);
        exit(2);
    }
}

/* Row held at time t: the last row with time <= t (within a relative 1e-9), the first row before it. */
static size_t held_row(const InputTable *table, double t) {
    size_t row = 0, i;
    for (i = 0; i < table->n_rows; i++) {
        double ti = table->time[i];
        if (ti <= t || fabs(ti - t) <= 1e-9 * fmax(fabs(ti), fabs(t))) row = i;
        else break;
    }
    return row;
}

static void read_opt(const char *path, double *start, double *stop) {
    char line[512];
    int have_stop = 0;
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "importer: cannot open %s\n", path);
        exit(2);
    }
    *start = 0.0;
    while (fgets(line, sizeof(line), f)) {
        char *comma = strchr(line, ',');
        if (!comma) continue;
        *comma = '\0';
        if (strcmp(line, "StartTime") == 0) *start = strtod(comma + 1, NULL);
        if (strcmp(line, "StopTime") == 0) {
            *stop = strtod(comma + 1, NULL);
            have_stop = 1;
        }
    }
    fclose(f);
    if (!have_stop) {
        fprintf(stderr, "importer: %s has no StopTime\n", path);
        exit(2);
    }
}

/* The FMI calls the replay makes, of an FMI 2.0 or an FMI 3.0 FMU. */
typedef struct {
    int fmi_version;
    void *instance;
    fmi2SetRealTYPE *set_real2;
    fmi2GetRealTYPE *get_real2;
    fmi2DoStepTYPE *do_step2;
    fmi3SetFloat64TYPE *set_real3;
    fmi3GetFloat64TYPE *get_real3;
    fmi3DoStepTYPE *do_step3;
} Slave;

static void check_status(int status, const char *call) {
    if (status != 0) { /* fmi2OK = fmi3OK = 0 */
        fprintf(stderr, "importer: %s returned status %d\n", call, status);
        exit(1);
    }
}

static void set_real(const Slave *s, const fmi2ValueReference vr[], size_t n, const double values[]) {
    if (s->fmi_version == 3) check_status((int)s->set_real3(s->instance, vr, n, values, n), "fmi3SetFloat64");
    else check_status((int)s->set_real2(s->instance, vr, n, values), "fmi2SetReal");
}

static void get_real(const Slave *s, const fmi2ValueReference vr[], size_t n, double values[]) {
    if (s->fmi_version == 3) check_status((int)s->get_real3(s->instance, vr, n, values, n), "fmi3GetFloat64");
    else check_status((int)s->get_real2(s->instance, vr, n, values), "fmi2GetReal");
}

static void do_step(const Slave *s, double t, double h) {
    if (s->fmi_version == 3) {
        fmi3Boolean event_needed, terminate, early_return;
        fmi3Float64 last_time;
        check_status((int)s->do_step3(s->instance, t, h, fmi3True, &event_needed, &terminate, &early_return,
                                      &last_time), "fmi3DoStep");
    } else {
        check_status((int)s->do_step2(s->instance, t, h, fmi2True), "fmi2DoStep");
    }
}

static void set_inputs(const Slave *s, const InputTable *table, double t) {
    fmi2ValueReference vrs[MAX_SIGNALS];
    size_t row;
    int i;
    if (table->n_columns == 0) return;
    row = held_row(table, t);
    for (i = 0; i < table->n_columns; i++) vrs[i] = table->columns[i].vr;
    set_real(s, vrs, (size_t)table->n_columns, &table->values[row * (size_t)table->n_columns]);
}

/* One line of the trace: the outputs' bits in hexadecimal. */
static void trace_point(FILE *trace, const Slave *s, const fmi2ValueReference vrs[], int n) {
    double values[MAX_SIGNALS];
    int i;
    if (!trace || n == 0) return;
    get_real(s, vrs, (size_t)n, values);
    for (i = 0; i < n; i++) {
        uint64_t bits;
        memcpy(&bits, &values[i], sizeof(bits));
        fprintf(trace, i ? " %016" PRIx64 : "%016" PRIx64, bits);
    }
    fputc('\n', trace);
}

/* One replay (the command line without @JOBS); returns the exit status. */
static int run(int argc, char **argv) {
    Signal given[MAX_SIGNALS], outputs[MAX_SIGNALS];
    fmi2ValueReference out_vrs[MAX_SIGNALS];
    double out_values[MAX_SIGNALS], start, stop, step = DEFAULT_STEP;
    int n_given = 0, n_outputs = 0, fmi_version = 2, i;
    long k, n_steps;
    InputTable table;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    const char *trace_path = NULL;
    FILE *trace = NULL;
    Library lib;
    Slave s;

    if (argc < 6) {
        fprintf(stderr, "usage: %s LIBRARY TOKEN RESOURCES INPUT_CSV|- OPT_FILE [in:NAME=VR ...] "
                        "[out:NAME=VR ...] [step:H] [fmi:3] [trace:FILE]\n       %s @JOBS\n", argv[0], argv[0]);
        return 2;
    }
    for (i = 6; i < argc; i++) {
        int is_in = strncmp(argv[i], "in:", 3) == 0, is_out = strncmp(argv[i], "out:", 4) == 0;
        Signal *sig = is_in ? &given[n_given] : &outputs[n_outputs];
        if (strncmp(argv[i], "step:", 5) == 0) {
            char *end;
            step = strtod(argv[i] + 5, &end);
            if (*end != '\0' || !(step > 0.0) || !isfinite(step)) {
                fprintf(stderr, "importer: bad step '%s'\n", argv[i] + 5);
                return 2;
            }
            continue;
        }
        if (strcmp(argv[i], "fmi:2") == 0 || strcmp(argv[i], "fmi:3") == 0) {
            fmi_version = argv[i][4] - '0';
            continue;
        }
        if (strncmp(argv[i], "trace:", 6) == 0 && argv[i][6]) {
            trace_path = argv[i] + 6;
            continue;
        }
        if ((!is_in && !is_out) || (is_in ? n_given : n_outputs) >= MAX_SIGNALS ||
            parse_signal(argv[i] + (is_in ? 3 : 4), sig) != 0) {
            fprintf(stderr, "importer: bad argument '%s' (expected in:NAME=VR, out:NAME=VR, step:H, fmi:2|3 or "
                            "trace:FILE)\n", argv[i]);
            return 2;
        }
        if (is_in) n_given++;
        else n_outputs++;
    }
    if (strcmp(argv[4], "-") == 0) memset(&table, 0, sizeof(table));
    else read_inputs(argv[4], given, n_given, &table);
    read_opt(argv[5], &start, &stop);
    for (i = 0; i < n_outputs; i++) out_vrs[i] = outputs[i].vr;

    lib = open_library(argv[1]);
    if (!lib) {
        fprintf(stderr, "importer: cannot load %s: %s\n", argv[1], library_error());
        return 1;
    }
    if (library_symbol(lib, "Py_IsInitialized") || library_symbol(lib, "Py_Initialize")) {
        fprintf(stderr, "importer: %s brings a Python interpreter into the process\n", argv[1]);
        return 3;
    }
    memset(&s, 0, sizeof(s));
    s.fmi_version = fmi_version;
    if (fmi_version == 3) {
        fmi3InstantiateCoSimulationTYPE *instantiate =
            (fmi3InstantiateCoSimulationTYPE *)resolve(lib, "fmi3InstantiateCoSimulation");
        s.set_real3 = (fmi3SetFloat64TYPE *)resolve(lib, "fmi3SetFloat64");
        s.get_real3 = (fmi3GetFloat64TYPE *)resolve(lib, "fmi3GetFloat64");
        s.do_step3 = (fmi3DoStepTYPE *)resolve(lib, "fmi3DoStep");
        s.instance = instantiate("importer", argv[2], strcmp(argv[3], "-") == 0 ? NULL : argv[3], fmi3False,
                                 fmi3False, fmi3False, fmi3False, NULL, 0, NULL, log_message, NULL);
        if (!s.instance) {
            fprintf(stderr, "importer: fmi3InstantiateCoSimulation failed\n");
            return 1;
        }
        check_status((int)((fmi3EnterInitializationModeTYPE *)resolve(lib, "fmi3EnterInitializationMode"))(
                         s.instance, fmi3False, 0.0, start, fmi3True, stop), "fmi3EnterInitializationMode");
        set_inputs(&s, &table, start);
        check_status((int)((fmi3ExitInitializationModeTYPE *)resolve(lib, "fmi3ExitInitializationMode"))(s.instance),
                     "fmi3ExitInitializationMode");
    } else {
        fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)resolve(lib, "fmi2Instantiate");
        s.set_real2 = (fmi2SetRealTYPE *)resolve(lib, "fmi2SetReal");
        s.get_real2 = (fmi2GetRealTYPE *)resolve(lib, "fmi2GetReal");
        s.do_step2 = (fmi2DoStepTYPE *)resolve(lib, "fmi2DoStep");
        s.instance = instantiate("importer", fmi2CoSimulation, argv[2], argv[3], &callbacks, fmi2False, fmi2False);
        if (!s.instance) {
            fprintf(stderr, "importer: fmi2Instantiate failed\n");
            return 1;
        }
        check_status((int)((fmi2SetupExperimentTYPE *)resolve(lib, "fmi2SetupExperiment"))(
                         s.instance, fmi2False, 0.0, start, fmi2True, stop), "fmi2SetupExperiment");
        check_status((int)((fmi2EnterInitializationModeTYPE *)resolve(lib, "fmi2EnterInitializationMode"))(s.instance),
                     "fmi2EnterInitializationMode");
        set_inputs(&s, &table, start);
        check_status((int)((fmi2ExitInitializationModeTYPE *)resolve(lib, "fmi2ExitInitializationMode"))(s.instance),
                     "fmi2ExitInitializationMode");
    }
    if (trace_path && !(trace = fopen(trace_path, "w"))) {
        fprintf(stderr, "importer: cannot write %s\n", trace_path);
        return 2;
    }

    n_steps = lround((stop - start) / step);
    trace_point(trace, &s, out_vrs, n_outputs);
    for (k = 0; k < n_steps; k++) {
        double t = start + (double)k * step;
        set_inputs(&s, &table, t);
        do_step(&s, t, step);
        trace_point(trace, &s, out_vrs, n_outputs);
    }
    if (trace) fclose(trace);
    if (n_outputs > 0) get_real(&s, out_vrs, (size_t)n_outputs, out_values);
    for (i = 0; i < n_outputs; i++) printf("%s %.17g\n", outputs[i].name, out_values[i]);

    if (fmi_version == 3) {
        check_status((int)((fmi3TerminateTYPE *)resolve(lib, "fmi3Terminate"))(s.instance), "fmi3Terminate");
        ((fmi3FreeInstanceTYPE *)resolve(lib, "fmi3FreeInstance"))(s.instance);
    } else {
        check_status((int)((fmi2TerminateTYPE *)resolve(lib, "fmi2Terminate"))(s.instance), "fmi2Terminate");
        ((fmi2FreeInstanceTYPE *)resolve(lib, "fmi2FreeInstance"))(s.instance);
    }
    free(table.time);
    free(table.values);
    close_library(lib);
    return 0;
}

/* @JOBS: one run per line, arguments separated by tabs. */
static int run_jobs(const char *program, const char *path) {
    static char line[MAX_LINE];
    char *args[MAX_ARGS], *field, *save;
    int job = 0, status = 0, n;
    FILE *f = fopen(path, "r");
    if (!f) {
        fprintf(stderr, "importer: cannot open %s\n", path);
        return 2;
    }
    while (status == 0 && fgets(line, sizeof(line), f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (!*line) continue;
        args[0] = (char *)program;
        n = 1;
        for (field = strtok_r(line, "\t", &save); field && n < MAX_ARGS; field = strtok_r(NULL, "\t", &save))
            args[n++] = field;
        printf("== %d\n", ++job);
        status = run(n, args);
        fflush(stdout);
    }
    fclose(f);
    return status;
}

int main(int argc, char **argv) {
    if (argc == 2 && argv[1][0] == '@') return run_jobs(argv[0], argv[1] + 1);
    return run(argc, argv);
}
