/* The hot paths compiled: one classical Runge-Kutta step of the arm in a fixed friction mode,
   the generated dynamics it evaluates (dynamics_generated.h, from the same sympy expressions as
   the Python functions mass_matrix_and_bias_k and torque_k), the time-optimal planner's
   backward and forward passes, and the motion generator's point evaluations (the joint path at
   one tool point, a spline profile and its time law).

   An optional CPython extension (setup.py builds it when a C compiler is there): plant.py,
   controllers.py and the planner use it when it imports and fall back to the pure-Python code
   otherwise, which stays the reference the tests compare it with. Every formula below is the
   Python one (plant._rk4 / plant._acceleration_function; reachability's Structure, _newton_edge,
   backward and forward), in the same order of operations. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>

#define IRB140_DYNAMICS_IMPLEMENTATION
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

/* A float argument. */
/* The argument count of a METH_FASTCALL function: a TypeError naming its signature otherwise. */
#define EXPECT_ARGS(count, signature)                                                              \
    do {                                                                                           \
        if (nargs != (count)) {                                                                    \
            PyErr_SetString(PyExc_TypeError, signature " takes " #count " arguments");             \
            return NULL;                                                                           \
        }                                                                                          \
    } while (0)

static int read_float(PyObject *o, double *out)
{
    *out = PyFloat_AsDouble(o);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

static PyObject *tuple3(const double *v)
{
    return Py_BuildValue("(ddd)", v[0], v[1], v[2]);
}

/* numpy's minimum and maximum of two values: NaN wins. */
static double nan_min(double m, double v) { return (isnan(m) || v < m || isnan(v)) ? (isnan(m) ? m : v) : m; }
static double nan_max(double m, double v) { return (isnan(m) || v > m || isnan(v)) ? (isnan(m) ? m : v) : m; }

/* The interval of s among n + 1 increasing points x: bisect.bisect_right(x, s) - 1, clamped to
   [0, n - 1]. */
static Py_ssize_t interval_of(const double *x, Py_ssize_t n, double s)
{
    Py_ssize_t lo = 0, hi = n + 1;
    while (lo < hi) {
        const Py_ssize_t mid = (lo + hi) / 2;
        if (s < x[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    const Py_ssize_t k = lo - 1;
    return k < 0 ? 0 : (k > n - 1 ? n - 1 : k);
}

/* kinematics._planar_partials with sin q1, cos q1 at q: the reach r and its partials in q2, q3,
   and z's (m, m/rad). */
typedef struct {
    double s1, c1, r, r2, r3, z2, z3;
} Partials;

/* The same from the sines and cosines of q1, q2 and q2 + q3. */
static void planar_partials_of(double a1, double a2, double a3, double s1, double c1, double s2, double c2, double s23,
                               double c23, Partials *pp)
{
    pp->s1 = s1;
    pp->c1 = c1;
    const double u = a3 * c23, w = a3 * s23;
    pp->r = a1 + a2 * s2 + u;
    pp->r2 = a2 * c2 - w;
    pp->r3 = -w;
    pp->z2 = -a2 * s2 - u;
    pp->z3 = -u;
}

/* The accelerations of one friction mode: the joints in `free` solve their sub-system of M
   (drive - bias - beta qd), the others stay at zero (plant._acceleration_function). */
typedef struct {
    const double *k;
    double drive[3], beta[3];
    int free[3], n_free;
} Mode;

/* plant._solve_spd3: M x = r for the triangle m of M (m00, m01, m02, m11, m12, m22). */
static void solve_spd3(const double *m, const double *r, double *out)
{
    const double a = m[0], d = m[1], e = m[2], f = m[3], g = m[4], kk = m[5];
    const double c0 = f * kk - g * g, c1 = e * g - d * kk, c2 = d * g - e * f;
    const double det = a * c0 + d * c1 + e * c2;
    const double c4 = a * kk - e * e, c5 = d * e - a * g, c8 = a * f - d * d;
    const double inv = 1.0 / det;
    out[0] = (c0 * r[0] + c1 * r[1] + c2 * r[2]) * inv;
    out[1] = (c1 * r[0] + c4 * r[1] + c5 * r[2]) * inv;
    out[2] = (c2 * r[0] + c5 * r[1] + c8 * r[2]) * inv;
}

static void accelerations(const Mode *md, const double *q, const double *qd, double *out)
{
    double m[6], b[3], r[3];
    irb140_mass_matrix_and_bias_k(md->k, q, qd, m, b);
    for (int i = 0; i < 3; i++)
        r[i] = md->drive[i] - b[i] - md->beta[i] * qd[i];
    out[0] = out[1] = out[2] = 0.0;
    if (md->n_free == 3) {
        solve_spd3(m, r, out);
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

/* One Runge-Kutta step of length h from (q, v) in the mode md, into (qn, vn). */
static void rk4_step(const Mode *md, const double *q, const double *v, double h, double *qn, double *vn)
{
    double a[3], b[3], c[3], e[3], p[3], u[3], r[3], w[3], s[3], z[3];
    const double g = 0.5 * h;
    accelerations(md, q, v, a); /* stage 1: (q, qd), slope (qd, a) */
    for (int i = 0; i < 3; i++) {
        p[i] = q[i] + g * v[i];
        u[i] = v[i] + g * a[i];
    }
    accelerations(md, p, u, b); /* stage 2: slope (u, b) */
    for (int i = 0; i < 3; i++) {
        r[i] = q[i] + g * u[i];
        w[i] = v[i] + g * b[i];
    }
    accelerations(md, r, w, c); /* stage 3: slope (w, c) */
    for (int i = 0; i < 3; i++) {
        s[i] = q[i] + h * w[i];
        z[i] = v[i] + h * c[i];
    }
    accelerations(md, s, z, e); /* stage 4: slope (z, e) */
    const double kh = h / 6.0;
    for (int i = 0; i < 3; i++) {
        qn[i] = q[i] + kh * (v[i] + 2.0 * (u[i] + w[i]) + z[i]);
        vn[i] = v[i] + kh * (a[i] + 2.0 * (b[i] + c[i]) + e[i]);
    }
}

/* The arguments rk4 and rk4_events share: k, q, qd, drive, beta, free, h. */
static int read_step(PyObject *const *args, Mode *md, double *q, double *v, double *h)
{
    if ((md->k = constants(args[0])) == NULL || read3(args[1], q, "q") || read3(args[2], v, "qd")
        || read3(args[3], md->drive, "drive") || read3(args[4], md->beta, "beta"))
        return -1;
    const long mask = PyLong_AsLong(args[5]);
    *h = PyFloat_AsDouble(args[6]);
    if (PyErr_Occurred())
        return -1;
    md->n_free = 0;
    for (int i = 0; i < 3; i++)
        if (mask & (1L << i))
            md->free[md->n_free++] = i;
    return 0;
}

static PyObject *step_result(const double *qn, const double *vn)
{
    PyObject *lq = list3(qn), *lv = list3(vn);
    if (lq == NULL || lv == NULL) {
        Py_XDECREF(lq);
        Py_XDECREF(lv);
        return NULL;
    }
    return Py_BuildValue("(NN)", lq, lv); /* steals both references */
}

/* rk4(k, q, qd, drive, beta, free, h) -> (q_new, v_new): plant._rk4's step of length h (s) with
   the drive torques tau - F_c mode (N m), the viscous coefficients beta (N m s/rad) and `free` a
   bit mask of the joints that move (bit i: joint i + 1). */
static PyObject *rk4(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(7, "rk4(k, q, qd, drive, beta, free, h)");
    Mode md;
    double q[3], v[3], h, qn[3], vn[3];
    if (read_step(args, &md, q, v, &h))
        return NULL;
    rk4_step(&md, q, v, h, qn, vn);
    return step_result(qn, vn);
}

/* A step in one friction mode with no joint at a stop: its mode (the drive tau_i - fc_i modes_i
   with friction, tau_i without, plant._mode_terms; with friction the joints of mode 0 are at rest,
   stuck), its state and what its event functions need. */
typedef struct {
    Mode md;
    double q[3], v[3], modes[3], lo[3], hi[3], tau[3], fc[3];
    int friction, limits, n_stuck;
} Moving;

/* Read k, q, qd, tau, modes, fc, beta (args 0-6; modes None: no friction) and lo, hi (args
   at_lo, at_lo + 1; lo None: no joint limits). */
static int read_moving(PyObject *const *args, int at_lo, Moving *m)
{
    m->friction = args[4] != Py_None;
    m->limits = args[at_lo] != Py_None;
    if ((m->md.k = constants(args[0])) == NULL || read3(args[1], m->q, "q") || read3(args[2], m->v, "qd")
        || read3(args[3], m->tau, "tau")
        || (m->friction
            && (read3(args[4], m->modes, "modes") || read3(args[5], m->fc, "fc") || read3(args[6], m->md.beta, "beta")))
        || (m->limits && (read3(args[at_lo], m->lo, "lo") || read3(args[at_lo + 1], m->hi, "hi"))))
        return -1;
    m->md.n_free = m->n_stuck = 0;
    for (int i = 0; i < 3; i++) {
        m->md.drive[i] = m->friction ? m->tau[i] - m->fc[i] * m->modes[i] : m->tau[i];
        if (!m->friction)
            m->md.beta[i] = m->fc[i] = m->modes[i] = 0.0;
        if (m->friction && m->modes[i] == 0.0)
            m->n_stuck++;
        else
            m->md.free[m->md.n_free++] = i;
    }
    return 0;
}

/* plant.accelerations with no joint at a stop: the accelerations of m's mode at (q, qd) and the
   torques friction must supply to hold its stuck joints at rest (zero for the moving joints), the
   same formulas in the same order (drive tau - bias; the moving joints' rows less Coulomb and
   viscous friction; their sub-system of M as _solve_spd3 and _solve_subset solve it; holding_i =
   drive_i - M_i qdd). */
static void plant_accelerations(const Moving *m, const double *q, const double *qd, double *qdd, double *holding)
{
    static const int at[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}}; /* M[i][j] in the triangle */
    double mm[6], b[3], drive[3], rhs[3];
    irb140_mass_matrix_and_bias_k(m->md.k, q, qd, mm, b);
    for (int i = 0; i < 3; i++) {
        drive[i] = m->tau[i] - b[i];
        qdd[i] = holding[i] = 0.0;
    }
    if (!m->friction) {
        solve_spd3(mm, drive, qdd);
        return;
    }
    const int n = m->md.n_free, *f = m->md.free;
    for (int r = 0; r < n; r++)
        rhs[r] = drive[f[r]] - m->fc[f[r]] * m->modes[f[r]] - m->md.beta[f[r]] * qd[f[r]];
    if (n == 3) {
        solve_spd3(mm, rhs, qdd);
        return;
    }
    if (n == 1) {
        qdd[f[0]] = rhs[0] / mm[at[f[0]][f[0]]];
    } else if (n == 2) {
        const double a = mm[at[f[0]][f[0]]], bb = mm[at[f[0]][f[1]]], c = mm[at[f[1]][f[0]]], d = mm[at[f[1]][f[1]]];
        const double det = a * d - bb * c;
        qdd[f[0]] = (d * rhs[0] - bb * rhs[1]) / det;
        qdd[f[1]] = (a * rhs[1] - c * rhs[0]) / det;
    }
    for (int i = 0; i < 3; i++)
        if (m->modes[i] == 0.0)
            holding[i] = drive[i] - (mm[at[i][0]] * qdd[0] + mm[at[i][1]] * qdd[1] + mm[at[i][2]] * qdd[2]);
}

/* plant.event_functions at (qn, vn) with no joint at a stop, into g (6): modes_i * qd_i for a
   moving joint (1 without friction), F_c,i - |holding_i| for a stuck one (1 for a joint in the bit
   mask quiet, where some joint is stuck), then each joint's distance to its nearer limit
   min(hi_i - q_i, q_i - lo_i) (1 without limits). */
static void event_values(const Moving *m, const double *qn, const double *vn, long quiet, double *g)
{
    double qdd[3], holding[3];
    if (m->n_stuck)
        plant_accelerations(m, qn, vn, qdd, holding);
    for (int i = 0; i < 3; i++) {
        if (!m->friction)
            g[i] = 1.0;
        else if (!m->n_stuck)
            g[i] = m->modes[i] * vn[i];
        else
            g[i] = (quiet >> i) & 1 ? 1.0 : (m->modes[i] != 0.0 ? m->modes[i] * vn[i] : m->fc[i] - fabs(holding[i]));
        const double up = m->hi[i] - qn[i], down = qn[i] - m->lo[i];
        g[3 + i] = m->limits ? (down < up ? down : up) : 1.0;
    }
}

/* The least of event_values (no joint quiet), as Python's min takes it. */
static double least_event(const Moving *m, const double *qn, const double *vn)
{
    double g[6];
    event_values(m, qn, vn, 0, g);
    double least = g[0];
    for (int i = 1; i < 6; i++)
        if (g[i] < least)
            least = g[i];
    return least;
}

/* plant._rk4 with no joint at a stop: the Runge-Kutta step of m's mode, its stuck joints left at rest. */
static void mode_rk4(const Moving *m, const double *q, const double *v, double h, double *qn, double *vn)
{
    rk4_step(&m->md, q, v, h, qn, vn);
    if (m->friction)
        for (int i = 0; i < 3; i++)
            if (m->modes[i] == 0.0)
                vn[i] = 0.0;
}

/* rk4_events(k, q, qd, tau, modes, fc, beta, h, lo, hi) -> (q_new, v_new, g_min): where every
   joint moves, plant._rk4's step of length h (s) with the torques tau (N m) and, with friction
   (modes not None), the Coulomb coefficients fc (N m) and the viscous beta (N m s/rad); and the
   least of its event functions at the end (least_event). */
static PyObject *rk4_events(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(10, "rk4_events(k, q, qd, tau, modes, fc, beta, h, lo, hi)");
    Moving m;
    double h, qn[3], vn[3];
    if (read_moving(args, 8, &m) || read_float(args[7], &h))
        return NULL;
    rk4_step(&m.md, m.q, m.v, h, qn, vn);
    return Py_BuildValue("(NNd)", list3(qn), list3(vn), least_event(&m, qn, vn));
}

/* mass_matrix_and_bias(k, q, qd) -> (M, bias): dynamics_generated.mass_matrix_and_bias_k. */
static PyObject *mass_matrix_and_bias(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "mass_matrix_and_bias(k, q, qd)");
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
    EXPECT_ARGS(5, "torque(k, q, qd, w, a)");
    const double *k;
    double q[3], qd[3], w[3], a[3], tau[3];
    if ((k = constants(args[0])) == NULL || read3(args[1], q, "q") || read3(args[2], qd, "qd")
        || read3(args[3], w, "w") || read3(args[4], a, "a"))
        return NULL;
    irb140_torque_k(k, q, qd, w, a, tau);
    return Py_BuildValue("(ddd)", tau[0], tau[1], tau[2]);
}

/* ---- The time-optimal planner's passes (irb140.planning.topp.reachability) ------------------

   Stage i's rows a x_i + b u_i <= c (x_i = sd^2 at gridpoint i, u_i = sdd on the interval),
   x_i+1 = x_i + two_d_i u_i. The same classification and formulas as reachability.Structure,
   _stage_arrays, _newton_edge, backward and forward, stage by stage in plain doubles. */

typedef struct {
    double eps, set_rel, set_abs, step_rel, step_abs, empty_row, newton_rel, newton_x;
} Tolerances;

typedef struct {
    Py_buffer view;
    int held;
} Buffer;

static int get_buffer(PyObject *o, Buffer *b, int writable, const char *name)
{
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    b->held = 0;
    if (PyObject_GetBuffer(o, &b->view, flags) < 0)
        return -1;
    b->held = 1;
    if (b->view.itemsize != (Py_ssize_t)sizeof(double) || b->view.format == NULL || strcmp(b->view.format, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "%s must be a contiguous float64 array", name);
        return -1;
    }
    return 0;
}

static void release(Buffer *b, int n)
{
    for (int i = 0; i < n; i++)
        if (b[i].held)
            PyBuffer_Release(&b[i].view);
}

/* get_buffer for objs[0..count) into buf, writable from first_writable on: -1 (all released,
   an error set) where one is not a contiguous float64 array. */
static int get_buffers(PyObject *const *objs, int count, Buffer *buf, const char *const *names, int first_writable)
{
    for (int i = 0; i < count; i++)
        if (get_buffer(objs[i], &buf[i], i >= first_writable, names[i])) {
            release(buf, count);
            return -1;
        }
    return 0;
}

/* The passes' rows a, b, c (n x rows) and steps two_d (n,), args[0..3] into buf[0..3]: -1 with
   an error set, 1 where their shapes do not fit (the caller says so), else 0 with n and the rows R. */
static int rows_buffers(PyObject *const *args, Buffer *buf, Py_ssize_t *n, int *R)
{
    if (get_buffer(args[0], &buf[0], 0, "a") || get_buffer(args[1], &buf[1], 0, "b")
        || get_buffer(args[2], &buf[2], 0, "c") || get_buffer(args[3], &buf[3], 0, "two_d"))
        return -1;
    *n = buf[3].view.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t total = buf[0].view.len / (Py_ssize_t)sizeof(double);
    if (*n < 1 || total % *n != 0 || buf[1].view.len != buf[0].view.len || buf[2].view.len != buf[0].view.len)
        return 1;
    *R = (int)(total / *n);
    return 0;
}

static int read_tolerances(PyObject *o, Tolerances *t)
{
    double v[8];
    PyObject *seq = PySequence_Fast(o, "tolerances");
    if (seq == NULL)
        return -1;
    if (PySequence_Fast_GET_SIZE(seq) != 8) {
        Py_DECREF(seq);
        PyErr_SetString(PyExc_ValueError, "tolerances must hold 8 numbers");
        return -1;
    }
    for (int i = 0; i < 8; i++) {
        v[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
        if (v[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(seq);
            return -1;
        }
    }
    Py_DECREF(seq);
    t->eps = v[0], t->set_rel = v[1], t->set_abs = v[2], t->step_rel = v[3];
    t->step_abs = v[4], t->empty_row = v[5], t->newton_rel = v[6], t->newton_x = v[7];
    return 0;
}

/* One end of {x : max_k (cl_k - al_k x) <= min_j (cu_j - au_j x)} by Newton steps from `x`
   toward the set (direction -1 from above, +1 from below): reachability._newton_edge. NaN where
   the set is empty. */
static double newton_edge(const double *cu, const double *au, int nu, const double *cl, const double *al, int nl,
                          double x, double direction, const Tolerances *t)
{
    for (int it = 0; it < 100; it++) {
        double u_hi = INFINITY, u_lo = -INFINITY, s_up = 0.0, s_dn = 0.0;
        for (int j = 0; j < nu; j++) { /* the first lowest up row, the first highest down row */
            const double v = cu[j] - au[j] * x;
            if (j == 0 || v < u_hi) {
                u_hi = v;
                s_up = au[j];
            }
        }
        for (int k = 0; k < nl; k++) {
            const double v = cl[k] - al[k] * x;
            if (k == 0 || v > u_lo) {
                u_lo = v;
                s_dn = al[k];
            }
        }
        const double phi = u_hi - u_lo, slope = s_dn - s_up;
        const double tol = (isfinite(u_hi) && isfinite(u_lo))
                               ? t->newton_rel * (1.0 + fabs(u_hi) + fabs(u_lo)) + t->newton_x * fabs(slope) * (1.0 + fabs(x))
                               : 0.0;
        if (!(phi < -tol))
            return x;
        if (!(slope * direction > 0.0))
            return NAN;
        x = x - phi / slope;
    }
    return NAN;
}

typedef struct {
    double *cu, *au, *cl, *al, *inv_a, *t_hi, *inv_a2, *t_lo;
    int nu, nl, empty;
    double x_lo, x_hi, b_max, b_min;
} Stage;

/* Stage i's classification of its rows and the projection of its polygon on x. */
static void stage_of(const double *a, const double *b, const double *c, int R, double two_d, const Tolerances *t,
                     Stage *st)
{
    double z_hi = INFINITY, z_lo = -INFINITY;
    int nu = 0, nl = 0, empty = 0;
    for (int r = 0; r < R; r++) {
        if (b[r] > t->eps) {
            const double inv = 1.0 / b[r];
            st->cu[nu] = c[r] * inv, st->au[nu] = a[r] * inv;
            nu++;
        } else if (b[r] < -t->eps) {
            const double inv = 1.0 / b[r];
            st->cl[nl] = c[r] * inv, st->al[nl] = a[r] * inv;
            nl++;
        } else if (fabs(a[r]) > t->eps) {
            const double inv = 1.0 / a[r], ca = c[r] * inv;
            if (inv > 0.0) {
                if (ca < z_hi)
                    z_hi = ca;
            } else if (ca > z_lo) {
                z_lo = ca;
            }
        } else if (c[r] < -t->empty_row) {
            empty = 1;
        }
    }
    if (z_lo < 0.0)
        z_lo = 0.0;
    if (z_lo > z_hi)
        empty = 1;
    double x_hi = newton_edge(st->cu, st->au, nu, st->cl, st->al, nl, z_hi, -1.0, t);
    double x_lo = newton_edge(st->cu, st->au, nu, st->cl, st->al, nl, z_lo, +1.0, t);
    if (!isfinite(x_hi) || !isfinite(x_lo) || x_lo > x_hi * (1.0 + t->set_rel) + t->set_abs)
        empty = 1;
    st->empty = empty;
    st->x_lo = empty ? INFINITY : (x_lo > 0.0 ? x_lo : 0.0);
    st->x_hi = empty ? -INFINITY : x_hi;
    /* The transition to the next set: down rows give lines in hi, up rows lines in lo. */
    st->b_max = -INFINITY, st->b_min = INFINITY;
    for (int k = 0; k < nl; k++) {
        const double A = 1.0 - two_d * st->al[k], B = two_d * st->cl[k];
        if (fabs(A) <= t->eps) {
            st->inv_a[k] = 0.0, st->t_hi[k] = 0.0;
            if (B > st->b_max)
                st->b_max = B;
        } else {
            st->inv_a[k] = 1.0 / A, st->t_hi[k] = B * st->inv_a[k];
        }
    }
    for (int j = 0; j < nu; j++) {
        const double A2 = 1.0 - two_d * st->au[j], B2 = two_d * st->cu[j];
        if (fabs(A2) <= t->eps) {
            st->inv_a2[j] = 0.0, st->t_lo[j] = 0.0;
            if (B2 < st->b_min)
                st->b_min = B2;
        } else {
            st->inv_a2[j] = 1.0 / A2, st->t_lo[j] = B2 * st->inv_a2[j];
        }
    }
    st->nu = nu, st->nl = nl;
}

/* backward(a, b, c, two_d, lo_end, hi_end, tolerances, lo_out, hi_out) -> -1, or the stage
   whose set is empty: the controllable sets [lo_i, hi_i] of reachability.backward. */
static PyObject *backward(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "backward(a, b, c, two_d, lo_end, hi_end, tolerances, lo, hi)");
    Buffer buf[6];
    memset(buf, 0, sizeof buf);
    Tolerances tol;
    const double lo_end = PyFloat_AsDouble(args[4]), hi_end = PyFloat_AsDouble(args[5]);
    Py_ssize_t n = 0;
    int R = 0, shapes = 0;
    if (PyErr_Occurred() || read_tolerances(args[6], &tol) || (shapes = rows_buffers(args, buf, &n, &R)) < 0
        || get_buffer(args[7], &buf[4], 1, "lo") || get_buffer(args[8], &buf[5], 1, "hi")) {
        release(buf, 6);
        return NULL;
    }
    if (shapes || buf[4].view.len != (n + 1) * (Py_ssize_t)sizeof(double) || buf[5].view.len != buf[4].view.len) {
        release(buf, 6);
        PyErr_SetString(PyExc_ValueError, "backward: a, b, c must be (n, rows), two_d (n,), lo and hi (n + 1,)");
        return NULL;
    }
    const double *a = buf[0].view.buf, *b = buf[1].view.buf, *c = buf[2].view.buf, *td = buf[3].view.buf;
    double *lo = buf[4].view.buf, *hi = buf[5].view.buf;
    double *scratch = PyMem_Malloc(8 * (size_t)R * sizeof(double));
    if (scratch == NULL) {
        release(buf, 6);
        return PyErr_NoMemory();
    }
    Stage st = {scratch, scratch + R, scratch + 2 * R, scratch + 3 * R, scratch + 4 * R, scratch + 5 * R,
                scratch + 6 * R, scratch + 7 * R, 0, 0, 0, 0.0, 0.0, 0.0, 0.0};
    double lo_n = lo_end, hi_n = hi_end;
    lo[n] = lo_n, hi[n] = hi_n;
    long failed = -1;
    for (Py_ssize_t i = n - 1; i >= 0; i--) {
        stage_of(a + i * R, b + i * R, c + i * R, R, td[i], &tol, &st);
        double upper = st.x_hi, lower = st.x_lo;
        for (int k = 0; k < st.nl; k++) { /* down rows: x <= or >= (hi - B) / A */
            if (st.inv_a[k] == 0.0)
                continue;
            const double v = hi_n * st.inv_a[k] - st.t_hi[k];
            if (st.inv_a[k] > 0.0) {
                if (v < upper)
                    upper = v;
            } else if (v > lower) {
                lower = v;
            }
        }
        for (int j = 0; j < st.nu; j++) { /* up rows: x >= or <= (lo - B') / A' */
            if (st.inv_a2[j] == 0.0)
                continue;
            const double v = lo_n * st.inv_a2[j] - st.t_lo[j];
            if (st.inv_a2[j] < 0.0) {
                if (v < upper)
                    upper = v;
            } else if (v > lower) {
                lower = v;
            }
        }
        const int ok = st.b_max <= hi_n * (1.0 + tol.step_rel) + tol.step_abs
                       && st.b_min >= lo_n * (1.0 - tol.step_rel) - tol.step_abs;
        if (!(ok && lower <= upper * (1.0 + tol.set_rel) + tol.set_abs)) {
            failed = (long)i;
            break;
        }
        lo_n = lower, hi_n = upper > lower ? upper : lower;
        lo[i] = lo_n, hi[i] = hi_n;
    }
    PyMem_Free(scratch);
    release(buf, 6);
    return PyLong_FromLong(failed);
}

/* forward(a, b, c, two_d, lo, hi, x0, x_out): the greedy forward pass of reachability.forward,
   the largest sdd on each interval that its up rows allow, landing inside the next set. */
static PyObject *forward(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "forward(a, b, c, two_d, lo, hi, x0, eps, x)");
    Buffer buf[7];
    memset(buf, 0, sizeof buf);
    const double x0 = PyFloat_AsDouble(args[6]), eps = PyFloat_AsDouble(args[7]);
    Py_ssize_t n = 0;
    int R = 0, shapes = 0;
    if (PyErr_Occurred() || (shapes = rows_buffers(args, buf, &n, &R)) < 0 || get_buffer(args[4], &buf[4], 0, "lo")
        || get_buffer(args[5], &buf[5], 0, "hi") || get_buffer(args[8], &buf[6], 1, "x")) {
        release(buf, 7);
        return NULL;
    }
    if (shapes || buf[4].view.len != (n + 1) * (Py_ssize_t)sizeof(double) || buf[5].view.len != buf[4].view.len
        || buf[6].view.len != buf[4].view.len) {
        release(buf, 7);
        PyErr_SetString(PyExc_ValueError, "forward: a, b, c must be (n, rows), two_d (n,), lo, hi and x (n + 1,)");
        return NULL;
    }
    const double *a = buf[0].view.buf, *b = buf[1].view.buf, *c = buf[2].view.buf, *td = buf[3].view.buf;
    const double *lo = buf[4].view.buf, *hi = buf[5].view.buf;
    double *xs = buf[6].view.buf;
    double x = x0;
    xs[0] = x;
    for (Py_ssize_t i = 0; i < n; i++) {
        double u = INFINITY;
        const double *ai = a + i * R, *bi = b + i * R, *ci = c + i * R;
        for (int r = 0; r < R; r++) {
            if (bi[r] > eps) {
                const double inv = 1.0 / bi[r];
                const double v = ci[r] * inv - ai[r] * inv * x;
                if (v < u)
                    u = v;
            }
        }
        const double next = x + td[i] * u;
        if (next >= hi[i + 1]) {
            x = hi[i + 1];
        } else {
            x = next;
            if (lo[i + 1] > x)
                x = lo[i + 1];
            if (x < 0.0)
                x = 0.0;
        }
        xs[i + 1] = x;
    }
    release(buf, 7);
    Py_RETURN_NONE;
}

/* ---- The motion generator's point evaluations (irb140.control.motion, every 4 ms) ------------

   joint_point: kinematics.ik then kinematics.path_rates (the joint path Phi, Phi', Phi'' at one
   tool point); piece_evaluate / piece_advance: PiecewiseProfile.evaluate and .advance (a cubic
   piecewise h(s) and one Runge-Kutta step of its time law). The same formulas, in the same order
   of operations; where the Python code raises (an unreachable point, a singular Jacobian),
   joint_point returns None and the caller runs the Python code for its message. */

/* ik then path_rates at one tool point p with the path's derivatives dp, ddp: 1 with q, dq, ddq
   set, 0 where the Python code raises (an unreachable point, a singular Jacobian). */
static int joint_point_at(double a1, double a2, double a3, double d1, int up, const double *p, const double *dp,
                          const double *ddp, double *q, double *dq, double *ddq)
{
    /* kinematics.ik */
    const double x = p[0], y = p[1], z = p[2];
    if (!(isfinite(x) && isfinite(y) && isfinite(z)))
        return 0;
    const double horizontal = hypot(x, y);
    if (horizontal < 1e-9)
        return 0;
    q[0] = atan2(y, x);
    const double rho = horizontal - a1;
    const double hh = z - d1;
    const double cos_psi = (rho * rho + hh * hh - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
    if (fabs(cos_psi) > 1.0 + 1e-12)
        return 0;
    const double clipped = 1.0 < cos_psi ? 1.0 : cos_psi;
    const double cp = clipped < -1.0 ? -1.0 : clipped;
    double psi = acos(cp), sp = sqrt((1.0 - cp) * (1.0 + cp)); /* sin psi, without sin(acos) */
    if (up)
        psi = -psi, sp = -sp;
    /* phi2 = A - B with A = atan2(hh, rho), B = atan2(a3 sin psi, a2 + a3 cos psi): its sine and
       cosine from the two vectors, and the planar partials from those (they need sin and cos of
       q2 = pi/2 - phi2 and q2 + q3 = -(phi2 + psi) modulo 2 pi, not the angles). */
    const double bx = a2 + a3 * cp, by = a3 * sp;
    const double la = sqrt(rho * rho + hh * hh), lb = sqrt(bx * bx + by * by);
    if (!(la > 0.0 && lb > 0.0))
        return 0;
    const double ca = rho / la, sa = hh / la, cb = bx / lb, sb = by / lb;
    const double cphi = ca * cb + sa * sb, sphi = sa * cb - ca * sb;
    q[1] = remainder(M_PI / 2 - atan2(sphi, cphi), 2.0 * M_PI); /* phi2 = A - B modulo 2 pi: one atan2 */
    q[2] = -psi - M_PI / 2;
    /* kinematics.path_rates */
    Partials pp;
    planar_partials_of(a1, a2, a3, y / horizontal, x / horizontal, cphi, sphi, -(sphi * cp + cphi * sp),
                       cphi * cp - sphi * sp, &pp);
    const double s1 = pp.s1, c1 = pp.c1, r = pp.r, r2 = pp.r2, r3 = pp.r3, z2 = pp.z2, z3 = pp.z3;
    const double det2 = r2 * z3 - r3 * z2;
    const double det = -r * det2;
    const double terms[8] = {fabs(s1 * r), fabs(c1 * r), fabs(c1 * r2), fabs(c1 * r3), fabs(s1 * r2), fabs(s1 * r3),
                             fabs(z2), fabs(z3)};
    double scale = terms[0];
    for (int i = 1; i < 8; i++)
        if (terms[i] > scale)
            scale = terms[i];
    if (scale == 0.0 || fabs(det) <= 1e-12 * (scale * scale * scale))
        return 0;
    {
        const double radial = c1 * dp[0] + s1 * dp[1];
        dq[0] = (c1 * dp[1] - s1 * dp[0]) / r;
        dq[1] = (radial * z3 - r3 * dp[2]) / det2;
        dq[2] = (r2 * dp[2] - z2 * radial) / det2;
    }
    const double v1 = dq[0], v2 = dq[1], v3 = dq[2];
    const double rd = r2 * v2 + r3 * v3, r2d = z2 * v2 + z3 * v3, r3d = z3 * (v2 + v3);
    const double z2d = -(r2 * v2 + r3 * v3), z3d = -r3 * (v2 + v3);
    const double j00 = -c1 * v1 * r - s1 * rd, j01 = -s1 * v1 * r2 + c1 * r2d, j02 = -s1 * v1 * r3 + c1 * r3d;
    const double j10 = -s1 * v1 * r + c1 * rd, j11 = c1 * v1 * r2 + s1 * r2d, j12 = c1 * v1 * r3 + s1 * r3d;
    const double j21 = z2d, j22 = z3d;
    const double b0 = ddp[0] - (j00 * v1 + j01 * v2 + j02 * v3);
    const double b1 = ddp[1] - (j10 * v1 + j11 * v2 + j12 * v3);
    const double b2 = ddp[2] - (j21 * v2 + j22 * v3);
    {
        const double radial = c1 * b0 + s1 * b1;
        ddq[0] = (c1 * b1 - s1 * b0) / r;
        ddq[1] = (radial * z3 - r3 * b2) / det2;
        ddq[2] = (r2 * b2 - z2 * radial) / det2;
    }
    return 1;
}

/* joint_point(a1, a2, a3, d1, up, p, dp, ddp) -> (q, dq, ddq) or None. */
static PyObject *joint_point(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(8, "joint_point(a1, a2, a3, d1, up, p, dp, ddp)");
    double a1, a2, a3, d1, p[3], dp[3], ddp[3], q[3], dq[3], ddq[3];
    if (read_float(args[0], &a1) || read_float(args[1], &a2) || read_float(args[2], &a3) || read_float(args[3], &d1)
        || read3(args[5], p, "p") || read3(args[6], dp, "dp") || read3(args[7], ddp, "ddp"))
        return NULL;
    const int up = PyObject_IsTrue(args[4]);
    if (up < 0)
        return NULL;
    if (!joint_point_at(a1, a2, a3, d1, up, p, dp, ddp, q, dq, ddq))
        Py_RETURN_NONE;
    return Py_BuildValue("(NNN)", tuple3(q), tuple3(dq), tuple3(ddq));
}

/* Three n x 3 float64 arrays and an output of 3 x n x 3 (args[0..3], into buf[0..3]): n, or -1
   with an error set (the buffers released). */
static Py_ssize_t point_rows(PyObject *const *args, Buffer *buf, const char *const *names, const char *what)
{
    memset(buf, 0, 4 * sizeof(Buffer));
    if (get_buffers(args, 4, buf, names, 3))
        return -1;
    const Py_ssize_t n = buf[0].view.len / (Py_ssize_t)(3 * sizeof(double));
    if (buf[0].view.len != n * 3 * (Py_ssize_t)sizeof(double) || buf[1].view.len != buf[0].view.len
        || buf[2].view.len != buf[0].view.len || buf[3].view.len != 3 * buf[0].view.len) {
        release(buf, 4);
        PyErr_Format(PyExc_ValueError, "%s: %s, %s, %s must be n x 3 and %s 3 x n x 3", what, names[0], names[1], names[2],
                     names[3]);
        return -1;
    }
    return n;
}

/* joint_points(a1, a2, a3, d1, up, p, dp, ddp, out) -> True, or False at the first point where
   the Python code raises: joint_point at every row of p, dp, ddp (n x 3), into out (3 x n x 3:
   Phi, Phi', Phi''). */
static PyObject *joint_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "joint_points(a1, a2, a3, d1, up, p, dp, ddp, out)");
    double a1, a2, a3, d1;
    if (read_float(args[0], &a1) || read_float(args[1], &a2) || read_float(args[2], &a3) || read_float(args[3], &d1))
        return NULL;
    const int up = PyObject_IsTrue(args[4]);
    if (up < 0)
        return NULL;
    Buffer buf[4];
    static const char *const names[4] = {"p", "dp", "ddp", "out"};
    const Py_ssize_t n = point_rows(args + 5, buf, names, "joint_points");
    if (n < 0)
        return NULL;
    const double *p = buf[0].view.buf, *dp = buf[1].view.buf, *ddp = buf[2].view.buf;
    double *out = buf[3].view.buf;
    int ok = 1;
    for (Py_ssize_t i = 0; i < n && ok; i++)
        ok = joint_point_at(a1, a2, a3, d1, up, p + 3 * i, dp + 3 * i, ddp + 3 * i, out + 3 * i, out + 3 * (n + i),
                            out + 3 * (2 * n + i));
    release(buf, 4);
    return PyBool_FromLong(ok);
}

/* A cubic piecewise polynomial: n + 1 knots and n pieces of 4 coefficients (c3, c2, c1, c0),
   bytes of doubles (PiecewiseProfile._pieces). */
typedef struct {
    const double *x, *c;
    Py_ssize_t n;
} Pieces;

static int read_pieces(PyObject *knots, PyObject *coef, Pieces *pp)
{
    if (!PyBytes_Check(knots) || !PyBytes_Check(coef)) {
        PyErr_SetString(PyExc_TypeError, "knots and coefficients must be bytes of doubles");
        return -1;
    }
    const Py_ssize_t nx = PyBytes_GET_SIZE(knots) / (Py_ssize_t)sizeof(double);
    pp->n = nx - 1;
    if (nx < 2 || PyBytes_GET_SIZE(coef) != 4 * pp->n * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "n + 1 knots need 4 n coefficients (n >= 1)");
        return -1;
    }
    pp->x = (const double *)PyBytes_AS_STRING(knots);
    pp->c = (const double *)PyBytes_AS_STRING(coef);
    return 0;
}

/* PiecewiseProfile.evaluate: (h(s), h'(s)) with s clamped to the range. */
static double piece_value(const Pieces *pp, double s, double *dh)
{
    const double *x = pp->x;
    const double lo_x = x[0], hi_x = x[pp->n];
    s = lo_x > s ? lo_x : s; /* min(max(s, knots[0]), knots[-1]) */
    s = hi_x < s ? hi_x : s;
    const Py_ssize_t k = interval_of(x, pp->n, s);
    const double *c = pp->c + 4 * k;
    const double t = s - x[k];
    if (dh)
        *dh = (3.0 * c[0] * t + 2.0 * c[1]) * t + c[2];
    return ((c[0] * t + c[1]) * t + c[2]) * t + c[3];
}

/* piece_evaluate(knots, coef, s) -> (h, dh). */
static PyObject *piece_evaluate(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "piece_evaluate(knots, coef, s)");
    Pieces pp;
    double s, dh;
    if (read_pieces(args[0], args[1], &pp) || read_float(args[2], &s))
        return NULL;
    const double h = piece_value(&pp, s, &dh);
    return Py_BuildValue("(dd)", h, dh);
}

/* piece_advance(knots, coef, s, dt, floor) -> s after dt (s) on sd = max(h(s), floor). */
static PyObject *piece_advance(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(5, "piece_advance(knots, coef, s, dt, floor)");
    Pieces pp;
    double s, dt, floor_;
    if (read_pieces(args[0], args[1], &pp) || read_float(args[2], &s) || read_float(args[3], &dt)
        || read_float(args[4], &floor_))
        return NULL;
    const double end = pp.x[pp.n];
    double k1 = piece_value(&pp, s, NULL);
    k1 = floor_ > k1 ? floor_ : k1; /* max(h, floor) */
    double k2 = piece_value(&pp, s + 0.5 * dt * k1, NULL);
    k2 = floor_ > k2 ? floor_ : k2;
    double k3 = piece_value(&pp, s + 0.5 * dt * k2, NULL);
    k3 = floor_ > k3 ? floor_ : k3;
    double k4 = piece_value(&pp, s + dt * k3, NULL);
    k4 = floor_ > k4 ? floor_ : k4;
    const double next = s + dt * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    return PyFloat_FromDouble(end < next ? end : next); /* min(next, end) */
}

/* free_step(k, q, qd, tau, modes, fc, beta, dt, substeps, lo, hi) -> (q_new, v_new) or None:
   plant.step over dt (s) where no joint is at a stop and the friction modes hold: `substeps`
   Runge-Kutta steps of rk4_events (the loop of plant.step, with its remaining-time arithmetic),
   or None as soon as one ends with an event function <= 0 (the caller then runs plant.step's
   event handling). With friction, a joint of mode 0 is at rest: it stays stuck where
   plant.settle_modes would keep it so (its holding torque within F_c, _release_ratio's test),
   else None at once; it ends each sub-step at rest, as plant._rk4 leaves it. */
static PyObject *free_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(11, "free_step(k, q, qd, tau, modes, fc, beta, dt, substeps, lo, hi)");
    Moving m;
    double dt, qn[3], vn[3];
    if (read_moving(args, 9, &m) || read_float(args[7], &dt))
        return NULL;
    const long substeps = PyLong_AsLong(args[8]);
    if (substeps == -1 && PyErr_Occurred())
        return NULL;
    if (m.n_stuck) {
        double qdd[3], holding[3];
        plant_accelerations(&m, m.q, m.v, qdd, holding);
        for (int i = 0; i < 3; i++)
            if (m.modes[i] == 0.0 && (m.fc[i] > 0.0 ? fabs(holding[i]) / m.fc[i] > 1.0 : holding[i] != 0.0))
                Py_RETURN_NONE; /* settle_modes releases it */
    }
    const double h = dt / (double)substeps;
    double remaining = dt;
    long guard = 0;
    while (remaining > 1e-15 * dt) {
        if (++guard > 1000 * substeps)
            Py_RETURN_NONE;
        const double hh = remaining < h ? remaining : h; /* min(h, remaining) */
        mode_rk4(&m, m.q, m.v, hh, qn, vn);
        if (!(least_event(&m, qn, vn) > 0.0))
            Py_RETURN_NONE;
        for (int i = 0; i < 3; i++) {
            m.q[i] = qn[i];
            m.v[i] = vn[i];
        }
        remaining -= hh;
    }
    return Py_BuildValue("(NN)", tuple3(m.q), tuple3(m.v));
}

/* events(k, q, qd, tau, modes, fc, beta, quiet, lo, hi) -> list of 6: plant.event_functions with
   no joint at a stop (event_values; quiet a bit mask of joints held for the rest of the step). */
static PyObject *events(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(10, "events(k, q, qd, tau, modes, fc, beta, quiet, lo, hi)");
    Moving m;
    double g[6];
    if (read_moving(args, 8, &m))
        return NULL;
    const long quiet = PyLong_AsLong(args[7]);
    if (quiet == -1 && PyErr_Occurred())
        return NULL;
    event_values(&m, m.q, m.v, quiet, g);
    return Py_BuildValue("[dddddd]", g[0], g[1], g[2], g[3], g[4], g[5]);
}

/* locate_event(k, q, qd, tau, modes, fc, beta, hh, g_end, quiet, lo, hi) -> (theta, q_e, v_e, hit):
   plant._locate_event with no joint at a stop, the same iteration in the same order: for each
   event function <= 0 at the end of the sub-step (g_end, 6 values), Illinois regula falsi on
   the Runge-Kutta step of length theta from (q, qd), with Newton's steps on a slipping joint's
   velocity; the earliest crossing, the state there and the events that hold there. */
static PyObject *locate_event(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(12, "locate_event(k, q, qd, tau, modes, fc, beta, hh, g_end, quiet, lo, hi)");
    Moving m;
    double hh, g_end[6], g0[6], fc[3];
    if (read_moving(args, 10, &m) || read_float(args[7], &hh))
        return NULL;
    PyObject *seq = PySequence_Fast(args[8], "g_end");
    if (seq == NULL)
        return NULL;
    if (PySequence_Fast_GET_SIZE(seq) != 6) {
        Py_DECREF(seq);
        PyErr_SetString(PyExc_ValueError, "g_end must hold 6 numbers");
        return NULL;
    }
    for (int i = 0; i < 6; i++) {
        g_end[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(seq, i));
        if (g_end[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(seq);
            return NULL;
        }
    }
    Py_DECREF(seq);
    const long quiet = PyLong_AsLong(args[9]);
    if ((quiet == -1 && PyErr_Occurred()) || read3(args[5], fc, "fc")) /* the tolerances take F_c with or without friction */
        return NULL;
    event_values(&m, m.q, m.v, quiet, g0);
    int crossing[6], n_cross = 0, moving[3];
    for (int i = 0; i < 6; i++)
        if (g_end[i] <= 0.0)
            crossing[n_cross++] = i;
    for (int i = 0; i < 3; i++)
        moving[i] = !m.friction || m.modes[i] != 0.0;
    double best = hh, qc[3], vc[3], gc_all[6];
    for (int c = 0; c < n_cross; c++) {
        const int i = crossing[c];
        double a = 0.0, fa = 0.0 > g0[i] ? 0.0 : g0[i]; /* max(g0[i], 0.0) */
        double b = hh, fb = g_end[i];
        if (fa == 0.0) {
            best = 0.0;
            continue;
        }
        const double scale = fc[i < 3 ? i : 0] > 1.0 ? fc[i < 3 ? i : 0] : 1.0; /* max(fc[i], 1.0) */
        const double tol = i >= 3 ? 1e-13 : (moving[i] ? 1e-13 : 1e-11 * scale);
        double theta = a - fa * (b - a) / (fb - fa), gc = 0.0;
        int side = 0;
        for (int it = 0; it < 50; it++) {
            mode_rk4(&m, m.q, m.v, theta, qc, vc);
            event_values(&m, qc, vc, quiet, gc_all);
            gc = gc_all[i];
            if (gc > 0.0) {
                a = theta;
                fa = gc;
                if (side == -1)
                    fb *= 0.5;
                side = -1;
            } else {
                b = theta;
                fb = gc;
                if (side == 1)
                    fa *= 0.5;
                side = 1;
            }
            if (fabs(gc) <= tol || b - a <= 1e-14 * hh)
                break;
            if (i < 3 && moving[i] && m.friction) {
                double qdd[3], holding[3];
                plant_accelerations(&m, qc, vc, qdd, holding);
                const double slope = m.modes[i] * qdd[i];
                const double newton = slope != 0.0 ? theta - gc / slope : -1.0;
                theta = (a < newton && newton < b) ? newton : a - fa * (b - a) / (fb - fa);
            } else {
                theta = a - fa * (b - a) / (fb - fa);
            }
        }
        const double at = (fabs(gc) <= tol || gc <= 0.0) ? theta : b;
        if (at < best) /* min(best_theta, at) */
            best = at;
    }
    double qe[3], ve[3], ge[6];
    if (best > 0.0) {
        mode_rk4(&m, m.q, m.v, best, qe, ve);
    } else {
        for (int i = 0; i < 3; i++) {
            qe[i] = m.q[i];
            ve[i] = m.v[i];
        }
    }
    event_values(&m, qe, ve, quiet, ge);
    PyObject *hit = PyList_New(0);
    if (hit == NULL)
        return NULL;
    for (int c = 0; c < n_cross; c++) {
        const int i = crossing[c];
        const double scale = fc[i < 3 ? i : 0] > 1.0 ? fc[i < 3 ? i : 0] : 1.0;
        const double bound = i >= 3 ? 1e-12 : (moving[i] ? 1e-9 : 1e-9 * scale);
        if (ge[i] <= bound) {
            PyObject *o = PyLong_FromLong(i);
            if (o == NULL || PyList_Append(hit, o) < 0) {
                Py_XDECREF(o);
                Py_DECREF(hit);
                return NULL;
            }
            Py_DECREF(o);
        }
    }
    if (PyList_GET_SIZE(hit) == 0 && n_cross > 0) {
        PyObject *o = PyLong_FromLong(crossing[0]);
        if (o == NULL || PyList_Append(hit, o) < 0) {
            Py_XDECREF(o);
            Py_DECREF(hit);
            return NULL;
        }
        Py_DECREF(o);
    }
    return Py_BuildValue("(dNNN)", best, list3(qe), list3(ve), hit);
}

/* ---- The time-optimal profile's time law (irb140.planning.topp.optimal.OptimalProfile) ---------

   A profile of n intervals as bytes of doubles (OptimalProfile._kernel_data): the gridpoints
   g[0..n], x = sd^2 there, x[0..n], and per interval the mean sdd u, its slope w and curvature v;
   `rest` a bit mask of its rest intervals (1: the first, 2: the last). opt_state is
   OptimalProfile._state; opt_curved_step, opt_rest_step and opt_curved_time its _curved_step,
   _rest_step and _curved_time: the same formulas in the same order. */
typedef struct {
    const double *g, *x, *u, *w, *v;
    Py_ssize_t n;
    long rest;
} Profile;

static int read_profile(PyObject *data, PyObject *rest, Profile *pr)
{
    if (!PyBytes_Check(data) || (PyBytes_GET_SIZE(data) / (Py_ssize_t)sizeof(double) - 2) % 5 != 0
        || PyBytes_GET_SIZE(data) % (Py_ssize_t)sizeof(double) != 0 || PyBytes_GET_SIZE(data) < 7 * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_TypeError, "the profile must be bytes of 5 n + 2 doubles (n >= 1)");
        return -1;
    }
    const double *d = (const double *)PyBytes_AS_STRING(data);
    pr->n = (PyBytes_GET_SIZE(data) / (Py_ssize_t)sizeof(double) - 2) / 5;
    pr->g = d;
    pr->x = d + pr->n + 1;
    pr->u = d + 2 * (pr->n + 1);
    pr->w = pr->u + pr->n;
    pr->v = pr->w + pr->n;
    pr->rest = PyLong_AsLong(rest);
    return (pr->rest == -1 && PyErr_Occurred()) ? -1 : 0;
}

static int read_interval(PyObject *o, const Profile *pr, Py_ssize_t *k)
{
    *k = PyLong_AsSsize_t(o);
    if (*k == -1 && PyErr_Occurred())
        return -1;
    if (*k < 0 || *k >= pr->n) {
        PyErr_SetString(PyExc_IndexError, "interval out of range");
        return -1;
    }
    return 0;
}

/* reachability.shape_terms at d = s - s_i in an interval of length span: the terms by which the
   slope w and the curvature v of sdd move x(s) (x1, x2) and sdd(s) (y1 = t, y2), the same
   operations in the same order. */
static void shape_terms(double d, double span, double *x1, double *y1, double *x2, double *y2)
{
    const double t = d - 0.5 * span, tt = t * t, sq = span * span;
    *x1 = d * (d - span);
    *y1 = t;
    *x2 = (2.0 / 3.0) * (tt * t) + (sq * span) / 12.0 - (sq / 6.0) * d;
    *y2 = tt - sq / 12.0;
}

/* One interval's numbers for OptimalProfile._state's formulas (profile_piece), made once where
   many points of the interval are evaluated (piece_state). */
typedef struct {
    Py_ssize_t k;
    int rest;                                   /* a rest interval (rest_ends) */
    double g0, span, sq, p3, x0, u, w, v;       /* sq = span^2, p3 = span^3 / 8 */
} Piece;

static void profile_piece(const Profile *pr, Py_ssize_t k, Piece *pc)
{
    pc->k = k;
    pc->rest = (k == 0 && (pr->rest & 1)) || (k == pr->n - 1 && (pr->rest & 2));
    pc->g0 = pr->g[k], pc->span = pr->g[k + 1] - pr->g[k];
    pc->sq = pc->span * pc->span, pc->p3 = pow(pc->span, 3.0) / 8.0;
    pc->x0 = pr->x[k], pc->u = pr->u[k], pc->w = pr->w[k], pc->v = pr->v[k];
}

/* OptimalProfile._state: (x(s), sdd(s)) on the interval of pc. */
static void piece_state(const Profile *pr, const Piece *pc, double s, double *xs, double *sdd)
{
    const double *g = pr->g, span = pc->span;
    if (pc->rest) { /* _rest_state */
        const int first = pc->k == 0;
        const double top = first ? pr->x[1] : pr->x[pr->n - 1];
        const double a = 2.0 * top / (3.0 * span);
        double theta = (first ? (s - g[0]) : (g[pr->n] - s)) / span;
        theta = theta < 0.0 ? 0.0 : (theta > 1.0 ? 1.0 : theta); /* np.clip */
        const double cube = cbrt(theta);
        const double xr = top * theta * cube;
        *xs = 0.0 > xr ? 0.0 : xr; /* max(xr, 0.0) */
        *sdd = (first ? a : -a) * cube;
        return;
    }
    const double d = s - pc->g0, u = pc->u, w = pc->w, c = pc->v;
    const double t = d - 0.5 * span;
    double xv;
    if (c == 0.0) {
        xv = pc->x0 + 2.0 * u * d + w * (d * d - span * d);
        *sdd = u + w * t;
    } else {
        const double x2 = 2.0 * ((t * t * t + pc->p3) / 3.0 - pc->sq * d / 12.0);
        xv = pc->x0 + 2.0 * u * d + w * (d * d - span * d) + c * x2;
        *sdd = u + w * t + c * (t * t - pc->sq / 12.0);
    }
    *xs = 0.0 > xv ? 0.0 : xv;
}

/* OptimalProfile._state: (x(s), sdd(s)) on interval k. */
static void profile_state(const Profile *pr, Py_ssize_t k, double s, double *xs, double *sdd)
{
    Piece pc;
    profile_piece(pr, k, &pc);
    piece_state(pr, &pc, s, xs, sdd);
}

/* opt_state(data, rest, k, s) -> (x, sdd). */
static PyObject *opt_state(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "opt_state(data, rest, k, s)");
    Profile pr;
    Py_ssize_t k;
    double s, xs, sdd;
    if (read_profile(args[0], args[1], &pr) || read_interval(args[2], &pr, &k) || read_float(args[3], &s))
        return NULL;
    profile_state(&pr, k, s, &xs, &sdd);
    return Py_BuildValue("(dd)", xs, sdd);
}

static double profile_rate(const Profile *pr, Py_ssize_t k, double p)
{
    double xs, sdd;
    profile_state(pr, k, p, &xs, &sdd);
    return sqrt(xs);
}

/* _linear_ode: position and velocity after t under sdd = a + w (s' - s) from (s, v). */
static void linear_ode(double s, double v, double a, double w, double t, double *pos, double *vel)
{
    if (w > 0.0) {
        const double r = sqrt(w), c = cosh(r * t), sh = sinh(r * t);
        *pos = s + (a / w) * (c - 1.0) + v * sh / r;
        *vel = v * c + (a / r) * sh;
        return;
    }
    const double r = sqrt(-w), c = cos(r * t), sn = sin(r * t);
    *pos = s + (a / w) * (c - 1.0) + v * sn / r;
    *vel = v * c + (a / r) * sn;
}

/* OptimalProfile._crossing: the time from s to the end of interval k under sdd linear in s; -1
   (None) where that lies beyond horizon. */
static double crossing(const Profile *pr, Py_ssize_t k, double s, double h, double sdd, double horizon)
{
    const double end = pr->g[k + 1], w = pr->w[k];
    double pos, vel;
    linear_ode(s, h, sdd, w, horizon, &pos, &vel);
    if (pos < end)
        return -1.0;
    double lo = 0.0, hi = horizon, t = 0.5 * horizon;
    const double aend = fabs(end), scale = 1.0 > aend ? 1.0 : aend; /* max(1.0, abs(end)) */
    for (int i = 0; i < 60; i++) {
        linear_ode(s, h, sdd, w, t, &pos, &vel);
        if (fabs(pos - end) <= 1e-15 * scale)
            return t;
        if (pos < end)
            lo = t;
        else
            hi = t;
        const double step = vel > 0.0 ? t - (pos - end) / vel : 0.5 * (lo + hi);
        t = (lo < step && step < hi) ? step : 0.5 * (lo + hi);
        if (hi - lo <= 1e-15 * horizon)
            break;
    }
    return 0.5 * (lo + hi);
}

static double rk4_rate_steps(const Profile *pr, Py_ssize_t k, double s, double dt, double longest)
{
    const double steps = ceil(dt / longest);
    const long n = steps > 1.0 ? (long)steps : 1;
    const double h = dt / (double)n;
    for (long i = 0; i < n; i++) {
        const double k1 = profile_rate(pr, k, s);
        const double k2 = profile_rate(pr, k, s + 0.5 * h * k1);
        const double k3 = profile_rate(pr, k, s + 0.5 * h * k2);
        const double k4 = profile_rate(pr, k, s + h * k3);
        s = s + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    }
    return s;
}

/* Returns 1 with the position in *out, 0 where the motion reaches the end (or rest) in dt. */
static int rest_steps(const Profile *pr, Py_ssize_t k, double s, double dt, double longest, double *out)
{
    double xs, a1, a2, a3, a4;
    const double end = pr->g[k + 1];
    const double steps = ceil(dt / longest);
    const long n = steps > 1.0 ? (long)steps : 1;
    const double h = dt / (double)n;
    profile_state(pr, k, s, &xs, &a1);
    double p = s, v = sqrt(xs);
    for (long i = 0; i < n; i++) {
        profile_state(pr, k, p, &xs, &a1);
        const double p2 = p + 0.5 * h * v, v2 = v + 0.5 * h * a1;
        profile_state(pr, k, p2, &xs, &a2);
        const double p3 = p + 0.5 * h * v2, v3 = v + 0.5 * h * a2;
        profile_state(pr, k, p3, &xs, &a3);
        const double p4 = p + h * v3, v4 = v + h * a3;
        profile_state(pr, k, p4, &xs, &a4);
        const double pn = p + h * (v + 2.0 * (v2 + v3) + v4) / 6.0;
        v = v + h * (a1 + 2.0 * (a2 + a3) + a4) / 6.0;
        p = pn;
        if (p >= end || v < 0.0)
            return 0;
    }
    *out = p;
    return 1;
}

/* Gauss-Legendre time from s to the end of interval k; -1 where x vanishes at a node (the
   Python division raises there). */
static double curved_time(const Profile *pr, Py_ssize_t k, double s, const double *nodes, const double *weights, Py_ssize_t m)
{
    const double half = 0.5 * (pr->g[k + 1] - s);
    double total = 0.0, xs, sdd;
    for (Py_ssize_t i = 0; i < m; i++) {
        profile_state(pr, k, s + 2.0 * half * nodes[i], &xs, &sdd);
        const double rate = sqrt(xs);
        if (rate == 0.0)
            return -1.0;
        total += weights[i] / rate;
    }
    return 2.0 * half * total;
}

/* Gauss-Legendre nodes and weights on [0, 1], bytes of as many doubles. */
static int read_nodes(PyObject *nodes, PyObject *weights, const double **t, const double **wt, Py_ssize_t *m)
{
    if (!PyBytes_Check(nodes) || !PyBytes_Check(weights) || PyBytes_GET_SIZE(nodes) != PyBytes_GET_SIZE(weights)) {
        PyErr_SetString(PyExc_TypeError, "nodes and weights must be bytes of as many doubles");
        return -1;
    }
    *t = (const double *)PyBytes_AS_STRING(nodes);
    *wt = (const double *)PyBytes_AS_STRING(weights);
    *m = PyBytes_GET_SIZE(nodes) / (Py_ssize_t)sizeof(double);
    return 0;
}

/* opt_advance(data, rest, s, dt, floor, curved_step, rest_step, nodes, weights) -> the position
   dt seconds after s (OptimalProfile.advance, every branch but one), or None where a curved
   interval at rest at an end is left within dt (the caller runs the Python advance, whose exact
   time to the interval's end integrates with numpy). */
static PyObject *opt_advance(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "opt_advance(data, rest, s, dt, floor, curved_step, rest_step, nodes, weights)");
    Profile pr;
    double s, dt, floor_, curved_step_, rest_step_;
    if (read_profile(args[0], args[1], &pr) || read_float(args[2], &s) || read_float(args[3], &dt)
        || read_float(args[4], &floor_) || read_float(args[5], &curved_step_) || read_float(args[6], &rest_step_))
        return NULL;
    const double *nodes, *weights;
    Py_ssize_t m;
    if (read_nodes(args[7], args[8], &nodes, &weights, &m))
        return NULL;
    if (!(isfinite(dt) && curved_step_ > 0.0 && rest_step_ > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "dt must be finite and the longest steps positive");
        return NULL;
    }
    const double *g = pr.g, *xl = pr.x;
    const Py_ssize_t n = pr.n;
    s = g[0] > s ? g[0] : s; /* min(max(s, g[0]), g[-1]) */
    s = g[n] < s ? g[n] : s;
    double left = dt;
    while (left > 0.0 && s < g[n]) {
        const Py_ssize_t k = interval_of(g, n, s);
        const int is_rest = (k == 0 && (pr.rest & 1)) || (k == n - 1 && (pr.rest & 2));
        if (is_rest && xl[k == 0 ? 1 : n - 1] > 0.0) { /* s - s_0 = J t^3 / 6 from rest, or to rest */
            const double top = k == 0 ? xl[1] : xl[n - 1], span = g[k + 1] - g[k];
            const double a = 2.0 * top / (3.0 * span);
            const double jerk = sqrt(pow(a, 3.0) / (6.0 * span));
            if (k == 0) {
                const double t_now = pow(6.0 * (s - g[0]) / jerk, 1.0 / 3.0), t_end = pow(6.0 * (g[1] - g[0]) / jerk, 1.0 / 3.0);
                if (t_end - t_now > left) {
                    const double at = g[0] + jerk * pow(t_now + left, 3.0) / 6.0;
                    return PyFloat_FromDouble(g[1] < at ? g[1] : at);
                }
                s = g[1];
                left = left - (t_end - t_now);
                continue;
            }
            const double to_go = pow(6.0 * (g[n] - s) / jerk, 1.0 / 3.0);
            if (to_go <= left)
                return PyFloat_FromDouble(g[n]);
            const double at = g[n] - jerk * pow(to_go - left, 3.0) / 6.0;
            return PyFloat_FromDouble(s > at ? s : at);
        }
        double xs, sdd;
        profile_state(&pr, k, s, &xs, &sdd);
        const double h = sqrt(xs);
        if (h <= 0.0 && sdd <= 0.0) {
            const double at = s + floor_ * left;
            return PyFloat_FromDouble(g[n] < at ? g[n] : at);
        }
        const double w = pr.w[k];
        double span;
        if (pr.v[k] != 0.0 && (xl[k] <= 0.0 || xl[k + 1] <= 0.0)) { /* curved, at rest at an end */
            double reached;
            if (rest_steps(&pr, k, s, left, rest_step_, &reached))
                return PyFloat_FromDouble(reached);
            Py_RETURN_NONE;
        }
        if (pr.v[k] != 0.0) { /* sdd quadratic in s */
            const double reached = rk4_rate_steps(&pr, k, s, left, curved_step_);
            if (reached < g[k + 1])
                return PyFloat_FromDouble(reached);
            span = curved_time(&pr, k, s, nodes, weights, m);
            if (span < 0.0) {
                PyErr_SetString(PyExc_ZeroDivisionError, "float division by zero");
                return NULL;
            }
        } else if (w == 0.0) {
            const double u = pr.u[k];
            const double h_next = sqrt(0.0 > xl[k + 1] ? 0.0 : xl[k + 1]); /* max(x, 0.0) */
            span = u != 0.0 ? (h_next - h) / u : (g[k + 1] - s) / h;
            if (span > left) {
                const double at = s + h * left + 0.5 * u * left * left;
                return PyFloat_FromDouble(g[k + 1] < at ? g[k + 1] : at);
            }
        } else {
            span = crossing(&pr, k, s, h, sdd, left);
            if (span == -1.0) {
                double pos, vel;
                linear_ode(s, h, sdd, w, left, &pos, &vel);
                if (vel < 0.0)
                    return PyFloat_FromDouble(xl[k + 1] <= 0.0 ? g[k + 1] : (s > pos ? s : pos));
                return PyFloat_FromDouble(g[k + 1] < pos ? g[k + 1] : pos);
            }
        }
        s = g[k + 1];
        left = left - span;
    }
    return PyFloat_FromDouble(s);
}

/* opt_period(data, rest, nodes, weights) -> OptimalProfile.period() over the whole profile (s):
   2 D / (sd_i + sd_i+1) where sdd is constant, Gauss-Legendre from each end to the middle
   (s = end +- (D/2) t^2) where it varies, the closed form on a rest interval; the same
   quadrature as the numpy code, with the point formulas of opt_state (to rounding). */
static PyObject *opt_period(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(4, "opt_period(data, rest, nodes, weights)");
    Profile pr;
    const double *nodes, *weights;
    Py_ssize_t m;
    if (read_profile(args[0], args[1], &pr) || read_nodes(args[2], args[3], &nodes, &weights, &m))
        return NULL;
    const double *g = pr.g;
    const Py_ssize_t n = pr.n;
    double total = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double a = g[i], b = g[i + 1];
        const int first = i == 0;
        if ((first && (pr.rest & 1)) || (i == n - 1 && (pr.rest & 2))) { /* x = top (d / D)^(4/3) */
            const double top = first ? pr.x[1] : pr.x[n - 1], span = b - a;
            total += 3.0 * pow(span, 2.0 / 3.0) * cbrt(span) / sqrt(top);
            continue;
        }
        if (pr.w[i] == 0.0 && pr.v[i] == 0.0) {
            double xa, xb, sdd;
            profile_state(&pr, i, a, &xa, &sdd);
            profile_state(&pr, i, b, &xb, &sdd);
            total += 2.0 * (b - a) / (sqrt(xa) + sqrt(xb));
            continue;
        }
        const double half = 0.5 * (b - a);
        double sum = 0.0;
        for (Py_ssize_t j = 0; j < m; j++) {
            const double node = half * nodes[j] * nodes[j], weight = weights[j] * 2.0 * half * nodes[j];
            double xs, sdd;
            profile_state(&pr, i, a + node, &xs, &sdd);
            sum += weight / sqrt(xs);
            profile_state(&pr, i, b - node, &xs, &sdd);
            sum += weight / sqrt(xs);
        }
        total += sum;
    }
    return PyFloat_FromDouble(isfinite(total) ? total : INFINITY);
}

/* The arguments the opt_* steps share: data, rest, k, s, dt, longest (a finite dt, a positive step). */
static int read_profile_step(PyObject *const *args, Profile *pr, Py_ssize_t *k, double *s, double *dt, double *longest)
{
    if (read_profile(args[0], args[1], pr) || read_interval(args[2], pr, k) || read_float(args[3], s)
        || read_float(args[4], dt) || read_float(args[5], longest))
        return -1;
    if (!(isfinite(*dt) && *longest > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "dt must be finite and the longest step positive");
        return -1;
    }
    return 0;
}

/* opt_curved_step(data, rest, k, s, dt, longest) -> s after dt (s) of ds/dt = sqrt(x(s)) on
   interval k, by Runge-Kutta steps of at most `longest` seconds. */
static PyObject *opt_curved_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "opt_curved_step(data, rest, k, s, dt, longest)");
    Profile pr;
    Py_ssize_t k;
    double s, dt, longest;
    if (read_profile_step(args, &pr, &k, &s, &dt, &longest))
        return NULL;
    return PyFloat_FromDouble(rk4_rate_steps(&pr, k, s, dt, longest));
}

/* opt_rest_step(data, rest, k, s, dt, longest) -> s after dt of s'' = sdd(s) from
   (s, sqrt(x(s))) on interval k, by Runge-Kutta steps of at most `longest` seconds; None where
   the motion reaches the interval's end (or rest) within dt. */
static PyObject *opt_rest_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "opt_rest_step(data, rest, k, s, dt, longest)");
    Profile pr;
    Py_ssize_t k;
    double s, dt, longest, reached;
    if (read_profile_step(args, &pr, &k, &s, &dt, &longest))
        return NULL;
    if (rest_steps(&pr, k, s, dt, longest, &reached))
        return PyFloat_FromDouble(reached);
    Py_RETURN_NONE;
}

/* opt_curved_time(data, rest, k, s, nodes, weights) -> the time (s) from s to the end of interval
   k by Gauss-Legendre. */
static PyObject *opt_curved_time(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "opt_curved_time(data, rest, k, s, nodes, weights)");
    Profile pr;
    Py_ssize_t k, m;
    double s;
    const double *nodes, *weights;
    if (read_profile(args[0], args[1], &pr) || read_interval(args[2], &pr, &k) || read_float(args[3], &s)
        || read_nodes(args[4], args[5], &nodes, &weights, &m))
        return NULL;
    const double span = curved_time(&pr, k, s, nodes, weights, m);
    if (span < 0.0) { /* as the Python division */
        PyErr_SetString(PyExc_ZeroDivisionError, "float division by zero");
        return NULL;
    }
    return PyFloat_FromDouble(span);
}

/* ---- Which limit binds each interval (irb140.planning.topp.switches._view) ---------------------

   binding_limits(slack, codes, tangent_positive, velocity_only, samples, active) -> (limit, kind):
   per interval, the limit that binds the profile (family * 3 + column; -1 where none binds) and
   its kind (+1 an upper bound on sdd, -1 a lower one, 0 a bound on x alone), from the rows' slack
   at the profile (n x rows, the block rows first: families x samples x 3), the block limits'
   kinds (StageRows.selection_codes: 1 upper, -1 lower, 2 x alone, 0 neither; n x families * 3),
   whether each velocity row between sub-samples bounds x (n x 3 (samples - 1)) and whether every
   velocity limit of the interval bounds x alone (n). The same selection as _view's numpy, with
   numpy's NaN rules (a NaN is the least in a minimum and an argmin), ending with its backward
   walk onto the braking arcs. */
static Py_ssize_t first_least(const double *v, Py_ssize_t n) /* np.argmin */
{
    Py_ssize_t best = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (isnan(v[i]))
            return i;
        if (v[i] < v[best])
            best = i;
    }
    return best;
}

static PyObject *binding_limits(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(6, "binding_limits(slack, codes, tangent_positive, velocity_only, samples, active)");
    Buffer buf[4];
    memset(buf, 0, sizeof buf);
    PyObject *out = NULL, *limits = NULL, *kinds = NULL;
    double active;
    const long k = PyLong_AsLong(args[4]);
    if ((k == -1 && PyErr_Occurred()) || read_float(args[5], &active))
        return NULL;
    if (get_buffer(args[0], &buf[0], 0, "slack") || get_buffer(args[1], &buf[1], 0, "codes")
        || get_buffer(args[2], &buf[2], 0, "tangent_positive") || get_buffer(args[3], &buf[3], 0, "velocity_only"))
        goto done;
    const Py_ssize_t n = buf[3].view.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t R = n ? buf[0].view.len / (Py_ssize_t)sizeof(double) / n : 0;
    const Py_ssize_t F = n ? buf[1].view.len / (Py_ssize_t)sizeof(double) / n : 0;
    const Py_ssize_t T = n ? buf[2].view.len / (Py_ssize_t)sizeof(double) / n : 0;
    const Py_ssize_t blocks = F * k;
    if (n < 1 || k < 1 || F % 3 != 0 || blocks + T > R || R * n * (Py_ssize_t)sizeof(double) != buf[0].view.len) {
        PyErr_SetString(PyExc_ValueError, "binding_limits: the arrays' shapes do not fit");
        goto done;
    }
    const double *slack = buf[0].view.buf, *codes = buf[1].view.buf, *tpos = buf[2].view.buf, *vel = buf[3].view.buf;
    double *worst = PyMem_Malloc(sizeof(double) * (size_t)(2 * F + T + 1));
    long *lim = PyMem_Malloc(sizeof(long) * (size_t)(2 * n));
    if (worst == NULL || lim == NULL) {
        PyMem_Free(worst);
        PyMem_Free(lim);
        PyErr_NoMemory();
        goto done;
    }
    double *mean = worst + F, *tw = mean + F;
    long *kind = lim + n;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *row = slack + i * R;
        const double *code = codes + i * F;
        int any_finite = 0;
        for (Py_ssize_t j = 0; j < F; j++) {
            const Py_ssize_t family = j / 3, column = j % 3;
            double least = INFINITY, sum = 0.0;
            for (long s = 0; s < k; s++) {
                const double value = row[family * 3 * k + 3 * s + column];
                least = nan_min(least, value); /* slack.min(axis=2) */
                sum += value;
            }
            worst[j] = code[j] != 0.0 ? least : INFINITY;
            mean[j] = worst[j] <= active ? sum / (double)k : INFINITY;
            any_finite |= isfinite(mean[j]);
        }
        Py_ssize_t best = any_finite ? first_least(mean, F) : first_least(worst, F);
        int bound = worst[best] <= active;
        long kd = code[best] == 1.0 ? 1 : (code[best] == -1.0 ? -1 : 0);
        if (T > 0) {
            for (Py_ssize_t c = 0; c < T; c++)
                tw[c] = tpos[i * T + c] != 0.0 ? row[blocks + c] : INFINITY;
            const Py_ssize_t at = first_least(tw, T);
            if (!bound && tw[at] <= active && vel[i] != 0.0) {
                best = at % 3;
                kd = 0;
                bound = 1;
            }
        }
        lim[i] = bound ? (long)best : -1;
        kind[i] = bound ? kd : 0;
    }
    /* An interval no row of its own binds is on the braking arc of a later stage: it follows that
       arc's limit (from the last such interval back to the first). */
    Py_ssize_t last = -1;
    for (Py_ssize_t i = 0; i + 1 < n; i++)
        if (lim[i] < 0 && lim[i + 1] >= 0 && kind[i + 1] < 0)
            last = i;
    for (Py_ssize_t i = last; i >= 0; i--) {
        const long next = lim[i + 1];
        if (lim[i] < 0 && next >= 0 && kind[i + 1] < 0 && codes[i * F + next] == -1.0) {
            lim[i] = next;
            kind[i] = -1;
        }
    }
    limits = PyList_New(n);
    kinds = PyList_New(n);
    if (limits != NULL && kinds != NULL) {
        for (Py_ssize_t i = 0; i < n; i++) {
            PyList_SET_ITEM(limits, i, PyLong_FromLong(lim[i]));
            PyList_SET_ITEM(kinds, i, PyLong_FromLong(kind[i]));
        }
        out = PyTuple_Pack(2, limits, kinds);
    }
    Py_XDECREF(limits);
    Py_XDECREF(kinds);
    PyMem_Free(worst);
    PyMem_Free(lim);
done:
    release(buf, 4);
    return out;
}

/* envelopes(a, q, c, xs, codes, limit, kind, env): switches._envelopes into env (n x samples): at
   every interval's samples the least upper bound on sdd (c - a x) / q over the limits bounding
   sdd from above where an upper bound binds (kind > 0), the greatest lower bound where a lower one
   does (kind < 0), the least bound c / a on x over the limits bounding x alone (a > 0) where such
   a bound binds; NaN where nothing binds or the envelope is not finite. a, q, c: the block rows
   (n x families x samples x 3), xs: x at the samples (n x samples), codes:
   StageRows.selection_codes' first array, limit and kind: per interval (floats). Minimum and
   maximum propagate NaN, as numpy's. */
static PyObject *envelopes(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(8, "envelopes(a, q, c, xs, codes, limit, kind, env)");
    Buffer buf[8];
    memset(buf, 0, sizeof buf);
    const char *names[8] = {"a", "q", "c", "xs", "codes", "limit", "kind", "env"};
    if (get_buffers(args, 8, buf, names, 7))
        return NULL;
    const Py_ssize_t n = buf[5].view.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t k = n ? buf[3].view.len / (Py_ssize_t)sizeof(double) / n : 0;
    const Py_ssize_t F = n ? buf[4].view.len / (Py_ssize_t)sizeof(double) / n : 0; /* families * 3 */
    const Py_ssize_t block = F * k; /* per interval */
    if (n < 1 || k < 1 || F % 3 != 0 || buf[0].view.len != n * block * (Py_ssize_t)sizeof(double)
        || buf[1].view.len != buf[0].view.len || buf[2].view.len != buf[0].view.len
        || buf[6].view.len != buf[5].view.len || buf[7].view.len != buf[3].view.len) {
        release(buf, 8);
        PyErr_SetString(PyExc_ValueError, "envelopes: the arrays' shapes do not fit");
        return NULL;
    }
    const double *a = buf[0].view.buf, *q = buf[1].view.buf, *c = buf[2].view.buf, *xs = buf[3].view.buf;
    const double *codes = buf[4].view.buf, *limit = buf[5].view.buf, *kind = buf[6].view.buf;
    double *env = buf[7].view.buf;
    const Py_ssize_t families = F / 3;
    for (Py_ssize_t i = 0; i < n; i++)
        for (Py_ssize_t s = 0; s < k; s++) {
            const double x = xs[i * k + s];
            double up = INFINITY, lo = -INFINITY, xo = INFINITY;
            for (Py_ssize_t f = 0; f < families; f++)
                for (int col = 0; col < 3; col++) {
                    const Py_ssize_t at = i * block + f * 3 * k + 3 * s + col; /* (i, f, s, col) */
                    const double code = codes[i * F + 3 * f + col];
                    const double b = (c[at] - a[at] * x) / q[at];
                    up = nan_min(up, code == 1.0 ? b : INFINITY);
                    lo = nan_max(lo, code == -1.0 ? b : -INFINITY);
                    xo = nan_min(xo, code == 2.0 && a[at] > 0.0 ? c[at] / a[at] : INFINITY);
                }
            const double e = kind[i] > 0.0 ? up : (kind[i] < 0.0 ? lo : xo);
            env[i * k + s] = limit[i] >= 0.0 && isfinite(e) ? e : NAN;
        }
    release(buf, 8);
    Py_RETURN_NONE;
}

/* The least-squares coefficients of design @ c = y (design k x 3, y k) by the normal equations
   solved with partial pivoting (numpy's matmul and LAPACK's gesv, to rounding); -1 where they are
   singular. */
static int fit3_one(const double *dp, const double *yp, Py_ssize_t k, double *out)
{
    double A[3][4];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double sum = 0.0;
            for (Py_ssize_t r = 0; r < k; r++)
                sum += dp[r * 3 + i] * dp[r * 3 + j];
            A[i][j] = sum;
        }
        double sum = 0.0;
        for (Py_ssize_t r = 0; r < k; r++)
            sum += dp[r * 3 + i] * yp[r];
        A[i][3] = sum;
    }
    for (int col = 0; col < 3; col++) { /* elimination with partial pivoting */
        int pivot = col;
        for (int r = col + 1; r < 3; r++)
            if (fabs(A[r][col]) > fabs(A[pivot][col]))
                pivot = r;
        if (pivot != col)
            for (int j = 0; j < 4; j++) {
                const double t = A[col][j];
                A[col][j] = A[pivot][j];
                A[pivot][j] = t;
            }
        if (A[col][col] == 0.0)
            return -1;
        for (int r = col + 1; r < 3; r++) {
            const double f = A[r][col] / A[col][col];
            for (int j = col; j < 4; j++)
                A[r][j] -= f * A[col][j];
        }
    }
    for (int i = 2; i >= 0; i--) {
        double sum = A[i][3];
        for (int j = i + 1; j < 3; j++)
            sum -= A[i][j] * out[j];
        out[i] = sum / A[i][i];
    }
    return 0;
}

/* fit3(design, values, out): switches._fit, fit3_one for a stack of small problems (design
   m x k x 3, values m x k, out m x 3). */
static PyObject *fit3(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(3, "fit3(design, values, out)");
    Buffer buf[3];
    memset(buf, 0, sizeof buf);
    if (get_buffer(args[0], &buf[0], 0, "design") || get_buffer(args[1], &buf[1], 0, "values")
        || get_buffer(args[2], &buf[2], 1, "out")) {
        release(buf, 3);
        return NULL;
    }
    const Py_ssize_t m = buf[2].view.len / (Py_ssize_t)(3 * sizeof(double));
    const Py_ssize_t k = m ? buf[1].view.len / (Py_ssize_t)sizeof(double) / m : 0;
    if (buf[0].view.len != 3 * buf[1].view.len || buf[2].view.len != m * 3 * (Py_ssize_t)sizeof(double)
        || (m && k * m * (Py_ssize_t)sizeof(double) != buf[1].view.len)) {
        release(buf, 3);
        PyErr_SetString(PyExc_ValueError, "fit3: the arrays' shapes do not fit");
        return NULL;
    }
    const double *d = buf[0].view.buf, *y = buf[1].view.buf;
    double *out = buf[2].view.buf;
    for (Py_ssize_t p = 0; p < m; p++)
        if (fit3_one(d + p * k * 3, y + p * k, k, out + p * 3)) {
            release(buf, 3);
            PyErr_SetString(PyExc_ArithmeticError, "fit3: singular normal equations");
            return NULL;
        }
    release(buf, 3);
    Py_RETURN_NONE;
}

/* shapes_fit(a, q, c, blocks, samples, xs, codes, limit, kind, x, offsets, grid, out_w, out_v):
   switches.binding_shapes after its view: per interval, the envelope of the limits that bind it
   at the sub-samples (switches._envelopes, from the rows' x and sdd coefficients a and q and right
   sides c, n x rows, block columns first; xs the profile's x there, n x samples), and from it the
   slope w and curvature v of sdd: the quadratic through the envelope in shape_terms's (1, t,
   t^2 - D^2 / 12) where a bound on sdd binds, half the curvature of the parabola through it where a
   bound on x does, the chord at rest at both ends or where a curved sdd would not leave (reach)
   rest (reachability.rest_ends_held); out_w holds the fallback slopes on entry, kept elsewhere
   (next to an unbound interval, or where the envelope is not finite), out_v zero there. */
static PyObject *shapes_fit(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(14, "shapes_fit(a, q, c, blocks, samples, xs, codes, limit, kind, x, offsets, grid, out_w, out_v)");
    const long blocks = PyLong_AsLong(args[3]), k = PyLong_AsLong(args[4]);
    if (PyErr_Occurred())
        return NULL;
    enum { NB = 12 };
    Buffer buf[NB];
    memset(buf, 0, sizeof buf);
    const char *names[NB] = {"a", "q", "c", "xs", "codes", "limit", "kind", "x", "offsets", "grid", "out_w", "out_v"};
    PyObject *objs[NB] = {args[0], args[1], args[2], args[5], args[6], args[7], args[8], args[9], args[10], args[11],
                          args[12], args[13]};
    if (get_buffers(objs, NB, buf, names, 10))
        return NULL;
    const Py_ssize_t D8 = (Py_ssize_t)sizeof(double), n = buf[9].view.len / D8 - 1;
    const Py_ssize_t R = n > 0 ? buf[0].view.len / D8 / n : 0, F = n > 0 ? buf[4].view.len / D8 / n : 0;
    int ok = n >= 1 && k >= 3 && k <= 64 && R * n * D8 == buf[0].view.len && buf[1].view.len == buf[0].view.len
             && buf[2].view.len == buf[0].view.len && F % 3 == 0 && F * k == blocks && blocks <= R
             && buf[3].view.len == n * k * D8 && buf[8].view.len == n * k * D8 && buf[5].view.len == n * D8
             && buf[6].view.len == n * D8 && buf[7].view.len == (n + 1) * D8 && buf[10].view.len == n * D8
             && buf[11].view.len == n * D8;
    if (!ok) {
        release(buf, NB);
        PyErr_SetString(PyExc_ValueError, "shapes_fit: the arrays' shapes do not fit");
        return NULL;
    }
    const double *a = buf[0].view.buf, *q = buf[1].view.buf, *c = buf[2].view.buf, *xs = buf[3].view.buf;
    const double *codes = buf[4].view.buf, *limit = buf[5].view.buf, *kind = buf[6].view.buf, *x = buf[7].view.buf;
    const double *off = buf[8].view.buf, *grid = buf[9].view.buf;
    double *out_w = buf[10].view.buf, *out_v = buf[11].view.buf;
    const Py_ssize_t families = F / 3;
    for (Py_ssize_t i = 0; i < n; i++) {
        out_v[i] = 0.0;
        /* next to an interval bound by nothing the envelope is no arc's: the fallback there */
        if (limit[i] < 0.0 || (i > 0 && limit[i - 1] < 0.0) || (i + 1 < n && limit[i + 1] < 0.0))
            continue;
        double env[64];
        int finite = 1;
        for (long s = 0; s < k; s++) { /* switches._envelopes */
            const double xv = xs[i * k + s];
            double up = INFINITY, lo = -INFINITY, xo = INFINITY;
            for (Py_ssize_t f = 0; f < families; f++)
                for (int col = 0; col < 3; col++) {
                    const Py_ssize_t at = i * R + f * 3 * k + 3 * s + col;
                    const double code = codes[i * F + 3 * f + col];
                    const double b = (c[at] - a[at] * xv) / q[at];
                    up = nan_min(up, code == 1.0 ? b : INFINITY);
                    lo = nan_max(lo, code == -1.0 ? b : -INFINITY);
                    xo = nan_min(xo, code == 2.0 && a[at] > 0.0 ? c[at] / a[at] : INFINITY);
                }
            env[s] = kind[i] > 0.0 ? up : (kind[i] < 0.0 ? lo : xo);
            finite &= isfinite(env[s]) != 0;
        }
        if (!finite)
            continue;
        const double *d = off + i * k, span = grid[i + 1] - grid[i];
        const double chord = (env[k - 1] - env[0]) / (d[k - 1] - d[0]);
        const int starts = x[i] <= 0.0, ends = x[i + 1] <= 0.0;
        double design[64 * 3], coef[3];
        if (kind[i] == 0.0) { /* x = A + B d + C d^2 along the velocity limit: sdd = B / 2 + C d */
            for (long s = 0; s < k; s++)
                design[3 * s] = 1.0, design[3 * s + 1] = d[s], design[3 * s + 2] = d[s] * d[s];
            if (fit3_one(design, env, k, coef))
                goto singular;
            out_w[i] = coef[2];
        } else if (starts && ends) {
            out_w[i] = chord;
        } else {
            for (long s = 0; s < k; s++) { /* the design (1, Y1, Y2) of shape_terms */
                double x1, x2;
                design[3 * s] = 1.0;
                shape_terms(d[s], span, &x1, &design[3 * s + 1], &x2, &design[3 * s + 2]);
            }
            if (fit3_one(design, env, k, coef))
                goto singular;
            const double w = coef[1], v = coef[2];
            /* reachability.rest_ends_held: at rest at an end the curved sdd must leave (reach) rest there */
            const double u = (x[i + 1] - x[i]) / (2.0 * span);
            const double sdd_start = u - 0.5 * w * span + v * span * span / 6.0;
            const double sdd_end = u + 0.5 * w * span + v * span * span / 6.0;
            const int held = (starts && ends) || (starts && !(sdd_start > 0.0)) || (ends && !(sdd_end < 0.0));
            out_w[i] = held ? chord : w;
            out_v[i] = held ? 0.0 : v;
        }
    }
    release(buf, NB);
    Py_RETURN_NONE;
singular:
    release(buf, NB);
    PyErr_SetString(PyExc_ArithmeticError, "shapes_fit: singular normal equations");
    return NULL;
}

/* path_dynamics(k, q, dq, ddq, out): dynamics.path_dynamics at every row of q, dq, ddq (n x 3),
   into out (3 x n x 3): alpha = M(q) dq, beta = M(q) ddq + C(q, dq) dq (the bias less gravity),
   gamma = G(q), from the hoisted generated expressions (the numpy code's closed forms, to
   rounding). */
static PyObject *path_dynamics(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(5, "path_dynamics(k, q, dq, ddq, out)");
    const double *k = constants(args[0]);
    if (k == NULL)
        return NULL;
    Buffer buf[4];
    static const char *const names[4] = {"q", "dq", "ddq", "out"};
    const Py_ssize_t n = point_rows(args + 1, buf, names, "path_dynamics");
    if (n < 0)
        return NULL;
    const double *q = buf[0].view.buf, *dq = buf[1].view.buf, *ddq = buf[2].view.buf;
    double *out = buf[3].view.buf;
    static const double zero[3] = {0.0, 0.0, 0.0};
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *qi = q + 3 * i, *v = dq + 3 * i, *a = ddq + 3 * i;
        double m[6], b[3], g[3];
        irb140_mass_matrix_and_bias_k(k, qi, v, m, b);
        irb140_torque_k(k, qi, zero, zero, zero, g); /* G(q) */
        const double rows[3][3] = {{m[0], m[1], m[2]}, {m[1], m[3], m[4]}, {m[2], m[4], m[5]}};
        double *alpha = out + 3 * i, *beta = out + 3 * (n + i), *gamma = out + 3 * (2 * n + i);
        for (int j = 0; j < 3; j++) {
            alpha[j] = rows[j][0] * v[0] + rows[j][1] * v[1] + rows[j][2] * v[2];
            beta[j] = rows[j][0] * a[0] + rows[j][1] * a[1] + rows[j][2] * a[2] + b[j] - g[j];
            gamma[j] = g[j];
        }
    }
    release(buf, 4);
    Py_RETURN_NONE;
}

/* reachability.overshoot into out (n x rows, zero beyond the first width columns): for each sampled
   limit, the largest positive excess over its bound of the quadratic through three consecutive
   sub-samples (its vertex between the outer two), in row units; g holds 2 k doubles. */
static void overshoot_rows(const double *a, const double *b, const double *c, const double *sc, const double *x,
                           const double *grid, Py_ssize_t n, Py_ssize_t R, long k, long width, double *out, double *g)
{
    memset(out, 0, sizeof(double) * (size_t)(n * R));
    double *per = g + k;
    const Py_ssize_t families = width / (3 * k);
    for (Py_ssize_t i = 0; i < n; i++) {
        const double u = (x[i + 1] - x[i]) / (2.0 * (grid[i + 1] - grid[i]));
        const Py_ssize_t base = i * R;
        for (Py_ssize_t f = 0; f < families; f++)
            for (int col = 0; col < 3; col++) {
                for (long s = 0; s < k; s++) { /* (stage, family, sample, joint) */
                    const Py_ssize_t at = base + f * 3 * k + 3 * s + col;
                    g[s] = (a[at] * x[i] + b[at] * u - c[at]) * sc[at];
                    per[s] = 0.0;
                }
                for (long t = 0; t + 2 < k; t++) {
                    const double g0 = g[t], g1 = g[t + 1], g2 = g[t + 2];
                    const double curv = g0 - 2.0 * g1 + g2;
                    const double vertex = (g0 - g2) / (2.0 * curv);
                    const double d = g2 - g0;
                    const double peak = g1 - d * d / (8.0 * curv);
                    const double excess = (curv < 0.0 && fabs(vertex) < 1.0) ? nan_max(peak, 0.0) : 0.0;
                    for (int o = 0; o < 3; o++) /* the triple's excess applies to its three samples */
                        per[t + o] = nan_max(per[t + o], excess);
                }
                for (long s = 0; s < k; s++) {
                    const Py_ssize_t at = base + f * 3 * k + 3 * s + col;
                    out[at] = per[s] / sc[at];
                }
            }
    }
}

/* Check the shared arguments of overshoot and excess: a, b, c, scale, x, grid (objs[0..5]) and the
   n x rows output (objs[last]); sets n and R. */
static int overshoot_buffers(PyObject **objs, int count, Buffer *buf, const char **names, long k, long width,
                             Py_ssize_t *n_out, Py_ssize_t *R_out, const char *who)
{
    if (get_buffers(objs, count, buf, names, count - 1))
        return -1;
    const Py_ssize_t n = buf[5].view.len / (Py_ssize_t)sizeof(double) - 1;
    const Py_ssize_t R = n > 0 ? buf[0].view.len / (Py_ssize_t)sizeof(double) / n : 0;
    int ok = n >= 1 && k >= 3 && width >= 0 && width <= R && width % (3 * k) == 0 && buf[4].view.len == buf[5].view.len
             && R * n * (Py_ssize_t)sizeof(double) == buf[0].view.len;
    for (int i = 1; i < count; i++)
        ok = ok && (i == 4 || i == 5 || buf[i].view.len == buf[0].view.len);
    if (!ok) {
        release(buf, count);
        PyErr_Format(PyExc_ValueError, "%s: the arrays' shapes do not fit", who);
        return -1;
    }
    *n_out = n, *R_out = R;
    return 0;
}

/* overshoot(a, b, c, scale, x, grid, samples, blocks, out): reachability.overshoot, into out. */
static PyObject *overshoot(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(9, "overshoot(a, b, c, scale, x, grid, samples, blocks, out)");
    const long k = PyLong_AsLong(args[6]), width = PyLong_AsLong(args[7]);
    if (PyErr_Occurred())
        return NULL;
    Buffer buf[7];
    memset(buf, 0, sizeof buf);
    const char *names[7] = {"a", "b", "c", "scale", "x", "grid", "out"};
    PyObject *objs[7] = {args[0], args[1], args[2], args[3], args[4], args[5], args[8]};
    Py_ssize_t n, R;
    if (overshoot_buffers(objs, 7, buf, names, k, width, &n, &R, "overshoot"))
        return NULL;
    double *g = PyMem_Malloc(sizeof(double) * (size_t)(2 * k));
    if (g == NULL) {
        release(buf, 7);
        return PyErr_NoMemory();
    }
    overshoot_rows(buf[0].view.buf, buf[1].view.buf, buf[2].view.buf, buf[3].view.buf, buf[4].view.buf, buf[5].view.buf,
                   n, R, k, width, buf[6].view.buf, g);
    PyMem_Free(g);
    release(buf, 7);
    Py_RETURN_NONE;
}

/* excess(a, b, c, scale, limit, x, grid, samples, blocks, margin, out) -> bool: optimal._excess, the
   rows' tightening where a limit rises above its planned bound between sub-samples by more than
   margin / 2 of it (overshoot x limit): 1.25 times the overshoot, spread to the same row of the
   neighbouring stages, and the velocity rows between sub-samples lowered with their sampled
   rows (optimal._tighten_between), into out; False (out undefined) where nothing exceeds. */
static PyObject *excess(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(11, "excess(a, b, c, scale, limit, x, grid, samples, blocks, margin, out)");
    const long k = PyLong_AsLong(args[7]), width = PyLong_AsLong(args[8]);
    double margin;
    if (PyErr_Occurred() || read_float(args[9], &margin))
        return NULL;
    Buffer buf[8];
    memset(buf, 0, sizeof buf);
    const char *names[8] = {"a", "b", "c", "scale", "x", "grid", "limit", "out"};
    PyObject *objs[8] = {args[0], args[1], args[2], args[3], args[5], args[6], args[4], args[10]};
    Py_ssize_t n, R;
    if (overshoot_buffers(objs, 8, buf, names, k, width, &n, &R, "excess"))
        return NULL;
    const double *a = buf[0].view.buf, *sc = buf[3].view.buf, *lim = buf[6].view.buf;
    double *e = buf[7].view.buf;
    double *over = PyMem_Malloc(sizeof(double) * (size_t)(n * R + 2 * k + 3 * n));
    if (over == NULL) {
        release(buf, 8);
        return PyErr_NoMemory();
    }
    double *g = over + n * R, *in_x = g + 2 * k;
    overshoot_rows(a, buf[1].view.buf, buf[2].view.buf, sc, buf[4].view.buf, buf[5].view.buf, n, R, k, width, over, g);
    int any = 0;
    for (Py_ssize_t at = 0; at < n * R; at++) { /* e0: 1.25 overshoot where it exceeds, in over */
        const int bad = over[at] * sc[at] > 0.5 * margin * lim[at];
        any |= bad;
        over[at] = bad ? 1.25 * over[at] : 0.0;
    }
    if (!any) {
        PyMem_Free(over);
        release(buf, 8);
        Py_RETURN_FALSE;
    }
    for (Py_ssize_t i = 0; i < n; i++) /* spread to the neighbouring stages (from e0 on both sides) */
        for (Py_ssize_t r = 0; r < R; r++) {
            double v = over[i * R + r];
            if (i > 0)
                v = nan_max(v, over[(i - 1) * R + r]);
            if (i + 1 < n)
                v = nan_max(v, over[(i + 1) * R + r]);
            e[i * R + r] = v;
        }
    const Py_ssize_t between = 3 * (k - 1);
    if (width + between <= R) { /* optimal._tighten_between */
        int cut_any = 0;
        for (Py_ssize_t i = 0; i < n; i++)
            for (int j = 0; j < 3; j++) {
                double m = 0.0;
                for (long s = 0; s < k; s++) {
                    const Py_ssize_t at = i * R + 3 * s + j;
                    const double cut = e[at] * sc[at], phi2 = a[at] * sc[at];
                    const double val = cut > 0.0 ? cut / phi2 : 0.0;
                    m = s == 0 ? val : nan_max(m, val);
                }
                in_x[3 * i + j] = isfinite(m) ? m : 0.0;
                cut_any |= in_x[3 * i + j] != 0.0;
            }
        if (cut_any)
            for (Py_ssize_t i = 0; i < n; i++)
                for (Py_ssize_t t = 0; t < between; t++) {
                    const Py_ssize_t at = i * R + width + t;
                    e[at] = nan_max(e[at], in_x[3 * i + t % 3] / sc[at]);
                }
    }
    PyMem_Free(over);
    release(buf, 8);
    Py_RETURN_TRUE;
}

/* row_codes(q, a, blocks, samples, x_row, codes, tangent_positive, velocity_only):
   StageRows.selection_codes from the rows' sdd coefficients q and x coefficients a (n x rows):
   per block limit (n x families * 3), 1 where q > x_row at every sub-sample (an upper bound on
   sdd), -1 where q < -x_row at every one (a lower bound), 2 where |q| <= x_row and a > 0 at every
   one (a bound on x alone), else 0 (StageRows.row_kinds); per velocity row between sub-samples
   (n x 3 (samples - 1)) 1 where a > 0; per interval (n) 1 where all three velocity limits (the
   first family) bound x alone. */
static PyObject *row_codes(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(8, "row_codes(q, a, blocks, samples, x_row, codes, tangent_positive, velocity_only)");
    const long blocks = PyLong_AsLong(args[2]), k = PyLong_AsLong(args[3]);
    double x_row;
    if (PyErr_Occurred() || read_float(args[4], &x_row))
        return NULL;
    Buffer buf[5];
    memset(buf, 0, sizeof buf);
    const char *names[5] = {"q", "a", "codes", "tangent_positive", "velocity_only"};
    PyObject *objs[5] = {args[0], args[1], args[5], args[6], args[7]};
    if (get_buffers(objs, 5, buf, names, 2))
        return NULL;
    const Py_ssize_t n = buf[4].view.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t R = n ? buf[0].view.len / (Py_ssize_t)sizeof(double) / n : 0;
    const Py_ssize_t F = n ? buf[2].view.len / (Py_ssize_t)sizeof(double) / n : 0;
    const Py_ssize_t T = n ? buf[3].view.len / (Py_ssize_t)sizeof(double) / n : 0;
    if (n < 1 || k < 1 || F * k != blocks || F % 3 != 0 || blocks + T > R || buf[1].view.len != buf[0].view.len
        || R * n * (Py_ssize_t)sizeof(double) != buf[0].view.len) {
        release(buf, 5);
        PyErr_SetString(PyExc_ValueError, "row_codes: the arrays' shapes do not fit");
        return NULL;
    }
    const double *q = buf[0].view.buf, *a = buf[1].view.buf;
    double *codes = buf[2].view.buf, *tpos = buf[3].view.buf, *vel = buf[4].view.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        for (Py_ssize_t j = 0; j < F; j++) {
            const Py_ssize_t family = j / 3, column = j % 3;
            int up = 1, dn = 1, xq = 1, xa = 1;
            for (long s = 0; s < k; s++) {
                const Py_ssize_t at = i * R + family * 3 * k + 3 * s + column;
                up &= q[at] > x_row;
                dn &= q[at] < -x_row;
                xq &= fabs(q[at]) <= x_row;
                xa &= a[at] > 0.0;
            }
            codes[i * F + j] = up ? 1.0 : (dn ? -1.0 : (xq && xa ? 2.0 : 0.0));
        }
        for (Py_ssize_t c = 0; c < T; c++)
            tpos[i * T + c] = a[i * R + blocks + c] > 0.0 ? 1.0 : 0.0;
        vel[i] = (codes[i * F] == 2.0 && codes[i * F + 1] == 2.0 && codes[i * F + 2] == 2.0) ? 1.0 : 0.0;
    }
    release(buf, 5);
    Py_RETURN_NONE;
}

/* stage_assemble(fine, grid, m, p, q, r, lim, dq, ddq, v_max, null_scale, null_row, a, b, c, scale, limit,
   offset, curved_c, sdd, slope, curve): reachability.stage_rows's rows from the limit families
   p x + q sdd + r <= lim (p, q, r: families x (n m + 1) x 3 at the sub-samples fine; lim:
   families x 3), the velocity rows between sub-samples from Phi' and Phi'' (dq, ddq) and
   v_max = qd_max^2 shrunk, and the two rows x >= 0, written scaled into a, b, c, scale, limit,
   offset (n x rows) and curved_c (n x 3 m), with the same formulas in the same order of
   operations; and the rows' cached views: StageRows.sdd_coefficient (b - 2 offset a) and
   shift_basis (a X1 + q Y1, a X2 + q Y2 at each row's offset, shape_terms) into sdd, slope, curve. */
static PyObject *stage_assemble(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(22, "stage_assemble(fine, grid, m, p, q, r, lim, dq, ddq, v_max, null_scale, null_row, a, b, c, scale, limit, offset, curved_c, sdd, slope, curve)");
    const long m = PyLong_AsLong(args[2]);
    double null_scale, null_row;
    if (PyErr_Occurred() || read_float(args[10], &null_scale) || read_float(args[11], &null_row))
        return NULL;
    enum { NB = 19 };
    Buffer buf[NB];
    memset(buf, 0, sizeof buf);
    const char *names[NB] = {"fine", "grid", "p", "q", "r", "lim", "dq", "ddq", "v_max",
                             "a", "b", "c", "scale", "limit", "offset", "curved_c", "sdd", "slope", "curve"};
    PyObject *objs[NB] = {args[0], args[1], args[3], args[4], args[5], args[6], args[7], args[8], args[9],
                          args[12], args[13], args[14], args[15], args[16], args[17], args[18], args[19], args[20], args[21]};
    if (get_buffers(objs, NB, buf, names, 9))
        return NULL;
    const Py_ssize_t D8 = (Py_ssize_t)sizeof(double);
    const Py_ssize_t nf = buf[0].view.len / D8, n = buf[1].view.len / D8 - 1;
    const Py_ssize_t F = buf[5].view.len / D8 / 3;
    const Py_ssize_t k = m + 1, blocks = F * 3 * k, T = 3 * m, R = blocks + T + 2;
    int ok = n >= 1 && m >= 1 && nf == n * m + 1 && F >= 1 && buf[5].view.len == F * 3 * D8
             && buf[8].view.len == 3 * D8 && buf[6].view.len == nf * 3 * D8 && buf[7].view.len == nf * 3 * D8
             && buf[15].view.len == n * T * D8;
    for (int i = 2; i < 5; i++)
        ok = ok && buf[i].view.len == F * nf * 3 * D8;
    for (int i = 9; i < 19; i++)
        ok = ok && (i == 15 || buf[i].view.len == n * R * D8);
    if (!ok) {
        release(buf, NB);
        PyErr_SetString(PyExc_ValueError, "stage_assemble: the arrays' shapes do not fit");
        return NULL;
    }
    const double *fine = buf[0].view.buf, *grid = buf[1].view.buf, *P = buf[2].view.buf, *Q = buf[3].view.buf;
    const double *Rf = buf[4].view.buf, *L = buf[5].view.buf, *dq = buf[6].view.buf, *ddq = buf[7].view.buf;
    const double *vmax = buf[8].view.buf;
    double *A = buf[9].view.buf, *B = buf[10].view.buf, *C = buf[11].view.buf, *S = buf[12].view.buf;
    double *LIM = buf[13].view.buf, *OFF = buf[14].view.buf, *CC = buf[15].view.buf;
    double *SDD = buf[16].view.buf, *SLOPE = buf[17].view.buf, *CURVE = buf[18].view.buf;
    double th[3 * 64];
    double *curve_h = m <= 64 ? th : PyMem_Malloc(sizeof(double) * (size_t)T);
    if (curve_h == NULL) {
        release(buf, NB);
        return PyErr_NoMemory();
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        double *a = A + i * R, *b = B + i * R, *c = C + i * R, *lim = LIM + i * R, *off = OFF + i * R;
        for (Py_ssize_t f = 0; f < F; f++) /* (family, sample, column) */
            for (long j = 0; j < k; j++) {
                const Py_ssize_t fi = i * m + j;
                const double d = fine[fi] - grid[i];
                for (int col = 0; col < 3; col++) {
                    const Py_ssize_t at = f * 3 * k + 3 * j + col, src = (f * nf + fi) * 3 + col;
                    a[at] = P[src];
                    b[at] = 2.0 * d * P[src] + Q[src];
                    c[at] = L[f * 3 + col] - Rf[src];
                    lim[at] = L[f * 3 + col];
                    off[at] = d;
                }
            }
        for (long j = 0; j < m; j++) { /* the velocity rows between sub-samples j and j + 1 */
            const Py_ssize_t lo = i * m + j;
            const double s0 = fine[lo], s1 = fine[lo + 1];
            for (int col = 0; col < 3; col++) {
                const double q0 = dq[lo * 3 + col], q1 = dq[(lo + 1) * 3 + col];
                const double f0 = vmax[col] / (q0 * q0), f1 = vmax[col] / (q1 * q1);
                const double d0 = -2.0 * f0 * ddq[lo * 3 + col] / q0, d1 = -2.0 * f1 * ddq[(lo + 1) * 3 + col] / q1;
                const double s_star = (f1 - f0 + d0 * s0 - d1 * s1) / (d0 - d1);
                const double value = f0 + d0 * (s_star - s0);
                const int valid = isfinite(value) && isfinite(s_star) && d0 < d1 && s_star > s0 && s_star < s1
                                  && value > 0.5 * (f1 < f0 ? f1 : f0);
                const Py_ssize_t at = blocks + 3 * j + col;
                const double h = s1 - s0, t = (s_star - s0) / h;
                const double curve = (((2.0 * t - 3.0) * t * t + 1.0) * f0 + ((t - 2.0) * t + 1.0) * t * h * d0
                                      + (3.0 - 2.0 * t) * t * t * f1 + (t - 1.0) * t * t * h * d1);
                a[at] = valid ? 1.0 : 0.0;
                off[at] = valid ? s_star - grid[i] : 0.0;
                b[at] = 2.0 * off[at];
                c[at] = valid ? value : 1.0;
                lim[at] = valid ? value : 0.0;
                curve_h[3 * j + col] = valid ? (isfinite(curve) ? nan_max(curve, value) : value) : 1.0;
            }
        }
        const double two_d = 2.0 * (grid[i + 1] - grid[i]);
        a[R - 2] = -1.0, b[R - 2] = 0.0, c[R - 2] = 0.0, lim[R - 2] = 0.0, off[R - 2] = 0.0;
        a[R - 1] = -1.0, b[R - 1] = -two_d, c[R - 1] = 0.0, lim[R - 1] = 0.0, off[R - 1] = two_d / 2.0;
        double *sc = S + i * R;
        for (Py_ssize_t r = 0; r < R; r++) { /* scaled to |a| + |b| = 1; rows without (x, u) terms keep c */
            double s = fabs(a[r]) + fabs(b[r]);
            if (s <= null_scale || fabs(c[r]) * null_row >= s) {
                a[r] = 0.0, b[r] = 0.0, s = 1.0;
            }
            sc[r] = s;
            a[r] /= s, b[r] /= s, c[r] /= s;
        }
        for (Py_ssize_t t = 0; t < T; t++)
            CC[i * T + t] = curve_h[t] / sc[blocks + t];
        const double span = grid[i + 1] - grid[i];
        for (Py_ssize_t r = 0; r < R; r++) { /* sdd_coefficient and shift_basis, from the scaled rows */
            const double d = off[r], q = b[r] - 2.0 * d * a[r];
            double x1, y1, x2, y2;
            shape_terms(d, span, &x1, &y1, &x2, &y2);
            SDD[i * R + r] = q;
            SLOPE[i * R + r] = a[r] * x1 + q * y1;
            CURVE[i * R + r] = a[r] * x2 + q * y2;
        }
    }
    if (curve_h != th)
        PyMem_Free(curve_h);
    release(buf, NB);
    Py_RETURN_NONE;
}

/* dense_worst(data, rest, s, dq, ddq, dynamics, coulomb, viscous, qd_max, qdd_max, tau_max, tool_dp, tool_ddp,
   tool_speed_max, tool_acceleration_max, points, out):
   per interval of the dense check (points + 1 consecutive points s each, optimal._dense_points),
   the largest ratio of a joint limit to its bound (limit_ratios.joint_ratios's ratios: velocity
   |Phi' sd| / qd_max, acceleration |Phi'' sd^2 + Phi' sdd| / qdd_max (qdd_max None: not limited),
   torque |alpha sdd + beta sd^2 + gamma (+ F_c sgn(Phi') + beta_v Phi' sd)| / tau_max (tau_max
   None: not limited; dynamics the 3 x n x 3 doubles of alpha, beta, gamma; coulomb None: without
   friction)) and of the tool's speed |p' sd| / tool_speed_max and acceleration |p' sdd + p'' sd^2| /
   tool_acceleration_max (None: not limited; tool_dp, tool_ddp the path's p', p'' at the points, n x 3,
   None without tool limits) at its points and between them, each limit's ratio modelled through every three
   consecutive points by their quadratic (its vertex where it lies between the outer two and the
   quadratic is concave), into out (intervals); the profile evaluated as OptimalProfile.state does
   (s clamped to its range, the interval bisect_right's). NaN wins, as numpy's max. */
static PyObject *dense_worst(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(17, "dense_worst(data, rest, s, dq, ddq, dynamics, coulomb, viscous, qd_max, qdd_max, tau_max, tool_dp, "
                    "tool_ddp, tool_speed_max, tool_acceleration_max, points, out)");
    Profile pr;
    if (read_profile(args[0], args[1], &pr))
        return NULL;
    double qd_max[3], qdd_max[3], tau_max[3], fc[3] = {0.0, 0.0, 0.0}, bv[3] = {0.0, 0.0, 0.0};
    const int acc = args[9] != Py_None, trq = args[10] != Py_None, fric = args[6] != Py_None;
    if (read3(args[8], qd_max, "qd_max") || (acc && read3(args[9], qdd_max, "qdd_max"))
        || (trq && read3(args[10], tau_max, "tau_max")) || (fric && (read3(args[6], fc, "coulomb") || read3(args[7], bv, "viscous"))))
        return NULL;
    const int tv = args[13] != Py_None, ta = args[14] != Py_None, tool = tv || ta;
    double v_tool = 0.0, a_tool = 0.0;
    if ((tv && read_float(args[13], &v_tool)) || (ta && read_float(args[14], &a_tool)))
        return NULL;
    const long points = PyLong_AsLong(args[15]);
    if (points == -1 && PyErr_Occurred())
        return NULL;
    enum { NB = 7 };
    Buffer buf[NB];
    memset(buf, 0, sizeof buf);
    const char *names[NB] = {"s", "dq", "ddq", "dynamics", "tool_dp", "tool_ddp", "out"};
    PyObject *objs[NB] = {args[2], args[3], args[4], trq ? args[5] : args[3], tool ? args[11] : args[3],
                          tool ? args[12] : args[3], args[16]};
    if (get_buffers(objs, NB, buf, names, 6))
        return NULL;
    const Py_ssize_t D8 = (Py_ssize_t)sizeof(double), n = buf[0].view.len / D8, per = points + 1;
    const Py_ssize_t intervals = per > 0 ? n / per : 0;
    if (points < 2 || intervals * per != n || buf[6].view.len != intervals * D8 || buf[1].view.len != 3 * n * D8
        || buf[2].view.len != 3 * n * D8 || (trq && buf[3].view.len != 9 * n * D8) || buf[4].view.len != 3 * n * D8
        || buf[5].view.len != 3 * n * D8) {
        release(buf, NB);
        PyErr_SetString(PyExc_ValueError, "dense_worst: the arrays' shapes do not fit");
        return NULL;
    }
    const double *s = buf[0].view.buf, *dq = buf[1].view.buf, *ddq = buf[2].view.buf, *dyn = buf[3].view.buf;
    const double *tdp = buf[4].view.buf, *tddp = buf[5].view.buf;
    double *out = buf[6].view.buf;
    double *r = PyMem_Malloc(sizeof(double) * 11 * (size_t)per); /* per point, the (up to) eleven ratios */
    if (r == NULL) {
        release(buf, NB);
        return PyErr_NoMemory();
    }
    const int L = 3 * (1 + acc + trq) + tv + ta;
    const double lo = pr.g[0], hi = pr.g[pr.n];
    Py_ssize_t at = 0;
    Piece piece;
    piece.k = -1;
    for (Py_ssize_t iv = 0; iv < intervals; iv++) {
        for (Py_ssize_t p = 0; p < per; p++) {
            const Py_ssize_t i = iv * per + p;
            const double si = s[i] < lo ? lo : (s[i] > hi ? hi : s[i]);
            if (si < pr.g[at]) /* bisect_right's interval: searched afresh, or walked on along increasing s */
                at = interval_of(pr.g, pr.n, si);
            else
                while (at + 1 < pr.n && si >= pr.g[at + 1])
                    at++;
            double xs, sdd;
            if (at != piece.k) /* the interval's numbers, once */
                profile_piece(&pr, at, &piece);
            piece_state(&pr, &piece, si, &xs, &sdd);
            const double h = sqrt(xs), hh = h * h;
            double *ri = r + p * L;
            for (int j = 0; j < 3; j++) {
                const double d1 = dq[3 * i + j], qd = d1 * h;
                int col = 0;
                ri[col++ * 3 + j] = fabs(qd) / qd_max[j];
                if (acc)
                    ri[col++ * 3 + j] = fabs(ddq[3 * i + j] * hh + d1 * sdd) / qdd_max[j];
                if (trq) {
                    double tau = dyn[3 * i + j] * sdd + dyn[3 * (n + i) + j] * hh + dyn[3 * (2 * n + i) + j];
                    if (fric)
                        tau = tau + fc[j] * (double)((d1 > 0.0) - (d1 < 0.0)) + bv[j] * qd;
                    ri[col * 3 + j] = fabs(tau) / tau_max[j];
                }
            }
            int t = 3 * (1 + acc + trq); /* the tool's speed |p' sd| and acceleration |p' sdd + p'' sd^2| */
            const double *d1 = tdp + 3 * i, *d2 = tddp + 3 * i;
            if (tv)
                ri[t++] = sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]) * h / v_tool;
            if (ta) {
                const double e0 = d1[0] * sdd + d2[0] * hh, e1 = d1[1] * sdd + d2[1] * hh, e2 = d1[2] * sdd + d2[2] * hh;
                ri[t] = sqrt(e0 * e0 + e1 * e1 + e2 * e2) / a_tool;
            }
        }
        double worst = -INFINITY;
        for (Py_ssize_t p = 0; p < per * L; p++)
            worst = nan_max(worst, r[p]);
        if (!isnan(worst))
            for (int l = 0; l < L; l++)
                for (Py_ssize_t p = 1; p + 1 < per; p++) { /* the quadratic through points p - 1, p, p + 1 */
                    const double g0 = r[(p - 1) * L + l], g1 = r[p * L + l], g2 = r[(p + 1) * L + l];
                    const double curv = g0 - 2.0 * g1 + g2, d = g2 - g0;
                    /* with its vertex within one spacing of p, |d| < 2 |curv|: the peak is below g1 + |d| / 4
                       (a triple that cannot raise the worst is skipped) */
                    if (curv < 0.0 && g1 + 0.25 * fabs(d) > worst && fabs((g0 - g2) / (2.0 * curv)) < 1.0)
                        worst = nan_max(worst, g1 - d * d / (8.0 * curv));
                }
        out[iv] = worst;
    }
    PyMem_Free(r);
    release(buf, NB);
    Py_RETURN_NONE;
}

/* profile_slack(a, b, c, curved_c, blocks, slope, curve, x, w, v, grid, offsets, slack, xs): every row's
   slack at the profile (x, w, v) (switches._view): c, with the velocity rows between sub-samples
   taking curved_c on an interval whose sdd is shaped (StageRows.shaped_c; curved_c None: never),
   less a x_i + b u_i + w_i slope + v_i curve (with_slopes's shift; v None: zero), into slack
   (n x rows); and x(s) at the sub-samples offsets (n x samples, s - s_i) into xs
   (switches._sample_state, shape_terms's formulas). The same operations in the same order. */
static PyObject *profile_slack(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(14, "profile_slack(a, b, c, curved_c, blocks, slope, curve, x, w, v, grid, offsets, slack, xs)");
    const long blocks = PyLong_AsLong(args[4]);
    if (blocks == -1 && PyErr_Occurred())
        return NULL;
    const int curved = args[3] != Py_None, has_v = args[9] != Py_None;
    enum { NB = 13 };
    Buffer buf[NB];
    memset(buf, 0, sizeof buf);
    const char *names[NB] = {"a", "b", "c", "curved_c", "slope", "curve", "x", "w", "v", "grid", "offsets", "slack", "xs"};
    PyObject *objs[NB] = {args[0], args[1], args[2], curved ? args[3] : args[2], args[5], args[6], args[7], args[8],
                          has_v ? args[9] : args[8], args[10], args[11], args[12], args[13]};
    if (get_buffers(objs, NB, buf, names, 11))
        return NULL;
    const Py_ssize_t D8 = (Py_ssize_t)sizeof(double), n = buf[9].view.len / D8 - 1;
    const Py_ssize_t R = n > 0 ? buf[0].view.len / D8 / n : 0, T = curved && n > 0 ? buf[3].view.len / D8 / n : 0;
    const Py_ssize_t k = n > 0 ? buf[10].view.len / D8 / n : 0;
    int ok = n >= 1 && R * n * D8 == buf[0].view.len && blocks >= 0 && blocks + T <= R && k >= 1
             && k * n * D8 == buf[10].view.len && buf[12].view.len == buf[10].view.len && buf[6].view.len == (n + 1) * D8
             && buf[7].view.len == n * D8 && buf[8].view.len == n * D8 && (!curved || T * n * D8 == buf[3].view.len);
    for (int i = 1; i < 6; i++)
        ok = ok && (i == 3 || buf[i].view.len == buf[0].view.len);
    ok = ok && buf[11].view.len == buf[0].view.len;
    if (!ok) {
        release(buf, NB);
        PyErr_SetString(PyExc_ValueError, "profile_slack: the arrays' shapes do not fit");
        return NULL;
    }
    const double *a = buf[0].view.buf, *b = buf[1].view.buf, *c = buf[2].view.buf, *cc = buf[3].view.buf;
    const double *slope = buf[4].view.buf, *curve = buf[5].view.buf, *x = buf[6].view.buf, *w = buf[7].view.buf;
    const double *v = buf[8].view.buf, *grid = buf[9].view.buf, *off = buf[10].view.buf;
    double *slack = buf[11].view.buf, *xs = buf[12].view.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double span = grid[i + 1] - grid[i];
        const double u = (x[i + 1] - x[i]) / (2.0 * span), wi = w[i], vi = has_v ? v[i] : 0.0;
        const int shaped = curved && (wi != 0.0 || vi != 0.0);
        for (Py_ssize_t r = 0; r < R; r++) {
            const Py_ssize_t at = i * R + r;
            double lhs = a[at] * x[i] + b[at] * u + wi * slope[at];
            if (has_v)
                lhs = lhs + vi * curve[at];
            const double rhs = (shaped && r >= blocks && r < blocks + T) ? cc[i * T + r - blocks] : c[at];
            slack[at] = rhs - lhs;
        }
        for (Py_ssize_t j = 0; j < k; j++) {
            const double d = off[i * k + j];
            double x1, y1, x2, y2;
            shape_terms(d, span, &x1, &y1, &x2, &y2);
            double value = x[i] + 2.0 * u * d + wi * x1;
            if (has_v)
                value = value + vi * x2;
            xs[i * k + j] = value;
        }
    }
    release(buf, NB);
    Py_RETURN_NONE;
}

/* shifted_c(c, curved_c, blocks, slope, curve, w, v, out): reachability.with_slopes's right-hand
   sides, StageRows.shaped_c (the velocity rows between sub-samples take curved_c on an interval
   whose sdd is shaped; curved_c None: never) less w_i slope + v_i curve (v None: zero), into out. */
static PyObject *shifted_c(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(8, "shifted_c(c, curved_c, blocks, slope, curve, w, v, out)");
    const long blocks = PyLong_AsLong(args[2]);
    if (blocks == -1 && PyErr_Occurred())
        return NULL;
    const int curved = args[1] != Py_None, has_v = args[6] != Py_None;
    enum { NB = 7 };
    Buffer buf[NB];
    memset(buf, 0, sizeof buf);
    const char *names[NB] = {"c", "curved_c", "slope", "curve", "w", "v", "out"};
    PyObject *objs[NB] = {args[0], curved ? args[1] : args[0], args[3], args[4], args[5], has_v ? args[6] : args[5], args[7]};
    if (get_buffers(objs, NB, buf, names, 6))
        return NULL;
    const Py_ssize_t D8 = (Py_ssize_t)sizeof(double), n = buf[4].view.len / D8;
    const Py_ssize_t R = n > 0 ? buf[0].view.len / D8 / n : 0, T = curved && n > 0 ? buf[1].view.len / D8 / n : 0;
    if (n < 1 || R * n * D8 != buf[0].view.len || buf[2].view.len != buf[0].view.len || buf[3].view.len != buf[0].view.len
        || buf[6].view.len != buf[0].view.len || buf[5].view.len != n * D8 || blocks < 0 || blocks + T > R
        || (curved && T * n * D8 != buf[1].view.len)) {
        release(buf, NB);
        PyErr_SetString(PyExc_ValueError, "shifted_c: the arrays' shapes do not fit");
        return NULL;
    }
    const double *c = buf[0].view.buf, *cc = buf[1].view.buf, *slope = buf[2].view.buf, *curve = buf[3].view.buf;
    const double *w = buf[4].view.buf, *v = buf[5].view.buf;
    double *out = buf[6].view.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        const double wi = w[i], vi = has_v ? v[i] : 0.0;
        const int shaped = curved && (wi != 0.0 || vi != 0.0);
        for (Py_ssize_t r = 0; r < R; r++) {
            const Py_ssize_t at = i * R + r;
            double shift = wi * slope[at];
            if (has_v)
                shift = shift + vi * curve[at];
            out[at] = ((shaped && r >= blocks && r < blocks + T) ? cc[i * T + r - blocks] : c[at]) - shift;
        }
    }
    release(buf, NB);
    Py_RETURN_NONE;
}

/* One limit's bound at interval i's sub-sample s (switches._row_bound): on x where kind is 0
   (c / a), else on sdd with x = xv ((c - a x) / q). */
static double row_bound_at(const double *a, const double *q, const double *c, Py_ssize_t R, long k, Py_ssize_t i,
                           long limit, double kind, long s, double xv)
{
    const Py_ssize_t at = i * R + (limit / 3) * 3 * k + 3 * s + limit % 3;
    return kind == 0.0 ? c[at] / a[at] : (c[at] - a[at] * xv) / q[at];
}

/* Interval i's polynomial x(s) continued to s (switches._continued_x, shape_terms's X1, X2). */
static double continued_x(const double *x, const double *w, const double *v, const double *grid, Py_ssize_t i, double s)
{
    const double span = grid[i + 1] - grid[i], u = (x[i + 1] - x[i]) / (2.0 * span), d = s - grid[i];
    double x1, y1, x2, y2;
    shape_terms(d, span, &x1, &y1, &x2, &y2);
    return x[i] + 2.0 * u * d + w[i] * x1 + (v == NULL ? 0.0 : v[i] * x2);
}

/* switches._quadratic_roots: the real roots of the quadratic through (z_m, g_m), m = 0, 1, 2. */
static int quadratic_roots(const double *z, const double *g, double *roots)
{
    const double f01 = (g[1] - g[0]) / (z[1] - z[0]), f12 = (g[2] - g[1]) / (z[2] - z[1]);
    const double a = (f12 - f01) / (z[2] - z[0]);
    const double b = f01 - a * (z[0] + z[1]);
    const double c = g[0] - f01 * z[0] + a * z[0] * z[1];
    if (a == 0.0) {
        if (b == 0.0)
            return 0;
        roots[0] = -c / b;
        return 1;
    }
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0)
        return 0;
    const double qq = -0.5 * (b + copysign(sqrt(disc), b));
    roots[0] = qq / a;
    if (qq == 0.0)
        return 1;
    roots[1] = c / qq;
    return 2;
}

/* switch_points(a, q, c, samples, limit, kind, x, w, v, grid, offsets) -> list of float:
   switches.switch_points after its view, the same rules and formulas: where the binding limit
   (limit, kind per interval, limit < 0 where none binds) changes between consecutive bound
   intervals (at most one unbound between), the sign change of the gap between the two arcs over
   their sub-samples, refined by the quadratic through three samples around it. a, q, c: the
   rows' x and sdd coefficients and right sides (n x rows, block columns first); x, w, v (None:
   zero) the profile; offsets (n x samples) s - s_i of the sub-samples. */
static PyObject *switch_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    EXPECT_ARGS(11, "switch_points(a, q, c, samples, limit, kind, x, w, v, grid, offsets)");
    const long k = PyLong_AsLong(args[3]);
    if (k == -1 && PyErr_Occurred())
        return NULL;
    const int has_v = args[8] != Py_None;
    enum { NB = 10 };
    Buffer buf[NB];
    memset(buf, 0, sizeof buf);
    const char *names[NB] = {"a", "q", "c", "limit", "kind", "x", "w", "v", "grid", "offsets"};
    PyObject *objs[NB] = {args[0], args[1], args[2], args[4], args[5], args[6], args[7], has_v ? args[8] : args[7],
                          args[9], args[10]};
    if (get_buffers(objs, NB, buf, names, NB))
        return NULL;
    const Py_ssize_t D8 = (Py_ssize_t)sizeof(double), n = buf[8].view.len / D8 - 1;
    const Py_ssize_t R = n > 0 ? buf[0].view.len / D8 / n : 0;
    if (n < 1 || k < 3 || k > 64 || R * n * D8 != buf[0].view.len || buf[1].view.len != buf[0].view.len
        || buf[2].view.len != buf[0].view.len || buf[3].view.len != n * D8 || buf[4].view.len != n * D8
        || buf[5].view.len != (n + 1) * D8 || buf[6].view.len != n * D8 || buf[7].view.len != n * D8
        || buf[9].view.len != n * k * D8) {
        release(buf, NB);
        PyErr_SetString(PyExc_ValueError, "switch_points: the arrays' shapes do not fit");
        return NULL;
    }
    const double *a = buf[0].view.buf, *q = buf[1].view.buf, *c = buf[2].view.buf, *lim = buf[3].view.buf;
    const double *kind = buf[4].view.buf, *x = buf[5].view.buf, *w = buf[6].view.buf;
    const double *v = has_v ? buf[7].view.buf : NULL, *grid = buf[8].view.buf, *off = buf[9].view.buf;
    PyObject *out = PyList_New(0);
    if (out == NULL) {
        release(buf, NB);
        return NULL;
    }
    double pts[3 * 64], gap[3 * 64], xe[3 * 64];
    Py_ssize_t prev = -1;
    for (Py_ssize_t j = 0; j < n; j++) {
        if (lim[j] < 0.0)
            continue;
        const Py_ssize_t i = prev;
        prev = j;
        if (i < 0 || j - i > 2 || lim[i] == lim[j])
            continue; /* (one unbound interval between is the switch's own: its sdd fits neither arc) */
        const double ka = kind[i], kb = kind[j];
        Py_ssize_t m = 0; /* the samples of intervals i..j, shared ends once */
        for (Py_ssize_t t = i; t <= j; t++)
            for (long s = t == i ? 0 : 1; s < k; s++)
                pts[m++] = grid[t] + off[t * k + s];
        const Py_ssize_t left = (i >= 1 && lim[i - 1] == lim[i]) ? i - 1 : i;
        const Py_ssize_t right = (j + 1 <= n - 1 && lim[j + 1] == lim[j]) ? j + 1 : j;
        /* Each arc: 0 its x continued (from `from`), 1 a bound (limit, kind) with x = xe, 2 a bound on x. */
        int kind_a, kind_b;
        Py_ssize_t from_a = 0, from_b = 0;
        if (ka == kb && ka != 0.0) {
            kind_a = kind_b = 1;
            const Py_ssize_t from = ka > 0.0 ? left : right;
            for (Py_ssize_t p = 0; p < m; p++)
                xe[p] = continued_x(x, w, v, grid, from, pts[p]);
        } else if (ka > 0.0 && kb < 0.0) {
            kind_a = kind_b = 0, from_a = left, from_b = right;
        } else if (ka > 0.0 && kb == 0.0) {
            kind_a = 2, kind_b = 0, from_b = left; /* the velocity limit's f less the arc's x */
        } else if (ka == 0.0 && kb < 0.0) {
            kind_a = 2, kind_b = 0, from_b = right;
        } else if (ka == 0.0 && kb == 0.0) {
            kind_a = kind_b = 2;
        } else {
            continue;
        }
        /* the limit of each side: ka > 0, kb == 0 takes the velocity limit of j; ka == 0, kb < 0 that of i */
        const double limit_a = (ka > 0.0 && kb == 0.0) ? lim[j] : lim[i], limit_b = lim[j];
        int finite = 1;
        for (Py_ssize_t p = 0; p < m; p++) {
            /* the interval holding sample p (a shared end belongs to the earlier one) and its sample index */
            const Py_ssize_t r = p == 0 ? 0 : (p - 1) / (k - 1), t = i + r;
            const long s = (long)(p - r * (k - 1));
            double side[2];
            for (int h = 0; h < 2; h++) {
                const int kk = h == 0 ? kind_a : kind_b;
                const double limit = h == 0 ? limit_a : limit_b;
                if (kk == 0)
                    side[h] = continued_x(x, w, v, grid, h == 0 ? from_a : from_b, pts[p]);
                else if (kk == 1)
                    side[h] = row_bound_at(a, q, c, R, k, t, (long)limit, h == 0 ? ka : kb, s, xe[p]);
                else
                    side[h] = row_bound_at(a, q, c, R, k, t, (long)limit, 0.0, s, 0.0);
            }
            gap[p] = side[0] - side[1];
            finite &= isfinite(gap[p]) != 0;
        }
        if (!finite)
            continue;
        Py_ssize_t at = -1, changes = 0;
        for (Py_ssize_t p = 0; p + 1 < m; p++) {
            const double s0 = (gap[p] > 0.0) - (gap[p] < 0.0), s1 = (gap[p + 1] > 0.0) - (gap[p + 1] < 0.0);
            if (s0 * s1 < 0.0)
                at = p, changes++;
        }
        if (changes != 1)
            continue;
        const double root = pts[at] + (pts[at + 1] - pts[at]) * gap[at] / (gap[at] - gap[at + 1]);
        Py_ssize_t lo = at - 1 < 0 ? 0 : at - 1;
        if (lo > m - 3)
            lo = m - 3;
        double z[3], roots[2];
        for (int e = 0; e < 3; e++)
            z[e] = pts[lo + e] - root;
        const int count = quadratic_roots(z, gap + lo, roots);
        int inside = 0;
        double found = root;
        for (int e = 0; e < count; e++) {
            const double rr = roots[e] + root;
            if (pts[at] <= rr && rr <= pts[at + 1])
                inside++, found = rr;
        }
        PyObject *value = PyFloat_FromDouble(inside == 1 ? found : root);
        if (value == NULL || PyList_Append(out, value) < 0) {
            Py_XDECREF(value);
            Py_DECREF(out);
            release(buf, NB);
            return NULL;
        }
        Py_DECREF(value);
    }
    release(buf, NB);
    return out;
}

static PyMethodDef methods[] = {
    {"backward", (PyCFunction)(void (*)(void))backward, METH_FASTCALL,
     "backward(a, b, c, two_d, lo_end, hi_end, tolerances, lo, hi) -> -1 or the stage whose set is empty."},
    {"forward", (PyCFunction)(void (*)(void))forward, METH_FASTCALL,
     "forward(a, b, c, two_d, lo, hi, x0, eps, x): the greedy forward pass, into x."},
    {"binding_limits", (PyCFunction)(void (*)(void))binding_limits, METH_FASTCALL,
     "binding_limits(slack, codes, tangent_positive, velocity_only, samples, active) -> (limit, kind) per interval."},
    {"envelopes", (PyCFunction)(void (*)(void))envelopes, METH_FASTCALL,
     "envelopes(a, q, c, xs, codes, limit, kind, env): the binding limits' envelope at the samples, into env."},
    {"fit3", (PyCFunction)(void (*)(void))fit3, METH_FASTCALL,
     "fit3(design, values, out): least-squares coefficients of stacked three-column problems, into out."},
    {"shapes_fit", (PyCFunction)(void (*)(void))shapes_fit, METH_FASTCALL,
     "shapes_fit(a, q, c, blocks, samples, xs, codes, limit, kind, x, offsets, grid, out_w, out_v): the slope and "
     "curvature of sdd along the binding limits' envelope, into out_w (the fallback on entry) and out_v."},
    {"path_dynamics", (PyCFunction)(void (*)(void))path_dynamics, METH_FASTCALL,
     "path_dynamics(k, q, dq, ddq, out): alpha, beta, gamma of the torques along a path, into out."},
    {"overshoot", (PyCFunction)(void (*)(void))overshoot, METH_FASTCALL,
     "overshoot(a, b, c, scale, x, grid, samples, blocks, out): the limits' rise between sub-samples, into out."},
    {"dense_worst", (PyCFunction)(void (*)(void))dense_worst, METH_FASTCALL,
     "dense_worst(data, rest, s, dq, ddq, dynamics, coulomb, viscous, qd_max, qdd_max, tau_max, tool_dp, tool_ddp, "
     "tool_speed_max, tool_acceleration_max, points, out): per interval, the largest joint or tool limit ratio at "
     "the points and between them, into out."},
    {"profile_slack", (PyCFunction)(void (*)(void))profile_slack, METH_FASTCALL,
     "profile_slack(a, b, c, curved_c, blocks, slope, curve, x, w, v, grid, offsets, slack, xs): the rows' slack "
     "and x at the sub-samples of a shaped profile, into slack and xs."},
    {"shifted_c", (PyCFunction)(void (*)(void))shifted_c, METH_FASTCALL,
     "shifted_c(c, curved_c, blocks, slope, curve, w, v, out): the right-hand sides of shaped rows, into out."},
    {"switch_points", (PyCFunction)(void (*)(void))switch_points, METH_FASTCALL,
     "switch_points(a, q, c, samples, limit, kind, x, w, v, grid, offsets) -> list of the binding limits' switches."},
    {"stage_assemble", (PyCFunction)(void (*)(void))stage_assemble, METH_FASTCALL,
     "stage_assemble(fine, grid, m, p, q, r, lim, dq, ddq, v_max, null_scale, null_row, a, b, c, scale, limit, offset, "
     "curved_c, sdd, slope, curve): the stage rows and their sdd coefficients and shift basis, into the arrays."},
    {"excess", (PyCFunction)(void (*)(void))excess, METH_FASTCALL,
     "excess(a, b, c, scale, limit, x, grid, samples, blocks, margin, out) -> whether a limit exceeds; the rows' "
     "tightening into out."},
    {"row_codes", (PyCFunction)(void (*)(void))row_codes, METH_FASTCALL,
     "row_codes(q, a, blocks, samples, x_row, codes, tangent_positive, velocity_only): the rows' kinds, into the arrays."},
    {"rk4", (PyCFunction)(void (*)(void))rk4, METH_FASTCALL,
     "rk4(k, q, qd, drive, beta, free, h) -> (q_new, v_new): one Runge-Kutta step in a friction mode."},
    {"events", (PyCFunction)(void (*)(void))events, METH_FASTCALL,
     "events(k, q, qd, tau, modes, fc, beta, quiet, lo, hi) -> list of 6: plant.event_functions with no joint at a stop."},
    {"locate_event", (PyCFunction)(void (*)(void))locate_event, METH_FASTCALL,
     "locate_event(k, q, qd, tau, modes, fc, beta, hh, g_end, quiet, lo, hi) -> (theta, q, qd, hit): plant._locate_event "
     "with no joint at a stop."},
    {"free_step", (PyCFunction)(void (*)(void))free_step, METH_FASTCALL,
     "free_step(k, q, qd, tau, modes, fc, beta, dt, substeps, lo, hi) -> (q, qd) or None: a plant step with no event."},
    {"rk4_events", (PyCFunction)(void (*)(void))rk4_events, METH_FASTCALL,
     "rk4_events(k, q, qd, tau, modes, fc, beta, h, lo, hi) -> (q_new, v_new, g_min): rk4 with every joint moving, and its least event function."},
    {"mass_matrix_and_bias", (PyCFunction)(void (*)(void))mass_matrix_and_bias, METH_FASTCALL,
     "mass_matrix_and_bias(k, q, qd) -> (M, bias) (kg m^2, N m)."},
    {"torque", (PyCFunction)(void (*)(void))torque, METH_FASTCALL,
     "torque(k, q, qd, w, a) -> M(q) a + C(q, qd) w + G(q) (N m)."},
    {"opt_advance", (PyCFunction)(void (*)(void))opt_advance, METH_FASTCALL,
     "opt_advance(data, rest, s, dt, floor, curved_step, rest_step, nodes, weights) -> s after dt, or None."},
    {"opt_period", (PyCFunction)(void (*)(void))opt_period, METH_FASTCALL,
     "opt_period(data, rest, nodes, weights) -> the profile's traversal time (s)."},
    {"opt_state", (PyCFunction)(void (*)(void))opt_state, METH_FASTCALL,
     "opt_state(data, rest, k, s) -> (x, sdd): a time-optimal profile on interval k."},
    {"opt_curved_step", (PyCFunction)(void (*)(void))opt_curved_step, METH_FASTCALL,
     "opt_curved_step(data, rest, k, s, dt, longest) -> s after dt of ds/dt = sqrt(x(s))."},
    {"opt_rest_step", (PyCFunction)(void (*)(void))opt_rest_step, METH_FASTCALL,
     "opt_rest_step(data, rest, k, s, dt, longest) -> s after dt of s'' = sdd(s), or None at the end."},
    {"opt_curved_time", (PyCFunction)(void (*)(void))opt_curved_time, METH_FASTCALL,
     "opt_curved_time(data, rest, k, s, nodes, weights) -> time to the end of interval k."},
    {"joint_points", (PyCFunction)(void (*)(void))joint_points, METH_FASTCALL,
     "joint_points(a1, a2, a3, d1, up, p, dp, ddp, out) -> True, or False where a point is unreachable or singular."},
    {"joint_point", (PyCFunction)(void (*)(void))joint_point, METH_FASTCALL,
     "joint_point(a1, a2, a3, d1, up, p, dp, ddp) -> (q, dq, ddq) or None: ik and path_rates at one point."},
    {"piece_evaluate", (PyCFunction)(void (*)(void))piece_evaluate, METH_FASTCALL,
     "piece_evaluate(knots, coef, s) -> (h, dh): a cubic piecewise polynomial and its derivative."},
    {"piece_advance", (PyCFunction)(void (*)(void))piece_advance, METH_FASTCALL,
     "piece_advance(knots, coef, s, dt, floor) -> s after dt on sd = max(h(s), floor)."},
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
