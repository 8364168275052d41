/*
 * A minimal FMI 2.0 co-simulation host in C (for the tests): it loads FMUs with dlopen,
 * sets parameters, initialises them, steps a system in Gauss-Seidel order at a fixed step,
 * prints the outputs it is asked to record, then terminates and frees every instance.
 *
 * Gauss-Seidel at each communication point t_k: the units of the order but the last
 * (feed-through units) get their inputs, their outputs are read at once, then they step;
 * the last unit (the state unit) is recorded at t_k, gets its inputs and steps.
 *
 * Usage: fmi2_host SYSTEM.txt > recording.txt
 *
 * The system file, one directive per line (fields separated by single spaces):
 *   unit NAME DIR MODEL_IDENTIFIER GUID      an extracted FMU (DIR holds modelDescription.xml)
 *   real|integer|boolean NAME VR VALUE       a start value, set before initialisation
 *   string NAME VR TEXT...                   a String start value (the rest of the line)
 *   connect SRC_NAME SRC_VR DST_NAME DST_VR  a Real connection
 *   order NAME...                            the stepping order (state units last)
 *   record NAME VR                           a Real output printed every step
 *   stop NAME VR                             a Boolean output that ends the run
 *   step H                                   the communication step (s)
 *   steps N                                  the largest number of steps
 *
 * Every FMI call is checked; the exit status is 0 only if every call returned fmi2OK. The wall
 * time of the stepping loop goes to stderr ("host: N steps in T s"): with nothing recorded, the
 * loop's own speed (the benchmarks' C master). The same source builds for Linux (dlopen, the
 * FMUs' binaries/linux64) and for Windows (LoadLibrary, binaries/win64; cross-compiled with
 * mingw-w64 and run under wine in the tests).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#if defined(_WIN32)
#include <windows.h>
#define PLATFORM "win64"
#define SUFFIX "dll"
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *library_symbol(Library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static const char *library_error(void) { return "LoadLibrary failed"; }
static double now(void) {
    LARGE_INTEGER f, c;
    QueryPerformanceFrequency(&f);
    QueryPerformanceCounter(&c);
    return (double)c.QuadPart / (double)f.QuadPart;
}
#else
#include <dlfcn.h>
#define PLATFORM "linux64"
#define SUFFIX "so"
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *library_symbol(Library lib, const char *name) { return dlsym(lib, name); }
static const char *library_error(void) { return dlerror(); }
static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
#endif

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    char name[64];
    Library lib;
    fmi2Component c;
    fmi2Component (*instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    fmi2Status (*setupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
    fmi2Status (*enterInit)(fmi2Component);
    fmi2Status (*exitInit)(fmi2Component);
    fmi2Status (*setReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    fmi2Status (*getReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    fmi2Status (*setInteger)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Integer *);
    fmi2Status (*setBoolean)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Boolean *);
    fmi2Status (*getBoolean)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Boolean *);
    fmi2Status (*setString)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2String *);
    fmi2Status (*doStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*terminate)(fmi2Component);
    void (*freeInstance)(fmi2Component);
} Unit;

typedef struct { int src, dst; fmi2ValueReference svr, dvr; } Connection;

#define MAX_UNITS 8
#define MAX_CONN 128
#define MAX_REC 64

static Unit units[MAX_UNITS];
static int n_units = 0;
static Connection conns[MAX_CONN];
static int n_conns = 0;
static int order[MAX_UNITS], n_order = 0;
static int rec_unit[MAX_REC];
static fmi2ValueReference rec_vr[MAX_REC];
static int n_rec = 0;
static int failures = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s (status %d): ", name ? name : "?", category ? category : "", (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fprintf(stderr, "\n");
}

static void check(fmi2Status status, const char *what, const char *unit) {
    if (status != fmi2OK) {
        fprintf(stderr, "host: %s of %s returned status %d\n", what, unit, (int)status);
        failures++;
    }
}

static void *symbol(Unit *u, const char *name) {
    void *f = library_symbol(u->lib, name);
    if (!f) {
        fprintf(stderr, "host: %s has no symbol %s\n", u->name, name);
        exit(2);
    }
    return f;
}

static int find_unit(const char *name) {
    for (int i = 0; i < n_units; i++)
        if (strcmp(units[i].name, name) == 0) return i;
    fprintf(stderr, "host: no unit %s\n", name);
    exit(2);
}

static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

static void load(const char *name, const char *dir, const char *id, const char *guid) {
    char path[4096], uri[4200];
    Unit *u = &units[n_units];
    snprintf(u->name, sizeof u->name, "%s", name);
    snprintf(path, sizeof path, "%s/binaries/" PLATFORM "/%s." SUFFIX, dir, id);
    u->lib = open_library(path);
    if (!u->lib) {
        fprintf(stderr, "host: cannot load %s: %s\n", path, library_error());
        exit(2);
    }
    u->instantiate = symbol(u, "fmi2Instantiate");
    u->setupExperiment = symbol(u, "fmi2SetupExperiment");
    u->enterInit = symbol(u, "fmi2EnterInitializationMode");
    u->exitInit = symbol(u, "fmi2ExitInitializationMode");
    u->setReal = symbol(u, "fmi2SetReal");
    u->getReal = symbol(u, "fmi2GetReal");
    u->setInteger = symbol(u, "fmi2SetInteger");
    u->setBoolean = symbol(u, "fmi2SetBoolean");
    u->getBoolean = symbol(u, "fmi2GetBoolean");
    u->setString = symbol(u, "fmi2SetString");
    u->doStep = symbol(u, "fmi2DoStep");
    u->terminate = symbol(u, "fmi2Terminate");
    u->freeInstance = symbol(u, "fmi2FreeInstance");
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    u->c = u->instantiate(name, fmi2CoSimulation, guid, uri, &callbacks, 0, 1);
    if (!u->c) {
        fprintf(stderr, "host: fmi2Instantiate of %s failed\n", name);
        exit(3);
    }
    n_units++;
}

int main(int argc, char **argv) {
    char line[1 << 16];
    double h = 0.004;
    long max_steps = 1000;
    int stop_unit = -1;
    fmi2ValueReference stop_vr = 0;
    if (argc != 2) {
        fprintf(stderr, "usage: %s SYSTEM.txt\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "r");
    if (!f) {
        perror(argv[1]);
        return 2;
    }
    while (fgets(line, sizeof line, f)) {
        char kind[16], a[4096], b[4096], c[4096], d[4096];
        line[strcspn(line, "\n")] = 0;
        if (sscanf(line, "%15s", kind) != 1) continue;
        if (strcmp(kind, "unit") == 0 && sscanf(line, "unit %4095s %4095s %4095s %4095s", a, b, c, d) == 4) {
            load(a, b, c, d);
        } else if (strcmp(kind, "real") == 0 && sscanf(line, "real %4095s %4095s %4095s", a, b, c) == 3) {
            Unit *u = &units[find_unit(a)];
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            fmi2Real v = strtod(c, NULL);
            check(u->setReal(u->c, &vr, 1, &v), "fmi2SetReal", a);
        } else if (strcmp(kind, "integer") == 0 && sscanf(line, "integer %4095s %4095s %4095s", a, b, c) == 3) {
            Unit *u = &units[find_unit(a)];
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            fmi2Integer v = atoi(c);
            check(u->setInteger(u->c, &vr, 1, &v), "fmi2SetInteger", a);
        } else if (strcmp(kind, "boolean") == 0 && sscanf(line, "boolean %4095s %4095s %4095s", a, b, c) == 3) {
            Unit *u = &units[find_unit(a)];
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            fmi2Boolean v = atoi(c);
            check(u->setBoolean(u->c, &vr, 1, &v), "fmi2SetBoolean", a);
        } else if (strcmp(kind, "string") == 0 && sscanf(line, "string %4095s %4095s", a, b) == 2) {
            Unit *u = &units[find_unit(a)];
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(b, NULL, 10);
            const char *text = line + strlen("string ") + strlen(a) + 1 + strlen(b) + 1;
            check(u->setString(u->c, &vr, 1, &text), "fmi2SetString", a);
        } else if (strcmp(kind, "connect") == 0 && sscanf(line, "connect %4095s %4095s %4095s %4095s", a, b, c, d) == 4) {
            conns[n_conns].src = find_unit(a);
            conns[n_conns].svr = (fmi2ValueReference)strtoul(b, NULL, 10);
            conns[n_conns].dst = find_unit(c);
            conns[n_conns].dvr = (fmi2ValueReference)strtoul(d, NULL, 10);
            n_conns++;
        } else if (strcmp(kind, "order") == 0) {
            char *tok = strtok(line + strlen("order"), " ");
            while (tok) {
                order[n_order++] = find_unit(tok);
                tok = strtok(NULL, " ");
            }
        } else if (strcmp(kind, "record") == 0 && sscanf(line, "record %4095s %4095s", a, b) == 2) {
            rec_unit[n_rec] = find_unit(a);
            rec_vr[n_rec++] = (fmi2ValueReference)strtoul(b, NULL, 10);
        } else if (strcmp(kind, "stop") == 0 && sscanf(line, "stop %4095s %4095s", a, b) == 2) {
            stop_unit = find_unit(a);
            stop_vr = (fmi2ValueReference)strtoul(b, NULL, 10);
        } else if (strcmp(kind, "step") == 0) {
            h = strtod(line + 5, NULL);
        } else if (strcmp(kind, "steps") == 0) {
            max_steps = strtol(line + 6, NULL, 10);
        } else {
            fprintf(stderr, "host: cannot read the line: %s\n", line);
            return 2;
        }
    }
    fclose(f);

    /* Initialise in the stepping order's reverse dependency: state units (last in the order)
       first, then each feed-through unit with its inputs from the units initialised before. */
    int initialised[MAX_UNITS] = {0};
    for (int pass = 0; pass < 2; pass++) {
        for (int k = n_order - 1; k >= 0; k--) {
            int i = order[k];
            int is_last = (k == n_order - 1);
            if ((pass == 0) != is_last) continue;
            Unit *u = &units[i];
            for (int j = 0; j < n_conns; j++) {
                if (conns[j].dst != i || !initialised[conns[j].src]) continue;
                Unit *s = &units[conns[j].src];
                fmi2Real v;
                check(s->getReal(s->c, &conns[j].svr, 1, &v), "fmi2GetReal", s->name);
                check(u->setReal(u->c, &conns[j].dvr, 1, &v), "fmi2SetReal", u->name);
            }
            check(u->setupExperiment(u->c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", u->name);
            check(u->enterInit(u->c), "fmi2EnterInitializationMode", u->name);
            check(u->exitInit(u->c), "fmi2ExitInitializationMode", u->name);
            initialised[i] = 1;
        }
    }

    /* Gauss-Seidel: each unit reads the latest outputs of its sources, then steps. */
    fmi2Real value[MAX_CONN];
    for (int j = 0; j < n_conns; j++) {
        Unit *s = &units[conns[j].src];
        check(s->getReal(s->c, &conns[j].svr, 1, &value[j]), "fmi2GetReal", s->name);
    }
    long k;
    const double started = now();
    for (k = 0; k < max_steps; k++) {
        double t = k * h;
        int done = 0;
        for (int m = 0; m < n_order; m++) {
            int i = order[m];
            Unit *u = &units[i];
            for (int j = 0; j < n_conns; j++)
                if (conns[j].dst == i) check(u->setReal(u->c, &conns[j].dvr, 1, &value[j]), "fmi2SetReal", u->name);
            if (m < n_order - 1) { /* feed-through: its outputs of t_k, then its step */
                for (int j = 0; j < n_conns; j++)
                    if (conns[j].src == i) check(u->getReal(u->c, &conns[j].svr, 1, &value[j]), "fmi2GetReal", u->name);
                if (stop_unit == i) check(u->getBoolean(u->c, &stop_vr, 1, &done), "fmi2GetBoolean", u->name);
                check(u->doStep(u->c, t, h, 1), "fmi2DoStep", u->name);
            } else { /* the state unit: recorded at t_k, then it steps to t_k+1 */
                if (n_rec) {
                    printf("%.17g", t);
                    for (int r = 0; r < n_rec; r++) {
                        fmi2Real v;
                        check(units[rec_unit[r]].getReal(units[rec_unit[r]].c, &rec_vr[r], 1, &v), "fmi2GetReal", "record");
                        printf(" %.17g", v);
                    }
                    printf("\n");
                }
                check(u->doStep(u->c, t, h, 1), "fmi2DoStep", u->name);
                for (int j = 0; j < n_conns; j++)
                    if (conns[j].src == i) check(u->getReal(u->c, &conns[j].svr, 1, &value[j]), "fmi2GetReal", u->name);
            }
        }
        if (done) {
            k++;
            goto finished;
        }
    }
finished:;
    const double elapsed = now() - started;
    fflush(stdout);
    for (int i = 0; i < n_units; i++) {
        check(units[i].terminate(units[i].c), "fmi2Terminate", units[i].name);
        units[i].freeInstance(units[i].c);
    }
    fprintf(stderr, "host: %ld steps in %.6f s, %d failed calls\n", k, elapsed, failures);
    return failures ? 1 : 0;
}
