/*
 * The binary a host loads: it exports the FMI 2.0 co-simulation functions and has no Python
 * symbols of its own, so it loads in any process. At the first fmi2Instantiate it makes the
 * Python library's symbols available (a Python host already has them; a C host gets the
 * library the FMU was built with, opened globally, so that numpy's and scipy's extension
 * modules find them), then opens the C layer over the Python unit (irb140_fmi2.c, built as
 * IRB140_IMPL next to this file) and forwards every call to it.
 *
 * Compile-time definitions: IRB140_IMPL (the layer's file name), IRB140_LIBPYTHON (the
 * Python library, an absolute path) and IRB140_LIBPYTHON_NAME (its soname).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "fmi2_types.h"

static void *impl = NULL;
static char load_error[2048] = "";
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

static int load_impl(void) {
    pthread_mutex_lock(&lock);
    if (!impl) {
        if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized")) {
            void *py = dlopen(IRB140_LIBPYTHON, RTLD_NOW | RTLD_GLOBAL);
            if (!py) py = dlopen(IRB140_LIBPYTHON_NAME, RTLD_NOW | RTLD_GLOBAL);
            if (!py) {
                snprintf(load_error, sizeof load_error, "cannot load the Python library %s: %s", IRB140_LIBPYTHON,
                         dlerror());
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
        if (!impl) snprintf(load_error, sizeof load_error, "cannot load %s: %s", path, dlerror());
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
            functions->logger(functions->componentEnvironment, instanceName ? instanceName : "", fmi2Fatal,
                              "logStatusFatal", message);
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
