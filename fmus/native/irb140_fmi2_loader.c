/*
 * The binary a host loads for a Python unit: it exports the FMI 2.0 co-simulation functions and
 * has no Python symbols of its own, so it loads in any process. At the first fmi2Instantiate it
 * makes a Python library's symbols available, then opens the C layer over the Python unit
 * (irb140_fmi2.c, built as IRB140_IMPL next to this file) and forwards every call to it.
 *
 * Which Python. A Python host already has one in the process: it is used if it is the version
 * the unit was built for (IRB140_PYTHON_VERSION). A C host gets an interpreter found in this
 * order: the environment variable IRB140_PYTHON (a python executable), the interpreter the unit
 * was built with (IRB140_PYTHON_EXECUTABLE) if it still exists, then the python3 on the PATH.
 * That interpreter is asked (one short run) for its version, its shared library, its home and
 * its module search path, and whether numpy, scipy and pythonfmu import in it; its library is
 * opened globally (numpy's extension modules need its symbols) and the embedded interpreter
 * starts at its home with its search path (a virtual environment's site-packages included).
 * Where none is suitable, fmi2Instantiate fails with one fmi2Error line that says what is
 * missing and how to point the unit at a Python.
 *
 * Compile-time definitions: IRB140_IMPL (the layer's file name), IRB140_PYTHON_VERSION ("3.11"),
 * IRB140_PYTHON_EXECUTABLE (the build's interpreter, an absolute path).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2_types.h"

static void *impl = NULL;
static char load_error[2048] = "";
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

/* What the chosen interpreter said about itself. */
typedef struct {
    char executable[2048], version[32], library[2048], home[2048], missing[256];
    char *paths; /* its sys.path, one entry per line */
} Interpreter;

/* The question put to an interpreter: no single quotes (the command quotes it so). */
static const char *QUESTION =
    "import sys, os, sysconfig, importlib.util as u\n"
    "v = sysconfig.get_config_var\n"
    "name = v(\"INSTSONAME\") or v(\"LDLIBRARY\") or \"\"\n"
    "print(\"EXECUTABLE\", sys.executable)\n"
    "print(\"VERSION\", \"%d.%d\" % sys.version_info[:2])\n"
    "print(\"LIBRARY\", os.path.join(v(\"LIBDIR\") or \"\", name) if v(\"Py_ENABLE_SHARED\") else \"\")\n"
    "print(\"HOME\", sys.base_prefix)\n"
    "print(\"MISSING\", \" \".join(m for m in (\"numpy\", \"scipy\", \"pythonfmu\") if u.find_spec(m) is None))\n"
    "[print(\"PATH\", p) for p in sys.path if p]\n";

/* Ask `python` about itself; 0 when it answered (*it filled), -1 when it could not be run. */
static int ask(const char *python, Interpreter *it) {
    if (strchr(python, '\'')) return -1;
    size_t n = strlen(python) + strlen(QUESTION) + 64;
    char *command = malloc(n);
    if (!command) return -1;
    snprintf(command, n, "'%s' -I -c '%s' 2>/dev/null", python, QUESTION);
    FILE *pipe = popen(command, "r");
    free(command);
    if (!pipe) return -1;
    memset(it, 0, sizeof *it);
    size_t paths_len = 0;
    char line[4096];
    while (fgets(line, sizeof line, pipe)) {
        line[strcspn(line, "\n")] = 0;
        char *value = strchr(line, ' ');
        if (!value) value = line + strlen(line);
        else *value++ = 0;
        if (strcmp(line, "EXECUTABLE") == 0) snprintf(it->executable, sizeof it->executable, "%s", value);
        else if (strcmp(line, "VERSION") == 0) snprintf(it->version, sizeof it->version, "%s", value);
        else if (strcmp(line, "LIBRARY") == 0) snprintf(it->library, sizeof it->library, "%s", value);
        else if (strcmp(line, "HOME") == 0) snprintf(it->home, sizeof it->home, "%s", value);
        else if (strcmp(line, "MISSING") == 0) snprintf(it->missing, sizeof it->missing, "%s", value);
        else if (strcmp(line, "PATH") == 0) {
            size_t add = strlen(value) + 1;
            char *grown = realloc(it->paths, paths_len + add + 1);
            if (!grown) break;
            it->paths = grown;
            memcpy(it->paths + paths_len, value, add - 1);
            paths_len += add;
            it->paths[paths_len - 1] = '\n';
            it->paths[paths_len] = 0;
        }
    }
    const int status = pclose(pipe);
    if (status != 0 || !it->version[0]) {
        free(it->paths);
        it->paths = NULL;
        return -1;
    }
    return 0;
}

/* The first suitable interpreter of IRB140_PYTHON, the build's, the PATH's python3; 0 with *it
   set, else -1 with load_error saying why each was refused. */
static int find_interpreter(Interpreter *it) {
    const char *env = getenv("IRB140_PYTHON");
    const char *candidates[3] = {env && *env ? env : NULL, IRB140_PYTHON_EXECUTABLE, "python3"};
    const char *labels[3] = {"IRB140_PYTHON", "the build's interpreter", "python3 on the PATH"};
    char why[1500] = "";
    for (int i = 0; i < 3; i++) {
        if (!candidates[i]) continue;
        if (i == 1 && access(candidates[i], X_OK) != 0) {
            snprintf(why + strlen(why), sizeof why - strlen(why), "%s%s %s is gone", *why ? "; " : "", labels[i],
                     candidates[i]);
            continue;
        }
        if (ask(candidates[i], it) != 0) {
            snprintf(why + strlen(why), sizeof why - strlen(why), "%s%s (%s) does not run", *why ? "; " : "", labels[i],
                     candidates[i]);
            continue;
        }
        if (strcmp(it->version, IRB140_PYTHON_VERSION) != 0) {
            snprintf(why + strlen(why), sizeof why - strlen(why), "%s%s %s is Python %s, not %s", *why ? "; " : "",
                     labels[i], it->executable, it->version, IRB140_PYTHON_VERSION);
        } else if (!it->library[0]) {
            snprintf(why + strlen(why), sizeof why - strlen(why), "%s%s %s has no shared Python library", *why ? "; " : "",
                     labels[i], it->executable);
        } else if (it->missing[0]) {
            snprintf(why + strlen(why), sizeof why - strlen(why), "%s%s %s lacks %s", *why ? "; " : "", labels[i],
                     it->executable, it->missing);
        } else {
            return 0;
        }
        free(it->paths);
        it->paths = NULL;
    }
    snprintf(load_error, sizeof load_error,
             "no Python %s with numpy, scipy and pythonfmu for this unit (%s): set IRB140_PYTHON to such a python "
             "executable, or put one first on the PATH as python3",
             IRB140_PYTHON_VERSION, *why ? why : "none found");
    return -1;
}

static int load_impl(void) {
    pthread_mutex_lock(&lock);
    if (!impl) {
        Interpreter it;
        int started = 0;
        const char *(*version)(void) = (const char *(*)(void))dlsym(RTLD_DEFAULT, "Py_GetVersion");
        if (version && dlsym(RTLD_DEFAULT, "Py_IsInitialized")) {
            const char *v = version();
            const size_t n = strlen(IRB140_PYTHON_VERSION);
            if (strncmp(v, IRB140_PYTHON_VERSION, n) != 0 || (v[n] != '.' && v[n] != ' ')) {
                snprintf(load_error, sizeof load_error, "this process runs Python %.20s; the unit was built for Python %s",
                         v, IRB140_PYTHON_VERSION);
                pthread_mutex_unlock(&lock);
                return 0;
            }
            started = 1;
        } else {
            if (find_interpreter(&it) != 0) {
                pthread_mutex_unlock(&lock);
                return 0;
            }
            if (!dlopen(it.library, RTLD_NOW | RTLD_GLOBAL)) {
                snprintf(load_error, sizeof load_error, "cannot load the Python library %s of %s: %s", it.library,
                         it.executable, dlerror());
                free(it.paths);
                pthread_mutex_unlock(&lock);
                return 0;
            }
        }
        Dl_info info;
        char path[4096];
        if (!dladdr((void *)&load_impl, &info) || !info.dli_fname) {
            snprintf(load_error, sizeof load_error, "cannot locate this FMU's binary");
            pthread_mutex_unlock(&lock);
            return 0;
        }
        snprintf(path, sizeof path, "%s", info.dli_fname);
        char *slash = strrchr(path, '/');
        if (slash) slash[1] = 0; else path[0] = 0;
        strncat(path, IRB140_IMPL, sizeof path - strlen(path) - 1);
        impl = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        if (!impl) {
            snprintf(load_error, sizeof load_error, "cannot load %s: %s", path, dlerror());
        } else if (!started) {
            /* the interpreter to start: its home and its module search path */
            void (*environment)(const char *, const char *) =
                (void (*)(const char *, const char *))dlsym(impl, "irb140_python_environment");
            if (environment) environment(it.home, it.paths ? it.paths : "");
        }
        if (!started) free(it.paths);
    }
    pthread_mutex_unlock(&lock);
    return impl != NULL;
}

#define FORWARD(ret, name, params, args, fallback)                   \
    ret name params {                                                \
        typedef ret(*fn_t) params;                                   \
        static fn_t fn = NULL;                                       \
        if (!fn) {                                                   \
            if (!impl && !load_impl()) return fallback;              \
            fn = (fn_t)dlsym(impl, #name);                           \
            if (!fn) return fallback;                                \
        }                                                            \
        return fn args;                                              \
    }

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    typedef fmi2Component (*fn_t)(fmi2String, fmi2Type, fmi2String, fmi2String, const fmi2CallbackFunctions *,
                                  fmi2Boolean, fmi2Boolean);
    if (!impl && !load_impl()) {
        if (functions && functions->logger) {
            char message[2200];
            size_t j = 0;
            const char *prefix = "fmi2Instantiate: ";
            for (const char *p = prefix; *p && j < sizeof message - 1; p++) message[j++] = *p;
            for (const char *p = load_error; *p && j < sizeof message - 2; p++) { /* no format directives */
                message[j++] = *p;
                if (*p == '%') message[j++] = '%';
            }
            message[j] = 0;
            functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Error,
                              "logStatusError", message);
        }
        return NULL;
    }
    fn_t fn = (fn_t)dlsym(impl, "fmi2Instantiate");
    return fn ? fn(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn) : NULL;
}

void fmi2FreeInstance(fmi2Component c) {
    typedef void (*fn_t)(fmi2Component);
    if (!impl || !c) return;
    fn_t fn = (fn_t)dlsym(impl, "fmi2FreeInstance");
    if (fn) fn(c);
}

FORWARD(fmi2Status, fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]),
        (c, on, n, cats), fmi2Error)
FORWARD(fmi2Status, fmi2SetupExperiment,
        (fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1),
        (c, td, tol, t0, sd, t1), fmi2Error)
FORWARD(fmi2Status, fmi2EnterInitializationMode, (fmi2Component c), (c), fmi2Error)
FORWARD(fmi2Status, fmi2ExitInitializationMode, (fmi2Component c), (c), fmi2Error)
FORWARD(fmi2Status, fmi2Terminate, (fmi2Component c), (c), fmi2Error)
FORWARD(fmi2Status, fmi2Reset, (fmi2Component c), (c), fmi2Error)
FORWARD(fmi2Status, fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]),
        (c, vr, n, v), fmi2Error)
FORWARD(fmi2Status, fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]),
        (c, vr, n, v), fmi2Error)
FORWARD(fmi2Status, fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]),
        (c, vr, n, v), fmi2Error)
FORWARD(fmi2Status, fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]),
        (c, vr, n, v), fmi2Error)
FORWARD(fmi2Status, fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]),
        (c, vr, n, v), fmi2Error)
FORWARD(fmi2Status, fmi2SetInteger,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]), (c, vr, n, v), fmi2Error)
FORWARD(fmi2Status, fmi2SetBoolean,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]), (c, vr, n, v), fmi2Error)
FORWARD(fmi2Status, fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]),
        (c, vr, n, v), fmi2Error)
FORWARD(fmi2Status, fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s), fmi2Error)
FORWARD(fmi2Status, fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s), fmi2Error)
FORWARD(fmi2Status, fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s), fmi2Error)
FORWARD(fmi2Status, fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *n), (c, s, n), fmi2Error)
FORWARD(fmi2Status, fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n), (c, s, b, n),
        fmi2Error)
FORWARD(fmi2Status, fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s),
        (c, b, n, s), fmi2Error)
FORWARD(fmi2Status, fmi2GetDirectionalDerivative,
        (fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference z[], size_t nz,
         const fmi2Real du[], fmi2Real dz[]),
        (c, u, nu, z, nz, du, dz), fmi2Error)
FORWARD(fmi2Status, fmi2SetRealInputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]),
        (c, vr, n, o, v), fmi2Error)
FORWARD(fmi2Status, fmi2GetRealOutputDerivatives,
        (fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]),
        (c, vr, n, o, v), fmi2Error)
FORWARD(fmi2Status, fmi2DoStep, (fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set), (c, t, h, no_set),
        fmi2Error)
FORWARD(fmi2Status, fmi2CancelStep, (fmi2Component c), (c), fmi2Error)
FORWARD(fmi2Status, fmi2GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *v), (c, s, v), fmi2Error)
FORWARD(fmi2Status, fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *v), (c, s, v), fmi2Error)
FORWARD(fmi2Status, fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *v), (c, s, v),
        fmi2Error)
FORWARD(fmi2Status, fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v), (c, s, v),
        fmi2Error)
FORWARD(fmi2Status, fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *v), (c, s, v),
        fmi2Error)
