/* irb140._core: the Python face of the numeric core (src/irb140/core).

   A thin CPython layer: it reads Python numbers, tuples, bytes and float64 arrays, calls the
   core and builds the results; it computes nothing itself. The core's structures (a plant's,
   sensor's or controller's configuration and memory, a packed path, profile or plan) travel as
   bytes, bytearrays or capsules that only this layer reads. Where the core reports a status
   other than IRB_OK the function raises CoreError(status, message); the Python package turns it
   into its typed errors. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string.h>

#include "chain.h"
#include "control.h"
#include "motion.h"
#include "planner.h"
#include "plant.h"
#include "sensor.h"

#ifndef IRB140_CORE_DIGEST
#define IRB140_CORE_DIGEST "" /* built outside setup.py: irb140.binding treats it as stale */
#endif

static PyObject *CoreError;

static PyObject *fail(int status)
{
    PyObject *args = Py_BuildValue("(is)", status, irb_status_text(status));
    if (args) {
        PyErr_SetObject(CoreError, args);
        Py_DECREF(args);
    }
    return NULL;
}

#define EXPECT_ARGS(count, signature)                                                                          \
    do {                                                                                                       \
        if (nargs != (count)) {                                                                                \
            PyErr_SetString(PyExc_TypeError, signature " takes " #count " arguments");                         \
            return NULL;                                                                                       \
        }                                                                                                      \
    } while (0)

/* ---- reading and building values ----------------------------------------------------------- */

static int read_double(PyObject *o, double *out)
{
    *out = PyFloat_AsDouble(o);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

static int read_int(PyObject *o, int *out)
{
    const long v = PyLong_AsLong(o);
    if (v == -1 && PyErr_Occurred())
        return -1;
    *out = (int)v;
    return 0;
}

/* n numbers from a sequence into out. */
static int read_n(PyObject *o, double *out, Py_ssize_t n, const char *name)
{
    if (PyTuple_CheckExact(o) && PyTuple_GET_SIZE(o) == n) {
        for (Py_ssize_t i = 0; i < n; i++) {
            PyObject *item = PyTuple_GET_ITEM(o, i);
            out[i] = PyFloat_CheckExact(item) ? PyFloat_AS_DOUBLE(item) : PyFloat_AsDouble(item);
            if (out[i] == -1.0 && PyErr_Occurred())
                return -1;
        }
        return 0;
    }
    PyObject *seq = PySequence_Fast(o, name);
    if (seq == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(seq) != n) {
        Py_DECREF(seq);
        PyErr_Format(PyExc_ValueError, "%s must hold %zd numbers", name, n);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
        if (out[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(seq);
            return -1;
        }
    }
    Py_DECREF(seq);
    return 0;
}

static int read3(PyObject *o, double *out, const char *name)
{
    return read_n(o, out, 3, name);
}

static int read_int3(PyObject *o, int *out, const char *name)
{
    double v[3];
    if (read3(o, v, name))
        return -1;
    for (int i = 0; i < 3; i++)
        out[i] = (int)v[i];
    return 0;
}

static PyObject *tuple_n(const double *v, Py_ssize_t n)
{
    PyObject *out = PyTuple_New(n);
    if (out == NULL)
        return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *f = PyFloat_FromDouble(v[i]);
        if (f == NULL) {
            Py_DECREF(out);
            return NULL;
        }
        PyTuple_SET_ITEM(out, i, f);
    }
    return out;
}

static PyObject *tuple3(const double *v)
{
    return tuple_n(v, 3);
}

static PyObject *rows3(const double *m9)
{
    return Py_BuildValue("((ddd)(ddd)(ddd))", m9[0], m9[1], m9[2], m9[3], m9[4], m9[5], m9[6], m9[7], m9[8]);
}

/* The robot's arm: (a1, a2, a3, d1) (m). */
static int read_arm(PyObject *o, irb_arm *arm)
{
    double v[4];
    if (read_n(o, v, 4, "arm"))
        return -1;
    arm->a1 = v[0], arm->a2 = v[1], arm->a3 = v[2], arm->d1 = v[3];
    return 0;
}

/* The contents of a bytes (or bytearray) object holding one core structure of `size` bytes. */
static void *struct_of(PyObject *o, size_t size, const char *name)
{
    char *data = NULL;
    Py_ssize_t len = -1;
    if (PyBytes_Check(o)) {
        data = PyBytes_AS_STRING(o);
        len = PyBytes_GET_SIZE(o);
    } else if (PyByteArray_Check(o)) {
        data = PyByteArray_AS_STRING(o);
        len = PyByteArray_GET_SIZE(o);
    }
    if (data == NULL || len != (Py_ssize_t)size) {
        PyErr_Format(PyExc_TypeError, "%s must be the core's bytes of %zu", name, size);
        return NULL;
    }
    return data;
}

/* Packed doubles in a bytes object: their count. */
static const double *doubles_of(PyObject *o, size_t *n, const char *name)
{
    if (!PyBytes_Check(o) || PyBytes_GET_SIZE(o) % (Py_ssize_t)sizeof(double) != 0) {
        PyErr_Format(PyExc_TypeError, "%s must be bytes of packed doubles", name);
        return NULL;
    }
    *n = (size_t)PyBytes_GET_SIZE(o) / sizeof(double);
    return (const double *)PyBytes_AS_STRING(o);
}

static PyObject *bytes_of_doubles(const double *v, size_t n)
{
    return PyBytes_FromStringAndSize((const char *)v, (Py_ssize_t)(n * sizeof(double)));
}

/* A float64 array, C-contiguous (writable for outputs), with its number of doubles. */
typedef struct {
    Py_buffer view;
    int held;
} Buffer;

static int get_buffer(PyObject *o, Buffer *b, int writable, const char *name, Py_ssize_t *count)
{
    const int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    b->held = 0;
    if (PyObject_GetBuffer(o, &b->view, flags) < 0)
        return -1;
    b->held = 1;
    if (b->view.itemsize != (Py_ssize_t)sizeof(double) || b->view.format == NULL || strcmp(b->view.format, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "%s must be a contiguous float64 array", name);
        return -1;
    }
    if (count)
        *count = b->view.len / (Py_ssize_t)sizeof(double);
    return 0;
}

static void release(Buffer *b, int n)
{
    for (int i = 0; i < n; i++)
        if (b[i].held)
            PyBuffer_Release(&b[i].view);
}

/* ---- kinematics and dynamics ---------------------------------------------------------------- */

/* fk(arm, q) -> tool point (m). */
static PyObject *py_fk(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "fk(arm, q)");
    irb_arm arm;
    double q[3], p[3];
    if (read_arm(args[0], &arm) || read3(args[1], q, "q"))
        return NULL;
    irb_fk(&arm, q, p);
    return tuple3(p);
}

/* ik(arm, up, p) -> q (rad), or the core's status (an int) where p is out of reach. */
static PyObject *py_ik(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "ik(arm, up, p)");
    irb_arm arm;
    double p[3], q[3];
    const int up = PyObject_IsTrue(args[1]);
    if (up < 0 || read_arm(args[0], &arm) || read3(args[2], p, "p"))
        return NULL;
    const int status = irb_ik(&arm, up, p, q);
    return status == IRB_OK ? tuple3(q) : PyLong_FromLong(status);
}

/* jacobian(arm, q) -> J, three rows (m/rad). */
static PyObject *py_jacobian(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "jacobian(arm, q)");
    irb_arm arm;
    double q[3], j[3][3];
    if (read_arm(args[0], &arm) || read3(args[1], q, "q"))
        return NULL;
    irb_jacobian(&arm, q, j);
    return rows3(&j[0][0]);
}

/* jacobian_dot(arm, q, qd) -> dJ/dt, three rows (m/(rad s)). */
static PyObject *py_jacobian_dot(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "jacobian_dot(arm, q, qd)");
    irb_arm arm;
    double q[3], qd[3], j[3][3];
    if (read_arm(args[0], &arm) || read3(args[1], q, "q") || read3(args[2], qd, "qd"))
        return NULL;
    irb_jacobian_dot(&arm, q, qd, j);
    return rows3(&j[0][0]);
}

/* path_rates(arm, q, dp, ddp) -> (dq, ddq), or the status where J is singular. */
static PyObject *py_path_rates(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "path_rates(arm, q, dp, ddp)");
    irb_arm arm;
    double q[3], dp[3], ddp[3], dq[3], ddq[3];
    if (read_arm(args[0], &arm) || read3(args[1], q, "q") || read3(args[2], dp, "dp") || read3(args[3], ddp, "ddp"))
        return NULL;
    const int status = irb_path_rates(&arm, q, dp, ddp, dq, ddq);
    if (status != IRB_OK)
        return PyLong_FromLong(status);
    return Py_BuildValue("(NN)", tuple3(dq), tuple3(ddq));
}

/* joint_point(arm, up, p, dp, ddp) -> (q, dq, ddq), or the status. */
static PyObject *py_joint_point(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(5, "joint_point(arm, up, p, dp, ddp)");
    irb_arm arm;
    double p[3], dp[3], ddp[3], q[3], dq[3], ddq[3];
    const int up = PyObject_IsTrue(args[1]);
    if (up < 0 || read_arm(args[0], &arm) || read3(args[2], p, "p") || read3(args[3], dp, "dp")
        || read3(args[4], ddp, "ddp"))
        return NULL;
    const int status = irb_joint_point(&arm, up, p, dp, ddp, q, dq, ddq);
    if (status != IRB_OK)
        return PyLong_FromLong(status);
    return Py_BuildValue("(NNN)", tuple3(q), tuple3(dq), tuple3(ddq));
}

/* Many points at once: kind 0 fk(q) -> p; 1 ik(p) -> q; 2 joint_point(p, dp, ddp) -> q, dq, ddq;
   3 path_rates(q, dp, ddp) -> dq, ddq. Inputs and outputs (n, 3) float64 arrays; returns -1,
   or the first point where the core failed (the outputs there and after unset), as (index,
   status). */
static PyObject *py_many(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs < 4) {
        PyErr_SetString(PyExc_TypeError, "many(kind, arm, up, arrays...) takes at least 4 arguments");
        return NULL;
    }
    int kind;
    irb_arm arm;
    const int up = PyObject_IsTrue(args[2]);
    if (read_int(args[0], &kind) || read_arm(args[1], &arm) || up < 0)
        return NULL;
    static const int inputs[4] = {1, 1, 3, 3}, outputs[4] = {1, 1, 3, 2};
    if (kind < 0 || kind > 3 || nargs != 3 + inputs[kind] + outputs[kind]) {
        PyErr_SetString(PyExc_ValueError, "many: unknown kind or wrong number of arrays");
        return NULL;
    }
    const int count = inputs[kind] + outputs[kind];
    Buffer buf[6];
    memset(buf, 0, sizeof buf);
    Py_ssize_t n = -1;
    for (int i = 0; i < count; i++) {
        Py_ssize_t len;
        if (get_buffer(args[3 + i], &buf[i], i >= inputs[kind], "array", &len)) {
            release(buf, count);
            return NULL;
        }
        if (len % 3 != 0 || (n >= 0 && len != n)) {
            release(buf, count);
            PyErr_SetString(PyExc_ValueError, "many: the arrays must all be (n, 3)");
            return NULL;
        }
        n = len;
    }
    n /= 3;
    double *a[6];
    for (int i = 0; i < count; i++)
        a[i] = buf[i].view.buf;
    Py_ssize_t failed = -1;
    int status = IRB_OK;
    for (Py_ssize_t k = 0; k < n && failed < 0; k++) {
        const Py_ssize_t o = 3 * k;
        switch (kind) {
        case 0:
            irb_fk(&arm, a[0] + o, a[1] + o);
            break;
        case 1:
            status = irb_ik(&arm, up, a[0] + o, a[1] + o);
            break;
        case 2:
            status = irb_joint_point(&arm, up, a[0] + o, a[1] + o, a[2] + o, a[3] + o, a[4] + o, a[5] + o);
            break;
        default:
            status = irb_path_rates(&arm, a[0] + o, a[1] + o, a[2] + o, a[3] + o, a[4] + o);
        }
        if (status != IRB_OK)
            failed = k;
    }
    release(buf, count);
    return failed < 0 ? PyLong_FromLong(-1) : Py_BuildValue("(ni)", failed, status);
}

/* model_parameters(p35, inertia_scale, mass_scale, payload) -> the 35 parameters of the scaled
   arm with the payload (kg) at its tool point. */
static PyObject *py_model_parameters(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "model_parameters(p35, inertia_scale, mass_scale, payload)");
    double p[IRB_PARAMETERS], out[IRB_PARAMETERS], scale, mass_scale[3], payload;
    if (read_n(args[0], p, IRB_PARAMETERS, "p35") || read_double(args[1], &scale) || read3(args[2], mass_scale, "mass_scale")
        || read_double(args[3], &payload))
        return NULL;
    irb_model_parameters(p, scale, mass_scale, payload, out);
    return tuple_n(out, IRB_PARAMETERS);
}

/* model_constants(p35) -> the dynamics' hoisted constants, bytes of IRB140_HOISTED doubles. */
static PyObject *py_model_constants(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(1, "model_constants(p35)");
    double p[IRB_PARAMETERS], k[IRB140_HOISTED];
    if (read_n(args[0], p, IRB_PARAMETERS, "p35"))
        return NULL;
    irb_model_constants(p, k);
    return bytes_of_doubles(k, IRB140_HOISTED);
}

static const double *constants_of(PyObject *o)
{
    size_t n;
    const double *k = doubles_of(o, &n, "k");
    if (k && n != IRB140_HOISTED) {
        PyErr_Format(PyExc_TypeError, "k must be bytes of %d doubles", IRB140_HOISTED);
        return NULL;
    }
    return k;
}

/* mass_matrix_and_bias(k, q, qd) -> (M rows, C(q, qd) qd + G(q)). */
static PyObject *py_mass_matrix_and_bias(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "mass_matrix_and_bias(k, q, qd)");
    const double *k = constants_of(args[0]);
    double q[3], qd[3], m[9], b[3];
    if (k == NULL || read3(args[1], q, "q") || read3(args[2], qd, "qd"))
        return NULL;
    irb_mass_matrix_and_bias(k, q, qd, m, b);
    return Py_BuildValue("(NN)", rows3(m), tuple3(b));
}

/* torque(k, q, qd, w, a) -> M(q) a + C(q, qd) w + G(q) (N m). */
static PyObject *py_torque(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(5, "torque(k, q, qd, w, a)");
    const double *k = constants_of(args[0]);
    double q[3], qd[3], w[3], a[3], tau[3];
    if (k == NULL || read3(args[1], q, "q") || read3(args[2], qd, "qd") || read3(args[3], w, "w") || read3(args[4], a, "a"))
        return NULL;
    irb_torque(k, q, qd, w, a, tau);
    return tuple3(tau);
}

/* ---- paths and profiles --------------------------------------------------------------------- */

static PyObject *path_bytes(const irb_path *path)
{
    double packed[IRB_PATH_DOUBLES];
    irb_path_pack(path, packed);
    return bytes_of_doubles(packed, IRB_PATH_DOUBLES);
}

/* circle(centre, radius, u, v, s0, s1) -> a packed arc. */
static PyObject *py_circle(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "circle(centre, radius, u, v, s0, s1)");
    double c[3], r, u[3], v[3], s0, s1;
    if (read3(args[0], c, "centre") || read_double(args[1], &r) || read3(args[2], u, "u") || read3(args[3], v, "v")
        || read_double(args[4], &s0) || read_double(args[5], &s1))
        return NULL;
    const irb_path path = irb_circle(c, r, u, v, s0, s1);
    return path_bytes(&path);
}

/* line(start, dp, s0, s1) -> a packed line. */
static PyObject *py_line(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "line(start, dp, s0, s1)");
    double a[3], dp[3], s0, s1;
    if (read3(args[0], a, "start") || read3(args[1], dp, "dp") || read_double(args[2], &s0) || read_double(args[3], &s1))
        return NULL;
    const irb_path path = irb_line(a, dp, s0, s1);
    return path_bytes(&path);
}

static int path_of(PyObject *o, irb_path *path)
{
    size_t n;
    const double *d = doubles_of(o, &n, "path");
    if (d == NULL)
        return -1;
    if (n != IRB_PATH_DOUBLES || irb_path_unpack(d, path) != IRB_OK) {
        PyErr_SetString(PyExc_TypeError, "path must be a packed path");
        return -1;
    }
    return 0;
}

/* path_derivatives(path, s) -> (p, p', p''). */
static PyObject *py_path_derivatives(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "path_derivatives(path, s)");
    irb_path path;
    double s, p[3], dp[3], ddp[3];
    if (path_of(args[0], &path) || read_double(args[1], &s))
        return NULL;
    irb_path_derivatives(&path, s, p, dp, ddp);
    return Py_BuildValue("(NNN)", tuple3(p), tuple3(dp), tuple3(ddp));
}

/* path_many(path, s, p, dp, ddp, dddp): p(s) and its derivatives into (n, 3) arrays for the n
   path coordinates s. */
static PyObject *py_path_many(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "path_many(path, s, p, dp, ddp, dddp)");
    irb_path path;
    if (path_of(args[0], &path))
        return NULL;
    Buffer buf[5];
    memset(buf, 0, sizeof buf);
    Py_ssize_t n, len[5];
    for (int i = 0; i < 5; i++)
        if (get_buffer(args[1 + i], &buf[i], i > 0, i ? "output" : "s", &len[i])) {
            release(buf, 5);
            return NULL;
        }
    n = len[0];
    if (len[1] != 3 * n || len[2] != 3 * n || len[3] != 3 * n || len[4] != 3 * n) {
        release(buf, 5);
        PyErr_SetString(PyExc_ValueError, "path_many: s (n,), the outputs (n, 3)");
        return NULL;
    }
    const double *s = buf[0].view.buf;
    double *p = buf[1].view.buf, *dp = buf[2].view.buf, *ddp = buf[3].view.buf, *dddp = buf[4].view.buf;
    for (Py_ssize_t k = 0; k < n; k++) {
        irb_path_derivatives(&path, s[k], p + 3 * k, dp + 3 * k, ddp + 3 * k);
        irb_path_third(&path, s[k], dddp + 3 * k);
    }
    release(buf, 5);
    Py_RETURN_NONE;
}

/* path_project(path, p, near) -> Pr(p); near None: the middle of the range. */
static PyObject *py_path_project(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "path_project(path, p, near)");
    irb_path path;
    double p[3], near = 0.0;
    const int has_near = args[2] != Py_None;
    if (path_of(args[0], &path) || read3(args[1], p, "p") || (has_near && read_double(args[2], &near)))
        return NULL;
    return PyFloat_FromDouble(irb_path_project(&path, p, near, has_near));
}

/* path_project_many(path, points, near, out): Pr of (n, 3) points, each in the turn nearest its
   near (an (n,) array, or None). */
static PyObject *py_path_project_many(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "path_project_many(path, points, near, out)");
    irb_path path;
    if (path_of(args[0], &path))
        return NULL;
    Buffer buf[3];
    memset(buf, 0, sizeof buf);
    Py_ssize_t n_points, n_out, n_near = 0;
    const int has_near = args[2] != Py_None;
    if (get_buffer(args[1], &buf[0], 0, "points", &n_points) || get_buffer(args[3], &buf[1], 1, "out", &n_out)
        || (has_near && get_buffer(args[2], &buf[2], 0, "near", &n_near))) {
        release(buf, 3);
        return NULL;
    }
    if (n_points != 3 * n_out || (has_near && n_near != n_out)) {
        release(buf, 3);
        PyErr_SetString(PyExc_ValueError, "path_project_many: points (n, 3), near and out (n,)");
        return NULL;
    }
    const double *pts = buf[0].view.buf, *near = has_near ? buf[2].view.buf : NULL;
    double *out = buf[1].view.buf;
    for (Py_ssize_t k = 0; k < n_out; k++)
        out[k] = irb_path_project(&path, pts + 3 * k, near ? near[k] : 0.0, has_near);
    release(buf, 3);
    Py_RETURN_NONE;
}

/* spline_profile(knots, coef) -> a packed spline: knots (n + 1,), coef (n, 4) float64 arrays. */
static PyObject *py_spline_profile(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "spline_profile(knots, coef)");
    Buffer buf[2];
    memset(buf, 0, sizeof buf);
    Py_ssize_t nk, nc;
    if (get_buffer(args[0], &buf[0], 0, "knots", &nk) || get_buffer(args[1], &buf[1], 0, "coef", &nc)) {
        release(buf, 2);
        return NULL;
    }
    if (nk < 2 || nc != 4 * (nk - 1)) {
        release(buf, 2);
        PyErr_SetString(PyExc_ValueError, "spline_profile: knots (n + 1,), coef (n, 4)");
        return NULL;
    }
    const int n = (int)(nk - 1);
    const size_t size = irb_spline_pack(n, NULL, NULL, NULL);
    PyObject *out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)(size * sizeof(double)));
    if (out)
        irb_spline_pack(n, buf[0].view.buf, buf[1].view.buf, (double *)PyBytes_AS_STRING(out));
    release(buf, 2);
    return out;
}

/* optimal_profile(g, x, w, v, rest) -> a packed optimal profile: g and x (n + 1,), w and v (n,). */
static PyObject *py_optimal_profile(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(5, "optimal_profile(g, x, w, v, rest)");
    Buffer buf[4];
    memset(buf, 0, sizeof buf);
    Py_ssize_t len[4];
    int rest;
    if (read_int(args[4], &rest))
        return NULL;
    for (int i = 0; i < 4; i++)
        if (get_buffer(args[i], &buf[i], 0, "profile array", &len[i])) {
            release(buf, 4);
            return NULL;
        }
    const Py_ssize_t n = len[0] - 1;
    if (n < 1 || len[1] != n + 1 || len[2] != n || len[3] != n) {
        release(buf, 4);
        PyErr_SetString(PyExc_ValueError, "optimal_profile: g and x (n + 1,), w and v (n,)");
        return NULL;
    }
    const size_t size = irb_optimal_pack((int)n, NULL, NULL, NULL, NULL, 0, NULL);
    PyObject *out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)(size * sizeof(double)));
    if (out)
        irb_optimal_pack((int)n, buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf, rest,
                         (double *)PyBytes_AS_STRING(out));
    release(buf, 4);
    return out;
}

static int profile_of(PyObject *o, irb_profile *pr)
{
    size_t n, used;
    const double *d = doubles_of(o, &n, "profile");
    if (d == NULL)
        return -1;
    if (irb_profile_unpack(d, n, pr, &used) != IRB_OK || used != n) {
        PyErr_SetString(PyExc_TypeError, "profile must be a packed profile");
        return -1;
    }
    return 0;
}

/* profile_evaluate(profile, s) -> (h, h'). */
static PyObject *py_profile_evaluate(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "profile_evaluate(profile, s)");
    irb_profile pr;
    double s, h, dh;
    if (profile_of(args[0], &pr) || read_double(args[1], &s))
        return NULL;
    irb_profile_evaluate(&pr, s, &h, &dh);
    return Py_BuildValue("(dd)", h, dh);
}

/* profile_states(profile, s, square, sdd): sd^2 = x(s) and sdd(s) at the (n,) path coordinates s. */
static PyObject *py_profile_states(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "profile_states(profile, s, square, sdd)");
    irb_profile pr;
    if (profile_of(args[0], &pr))
        return NULL;
    Buffer buf[3];
    memset(buf, 0, sizeof buf);
    Py_ssize_t len[3];
    for (int i = 0; i < 3; i++)
        if (get_buffer(args[1 + i], &buf[i], i > 0, i ? "output" : "s", &len[i])) {
            release(buf, 3);
            return NULL;
        }
    if (len[1] != len[0] || len[2] != len[0]) {
        release(buf, 3);
        PyErr_SetString(PyExc_ValueError, "profile_states: s and the outputs (n,)");
        return NULL;
    }
    const double *s = buf[0].view.buf;
    double *x = buf[1].view.buf, *sdd = buf[2].view.buf;
    for (Py_ssize_t k = 0; k < len[0]; k++)
        irb_profile_square_state(&pr, s[k], x + k, sdd + k);
    release(buf, 3);
    Py_RETURN_NONE;
}

/* profile_advance(profile, s, dt, floor) -> s dt seconds later along the planned time law. */
static PyObject *py_profile_advance(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "profile_advance(profile, s, dt, floor)");
    irb_profile pr;
    double s, dt, floor;
    if (profile_of(args[0], &pr) || read_double(args[1], &s) || read_double(args[2], &dt) || read_double(args[3], &floor))
        return NULL;
    if (!isfinite(dt)) {
        PyErr_SetString(PyExc_ValueError, "profile_advance: dt must be finite");
        return NULL;
    }
    return PyFloat_FromDouble(irb_profile_advance(&pr, s, dt, floor));
}

/* profile_period(profile, lo, hi) -> the planned time from lo to hi (s). */
static PyObject *py_profile_period(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "profile_period(profile, lo, hi)");
    irb_profile pr;
    double lo, hi;
    if (profile_of(args[0], &pr) || read_double(args[1], &lo) || read_double(args[2], &hi))
        return NULL;
    return PyFloat_FromDouble(irb_profile_period(&pr, lo, hi));
}

/* ---- the motion generator ------------------------------------------------------------------- */

/* plan(segments) -> a packed plan; each segment (path, arm, up, s_start, s_end, profile). */
static PyObject *py_plan(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(1, "plan(segments)");
    PyObject *seq = PySequence_Fast(args[0], "segments");
    if (seq == NULL)
        return NULL;
    const Py_ssize_t count = PySequence_Fast_GET_SIZE(seq);
    size_t total = 3;
    for (int pass = 0; pass < 2; pass++) {
        PyObject *out = NULL;
        double *at = NULL;
        if (pass == 1) {
            out = PyBytes_FromStringAndSize(NULL, (Py_ssize_t)(total * sizeof(double)));
            if (out == NULL) {
                Py_DECREF(seq);
                return NULL;
            }
            at = (double *)PyBytes_AS_STRING(out);
            at[0] = IRB_PLAN_MAGIC, at[1] = IRB_PLAN_VERSION, at[2] = (double)count;
            at += 3;
        }
        for (Py_ssize_t i = 0; i < count; i++) {
            PyObject *item = PySequence_Fast_GET_ITEM(seq, i);
            irb_path path;
            irb_arm arm;
            double s_start, s_end;
            size_t plen;
            const double *profile;
            if (!PyTuple_Check(item) || PyTuple_GET_SIZE(item) != 6 || path_of(PyTuple_GET_ITEM(item, 0), &path)
                || read_arm(PyTuple_GET_ITEM(item, 1), &arm) || read_double(PyTuple_GET_ITEM(item, 3), &s_start)
                || read_double(PyTuple_GET_ITEM(item, 4), &s_end)
                || (profile = doubles_of(PyTuple_GET_ITEM(item, 5), &plen, "profile")) == NULL) {
                if (!PyErr_Occurred())
                    PyErr_SetString(PyExc_TypeError, "plan: a segment is (path, arm, up, s_start, s_end, profile)");
                Py_XDECREF(out);
                Py_DECREF(seq);
                return NULL;
            }
            const int up = PyObject_IsTrue(PyTuple_GET_ITEM(item, 2));
            const size_t size = irb_plan_pack_segment(&path, &arm, up, s_start, s_end, profile, plen, at);
            if (pass == 0)
                total += size;
            else
                at += size;
        }
        if (pass == 1) {
            Py_DECREF(seq);
            size_t n = total;
            if (irb_plan_segments((const double *)PyBytes_AS_STRING(out), n) != count) {
                Py_DECREF(out);
                PyErr_SetString(PyExc_ValueError, "plan: a segment's numbers are not a valid plan");
                return NULL;
            }
            return out;
        }
    }
    Py_DECREF(seq);
    return NULL;
}

/* A plan read once: its segments, pointing into the packed plan it keeps alive. */
typedef struct {
    PyObject *plan;
    int n;
    irb_segment segs[];
} Motion;

static void motion_free(PyObject *capsule)
{
    Motion *m = PyCapsule_GetPointer(capsule, "irb140.motion");
    if (m) {
        Py_XDECREF(m->plan);
        PyMem_Free(m);
    }
}

/* motion(plan) -> the plan's segments, read once (a capsule for the other motion_ functions). */
static PyObject *py_motion(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(1, "motion(plan)");
    size_t len;
    const double *d = doubles_of(args[0], &len, "plan");
    if (d == NULL)
        return NULL;
    const int n = irb_plan_segments(d, len);
    if (n < 1) {
        PyErr_SetString(PyExc_ValueError, "motion: not a packed plan");
        return NULL;
    }
    Motion *m = PyMem_Malloc(sizeof(Motion) + (size_t)n * sizeof(irb_segment));
    if (m == NULL)
        return PyErr_NoMemory();
    int count;
    irb_plan_unpack(d, len, m->segs, n, &count);
    m->n = count;
    m->plan = args[0];
    Py_INCREF(m->plan);
    PyObject *capsule = PyCapsule_New(m, "irb140.motion", motion_free);
    if (capsule == NULL) {
        Py_DECREF(m->plan);
        PyMem_Free(m);
    }
    return capsule;
}

static Motion *motion_of(PyObject *o)
{
    return PyCapsule_GetPointer(o, "irb140.motion");
}

/* motion_ends(motion) -> the path coordinate where the motion counts as done, per segment. */
static PyObject *py_motion_ends(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(1, "motion_ends(motion)");
    Motion *m = motion_of(args[0]);
    if (m == NULL)
        return NULL;
    PyObject *out = PyTuple_New(m->n);
    for (int i = 0; out && i < m->n; i++)
        PyTuple_SET_ITEM(out, i, PyFloat_FromDouble(m->segs[i].end));
    return out;
}

/* motion_start_state(motion) -> (q, qd) at the start of the first segment. */
static PyObject *py_motion_start_state(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(1, "motion_start_state(motion)");
    Motion *m = motion_of(args[0]);
    double q[3], qd[3];
    if (m == NULL)
        return NULL;
    const int status = irb_motion_start_state(m->segs, q, qd);
    if (status != IRB_OK)
        return fail(status);
    return Py_BuildValue("(NN)", tuple3(q), tuple3(qd));
}

/* motion_point(motion, k, s, rest) -> (q*, qd*, qdd*) on segment k at s. */
static PyObject *py_motion_point(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "motion_point(motion, k, s, rest)");
    Motion *m = motion_of(args[0]);
    int k;
    double s, q[3], qd[3], qdd[3];
    const int rest = PyObject_IsTrue(args[3]);
    if (m == NULL || read_int(args[1], &k) || read_double(args[2], &s) || rest < 0)
        return NULL;
    if (k < 0 || k >= m->n) {
        PyErr_SetString(PyExc_IndexError, "motion_point: no such segment");
        return NULL;
    }
    const int status = irb_motion_point(&m->segs[k], s, rest, q, qd, qdd);
    if (status != IRB_OK)
        return fail(status);
    return Py_BuildValue("(NNN)", tuple3(q), tuple3(qd), tuple3(qdd));
}

/* motion_ahead(motion, k, s, lead) -> (k', s'): the planned time law lead seconds later. */
static PyObject *py_motion_ahead(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "motion_ahead(motion, k, s, lead)");
    Motion *m = motion_of(args[0]);
    int k, k_out;
    double s, lead, s_out;
    if (m == NULL || read_int(args[1], &k) || read_double(args[2], &s) || read_double(args[3], &lead))
        return NULL;
    if (k < 0 || k >= m->n) {
        PyErr_SetString(PyExc_IndexError, "motion_ahead: no such segment");
        return NULL;
    }
    irb_motion_ahead(m->segs, m->n, k, s, lead, &k_out, &s_out);
    return Py_BuildValue("(id)", k_out, s_out);
}

/* motion_reference(motion, state, q, dt, window, lead) -> (reference, state'): state is
   (segment, s, done, timed, s_ref); the reference (q*, qd*, qdd*, s, sd, sdd, segment, done,
   s_ref, q_ff, qd_ff, qdd_ff). */
static PyObject *py_motion_reference(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "motion_reference(motion, state, q, dt, window, lead)");
    Motion *m = motion_of(args[0]);
    irb_generator g;
    irb_reference r;
    double q[3], dt, window, lead;
    if (m == NULL || !PyArg_ParseTuple(args[1], "idppd", &g.segment, &g.s, &g.done, &g.timed, &g.s_ref)
        || read3(args[2], q, "q") || read_double(args[3], &dt) || read_double(args[4], &window)
        || read_double(args[5], &lead))
        return NULL;
    if (g.segment < 0 || g.segment >= m->n) {
        PyErr_SetString(PyExc_IndexError, "motion_reference: no such segment");
        return NULL;
    }
    const int status = irb_motion_reference(m->segs, m->n, &g, q, dt, window, lead, &r, &g);
    if (status != IRB_OK)
        return fail(status);
    return Py_BuildValue("((NNNdddiOdNNN)(idOOd))", tuple3(r.q), tuple3(r.qd), tuple3(r.qdd), r.s, r.sd, r.sdd,
                         r.segment, r.done ? Py_True : Py_False, r.s_ref, tuple3(r.q_ff), tuple3(r.qd_ff),
                         tuple3(r.qdd_ff), g.segment, g.s, g.done ? Py_True : Py_False,
                         g.timed ? Py_True : Py_False, g.s_ref);
}

/* ---- the plant ------------------------------------------------------------------------------ */

/* plant_config(k, fc, beta, lo, hi, tau_max, friction, joint_limits, substeps) -> bytes. */
static PyObject *py_plant_config(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "plant_config(k, fc, beta, lo, hi, tau_max, friction, joint_limits, substeps)");
    irb_plant_config cfg;
    memset(&cfg, 0, sizeof cfg);
    const double *k = constants_of(args[0]);
    if (k == NULL || read3(args[1], cfg.fc, "fc") || read3(args[2], cfg.beta, "beta") || read3(args[3], cfg.lo, "lo")
        || read3(args[4], cfg.hi, "hi") || read3(args[5], cfg.tau_max, "tau_max") || read_int(args[8], &cfg.substeps))
        return NULL;
    memcpy(cfg.k, k, sizeof cfg.k);
    cfg.friction = PyObject_IsTrue(args[6]);
    cfg.joint_limits = PyObject_IsTrue(args[7]);
    if (cfg.friction < 0 || cfg.joint_limits < 0)
        return NULL;
    if (cfg.substeps < 1) {
        PyErr_SetString(PyExc_ValueError, "plant_config: substeps must be >= 1");
        return NULL;
    }
    return PyBytes_FromStringAndSize((const char *)&cfg, sizeof cfg);
}

static int read_plant_state(PyObject *o, irb_plant_state *st)
{
    PyObject *q, *qd, *modes, *stops;
    if (!PyArg_ParseTuple(o, "OOOOi", &q, &qd, &modes, &stops, &st->limit_hit))
        return -1;
    return (read3(q, st->q, "q") || read3(qd, st->qd, "qd") || read_int3(modes, st->modes, "modes")
            || read_int3(stops, st->stops, "stops"))
               ? -1
               : 0;
}

/* plant_step(config, (q, qd, modes, stops, limit_hit), tau, dt) -> the state dt seconds later. */
static PyObject *py_plant_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "plant_step(config, state, tau, dt)");
    const irb_plant_config *cfg = struct_of(args[0], sizeof(irb_plant_config), "config");
    irb_plant_state st;
    double tau[3], dt;
    if (cfg == NULL || read_plant_state(args[1], &st) || read3(args[2], tau, "tau") || read_double(args[3], &dt))
        return NULL;
    if (!(dt > 0.0 && isfinite(dt))) {
        PyErr_SetString(PyExc_ValueError, "plant_step: dt must be a positive number of seconds");
        return NULL;
    }
    const int status = irb_plant_step(cfg, &st, tau, dt);
    if (status != IRB_OK)
        return fail(status);
    return Py_BuildValue("(NN(iii)(iii)i)", tuple3(st.q), tuple3(st.qd), st.modes[0], st.modes[1], st.modes[2],
                         st.stops[0], st.stops[1], st.stops[2], st.limit_hit);
}

/* plant_accelerations(config, q, qd, tau, modes, stops) -> (qdd, holding). */
static PyObject *py_plant_accelerations(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "plant_accelerations(config, q, qd, tau, modes, stops)");
    const irb_plant_config *cfg = struct_of(args[0], sizeof(irb_plant_config), "config");
    double q[3], qd[3], tau[3], qdd[3], holding[3];
    int modes[3], stops[3];
    if (cfg == NULL || read3(args[1], q, "q") || read3(args[2], qd, "qd") || read3(args[3], tau, "tau")
        || read_int3(args[4], modes, "modes") || read_int3(args[5], stops, "stops"))
        return NULL;
    irb_plant_accelerations(cfg, q, qd, tau, modes, stops, qdd, holding);
    return Py_BuildValue("(NN)", tuple3(qdd), tuple3(holding));
}

/* plant_impact(config, q, qd, stops) -> the velocities after the stops' inelastic impact. */
static PyObject *py_plant_impact(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "plant_impact(config, q, qd, stops)");
    const irb_plant_config *cfg = struct_of(args[0], sizeof(irb_plant_config), "config");
    double q[3], qd[3];
    int stops[3];
    if (cfg == NULL || read3(args[1], q, "q") || read3(args[2], qd, "qd") || read_int3(args[3], stops, "stops"))
        return NULL;
    irb_plant_impact(cfg, q, qd, stops);
    return tuple3(qd);
}

/* plant_saturate(config, tau) -> the torque within the actuators' limits. */
static PyObject *py_plant_saturate(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "plant_saturate(config, tau)");
    const irb_plant_config *cfg = struct_of(args[0], sizeof(irb_plant_config), "config");
    double tau[3], out[3];
    if (cfg == NULL || read3(args[1], tau, "tau"))
        return NULL;
    irb_plant_saturate(cfg, tau, out);
    return tuple3(out);
}

/* ---- the sensor ----------------------------------------------------------------------------- */

/* sensor_config(resolution, noise_q, noise_qd, seed, differenced, delay_steps) -> bytes. */
static PyObject *py_sensor_config(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "sensor_config(resolution, noise_q, noise_qd, seed, differenced, delay_steps)");
    irb_sensor_config cfg;
    memset(&cfg, 0, sizeof cfg);
    const unsigned long long seed = PyLong_AsUnsignedLongLong(args[3]);
    if ((seed == (unsigned long long)-1 && PyErr_Occurred()) || read_double(args[0], &cfg.resolution)
        || read_double(args[1], &cfg.noise_q) || read_double(args[2], &cfg.noise_qd) || read_int(args[5], &cfg.delay_steps))
        return NULL;
    cfg.seed = seed;
    cfg.differenced = PyObject_IsTrue(args[4]);
    if (cfg.differenced < 0)
        return NULL;
    if (cfg.delay_steps < 0 || cfg.delay_steps > IRB_SENSOR_MAX_DELAY) {
        PyErr_SetString(PyExc_ValueError, "sensor_config: delay_steps out of range");
        return NULL;
    }
    return PyBytes_FromStringAndSize((const char *)&cfg, sizeof cfg);
}

/* sensor_quantise(resolution, q) -> the encoder's readings of the 3 angles q (rad). */
static PyObject *py_sensor_quantise(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "sensor_quantise(resolution, q)");
    double resolution, q[3];
    if (read_double(args[0], &resolution) || read3(args[1], q, "q"))
        return NULL;
    for (int i = 0; i < 3; i++)
        q[i] = irb_sensor_quantise(resolution, q[i]);
    return tuple3(q);
}

/* sensor_start(config) -> the sensor's memory (a bytearray the other calls update). */
static PyObject *py_sensor_start(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(1, "sensor_start(config)");
    const irb_sensor_config *cfg = struct_of(args[0], sizeof(irb_sensor_config), "config");
    if (cfg == NULL)
        return NULL;
    PyObject *out = PyByteArray_FromStringAndSize(NULL, sizeof(irb_sensor_state));
    if (out)
        irb_sensor_start(cfg, (irb_sensor_state *)PyByteArray_AS_STRING(out));
    return out;
}

static int sensor_args(PyObject *const *args, const irb_sensor_config **cfg, irb_sensor_state **st, double *q,
                       double *qd, double *dt)
{
    *cfg = struct_of(args[0], sizeof(irb_sensor_config), "config");
    if (*cfg == NULL || !PyByteArray_Check(args[1])) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_TypeError, "the sensor's memory must be its bytearray");
        return -1;
    }
    *st = struct_of(args[1], sizeof(irb_sensor_state), "state");
    return (*st == NULL || read3(args[2], q, "q") || read3(args[3], qd, "qd") || read_double(args[4], dt)) ? -1 : 0;
}

/* sensor_sample(config, state, q, qd, dt) -> (q_meas, qd_meas) of the present sample. */
static PyObject *py_sensor_sample(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(5, "sensor_sample(config, state, q, qd, dt)");
    const irb_sensor_config *cfg;
    irb_sensor_state *st;
    double q[3], qd[3], dt, out[6];
    if (sensor_args(args, &cfg, &st, q, qd, &dt))
        return NULL;
    irb_sensor_sample(cfg, st, q, qd, dt, out);
    return Py_BuildValue("(NN)", tuple3(out), tuple3(out + 3));
}

/* sensor_commit(config, state, q, qd, dt): end the present sample. */
static PyObject *py_sensor_commit(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(5, "sensor_commit(config, state, q, qd, dt)");
    const irb_sensor_config *cfg;
    irb_sensor_state *st;
    double q[3], qd[3], dt;
    if (sensor_args(args, &cfg, &st, q, qd, &dt))
        return NULL;
    irb_sensor_commit(cfg, st, q, qd, dt);
    Py_RETURN_NONE;
}

/* sensor_last(state) -> the measurement of the last sample ended, or None. */
static PyObject *py_sensor_last(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(1, "sensor_last(state)");
    const irb_sensor_state *st = struct_of(args[0], sizeof(irb_sensor_state), "state");
    if (st == NULL)
        return NULL;
    if (!st->has_last)
        Py_RETURN_NONE;
    return Py_BuildValue("(NN)", tuple3(st->last), tuple3(st->last + 3));
}

/* ---- the control laws ----------------------------------------------------------------------- */

/* orbital_config(p35, fc, beta, wp, wd, wi, loop_delay, integral_max, tangential_max,
   position_filter, tau_max, payload, payload_window, friction_compensation) -> bytes. */
static PyObject *py_orbital_config(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(14, "orbital_config(p35, fc, beta, wp, wd, wi, loop_delay, integral_max, tangential_max, "
                    "position_filter, tau_max, payload, payload_window, friction_compensation)");
    irb_orbital_config cfg;
    memset(&cfg, 0, sizeof cfg);
    double p[IRB_PARAMETERS];
    if (read_n(args[0], p, IRB_PARAMETERS, "p35") || read3(args[1], cfg.fc, "fc") || read3(args[2], cfg.beta, "beta")
        || read3(args[3], cfg.wp, "wp") || read3(args[4], cfg.wd, "wd") || read3(args[5], cfg.wi, "wi")
        || read_int(args[6], &cfg.loop_delay) || read_double(args[7], &cfg.integral_max)
        || read_double(args[8], &cfg.tangential_max) || read_double(args[9], &cfg.position_filter)
        || read3(args[10], cfg.tau_max, "tau_max") || read_double(args[11], &cfg.payload)
        || read_double(args[12], &cfg.payload_window))
        return NULL;
    cfg.friction_compensation = PyObject_IsTrue(args[13]);
    if (cfg.friction_compensation < 0)
        return NULL;
    if (cfg.loop_delay < 0 || cfg.loop_delay > IRB_MAX_LOOP_DELAY) {
        PyErr_SetString(PyExc_ValueError, "orbital_config: loop_delay out of range");
        return NULL;
    }
    irb_orbital_model(&cfg, p);
    return PyBytes_FromStringAndSize((const char *)&cfg, sizeof cfg);
}

/* orbital_state(xi, history, q_hat, qd_last, torques, measured, payload, fit, v) -> bytes: the
   memory of the law from its parts (q_hat, measured, payload None: not yet). */
static PyObject *py_orbital_state(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "orbital_state(xi, history, q_hat, qd_last, torques, measured, payload, fit, v)");
    irb_orbital_state st;
    irb_orbital_start(&st);
    if (read3(args[0], st.xi, "xi") || read3(args[3], st.qd_last, "qd_last") || read_n(args[7], st.fit, 2, "fit")
        || read3(args[8], st.v, "v"))
        return NULL;
    PyObject *lists[2] = {args[1], args[4]};
    const int limits[2] = {IRB_MAX_LOOP_DELAY, IRB_MAX_LOOP_DELAY + 1};
    for (int l = 0; l < 2; l++) {
        PyObject *seq = PySequence_Fast(lists[l], "history");
        if (seq == NULL)
            return NULL;
        const Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
        if (n > limits[l]) {
            Py_DECREF(seq);
            PyErr_SetString(PyExc_ValueError, "orbital_state: too many commands in flight");
            return NULL;
        }
        for (Py_ssize_t i = 0; i < n; i++)
            if (read3(PySequence_Fast_GET_ITEM(seq, i), l == 0 ? st.history[i] : st.torques[i], "command")) {
                Py_DECREF(seq);
                return NULL;
            }
        if (l == 0)
            st.n_history = (int)n;
        else
            st.n_torques = (int)n;
        Py_DECREF(seq);
    }
    if (args[2] != Py_None) {
        if (read3(args[2], st.q_hat, "q_hat"))
            return NULL;
        st.has_q_hat = 1;
    }
    if (args[5] != Py_None) {
        PyObject *mq, *mqd;
        if (!PyArg_ParseTuple(args[5], "OO", &mq, &mqd) || read3(mq, st.measured, "measured")
            || read3(mqd, st.measured + 3, "measured"))
            return NULL;
        st.has_measured = 1;
    }
    if (args[6] != Py_None) {
        if (read_double(args[6], &st.payload))
            return NULL;
        st.has_payload = 1;
    }
    return PyBytes_FromStringAndSize((const char *)&st, sizeof st);
}

static PyObject *rows_tuple(const double (*rows)[3], int n)
{
    PyObject *out = PyTuple_New(n);
    for (int i = 0; out && i < n; i++)
        PyTuple_SET_ITEM(out, i, tuple3(rows[i]));
    return out;
}

/* orbital_state_fields(state) -> (xi, history, q_hat, qd_last, torques, measured, payload, fit, v). */
static PyObject *py_orbital_state_fields(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(1, "orbital_state_fields(state)");
    const irb_orbital_state *st = struct_of(args[0], sizeof(irb_orbital_state), "state");
    if (st == NULL)
        return NULL;
    PyObject *q_hat = st->has_q_hat ? tuple3(st->q_hat) : (Py_INCREF(Py_None), Py_None);
    PyObject *measured = st->has_measured ? Py_BuildValue("(NN)", tuple3(st->measured), tuple3(st->measured + 3))
                                          : (Py_INCREF(Py_None), Py_None);
    PyObject *payload = st->has_payload ? PyFloat_FromDouble(st->payload) : (Py_INCREF(Py_None), Py_None);
    return Py_BuildValue("(NNNNNNN(dd)N)", tuple3(st->xi), rows_tuple(st->history, st->n_history), q_hat,
                         tuple3(st->qd_last), rows_tuple((const double(*)[3])st->torques, st->n_torques), measured,
                         payload, st->fit[0], st->fit[1], tuple3(st->v));
}

/* orbital_torque(config, state, q, qd, q_ref, qd_ref, qdd_ref, ff, dt) -> (tau, payload, state'):
   ff the reference where the torque acts, 9 numbers, or None. */
static PyObject *py_orbital_torque(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "orbital_torque(config, state, q, qd, q_ref, qd_ref, qdd_ref, ff, dt)");
    const irb_orbital_config *cfg = struct_of(args[0], sizeof(irb_orbital_config), "config");
    const irb_orbital_state *in = cfg ? struct_of(args[1], sizeof(irb_orbital_state), "state") : NULL;
    double q[3], qd[3], q_ref[3], qd_ref[3], qdd_ref[3], ff[9], dt, tau[3];
    const int has_ff = args[7] != Py_None;
    if (in == NULL || read3(args[2], q, "q") || read3(args[3], qd, "qd") || read3(args[4], q_ref, "q_ref")
        || read3(args[5], qd_ref, "qd_ref") || read3(args[6], qdd_ref, "qdd_ref")
        || (has_ff && read_n(args[7], ff, 9, "ff")) || read_double(args[8], &dt))
        return NULL;
    PyObject *out = PyBytes_FromStringAndSize(NULL, sizeof(irb_orbital_state));
    if (out == NULL)
        return NULL;
    irb_orbital_state *next = (irb_orbital_state *)PyBytes_AS_STRING(out);
    irb_orbital_torque(cfg, in, q, qd, q_ref, qd_ref, qdd_ref, has_ff ? ff : NULL, dt, tau, next);
    return Py_BuildValue("(NdN)", tuple3(tau), next->payload, out);
}

/* pd_torque(k, fc, beta, kp, kd, friction_compensation, q, qd, q_ref, qd_ref) -> tau (N m). */
static PyObject *py_pd_torque(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(10, "pd_torque(k, fc, beta, kp, kd, friction_compensation, q, qd, q_ref, qd_ref)");
    const double *k = constants_of(args[0]);
    double fc[3], beta[3], kp[3], kd[3], q[3], qd[3], q_ref[3], qd_ref[3], tau[3];
    const int comp = PyObject_IsTrue(args[5]);
    if (k == NULL || comp < 0 || read3(args[1], fc, "fc") || read3(args[2], beta, "beta") || read3(args[3], kp, "kp")
        || read3(args[4], kd, "kd") || read3(args[6], q, "q") || read3(args[7], qd, "qd")
        || read3(args[8], q_ref, "q_ref") || read3(args[9], qd_ref, "qd_ref"))
        return NULL;
    irb_pd_torque(k, fc, beta, kp, kd, comp, q, qd, q_ref, qd_ref, tau);
    return tuple3(tau);
}

/* ---- the planner's passes (planner.h) ------------------------------------------------------- */

/* Float64 arrays objs[0..count) into buf (writable from first_writable on), their lengths in
   doubles into len; -1 (all released, an error set) where one is not a contiguous float64 array. */
static int get_arrays(PyObject *const *objs, int count, Buffer *buf, Py_ssize_t *len, int first_writable)
{
    memset(buf, 0, (size_t)count * sizeof(Buffer));
    for (int i = 0; i < count; i++)
        if (get_buffer(objs[i], &buf[i], i >= first_writable, "array", &len[i])) {
            release(buf, count);
            return -1;
        }
    return 0;
}

static PyObject *shapes_error(Buffer *buf, int count, const char *who)
{
    release(buf, count);
    PyErr_Format(PyExc_ValueError, "%s: the arrays' shapes do not fit", who);
    return NULL;
}

static int read_long(PyObject *o, long *out)
{
    *out = PyLong_AsLong(o);
    return (*out == -1 && PyErr_Occurred()) ? -1 : 0;
}

/* backward(a, b, c, two_d, lo_end, hi_end, tolerances, lo, hi) -> -1 or the stage whose set is empty. */
static PyObject *py_backward(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "backward(a, b, c, two_d, lo_end, hi_end, tolerances, lo, hi)");
    double lo_end, hi_end, t8[8];
    if (read_double(args[4], &lo_end) || read_double(args[5], &hi_end) || read_n(args[6], t8, 8, "tolerances"))
        return NULL;
    const irb_tolerances tol = {t8[0], t8[1], t8[2], t8[3], t8[4], t8[5], t8[6], t8[7]};
    PyObject *objs[6] = {args[0], args[1], args[2], args[3], args[7], args[8]};
    Buffer buf[6];
    Py_ssize_t len[6];
    if (get_arrays(objs, 6, buf, len, 4))
        return NULL;
    const Py_ssize_t n = len[3], R = n > 0 ? len[0] / n : 0;
    if (n < 1 || R * n != len[0] || len[1] != len[0] || len[2] != len[0] || len[4] != n + 1 || len[5] != n + 1)
        return shapes_error(buf, 6, "backward");
    const long failed = irb_planner_backward(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf, n, R,
                                             lo_end, hi_end, &tol, buf[4].view.buf, buf[5].view.buf);
    release(buf, 6);
    return failed == -2 ? PyErr_NoMemory() : PyLong_FromLong(failed);
}

/* forward(a, b, c, two_d, lo, hi, x0, eps, x): the greedy forward pass into x. */
static PyObject *py_forward(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "forward(a, b, c, two_d, lo, hi, x0, eps, x)");
    double x0, eps;
    if (read_double(args[6], &x0) || read_double(args[7], &eps))
        return NULL;
    PyObject *objs[7] = {args[0], args[1], args[2], args[3], args[4], args[5], args[8]};
    Buffer buf[7];
    Py_ssize_t len[7];
    if (get_arrays(objs, 7, buf, len, 6))
        return NULL;
    const Py_ssize_t n = len[3], R = n > 0 ? len[0] / n : 0;
    if (n < 1 || R * n != len[0] || len[1] != len[0] || len[2] != len[0] || len[4] != n + 1 || len[5] != n + 1
        || len[6] != n + 1)
        return shapes_error(buf, 7, "forward");
    irb_planner_forward(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf, n, R, buf[4].view.buf,
                        buf[5].view.buf, x0, eps, buf[6].view.buf);
    release(buf, 7);
    Py_RETURN_NONE;
}

/* binding_limits(slack, codes, tangent_positive, velocity_only, samples, active) -> (limit, kind) lists. */
static PyObject *py_binding_limits(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "binding_limits(slack, codes, tangent_positive, velocity_only, samples, active)");
    long k;
    double active;
    if (read_long(args[4], &k) || read_double(args[5], &active))
        return NULL;
    Buffer buf[4];
    Py_ssize_t len[4];
    if (get_arrays(args, 4, buf, len, 4))
        return NULL;
    const Py_ssize_t n = len[3];
    const Py_ssize_t R = n ? len[0] / n : 0, F = n ? len[1] / n : 0, T = n ? len[2] / n : 0;
    if (n < 1 || k < 1 || F % 3 != 0 || F * k + T > R || R * n != len[0] || F * n != len[1] || T * n != len[2])
        return shapes_error(buf, 4, "binding_limits");
    long *lim = PyMem_Malloc(sizeof(long) * (size_t)(2 * n));
    PyObject *out = NULL;
    if (lim == NULL || irb_planner_binding_limits(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf,
                                                  n, R, F, T, k, active, lim, lim + n)) {
        PyErr_NoMemory();
    } else {
        PyObject *limits = PyList_New(n), *kinds = PyList_New(n);
        if (limits && kinds) {
            for (Py_ssize_t i = 0; i < n; i++) {
                PyList_SET_ITEM(limits, i, PyLong_FromLong(lim[i]));
                PyList_SET_ITEM(kinds, i, PyLong_FromLong(lim[n + i]));
            }
            out = PyTuple_Pack(2, limits, kinds);
        }
        Py_XDECREF(limits);
        Py_XDECREF(kinds);
    }
    PyMem_Free(lim);
    release(buf, 4);
    return out;
}

/* envelopes(a, q, c, xs, codes, limit, kind, env): the binding limits' envelopes into env. */
static PyObject *py_envelopes(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(8, "envelopes(a, q, c, xs, codes, limit, kind, env)");
    Buffer buf[8];
    Py_ssize_t len[8];
    if (get_arrays(args, 8, buf, len, 7))
        return NULL;
    const Py_ssize_t n = len[5], k = n ? len[3] / n : 0, F = n ? len[4] / n : 0;
    if (n < 1 || k < 1 || F % 3 != 0 || len[0] != n * F * k || len[1] != len[0] || len[2] != len[0] || len[6] != n
        || len[7] != len[3] || len[3] != n * k || len[4] != n * F)
        return shapes_error(buf, 8, "envelopes");
    irb_planner_envelopes(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf, buf[4].view.buf,
                          buf[5].view.buf, buf[6].view.buf, n, k, F, buf[7].view.buf);
    release(buf, 8);
    Py_RETURN_NONE;
}

/* fit3(design, values, out): least squares of stacked 3-coefficient problems. */
static PyObject *py_fit3(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "fit3(design, values, out)");
    Buffer buf[3];
    Py_ssize_t len[3];
    if (get_arrays(args, 3, buf, len, 2))
        return NULL;
    const Py_ssize_t m = len[2] / 3, k = m ? len[1] / m : 0;
    if (len[0] != 3 * len[1] || len[2] != 3 * m || (m && k * m != len[1]))
        return shapes_error(buf, 3, "fit3");
    const int status = irb_planner_fit3(buf[0].view.buf, buf[1].view.buf, m, k, buf[2].view.buf);
    release(buf, 3);
    if (status) {
        PyErr_SetString(PyExc_ArithmeticError, "fit3: singular normal equations");
        return NULL;
    }
    Py_RETURN_NONE;
}

/* shapes_fit(a, q, c, blocks, samples, xs, codes, limit, kind, x, offsets, grid, out_w, out_v). */
static PyObject *py_shapes_fit(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(14, "shapes_fit(a, q, c, blocks, samples, xs, codes, limit, kind, x, offsets, grid, out_w, out_v)");
    long blocks, k;
    if (read_long(args[3], &blocks) || read_long(args[4], &k))
        return NULL;
    PyObject *objs[12] = {args[0], args[1], args[2], args[5], args[6], args[7], args[8], args[9], args[10], args[11],
                          args[12], args[13]};
    Buffer buf[12];
    Py_ssize_t len[12];
    if (get_arrays(objs, 12, buf, len, 10))
        return NULL;
    const Py_ssize_t n = len[9] - 1, R = n > 0 ? len[0] / n : 0, F = n > 0 ? len[4] / n : 0;
    if (!(n >= 1 && k >= 3 && k <= 64 && R * n == len[0] && len[1] == len[0] && len[2] == len[0] && F % 3 == 0
          && F * k == blocks && blocks <= R && len[3] == n * k && len[8] == n * k && len[5] == n && len[6] == n
          && len[7] == n + 1 && len[10] == n && len[11] == n))
        return shapes_error(buf, 12, "shapes_fit");
    const int status = irb_planner_shapes_fit(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, blocks, k,
                                              buf[3].view.buf, buf[4].view.buf, buf[5].view.buf, buf[6].view.buf,
                                              buf[7].view.buf, buf[8].view.buf, buf[9].view.buf, n, R, F,
                                              buf[10].view.buf, buf[11].view.buf);
    release(buf, 12);
    if (status) {
        PyErr_SetString(PyExc_ArithmeticError, "shapes_fit: singular normal equations");
        return NULL;
    }
    Py_RETURN_NONE;
}

/* path_dynamics(k, q, dq, ddq, out): alpha, beta, gamma at every row into out (3 x n x 3). */
static PyObject *py_path_dynamics(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(5, "path_dynamics(k, q, dq, ddq, out)");
    const double *k = constants_of(args[0]);
    if (k == NULL)
        return NULL;
    Buffer buf[4];
    Py_ssize_t len[4];
    if (get_arrays(args + 1, 4, buf, len, 3))
        return NULL;
    const Py_ssize_t n = len[0] / 3;
    if (len[0] != 3 * n || len[1] != len[0] || len[2] != len[0] || len[3] != 3 * len[0])
        return shapes_error(buf, 4, "path_dynamics");
    irb_planner_path_dynamics(k, buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, n, buf[3].view.buf);
    release(buf, 4);
    Py_RETURN_NONE;
}

/* The shared shapes of overshoot and excess: a, b, c, scale (n x R), x and grid (n + 1). */
static int rows_fit(const Py_ssize_t *len, int count, long k, long width, Py_ssize_t *n, Py_ssize_t *R)
{
    *n = len[5] - 1;
    *R = *n > 0 ? len[0] / *n : 0;
    int ok = *n >= 1 && k >= 3 && width >= 0 && width <= *R && width % (3 * k) == 0 && len[4] == len[5]
             && *R * *n == len[0];
    for (int i = 1; i < count; i++)
        ok = ok && (i == 4 || i == 5 || len[i] == len[0]);
    return ok;
}

/* overshoot(a, b, c, scale, x, grid, samples, blocks, out). */
static PyObject *py_overshoot(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "overshoot(a, b, c, scale, x, grid, samples, blocks, out)");
    long k, width;
    if (read_long(args[6], &k) || read_long(args[7], &width))
        return NULL;
    PyObject *objs[7] = {args[0], args[1], args[2], args[3], args[4], args[5], args[8]};
    Buffer buf[7];
    Py_ssize_t len[7], n, R;
    if (get_arrays(objs, 7, buf, len, 6))
        return NULL;
    if (!rows_fit(len, 7, k, width, &n, &R))
        return shapes_error(buf, 7, "overshoot");
    const int status = irb_planner_overshoot(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf,
                                             buf[4].view.buf, buf[5].view.buf, n, R, k, width, buf[6].view.buf);
    release(buf, 7);
    if (status)
        return PyErr_NoMemory();
    Py_RETURN_NONE;
}

/* excess(a, b, c, scale, limit, x, grid, samples, blocks, margin, out) -> whether a row is tightened. */
static PyObject *py_excess(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(11, "excess(a, b, c, scale, limit, x, grid, samples, blocks, margin, out)");
    long k, width;
    double margin;
    if (read_long(args[7], &k) || read_long(args[8], &width) || read_double(args[9], &margin))
        return NULL;
    PyObject *objs[8] = {args[0], args[1], args[2], args[3], args[5], args[6], args[4], args[10]};
    Buffer buf[8];
    Py_ssize_t len[8], n, R;
    if (get_arrays(objs, 8, buf, len, 7))
        return NULL;
    if (!rows_fit(len, 8, k, width, &n, &R))
        return shapes_error(buf, 8, "excess");
    const int any = irb_planner_excess(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf,
                                       buf[6].view.buf, buf[4].view.buf, buf[5].view.buf, n, R, k, width, margin,
                                       buf[7].view.buf);
    release(buf, 8);
    if (any < 0)
        return PyErr_NoMemory();
    return PyBool_FromLong(any);
}

/* row_codes(q, a, blocks, samples, x_row, codes, tangent_positive, velocity_only). */
static PyObject *py_row_codes(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(8, "row_codes(q, a, blocks, samples, x_row, codes, tangent_positive, velocity_only)");
    long blocks, k;
    double x_row;
    if (read_long(args[2], &blocks) || read_long(args[3], &k) || read_double(args[4], &x_row))
        return NULL;
    PyObject *objs[5] = {args[0], args[1], args[5], args[6], args[7]};
    Buffer buf[5];
    Py_ssize_t len[5];
    if (get_arrays(objs, 5, buf, len, 2))
        return NULL;
    const Py_ssize_t n = len[4], R = n ? len[0] / n : 0, F = n ? len[2] / n : 0, T = n ? len[3] / n : 0;
    if (n < 1 || k < 1 || F * k != blocks || F % 3 != 0 || blocks + T > R || len[1] != len[0] || R * n != len[0])
        return shapes_error(buf, 5, "row_codes");
    irb_planner_row_codes(buf[0].view.buf, buf[1].view.buf, blocks, k, x_row, n, R, F, T, buf[2].view.buf,
                          buf[3].view.buf, buf[4].view.buf);
    release(buf, 5);
    Py_RETURN_NONE;
}

/* stage_assemble(fine, grid, m, p, q, r, lim, dq, ddq, v_max, null_scale, null_row, a, b, c, scale,
   limit, offset, curved_c, sdd, slope, curve). */
static PyObject *py_stage_assemble(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(22, "stage_assemble(fine, grid, m, p, q, r, lim, dq, ddq, v_max, null_scale, null_row, a, b, c, "
                    "scale, limit, offset, curved_c, sdd, slope, curve)");
    long m;
    double null_scale, null_row;
    if (read_long(args[2], &m) || read_double(args[10], &null_scale) || read_double(args[11], &null_row))
        return NULL;
    PyObject *objs[19] = {args[0], args[1], args[3], args[4], args[5], args[6], args[7], args[8], args[9], args[12],
                          args[13], args[14], args[15], args[16], args[17], args[18], args[19], args[20], args[21]};
    Buffer buf[19];
    Py_ssize_t len[19];
    if (get_arrays(objs, 19, buf, len, 9))
        return NULL;
    const Py_ssize_t nf = len[0], n = len[1] - 1, F = len[5] / 3;
    const Py_ssize_t k = m + 1, T = 3 * m, R = F * 3 * k + T + 2;
    int ok = n >= 1 && m >= 1 && nf == n * m + 1 && F >= 1 && len[5] == F * 3 && len[8] == 3 && len[6] == nf * 3
             && len[7] == nf * 3 && len[15] == n * T;
    for (int i = 2; i < 5; i++)
        ok = ok && len[i] == F * nf * 3;
    for (int i = 9; i < 19; i++)
        ok = ok && (i == 15 || len[i] == n * R);
    if (!ok)
        return shapes_error(buf, 19, "stage_assemble");
    double *v[19];
    for (int i = 0; i < 19; i++)
        v[i] = buf[i].view.buf;
    const int status = irb_planner_stage_assemble(v[0], v[1], n, m, v[2], v[3], v[4], v[5], F, v[6], v[7], v[8],
                                                  null_scale, null_row, v[9], v[10], v[11], v[12], v[13], v[14], v[15],
                                                  v[16], v[17], v[18]);
    release(buf, 19);
    if (status)
        return PyErr_NoMemory();
    Py_RETURN_NONE;
}

/* ratios(profile, s, dq, ddq, dynamics, coulomb, viscous, qd_max, qdd_max, tau_max, tool_dp, tool_ddp,
   tool_speed_max, tool_acceleration_max, out): every limit's ratio to its bound at the points s into
   out (L x n); None for a limit not imposed. */
static PyObject *py_ratios(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(15, "ratios(profile, s, dq, ddq, dynamics, coulomb, viscous, qd_max, qdd_max, tau_max, tool_dp, "
                    "tool_ddp, tool_speed_max, tool_acceleration_max, out)");
    irb_profile pr;
    double qd_max[3], qdd_max[3], tau_max[3], fc[3], bv[3], v_tool = 0.0, a_tool = 0.0;
    const int acc = args[8] != Py_None, trq = args[9] != Py_None, fric = args[5] != Py_None;
    const int tv = args[12] != Py_None, ta = args[13] != Py_None, tool = tv || ta;
    if (profile_of(args[0], &pr) || read3(args[7], qd_max, "qd_max") || (acc && read3(args[8], qdd_max, "qdd_max"))
        || (trq && read3(args[9], tau_max, "tau_max"))
        || (fric && (read3(args[5], fc, "coulomb") || read3(args[6], bv, "viscous")))
        || (tv && read_double(args[12], &v_tool)) || (ta && read_double(args[13], &a_tool)))
        return NULL;
    if ((tv && !(v_tool > 0.0)) || (ta && !(a_tool > 0.0))) {
        PyErr_SetString(PyExc_ValueError, "ratios: the tool's bounds must be positive");
        return NULL;
    }
    PyObject *objs[7] = {args[1], args[2], args[3], trq ? args[4] : args[2], tool ? args[10] : args[2],
                         tool ? args[11] : args[2], args[14]};
    Buffer buf[7];
    Py_ssize_t len[7];
    if (get_arrays(objs, 7, buf, len, 6))
        return NULL;
    const Py_ssize_t n = len[0];
    const long L = irb_planner_ratio_count(acc ? qdd_max : NULL, trq ? tau_max : NULL, tv ? v_tool : 0.0,
                                           ta ? a_tool : 0.0);
    if (len[6] != L * n || len[1] != 3 * n || len[2] != 3 * n || (trq && len[3] != 9 * n) || len[4] != 3 * n
        || len[5] != 3 * n)
        return shapes_error(buf, 7, "ratios");
    irb_planner_ratios(&pr, buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, trq ? buf[3].view.buf : NULL,
                       fric ? fc : NULL, fric ? bv : NULL, qd_max, acc ? qdd_max : NULL, trq ? tau_max : NULL,
                       tool ? buf[4].view.buf : NULL, tool ? buf[5].view.buf : NULL, tv ? v_tool : 0.0,
                       ta ? a_tool : 0.0, n, buf[6].view.buf);
    release(buf, 7);
    Py_RETURN_NONE;
}

/* chain_time(span, x) -> the traversal time sum 2 D / (sqrt x_k + sqrt x_k+1) (s). */
static PyObject *py_chain_time(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "chain_time(span, x)");
    Buffer buf[2];
    Py_ssize_t len[2];
    if (get_arrays(args, 2, buf, len, 2))
        return NULL;
    if (len[0] < 1 || len[1] != len[0] + 1)
        return shapes_error(buf, 2, "chain_time");
    const double t = irb_chain_time(buf[0].view.buf, (long)len[0], buf[1].view.buf);
    release(buf, 2);
    return PyFloat_FromDouble(t);
}

/* chain_optimum(span, stage, A, B, C, held, tol, max_iter, x) -> iterations, -1 or -2 (chain.h);
   stage and held as float64 arrays (whole numbers; held 0 or 1). */
static PyObject *py_chain_optimum(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "chain_optimum(span, stage, A, B, C, held, tol, max_iter, x)");
    double tol;
    long max_iter;
    if (read_double(args[6], &tol) || read_long(args[7], &max_iter))
        return NULL;
    PyObject *objs[7] = {args[0], args[1], args[2], args[3], args[4], args[5], args[8]};
    Buffer buf[7];
    Py_ssize_t len[7];
    if (get_arrays(objs, 7, buf, len, 6))
        return NULL;
    const Py_ssize_t n = len[0], m = len[1];
    if (n < 1 || len[2] != m || len[3] != m || len[4] != m || len[5] != n + 1 || len[6] != n + 1)
        return shapes_error(buf, 7, "chain_optimum");
    long *stage = PyMem_Malloc(sizeof(long) * (size_t)(m ? m : 1));
    unsigned char *held = PyMem_Malloc((size_t)(n + 1));
    if (!stage || !held) {
        PyMem_Free(stage), PyMem_Free(held), release(buf, 7);
        return PyErr_NoMemory();
    }
    const double *st = buf[1].view.buf, *hd = buf[5].view.buf;
    for (Py_ssize_t r = 0; r < m; r++) {
        stage[r] = (long)st[r];
        if (!(stage[r] >= 0 && stage[r] < n && (double)stage[r] == st[r])) {
            PyMem_Free(stage), PyMem_Free(held), release(buf, 7);
            PyErr_SetString(PyExc_ValueError, "chain_optimum: a stage index is not an interval of the chain");
            return NULL;
        }
    }
    for (Py_ssize_t k = 0; k <= n; k++)
        held[k] = hd[k] != 0.0;
    const long it = irb_chain_optimum(buf[0].view.buf, (long)n, stage, buf[2].view.buf, buf[3].view.buf,
                                      buf[4].view.buf, (long)m, held, tol, max_iter, buf[6].view.buf);
    PyMem_Free(stage), PyMem_Free(held), release(buf, 7);
    return PyLong_FromLong(it);
}

/* rest_held(x, w, v, span, held, sdd_start, sdd_end): per interval, whether (w, v) keeps rest at an end. */
static PyObject *py_rest_held(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(7, "rest_held(x, w, v, span, held, sdd_start, sdd_end)");
    Buffer buf[7];
    Py_ssize_t len[7];
    if (get_arrays(args, 7, buf, len, 4))
        return NULL;
    const Py_ssize_t n = len[1];
    if (n < 1 || len[0] != n + 1 || len[2] != n || len[3] != n || len[4] != n || len[5] != n || len[6] != n)
        return shapes_error(buf, 7, "rest_held");
    irb_planner_rest_held(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf, (long)n,
                          buf[4].view.buf, buf[5].view.buf, buf[6].view.buf);
    release(buf, 7);
    Py_RETURN_NONE;
}

/* interval_peaks(ratios, points, out): per interval, the largest ratio at its points and between them. */
static PyObject *py_interval_peaks(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "interval_peaks(ratios, points, out)");
    long points;
    if (read_long(args[1], &points))
        return NULL;
    PyObject *objs[2] = {args[0], args[2]};
    Buffer buf[2];
    Py_ssize_t len[2];
    if (get_arrays(objs, 2, buf, len, 1))
        return NULL;
    const Py_ssize_t per = points + 1, intervals = len[1], n = intervals * per;
    if (points < 2 || n < 1 || len[0] % n != 0)
        return shapes_error(buf, 2, "interval_peaks");
    irb_planner_interval_peaks(buf[0].view.buf, len[0] / n, n, points, buf[1].view.buf);
    release(buf, 2);
    Py_RETURN_NONE;
}

/* profile_slack(a, b, c, curved_c, blocks, slope, curve, x, w, v, grid, offsets, slack, xs). */
static PyObject *py_profile_slack(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(14, "profile_slack(a, b, c, curved_c, blocks, slope, curve, x, w, v, grid, offsets, slack, xs)");
    long blocks;
    if (read_long(args[4], &blocks))
        return NULL;
    const int curved = args[3] != Py_None, has_v = args[9] != Py_None;
    PyObject *objs[13] = {args[0], args[1], args[2], curved ? args[3] : args[2], args[5], args[6], args[7], args[8],
                          has_v ? args[9] : args[8], args[10], args[11], args[12], args[13]};
    Buffer buf[13];
    Py_ssize_t len[13];
    if (get_arrays(objs, 13, buf, len, 11))
        return NULL;
    const Py_ssize_t n = len[9] - 1, R = n > 0 ? len[0] / n : 0, T = curved && n > 0 ? len[3] / n : 0;
    const Py_ssize_t k = n > 0 ? len[10] / n : 0;
    int ok = n >= 1 && R * n == len[0] && blocks >= 0 && blocks + T <= R && k >= 1 && k * n == len[10]
             && len[12] == len[10] && len[6] == n + 1 && len[7] == n && len[8] == n && (!curved || T * n == len[3])
             && len[11] == len[0];
    for (int i = 1; i < 6; i++)
        ok = ok && (i == 3 || len[i] == len[0]);
    if (!ok)
        return shapes_error(buf, 13, "profile_slack");
    irb_planner_profile_slack(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, curved ? buf[3].view.buf : NULL,
                              blocks, buf[4].view.buf, buf[5].view.buf, buf[6].view.buf, buf[7].view.buf,
                              has_v ? buf[8].view.buf : NULL, buf[9].view.buf, buf[10].view.buf, n, R, T, k,
                              buf[11].view.buf, buf[12].view.buf);
    release(buf, 13);
    Py_RETURN_NONE;
}

/* shifted_c(c, curved_c, blocks, slope, curve, w, v, out). */
static PyObject *py_shifted_c(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(8, "shifted_c(c, curved_c, blocks, slope, curve, w, v, out)");
    long blocks;
    if (read_long(args[2], &blocks))
        return NULL;
    const int curved = args[1] != Py_None, has_v = args[6] != Py_None;
    PyObject *objs[7] = {args[0], curved ? args[1] : args[0], args[3], args[4], args[5], has_v ? args[6] : args[5],
                         args[7]};
    Buffer buf[7];
    Py_ssize_t len[7];
    if (get_arrays(objs, 7, buf, len, 6))
        return NULL;
    const Py_ssize_t n = len[4], R = n > 0 ? len[0] / n : 0, T = curved && n > 0 ? len[1] / n : 0;
    if (n < 1 || R * n != len[0] || len[2] != len[0] || len[3] != len[0] || len[6] != len[0] || len[5] != n
        || blocks < 0 || blocks + T > R || (curved && T * n != len[1]))
        return shapes_error(buf, 7, "shifted_c");
    irb_planner_shifted_c(buf[0].view.buf, curved ? buf[1].view.buf : NULL, blocks, buf[2].view.buf, buf[3].view.buf,
                          buf[4].view.buf, has_v ? buf[5].view.buf : NULL, n, R, T, buf[6].view.buf);
    release(buf, 7);
    Py_RETURN_NONE;
}

/* quadratic_roots(z, g) -> the real roots of the quadratic through three points. */
static PyObject *py_quadratic_roots(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(2, "quadratic_roots(z, g)");
    double z[3], g[3], roots[2];
    if (read3(args[0], z, "z") || read3(args[1], g, "g"))
        return NULL;
    return tuple_n(roots, irb_planner_quadratic_roots(z, g, roots));
}

/* switch_points(a, q, c, samples, limit, kind, x, w, v, grid, offsets) -> list of the switches. */
static PyObject *py_switch_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(11, "switch_points(a, q, c, samples, limit, kind, x, w, v, grid, offsets)");
    long k;
    if (read_long(args[3], &k))
        return NULL;
    const int has_v = args[8] != Py_None;
    PyObject *objs[10] = {args[0], args[1], args[2], args[4], args[5], args[6], args[7], has_v ? args[8] : args[7],
                          args[9], args[10]};
    Buffer buf[10];
    Py_ssize_t len[10];
    if (get_arrays(objs, 10, buf, len, 10))
        return NULL;
    const Py_ssize_t n = len[8] - 1, R = n > 0 ? len[0] / n : 0;
    if (n < 1 || k < 3 || k > 64 || R * n != len[0] || len[1] != len[0] || len[2] != len[0] || len[3] != n
        || len[4] != n || len[5] != n + 1 || len[6] != n || len[7] != n || len[9] != n * k)
        return shapes_error(buf, 10, "switch_points");
    double *found = PyMem_Malloc(sizeof(double) * (size_t)(n + 1));
    if (found == NULL) {
        release(buf, 10);
        return PyErr_NoMemory();
    }
    const long count = irb_planner_switch_points(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, k, buf[3].view.buf,
                                                 buf[4].view.buf, buf[5].view.buf, buf[6].view.buf,
                                                 has_v ? buf[7].view.buf : NULL, buf[8].view.buf, buf[9].view.buf, n, R,
                                                 found);
    release(buf, 10);
    PyObject *out = PyList_New(count);
    for (long i = 0; out && i < count; i++)
        PyList_SET_ITEM(out, i, PyFloat_FromDouble(found[i]));
    PyMem_Free(found);
    return out;
}

/* ---- the module ----------------------------------------------------------------------------- */

#define FAST(name, doc) {#name, (PyCFunction)(void (*)(void))py_##name, METH_FASTCALL, doc}

static PyMethodDef methods[] = {
    FAST(fk, "fk(arm, q) -> tool point (m)"),
    FAST(ik, "ik(arm, up, p) -> q (rad), or the core's status"),
    FAST(jacobian, "jacobian(arm, q) -> J (m/rad)"),
    FAST(jacobian_dot, "jacobian_dot(arm, q, qd) -> dJ/dt (m/(rad s))"),
    FAST(path_rates, "path_rates(arm, q, dp, ddp) -> (dq, ddq), or the status"),
    FAST(joint_point, "joint_point(arm, up, p, dp, ddp) -> (q, dq, ddq), or the status"),
    FAST(many, "many(kind, arm, up, arrays...) -> -1 or (index, status) of the first failure"),
    FAST(model_parameters, "model_parameters(p35, inertia_scale, mass_scale, payload) -> p35"),
    FAST(model_constants, "model_constants(p35) -> the hoisted constants (bytes)"),
    FAST(mass_matrix_and_bias, "mass_matrix_and_bias(k, q, qd) -> (M, C qd + G)"),
    FAST(torque, "torque(k, q, qd, w, a) -> M a + C w + G"),
    FAST(circle, "circle(centre, radius, u, v, s0, s1) -> packed path"),
    FAST(line, "line(start, dp, s0, s1) -> packed path"),
    FAST(path_derivatives, "path_derivatives(path, s) -> (p, p', p'')"),
    FAST(path_many, "path_many(path, s, p, dp, ddp, dddp)"),
    FAST(path_project, "path_project(path, p, near) -> s"),
    FAST(path_project_many, "path_project_many(path, points, near, out)"),
    FAST(spline_profile, "spline_profile(knots, coef) -> packed profile"),
    FAST(optimal_profile, "optimal_profile(g, x, w, v, rest) -> packed profile"),
    FAST(profile_evaluate, "profile_evaluate(profile, s) -> (h, h')"),
    FAST(profile_states, "profile_states(profile, s, square, sdd)"),
    FAST(profile_advance, "profile_advance(profile, s, dt, floor) -> s"),
    FAST(profile_period, "profile_period(profile, lo, hi) -> seconds"),
    FAST(plan, "plan(segments) -> packed plan"),
    FAST(motion, "motion(plan) -> the plan's segments"),
    FAST(motion_ends, "motion_ends(motion) -> ends"),
    FAST(motion_start_state, "motion_start_state(motion) -> (q, qd)"),
    FAST(motion_point, "motion_point(motion, k, s, rest) -> (q, qd, qdd)"),
    FAST(motion_ahead, "motion_ahead(motion, k, s, lead) -> (k, s)"),
    FAST(motion_reference, "motion_reference(motion, state, q, dt, window, lead) -> (reference, state)"),
    FAST(plant_config, "plant_config(k, fc, beta, lo, hi, tau_max, friction, joint_limits, substeps) -> bytes"),
    FAST(plant_step, "plant_step(config, state, tau, dt) -> state"),
    FAST(plant_accelerations, "plant_accelerations(config, q, qd, tau, modes, stops) -> (qdd, holding)"),
    FAST(plant_impact, "plant_impact(config, q, qd, stops) -> qd"),
    FAST(plant_saturate, "plant_saturate(config, tau) -> tau"),
    FAST(sensor_config, "sensor_config(resolution, noise_q, noise_qd, seed, differenced, delay_steps) -> bytes"),
    FAST(sensor_quantise, "sensor_quantise(resolution, q) -> readings"),
    FAST(sensor_start, "sensor_start(config) -> bytearray"),
    FAST(sensor_sample, "sensor_sample(config, state, q, qd, dt) -> (q, qd)"),
    FAST(sensor_commit, "sensor_commit(config, state, q, qd, dt)"),
    FAST(sensor_last, "sensor_last(state) -> (q, qd) or None"),
    FAST(orbital_config, "orbital_config(...) -> bytes"),
    FAST(orbital_state, "orbital_state(xi, history, q_hat, qd_last, torques, measured, payload, fit, v) -> bytes"),
    FAST(orbital_state_fields, "orbital_state_fields(state) -> fields"),
    FAST(orbital_torque, "orbital_torque(config, state, q, qd, q_ref, qd_ref, qdd_ref, ff, dt) -> (tau, payload, state)"),
    FAST(pd_torque, "pd_torque(k, fc, beta, kp, kd, friction_compensation, q, qd, q_ref, qd_ref) -> tau"),
    FAST(backward, "backward(a, b, c, two_d, lo_end, hi_end, tolerances, lo, hi) -> -1 or the empty stage"),
    FAST(forward, "forward(a, b, c, two_d, lo, hi, x0, eps, x)"),
    FAST(binding_limits, "binding_limits(slack, codes, tangent_positive, velocity_only, samples, active) -> (limit, kind)"),
    FAST(envelopes, "envelopes(a, q, c, xs, codes, limit, kind, env)"),
    FAST(fit3, "fit3(design, values, out)"),
    FAST(shapes_fit, "shapes_fit(a, q, c, blocks, samples, xs, codes, limit, kind, x, offsets, grid, out_w, out_v)"),
    FAST(path_dynamics, "path_dynamics(k, q, dq, ddq, out)"),
    FAST(overshoot, "overshoot(a, b, c, scale, x, grid, samples, blocks, out)"),
    FAST(excess, "excess(a, b, c, scale, limit, x, grid, samples, blocks, margin, out) -> bool"),
    FAST(row_codes, "row_codes(q, a, blocks, samples, x_row, codes, tangent_positive, velocity_only)"),
    FAST(stage_assemble, "stage_assemble(fine, grid, m, p, q, r, lim, dq, ddq, v_max, null_scale, null_row, ...)"),
    FAST(ratios, "ratios(profile, s, dq, ddq, dynamics, coulomb, viscous, qd_max, ..., out)"),
    FAST(interval_peaks, "interval_peaks(ratios, points, out)"),
    FAST(rest_held, "rest_held(x, w, v, span, held, sdd_start, sdd_end)"),
    FAST(chain_time, "chain_time(span, x) -> s"),
    FAST(chain_optimum, "chain_optimum(span, stage, A, B, C, held, tol, max_iter, x) -> iterations"),
    FAST(profile_slack, "profile_slack(a, b, c, curved_c, blocks, slope, curve, x, w, v, grid, offsets, slack, xs)"),
    FAST(shifted_c, "shifted_c(c, curved_c, blocks, slope, curve, w, v, out)"),
    FAST(quadratic_roots, "quadratic_roots(z, g) -> roots"),
    FAST(switch_points, "switch_points(a, q, c, samples, limit, kind, x, w, v, grid, offsets) -> switches"),
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "irb140._core",
                                    "The numeric core of the IRB140 loop (src/irb140/core), bound for Python.", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__core(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m == NULL)
        return NULL;
    CoreError = PyErr_NewExceptionWithDoc("irb140._core.CoreError", "A status of the numeric core: (status, message).",
                                          PyExc_ValueError, NULL);
    if (CoreError == NULL || PyModule_AddObjectRef(m, "CoreError", CoreError) < 0)
        return NULL;
    PyObject *gauss_t = tuple_n(IRB_GAUSS_T, 12), *gauss_w = tuple_n(IRB_GAUSS_W, 12);
    if (PyModule_AddStringConstant(m, "DIGEST", IRB140_CORE_DIGEST) < 0
        || PyModule_AddIntConstant(m, "HOISTED", IRB140_HOISTED) < 0
        || PyModule_AddIntConstant(m, "MAX_LOOP_DELAY", IRB_MAX_LOOP_DELAY) < 0
        || PyModule_AddIntConstant(m, "SENSOR_MAX_DELAY", IRB_SENSOR_MAX_DELAY) < 0
        || PyModule_AddObject(m, "CREEP_VELOCITY", PyFloat_FromDouble(IRB_CREEP_VELOCITY)) < 0
        || PyModule_AddObject(m, "PHASE_WINDOW", PyFloat_FromDouble(IRB_PHASE_WINDOW)) < 0
        || PyModule_AddObject(m, "END_TOLERANCE", PyFloat_FromDouble(IRB_END_TOLERANCE)) < 0
        || PyModule_AddObject(m, "SLIDING", PyFloat_FromDouble(IRB_SLIDING)) < 0
        || PyModule_AddObject(m, "PAYLOAD_MAX", PyFloat_FromDouble(IRB_PAYLOAD_MAX)) < 0
        || PyModule_AddObject(m, "PAYLOAD_EVIDENCE", PyFloat_FromDouble(IRB_PAYLOAD_EVIDENCE)) < 0
        || PyModule_AddObject(m, "CURVED_STEP", PyFloat_FromDouble(IRB_CURVED_STEP)) < 0
        || PyModule_AddObject(m, "REST_STEP", PyFloat_FromDouble(IRB_REST_STEP)) < 0
        || PyModule_AddObject(m, "GAUSS_T", gauss_t) < 0 || PyModule_AddObject(m, "GAUSS_W", gauss_w) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    static const char *const statuses[] = {"OK", "UNREACHABLE", "SINGULAR", "CHATTER", "BAD_ARGUMENT", "DIVISION"};
    for (int i = 0; i < 6; i++) {
        char name[32];
        snprintf(name, sizeof name, "STATUS_%s", statuses[i]);
        if (PyModule_AddIntConstant(m, name, i) < 0) {
            Py_DECREF(m);
            return NULL;
        }
    }
    return m;
}
