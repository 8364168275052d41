/*
 * The FMI 2.0 co-simulation interface of the IRB140 units: a C layer over the unit's Python class.
 *
 * pythonfmu builds the FMU (model description, resources, the Python class); this file replaces
 * its native export library on Linux, compiled for each unit at build time (fmus/build.py), to
 * keep the FMI 2.0 contract in any host:
 *
 *  - it is opened by the loader (irb140_fmi2_loader.c), which has made the Python library's
 *    symbols available first, so a C host needs no LD_PRELOAD;
 *  - fmi2Instantiate refuses a GUID other than the model description's, and a model exchange
 *    instance;
 *  - an exception raised by the Python class is an fmi2Error (or the status the exception names:
 *    FmiDiscard, FmiFatal), logged with its message; the instance stays usable, as the standard
 *    allows after fmi2Error (get, terminate, reset, free);
 *  - the embedded interpreter is never finalised: an interpreter that imported numpy cannot be
 *    finalised and started again, and the process's own exit releases it.
 *
 * Compile-time definitions: IRB140_GUID, IRB140_MODULE (the slave module), IRB140_CLASS,
 * IRB140_PYTHON_HOME (the prefix of the Python the FMU was built with, where the loader chose no
 * other interpreter).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_types.h"
#include "fmi2_resources.h"

#ifndef IRB140_GUID
#error "IRB140_GUID must be defined"
#endif

/* A copy of the host's callbacks (fmi2CallbackFunctions has const members). */
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} Callbacks;

/* The unit's methods the C functions call, looked up once per unit instance (bind_slave). */
typedef enum {
    M_SETUP_EXPERIMENT, M_ENTER_INITIALIZATION, M_EXIT_INITIALIZATION, M_TERMINATE, M_DO_STEP,
    M_GET_REAL, M_GET_INTEGER, M_GET_BOOLEAN, M_GET_STRING, M_SET_REAL, M_SET_INTEGER, M_SET_BOOLEAN,
    M_SET_STRING, M_COUNT
} Method;

static const char *const METHOD_NAMES[M_COUNT] = {
    "setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "terminate", "do_step",
    "get_real", "get_integer", "get_boolean", "get_string", "set_real", "set_integer", "set_boolean",
    "set_string",
};

/* An accessor the unit bound to one list of value references (its bound_getter / bound_setter):
   a host that reads and writes the same lists at every step skips building the list and the
   unit's lookup of its variables. */
enum { ACCESSORS = 12, ACCESSOR_VRS = 16 };
typedef struct {
    int method;                              /* M_GET_REAL ... M_SET_BOOLEAN; -1: empty */
    size_t nvr;
    fmi2ValueReference vr[ACCESSOR_VRS];
    PyObject *fn;                            /* () -> values, or (values) -> None */
} Accessor;

typedef struct {
    PyObject *slave;          /* the Python unit instance */
    PyObject *bound[M_COUNT]; /* its methods (NULL: looked up at each call) */
    Accessor accessors[ACCESSORS];
    int next_accessor;        /* the slot the next new accessor takes (round robin) */
    int no_accessors;         /* the unit has no bound_getter / bound_setter (a foreign unit) */
    PyObject *log_queue;      /* the list pythonfmu's log() appends to (NULL: looked up) */
    char *name;               /* instance name */
    char *resources;          /* resources folder, a path */
    int visible;
    int logging;
    Callbacks callbacks;
} Instance;

static int python_ready = 0;

static void escaped_log(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name, fmi2Status status,
                        const char *category, const char *message);

/* A message for the host before an instance exists (instantiation): formatted here. */
static void host_log(const fmi2CallbackFunctions *f, const char *name, fmi2Status status, const char *format, ...) {
    char buffer[2048];
    va_list args;
    if (!f || !f->logger) return;
    va_start(args, format);
    vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    escaped_log(f->logger, f->componentEnvironment, name, status, status == fmi2Fatal ? "logStatusFatal" : "logStatusError",
                buffer);
}

/* The message is the format string itself, with every % doubled: a host that formats it shows the
   message, and one that cannot read the variadic arguments (a Python ctypes callback) still has it. */
static void log_message(Instance *in, fmi2Status status, const char *category, const char *message) {
    if (!in->callbacks.logger) return;
    if (status == fmi2OK && !in->logging) return;
    escaped_log(in->callbacks.logger, in->callbacks.componentEnvironment, in->name, status, category, message);
}

static void escaped_log(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *name, fmi2Status status,
                        const char *category, const char *message) {
    size_t n = strlen(message), extra = 0;
    for (size_t i = 0; i < n; i++) extra += message[i] == '%';
    char *format = malloc(n + extra + 1);
    if (!format) return;
    size_t j = 0;
    for (size_t i = 0; i < n; i++) {
        format[j++] = message[i];
        if (message[i] == '%') format[j++] = '%';
    }
    format[j] = 0;
    logger(env, name, status, category, format);
    free(format);
}

/* The interpreter the loader chose (irb140_fmi2_loader.c): its home and its module search path,
   one entry per line; unset, the home of the Python the FMU was built with. */
static char *chosen_home = NULL, *chosen_paths = NULL;

void irb140_python_environment(const char *home, const char *paths) {
    free(chosen_home);
    free(chosen_paths);
    chosen_home = home ? strdup(home) : NULL;
    chosen_paths = paths ? strdup(paths) : NULL;
}

/* Start the interpreter in a host that has none, at the chosen interpreter's home with its
   search path (a virtual environment's site-packages included): left to itself an embedded
   interpreter looks for "python3" on the PATH and may take a different installation's standard
   library. */
static int ensure_python(const fmi2CallbackFunctions *callbacks, const char *name) {
    if (python_ready) return 1;
    if (!Py_IsInitialized()) {
        PyConfig config;
        PyConfig_InitPythonConfig(&config);
        config.install_signal_handlers = 0;
        const char *home = chosen_home && *chosen_home ? chosen_home : IRB140_PYTHON_HOME;
        PyStatus status = PyConfig_SetBytesString(&config, &config.home, home);
        if (!PyStatus_Exception(status) && chosen_paths && *chosen_paths) {
            config.module_search_paths_set = 1;
            for (char *line = chosen_paths, *next; !PyStatus_Exception(status) && line && *line; line = next) {
                next = strchr(line, '\n');
                if (next) *next = 0;
                wchar_t *entry = Py_DecodeLocale(line, NULL);
                if (entry) {
                    status = PyWideStringList_Append(&config.module_search_paths, entry);
                    PyMem_RawFree(entry);
                }
                if (next) *next++ = '\n';
            }
        }
        if (!PyStatus_Exception(status)) status = Py_InitializeFromConfig(&config);
        PyConfig_Clear(&config);
        if (PyStatus_Exception(status)) {
            host_log(callbacks, name, fmi2Error, "cannot start Python (home %s): %s", home,
                     status.err_msg ? status.err_msg : "unknown error");
            return 0;
        }
        PyEval_SaveThread(); /* release the GIL: every call takes it with PyGILState_Ensure */
    }
    python_ready = 1;
    return 1;
}

/* The exception in flight as a status and a one-line message (the exception is cleared). */
static fmi2Status exception_status(Instance *in, const char *what) {
    PyObject *type, *value, *traceback;
    fmi2Status status = fmi2Error;
    PyErr_Fetch(&type, &value, &traceback);
    PyErr_NormalizeException(&type, &value, &traceback);
    const char *kind = type ? ((PyTypeObject *)type)->tp_name : "error";
    if (type) {
        PyObject *fmi_status = PyObject_GetAttrString(type, "fmi_status");
        if (fmi_status && PyLong_Check(fmi_status)) status = (fmi2Status)PyLong_AsLong(fmi_status);
        Py_XDECREF(fmi_status);
        PyErr_Clear();
    }
    PyObject *text = value ? PyObject_Str(value) : NULL;
    const char *message = text ? PyUnicode_AsUTF8(text) : NULL;
    char buffer[4096];
    const char *dot = strrchr(kind, '.');
    const char *short_kind = dot ? dot + 1 : kind;
    if (strncmp(short_kind, "Fmi", 3) == 0) /* the units' own errors: their message says it all */
        snprintf(buffer, sizeof buffer, "%s: %s", what, message ? message : "unknown error");
    else
        snprintf(buffer, sizeof buffer, "%s: %s: %s", what, short_kind, message ? message : "unknown error");
    PyErr_Clear();
    log_message(in, status, status == fmi2Fatal ? "logStatusFatal" : (status == fmi2Discard ? "logStatusDiscard" : "logStatusError"),
                buffer);
    Py_XDECREF(text);
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(traceback);
    return status;
}

/* Forward the messages the Python unit queued with self.log(...) to the host's logger. */
static void drain_log(Instance *in) {
    if (!in->slave) return;
    if (in->log_queue && PyList_GET_SIZE(in->log_queue) == 0) return; /* nothing queued: the common case */
    PyObject *queue = in->log_queue ? (Py_INCREF(in->log_queue), in->log_queue)
                                    : PyObject_GetAttrString(in->slave, "log_queue");
    if (!queue || !PyList_Check(queue)) {
        Py_XDECREF(queue);
        PyErr_Clear();
        return;
    }
    Py_ssize_t n = PyList_Size(queue);
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *item = PyList_GetItem(queue, i); /* borrowed */
        PyObject *status = PyObject_GetAttrString(item, "status");
        PyObject *category = PyObject_GetAttrString(item, "category");
        PyObject *msg = PyObject_GetAttrString(item, "msg");
        PyObject *msg_text = msg ? PyObject_Str(msg) : NULL;
        PyObject *cat_text = (category && category != Py_None) ? PyObject_Str(category) : NULL;
        long level = status ? PyLong_AsLong(status) : 0;
        const char *m = msg_text ? PyUnicode_AsUTF8(msg_text) : "";
        const char *c = cat_text ? PyUnicode_AsUTF8(cat_text) : "logAll";
        PyErr_Clear();
        log_message(in, (fmi2Status)level, c ? c : "logAll", m ? m : "");
        Py_XDECREF(status);
        Py_XDECREF(category);
        Py_XDECREF(msg);
        Py_XDECREF(msg_text);
        Py_XDECREF(cat_text);
    }
    PyList_SetSlice(queue, 0, n, NULL);
    Py_DECREF(queue);
    PyErr_Clear();
}

/* fn(*args) with the unit's exceptions turned into a status and its log forwarded. */
static PyObject *call_fn(Instance *in, const char *what, PyObject *fn, PyObject *args, fmi2Status *status) {
    *status = fmi2OK;
    PyObject *result = fn ? PyObject_CallObject(fn, args) : NULL;
    if (!result) *status = exception_status(in, what);
    drain_log(in);
    return result;
}

/* Call a method of the unit; NULL with the status in *status on an exception. */
static PyObject *call(Instance *in, const char *what, Method method, PyObject *args, fmi2Status *status) {
    *status = fmi2OK;
    if (!in->slave) {
        log_message(in, fmi2Error, "logStatusError", "the instance has no unit (instantiation failed)");
        *status = fmi2Error;
        return NULL;
    }
    PyObject *f = in->bound[method];
    if (f) Py_INCREF(f);
    else f = PyObject_GetAttrString(in->slave, METHOD_NAMES[method]);
    PyObject *result = call_fn(in, what, f, args, status);
    Py_XDECREF(f);
    return result;
}

static void clear_accessors(Instance *in) {
    for (int i = 0; i < ACCESSORS; i++) {
        Py_CLEAR(in->accessors[i].fn);
        in->accessors[i].method = -1;
    }
    in->next_accessor = 0;
    in->no_accessors = 0;
}

/* The value references as a Python list. */
static PyObject *vr_list(const fmi2ValueReference vr[], size_t nvr) {
    PyObject *list = PyList_New((Py_ssize_t)nvr);
    for (size_t i = 0; i < nvr; i++) PyList_SET_ITEM(list, (Py_ssize_t)i, PyLong_FromUnsignedLong(vr[i]));
    return list;
}

/* The unit's accessor bound to (method, vr) (a borrowed reference), made at the first call on that
   list; NULL (no error set) where the unit has none, the list is long, or binding failed (the
   caller then calls the unit's FMI method, which reports any error itself). */
static PyObject *accessor(Instance *in, Method method, const fmi2ValueReference vr[], size_t nvr) {
    if (!in->slave || in->no_accessors || nvr > ACCESSOR_VRS) return NULL;
    for (int i = 0; i < ACCESSORS; i++) {
        Accessor *a = &in->accessors[i];
        if (a->method == (int)method && a->nvr == nvr && memcmp(a->vr, vr, nvr * sizeof vr[0]) == 0) return a->fn;
    }
    const int setter = method >= M_SET_REAL;
    const char *kind = (method == M_GET_REAL || method == M_SET_REAL) ? "Real"
                       : (method == M_GET_INTEGER || method == M_SET_INTEGER) ? "Integer" : "Boolean";
    PyObject *bind = PyObject_GetAttrString(in->slave, setter ? "bound_setter" : "bound_getter");
    if (!bind) {
        PyErr_Clear();
        in->no_accessors = 1;
        return NULL;
    }
    PyObject *fn = PyObject_CallFunction(bind, "Ns", vr_list(vr, nvr), kind);
    Py_DECREF(bind);
    if (!fn) {
        PyErr_Clear();
        return NULL;
    }
    Accessor *a = &in->accessors[in->next_accessor];
    in->next_accessor = (in->next_accessor + 1) % ACCESSORS;
    Py_XDECREF(a->fn);
    a->fn = fn;
    a->method = (int)method;
    a->nvr = nvr;
    memcpy(a->vr, vr, nvr * sizeof vr[0]);
    return fn;
}

/* Look up the unit's methods and its log queue once (the hot calls then skip the attribute
   lookups); a failed lookup leaves the entry NULL and the call looks it up itself. */
static void bind_slave(Instance *in) {
    clear_accessors(in);
    for (int m = 0; m < M_COUNT; m++) {
        Py_CLEAR(in->bound[m]);
        if (in->slave) in->bound[m] = PyObject_GetAttrString(in->slave, METHOD_NAMES[m]);
    }
    Py_CLEAR(in->log_queue);
    if (in->slave) {
        PyObject *queue = PyObject_GetAttrString(in->slave, "log_queue");
        if (queue && PyList_Check(queue)) in->log_queue = queue;
        else Py_XDECREF(queue);
    }
    PyErr_Clear();
}

static void unbind_slave(Instance *in) {
    clear_accessors(in);
    for (int m = 0; m < M_COUNT; m++) Py_CLEAR(in->bound[m]);
    Py_CLEAR(in->log_queue);
}

static PyObject *new_slave(Instance *in) {
    PyObject *sys_path = PySys_GetObject("path"); /* borrowed */
    PyObject *folder = PyUnicode_FromString(in->resources);
    if (sys_path && folder && !PySequence_Contains(sys_path, folder)) PyList_Insert(sys_path, 0, folder);
    Py_XDECREF(folder);
    PyObject *module = PyImport_ImportModule(IRB140_MODULE);
    if (!module) return NULL;
    PyObject *cls = PyObject_GetAttrString(module, IRB140_CLASS);
    Py_DECREF(module);
    if (!cls) return NULL;
    PyObject *kwargs = Py_BuildValue("{s:s,s:s,s:O}", "instance_name", in->name, "resources", in->resources,
                                     "visible", in->visible ? Py_True : Py_False);
    PyObject *empty = PyTuple_New(0);
    PyObject *slave = PyObject_Call(cls, empty, kwargs);
    Py_DECREF(empty);
    Py_DECREF(kwargs);
    Py_DECREF(cls);
    return slave;
}


/* ---------------------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return "default"; }
const char *fmi2GetVersion(void) { return "2.0"; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    const char *name = instanceName ? instanceName : "";
    if (!functions) return NULL;
    if (fmuType != fmi2CoSimulation) {
        host_log(functions, name, fmi2Error, "fmi2Instantiate: this FMU supports co-simulation only");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, IRB140_GUID) != 0) {
        host_log(functions, name, fmi2Error, "fmi2Instantiate: GUID %s does not match this FMU's %s",
                 fmuGUID ? fmuGUID : "(null)", IRB140_GUID);
        return NULL;
    }
    if (!fmuResourceLocation) {
        host_log(functions, name, fmi2Error, "fmi2Instantiate: no resource location");
        return NULL;
    }
    if (!ensure_python(functions, name)) return NULL;
    Instance *in = calloc(1, sizeof(Instance));
    in->name = strdup(name);
    in->resources = resource_path(fmuResourceLocation);
    in->visible = visible;
    in->logging = loggingOn;
    memcpy(&in->callbacks, functions, sizeof in->callbacks);
    PyGILState_STATE gil = PyGILState_Ensure();
    in->slave = new_slave(in);
    if (!in->slave) {
        exception_status(in, "fmi2Instantiate");
        PyGILState_Release(gil);
        free(in->name);
        free(in->resources);
        free(in);
        return NULL;
    }
    bind_slave(in);
    drain_log(in);
    PyGILState_Release(gil);
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *in = c;
    if (!in) return;
    PyGILState_STATE gil = PyGILState_Ensure();
    unbind_slave(in);
    Py_XDECREF(in->slave);
    PyGILState_Release(gil);
    free(in->name);
    free(in->resources);
    free(in);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    Instance *in = c;
    (void)nCategories;
    (void)categories;
    if (!in) return fmi2Error;
    in->logging = loggingOn;
    return fmi2OK;
}

static fmi2Status simple(fmi2Component c, const char *what, Method method, PyObject *(*make)(void *), void *data) {
    Instance *in = c;
    if (!in) return fmi2Error;
    fmi2Status status;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *args = make ? make(data) : PyTuple_New(0);
    PyObject *result = call(in, what, method, args, &status);
    Py_XDECREF(args);
    if (result && status == fmi2OK && PyBool_Check(result) && result == Py_False) status = fmi2Discard;
    Py_XDECREF(result);
    PyGILState_Release(gil);
    return status;
}

typedef struct { double start, stop, tolerance; int has_stop, has_tolerance; } Setup;

static PyObject *setup_args(void *data) {
    Setup *s = data;
    PyObject *stop = s->has_stop ? PyFloat_FromDouble(s->stop) : (Py_INCREF(Py_None), Py_None);
    PyObject *tol = s->has_tolerance ? PyFloat_FromDouble(s->tolerance) : (Py_INCREF(Py_None), Py_None);
    PyObject *args = Py_BuildValue("(dNN)", s->start, stop, tol);
    return args;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Setup s = {startTime, stopTime, tolerance, stopTimeDefined, toleranceDefined};
    return simple(c, "fmi2SetupExperiment", M_SETUP_EXPERIMENT, setup_args, &s);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return simple(c, "fmi2EnterInitializationMode", M_ENTER_INITIALIZATION, NULL, NULL);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return simple(c, "fmi2ExitInitializationMode", M_EXIT_INITIALIZATION, NULL, NULL);
}

fmi2Status fmi2Terminate(fmi2Component c) { return simple(c, "fmi2Terminate", M_TERMINATE, NULL, NULL); }

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *in = c;
    if (!in) return fmi2Error;
    fmi2Status status = fmi2OK;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *fresh = new_slave(in);
    if (!fresh) {
        status = exception_status(in, "fmi2Reset");
    } else {
        drain_log(in);
        unbind_slave(in);
        Py_XDECREF(in->slave);
        in->slave = fresh;
        bind_slave(in);
        drain_log(in);
    }
    PyGILState_Release(gil);
    return status;
}

typedef enum { REAL, INTEGER, BOOLEAN, STRING } Kind;

static fmi2Status get_values(fmi2Component c, const char *what, Method method, const fmi2ValueReference vr[],
                             size_t nvr, void *values, Kind kind) {
    Instance *in = c;
    if (!in) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (!vr || !values) {
        log_message(in, fmi2Error, "logStatusError", "a value-reference or value array is NULL");
        return fmi2Error;
    }
    fmi2Status status;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *fn = kind == STRING ? NULL : accessor(in, method, vr, nvr);
    PyObject *result;
    if (fn) {
        result = call_fn(in, what, fn, NULL, &status);
    } else {
        PyObject *args = Py_BuildValue("(N)", vr_list(vr, nvr));
        result = call(in, what, method, args, &status);
        Py_DECREF(args);
    }
    if (result) {
        PyObject *seq = PySequence_Fast(result, "the unit's get method must return a list");
        if (!seq || (size_t)PySequence_Fast_GET_SIZE(seq) != nvr) {
            if (!seq) PyErr_Clear();
            log_message(in, fmi2Error, "logStatusError", "the unit returned the wrong number of values");
            status = fmi2Error;
        } else {
            for (size_t i = 0; i < nvr; i++) {
                PyObject *item = PySequence_Fast_GET_ITEM(seq, (Py_ssize_t)i);
                if (kind == REAL) ((fmi2Real *)values)[i] = PyFloat_AsDouble(item);
                else if (kind == INTEGER) ((fmi2Integer *)values)[i] = (fmi2Integer)PyLong_AsLong(item);
                else if (kind == BOOLEAN) ((fmi2Boolean *)values)[i] = PyObject_IsTrue(item) ? fmi2True : fmi2False;
                else {
                    /* The strings stay valid until the next call on this instance (kept on the unit). */
                    ((fmi2String *)values)[i] = PyUnicode_AsUTF8(item);
                }
            }
            if (PyErr_Occurred()) status = exception_status(in, what);
            if (kind == STRING) PyObject_SetAttrString(in->slave, "_c_strings", seq);
        }
        Py_XDECREF(seq);
        Py_DECREF(result);
    }
    PyGILState_Release(gil);
    return status;
}

static fmi2Status set_values(fmi2Component c, const char *what, Method method, const fmi2ValueReference vr[],
                             size_t nvr, const void *values, Kind kind) {
    Instance *in = c;
    if (!in) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (!vr || !values) {
        log_message(in, fmi2Error, "logStatusError", "a value-reference or value array is NULL");
        return fmi2Error;
    }
    fmi2Status status;
    PyGILState_STATE gil = PyGILState_Ensure();
    PyObject *list = PyList_New((Py_ssize_t)nvr);
    for (size_t i = 0; i < nvr; i++) {
        PyObject *item;
        if (kind == REAL) item = PyFloat_FromDouble(((const fmi2Real *)values)[i]);
        else if (kind == INTEGER) item = PyLong_FromLong(((const fmi2Integer *)values)[i]);
        else if (kind == BOOLEAN) item = PyBool_FromLong(((const fmi2Boolean *)values)[i]);
        else {
            const char *s = ((const fmi2String *)values)[i];
            item = PyUnicode_DecodeUTF8(s ? s : "", (Py_ssize_t)strlen(s ? s : ""), "replace");
        }
        PyList_SET_ITEM(list, (Py_ssize_t)i, item);
    }
    PyObject *fn = kind == STRING ? NULL : accessor(in, method, vr, nvr);
    PyObject *args = fn ? Py_BuildValue("(N)", list) : Py_BuildValue("(NN)", vr_list(vr, nvr), list);
    PyObject *result = fn ? call_fn(in, what, fn, args, &status) : call(in, what, method, args, &status);
    Py_DECREF(args);
    Py_XDECREF(result);
    PyGILState_Release(gil);
    return status;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, "fmi2GetReal", M_GET_REAL, vr, nvr, value, REAL);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_values(c, "fmi2GetInteger", M_GET_INTEGER, vr, nvr, value, INTEGER);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_values(c, "fmi2GetBoolean", M_GET_BOOLEAN, vr, nvr, value, BOOLEAN);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    return get_values(c, "fmi2GetString", M_GET_STRING, vr, nvr, value, STRING);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values(c, "fmi2SetReal", M_SET_REAL, vr, nvr, value, REAL);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return set_values(c, "fmi2SetInteger", M_SET_INTEGER, vr, nvr, value, INTEGER);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return set_values(c, "fmi2SetBoolean", M_SET_BOOLEAN, vr, nvr, value, BOOLEAN);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    return set_values(c, "fmi2SetString", M_SET_STRING, vr, nvr, value, STRING);
}

typedef struct { double t, h; } Step;

static PyObject *step_args(void *data) {
    Step *s = data;
    return Py_BuildValue("(dd)", s->t, s->h);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Step s = {currentCommunicationPoint, communicationStepSize};
    (void)noSetFMUStatePriorToCurrentPoint;
    return simple(c, "fmi2DoStep", M_DO_STEP, step_args, &s);
}

static fmi2Status unsupported(fmi2Component c, const char *what) {
    Instance *in = c;
    if (in) {
        char buffer[256];
        snprintf(buffer, sizeof buffer, "%s is not supported by this FMU", what);
        log_message(in, fmi2Error, "logStatusError", buffer);
    }
    return fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return unsupported(c, "fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return unsupported(c, "fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return unsupported(c, "fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n;
    return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)b; (void)n; (void)s;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real du[], fmi2Real dz[]) {
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives (canInterpolateInputs is false)");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder is 0)");
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard; /* the steps are synchronous: there is no pending status to ask for */
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value; (void)c;
    return fmi2Discard;
}
