/* A minimal FMI 2.0 co-simulation importer in plain C (no Python anywhere in the process).
 *
 * It loads the linux64 binary of a native tcpa-fmi FMU with dlopen, resolves the FMI functions
 * it calls with dlsym, replays the FMU's Cross-Check case and prints the final output values:
 *
 *   importer LIBRARY GUID RESOURCES_URI INPUT_CSV OPT_FILE [in:NAME=VR ...] [out:NAME=VR ...] [step:H]
 *
 *   LIBRARY        binaries/linux64/<Name>.so of the extracted FMU
 *   GUID           the guid of its modelDescription.xml
 *   RESOURCES_URI  file URI of its resources folder (given to fmi2Instantiate)
 *   INPUT_CSV      <Name>_in.csv: a "time" column, then one column per input; "-" for none.
 *                  Inputs are held piecewise: at time t the last row whose time is <= t (up to a
 *                  relative 1e-9, as FMPy's math.isclose) applies, so at a repeated time the row
 *                  after the jump wins (FMPy's "after event" value).
 *   OPT_FILE       <Name>_ref.opt: StartTime and StopTime
 *   in:NAME=VR     value reference of the Real input in CSV column NAME (every column needs one)
 *   out:NAME=VR    a Real output to print at the stop time
 *   step:H         communication step [s], default 0.001 (the controllers' Ts)
 *
 * It steps with a fixed communication step h, at t_k = StartTime + k h, and prints
 * one line "NAME VALUE" (%.17g) per output.  Exit status 0 on success; any FMI call that does not
 * return fmi2OK ends it with a message on stderr and status 1 (2 for usage and file errors, 3 if
 * the library or one of its dependencies defines Py_Initialize: a Python interpreter in the process).
 */
#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

#define DEFAULT_STEP 0.001
#define MAX_SIGNALS 64
#define MAX_LINE 8192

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

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s (status %d): ", category ? category : "", instance ? instance : "", (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void *resolve(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "importer: %s not found: %s\n", name, dlerror());
        exit(1);
    }
    return f;
}

static void check(fmi2Status status, const char *call) {
    if (status != fmi2OK) {
        fprintf(stderr, "importer: %s returned status %d\n", call, (int)status);
        exit(1);
    }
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

static void set_inputs(fmi2SetRealTYPE *set_real, fmi2Component c, const InputTable *table, double t) {
    fmi2ValueReference vrs[MAX_SIGNALS];
    size_t row;
    int i;
    if (table->n_columns == 0) return;
    row = held_row(table, t);
    for (i = 0; i < table->n_columns; i++) vrs[i] = table->columns[i].vr;
    check(set_real(c, vrs, (size_t)table->n_columns, &table->values[row * (size_t)table->n_columns]),
          "fmi2SetReal");
}

int main(int argc, char **argv) {
    Signal given[MAX_SIGNALS], outputs[MAX_SIGNALS];
    fmi2ValueReference out_vrs[MAX_SIGNALS];
    double out_values[MAX_SIGNALS], start, stop, step = DEFAULT_STEP;
    int n_given = 0, n_outputs = 0, i;
    long k, n_steps;
    InputTable table;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    void *lib;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization;
    fmi2ExitInitializationModeTYPE *exit_initialization;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;

    if (argc < 6) {
        fprintf(stderr, "usage: %s LIBRARY GUID RESOURCES_URI INPUT_CSV|- OPT_FILE [in:NAME=VR ...] "
                        "[out:NAME=VR ...] [step:H]\n", argv[0]);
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
        if ((!is_in && !is_out) || (is_in ? n_given : n_outputs) >= MAX_SIGNALS ||
            parse_signal(argv[i] + (is_in ? 3 : 4), sig) != 0) {
            fprintf(stderr, "importer: bad argument '%s' (expected in:NAME=VR, out:NAME=VR or step:H)\n", argv[i]);
            return 2;
        }
        if (is_in) n_given++;
        else n_outputs++;
    }
    if (strcmp(argv[4], "-") == 0) memset(&table, 0, sizeof(table));
    else read_inputs(argv[4], given, n_given, &table);
    read_opt(argv[5], &start, &stop);

    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "importer: dlopen %s: %s\n", argv[1], dlerror());
        return 1;
    }
    /* dlsym on the handle searches the library and everything it loaded: no Python among them */
    if (dlsym(lib, "Py_IsInitialized") || dlsym(lib, "Py_Initialize")) {
        fprintf(stderr, "importer: %s brings a Python interpreter into the process\n", argv[1]);
        return 3;
    }
    instantiate = (fmi2InstantiateTYPE *)resolve(lib, "fmi2Instantiate");
    setup_experiment = (fmi2SetupExperimentTYPE *)resolve(lib, "fmi2SetupExperiment");
    enter_initialization = (fmi2EnterInitializationModeTYPE *)resolve(lib, "fmi2EnterInitializationMode");
    exit_initialization = (fmi2ExitInitializationModeTYPE *)resolve(lib, "fmi2ExitInitializationMode");
    set_real = (fmi2SetRealTYPE *)resolve(lib, "fmi2SetReal");
    get_real = (fmi2GetRealTYPE *)resolve(lib, "fmi2GetReal");
    do_step = (fmi2DoStepTYPE *)resolve(lib, "fmi2DoStep");
    terminate = (fmi2TerminateTYPE *)resolve(lib, "fmi2Terminate");
    free_instance = (fmi2FreeInstanceTYPE *)resolve(lib, "fmi2FreeInstance");

    c = instantiate("importer", fmi2CoSimulation, argv[2], argv[3], &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "importer: fmi2Instantiate failed\n");
        return 1;
    }
    check(setup_experiment(c, fmi2False, 0.0, start, fmi2True, stop), "fmi2SetupExperiment");
    check(enter_initialization(c), "fmi2EnterInitializationMode");
    set_inputs(set_real, c, &table, start);
    check(exit_initialization(c), "fmi2ExitInitializationMode");

    n_steps = lround((stop - start) / step);
    for (k = 0; k < n_steps; k++) {
        double t = start + (double)k * step;
        set_inputs(set_real, c, &table, t);
        check(do_step(c, t, step, fmi2True), "fmi2DoStep");
    }
    for (i = 0; i < n_outputs; i++) out_vrs[i] = outputs[i].vr;
    if (n_outputs > 0) check(get_real(c, out_vrs, (size_t)n_outputs, out_values), "fmi2GetReal");
    for (i = 0; i < n_outputs; i++) printf("%s %.17g\n", outputs[i].name, out_values[i]);

    check(terminate(c), "fmi2Terminate");
    free_instance(c);
    free(table.time);
    free(table.values);
    dlclose(lib);
    return 0;
}
