/* The plant's hot path compiled: one classical Runge-Kutta step of the arm in a fixed friction
   mode, and the generated dynamics it evaluates (dynamics_generated.h, from the same sympy
   expressions as the Python functions mass_matrix_and_bias_k and torque_k).

   An optional CPython extension (setup.py builds it when a C compiler is there): plant.py and
   controllers.py use it when it imports and fall back to the pure-Python code otherwise, which
   stays the reference the tests compare it with. Every formula below is the Python one of
   plant._rk4 / plant._acceleration_function, in the same order of operations. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "dynamics_generated.h"

#ifndef IRB140_KERNEL_DIGEST
#define IRB140_KERNEL_DIGEST "" /* built outside setup.py: irb140.model.kernel treats it as stale */
#endif

/* The hoisted constants: a bytes object of IRB140_HOISTED doubles (RobotParameters.hoisted_bytes()). */
static const double *constants(PyObject *k)
{
    if (!PyBytes_Check(k) || PyBytes_GET_SIZE(k) != (Py_ssize_t)(IRB140_HOISTED * sizeof(double))) {
        PyErr_Format(PyExc_TypeError, "k must be bytes of %d doubles", IRB140_HOISTED);
        return NULL;
    }
    return (const double *)PyBytes_AS_STRING(k);
}

/* Three floats from a sequence (tuple or list). */
static int read3(PyObject *o, double *out, const char *name)
{
    PyObject *seq = PySequence_Fast(o, name);
    if (seq == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(seq) != 3) {
        Py_DECREF(seq);
        PyErr_Format(PyExc_ValueError, "%s must hold 3 numbers", name);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(seq);
    for (int i = 0; i < 3; i++) {
        out[i] = PyFloat_AsDouble(items[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(seq);
            return -1;
        }
    }
    Py_DECREF(seq);
    return 0;
}

static PyObject *list3(const double *v)
{
    PyObject *out = PyList_New(3);
    if (out == NULL)
        return NULL;
    for (int i = 0; i < 3; i++) {
        PyObject *f = PyFloat_FromDouble(v[i]);
        if (f == NULL) {
            Py_DECREF(out);
            return NULL;
        }
        PyList_SET_ITEM(out, i, f);
    }
    return out;
}

/* The accelerations of one friction mode: the joints in `free` solve their sub-system of M
   (drive - bias - beta qd), the others stay at zero (plant._acceleration_function). */
typedef struct {
    const double *k;
    double drive[3], beta[3];
    int free[3], n_free;
} Mode;

static void accelerations(const Mode *md, const double *q, const double *qd, double *out)
{
    double m[6], b[3], r[3];
    irb140_mass_matrix_and_bias_k(md->k, q, qd, m, b);
    for (int i = 0; i < 3; i++)
        r[i] = md->drive[i] - b[i] - md->beta[i] * qd[i];
    out[0] = out[1] = out[2] = 0.0;
    if (md->n_free == 3) { /* plant._solve_spd3 */
        const double a = m[0], d = m[1], e = m[2], f = m[3], g = m[4], kk = m[5];
        const double c0 = f * kk - g * g, c1 = e * g - d * kk, c2 = d * g - e * f;
        const double det = a * c0 + d * c1 + e * c2;
        const double c4 = a * kk - e * e, c5 = d * e - a * g, c8 = a * f - d * d;
        const double inv = 1.0 / det;
        out[0] = (c0 * r[0] + c1 * r[1] + c2 * r[2]) * inv;
        out[1] = (c1 * r[0] + c4 * r[1] + c5 * r[2]) * inv;
        out[2] = (c2 * r[0] + c5 * r[1] + c8 * r[2]) * inv;
    } else if (md->n_free == 2) {
        static const int at[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}}; /* M[i][j] in the triangle */
        const int i = md->free[0], j = md->free[1];
        const double a = m[at[i][i]], bb = m[at[i][j]], d = m[at[j][j]];
        const double det = a * d - bb * bb;
        out[i] = (d * r[i] - bb * r[j]) / det;
        out[j] = (a * r[j] - bb * r[i]) / det;
    } else if (md->n_free == 1) {
        static const int diag[3] = {0, 3, 5};
        const int i = md->free[0];
        out[i] = r[i] / m[diag[i]];
    }
}

/* rk4(k, q, qd, drive, beta, free, h) -> (q_new, v_new): plant._rk4's step of length h (s) with
   the drive torques tau - F_c mode (N m), the viscous coefficients beta (N m s/rad) and `free` a
   bit mask of the joints that move (bit i: joint i + 1). */
static PyObject *rk4(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError, "rk4(k, q, qd, drive, beta, free, h) takes 7 arguments");
        return NULL;
    }
    Mode md;
    double q[3], v[3];
    if ((md.k = constants(args[0])) == NULL || read3(args[1], q, "q") || read3(args[2], v, "qd")
        || read3(args[3], md.drive, "drive") || read3(args[4], md.beta, "beta"))
        return NULL;
    const long mask = PyLong_AsLong(args[5]);
    const double h = PyFloat_AsDouble(args[6]);
    if (PyErr_Occurred())
        return NULL;
    md.n_free = 0;
    for (int i = 0; i < 3; i++)
        if (mask & (1L << i))
            md.free[md.n_free++] = i;
    double a[3], b[3], c[3], e[3], p[3], u[3], r[3], w[3], s[3], z[3], qn[3], vn[3];
    const double g = 0.5 * h;
    accelerations(&md, q, v, a); /* stage 1: (q, qd), slope (qd, a) */
    for (int i = 0; i < 3; i++) {
        p[i] = q[i] + g * v[i];
        u[i] = v[i] + g * a[i];
    }
    accelerations(&md, p, u, b); /* stage 2: slope (u, b) */
    for (int i = 0; i < 3; i++) {
        r[i] = q[i] + g * u[i];
        w[i] = v[i] + g * b[i];
    }
    accelerations(&md, r, w, c); /* stage 3: slope (w, c) */
    for (int i = 0; i < 3; i++) {
        s[i] = q[i] + h * w[i];
        z[i] = v[i] + h * c[i];
    }
    accelerations(&md, s, z, e); /* stage 4: slope (z, e) */
    const double kh = h / 6.0;
    for (int i = 0; i < 3; i++) {
        qn[i] = q[i] + kh * (v[i] + 2.0 * (u[i] + w[i]) + z[i]);
        vn[i] = v[i] + kh * (a[i] + 2.0 * (b[i] + c[i]) + e[i]);
    }
    PyObject *lq = list3(qn), *lv = list3(vn);
    if (lq == NULL || lv == NULL) {
        Py_XDECREF(lq);
        Py_XDECREF(lv);
        return NULL;
    }
    return Py_BuildValue("(NN)", lq, lv); /* steals both references */
}

/* mass_matrix_and_bias(k, q, qd) -> (M, bias): dynamics_generated.mass_matrix_and_bias_k. */
static PyObject *mass_matrix_and_bias(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "mass_matrix_and_bias(k, q, qd) takes 3 arguments");
        return NULL;
    }
    const double *k;
    double q[3], qd[3], m[6], b[3];
    if ((k = constants(args[0])) == NULL || read3(args[1], q, "q") || read3(args[2], qd, "qd"))
        return NULL;
    irb140_mass_matrix_and_bias_k(k, q, qd, m, b);
    return Py_BuildValue("(((ddd)(ddd)(ddd))(ddd))", m[0], m[1], m[2], m[1], m[3], m[4], m[2], m[4], m[5],
                         b[0], b[1], b[2]);
}

/* torque(k, q, qd, w, a) -> tau: dynamics_generated.torque_k, M(q) a + C(q, qd) w + G(q) (N m). */
static PyObject *torque(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "torque(k, q, qd, w, a) takes 5 arguments");
        return NULL;
    }
    const double *k;
    double q[3], qd[3], w[3], a[3], tau[3];
    if ((k = constants(args[0])) == NULL || read3(args[1], q, "q") || read3(args[2], qd, "qd")
        || read3(args[3], w, "w") || read3(args[4], a, "a"))
        return NULL;
    irb140_torque_k(k, q, qd, w, a, tau);
    return Py_BuildValue("(ddd)", tau[0], tau[1], tau[2]);
}

static PyMethodDef methods[] = {
    {"rk4", (PyCFunction)(void (*)(void))rk4, METH_FASTCALL,
     "rk4(k, q, qd, drive, beta, free, h) -> (q_new, v_new): one Runge-Kutta step in a friction mode."},
    {"mass_matrix_and_bias", (PyCFunction)(void (*)(void))mass_matrix_and_bias, METH_FASTCALL,
     "mass_matrix_and_bias(k, q, qd) -> (M, bias) (kg m^2, N m)."},
    {"torque", (PyCFunction)(void (*)(void))torque, METH_FASTCALL,
     "torque(k, q, qd, w, a) -> M(q) a + C(q, qd) w + G(q) (N m)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "The plant's Runge-Kutta step and the generated dynamics, compiled (see plant.py).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernel(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m != NULL && (PyModule_AddIntConstant(m, "HOISTED", IRB140_HOISTED) < 0
                      || PyModule_AddStringConstant(m, "DIGEST", IRB140_KERNEL_DIGEST) < 0)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
