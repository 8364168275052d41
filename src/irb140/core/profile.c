/* Velocity profiles: evaluation, time law, period (profile.h). */

#include "profile.h"

const double IRB_GAUSS_T[12] = {0.009219682876640378, 0.0479413718147626, 0.11504866290284765, 0.20634102285669126,
                                0.31608425050090994, 0.43738329574426554, 0.5626167042557344, 0.6839157494990901,
                                0.7936589771433087, 0.8849513370971523, 0.9520586281852375, 0.9907803171233596};
const double IRB_GAUSS_W[12] = {0.023587668193255706, 0.05346966299765953, 0.08003916427167321, 0.10158371336153287,
                                0.1167462682691773, 0.12457352290670134, 0.12457352290670134, 0.1167462682691773,
                                0.10158371336153287, 0.08003916427167321, 0.05346966299765953, 0.023587668193255706};

/* ---- packing ------------------------------------------------------------------------------- */

size_t irb_spline_pack(int n, const double *knots, const double *coef, double *out)
{
    const size_t size = 2 + (size_t)(n + 1) + 4 * (size_t)n;
    if (out) {
        out[0] = IRB_PROFILE_SPLINE;
        out[1] = n;
        for (int i = 0; i <= n; i++)
            out[2 + i] = knots[i];
        for (int i = 0; i < 4 * n; i++)
            out[3 + n + i] = coef[i];
    }
    return size;
}

size_t irb_optimal_pack(int n, const double *g, const double *x, const double *w, const double *v, int rest,
                        double *out)
{
    const size_t size = 4 + 2 * (size_t)(n + 1) + 3 * (size_t)n;
    if (out) {
        double *og = out + 4, *ox = og + n + 1, *ou = ox + n + 1, *ow = ou + n, *ov = ow + n;
        int curved = 0;
        for (int i = 0; i <= n; i++) {
            og[i] = g[i];
            ox[i] = x[i] > 0.0 ? x[i] : 0.0;
        }
        for (int i = 0; i < n; i++) {
            ou[i] = (ox[i + 1] - ox[i]) / (2.0 * (og[i + 1] - og[i]));
            ow[i] = w ? w[i] : 0.0;
            ov[i] = v ? v[i] : 0.0;
            curved |= ov[i] != 0.0;
        }
        out[0] = IRB_PROFILE_OPTIMAL;
        out[1] = n;
        out[2] = rest;
        out[3] = curved;
    }
    return size;
}

int irb_profile_unpack(const double *in, size_t len, irb_profile *pr, size_t *used)
{
    if (len < 2)
        return IRB_BAD_ARGUMENT;
    const int kind = (int)in[0];
    const double n_value = in[1];
    if (!(n_value >= 1.0 && n_value < 1e8))
        return IRB_BAD_ARGUMENT;
    const int n = (int)n_value;
    pr->kind = kind;
    pr->n = n;
    pr->knots = pr->coef = pr->g = pr->x = pr->u = pr->w = pr->v = NULL;
    pr->rest = pr->curved = 0;
    if (kind == IRB_PROFILE_SPLINE) {
        const size_t size = irb_spline_pack(n, NULL, NULL, NULL);
        if (len < size)
            return IRB_BAD_ARGUMENT;
        pr->knots = in + 2;
        pr->coef = in + 3 + n;
        *used = size;
    } else if (kind == IRB_PROFILE_OPTIMAL) {
        const size_t size = irb_optimal_pack(n, NULL, NULL, NULL, NULL, 0, NULL);
        if (len < size)
            return IRB_BAD_ARGUMENT;
        pr->rest = (int)in[2];
        pr->curved = in[3] != 0.0;
        pr->g = in + 4;
        pr->x = pr->g + n + 1;
        pr->u = pr->x + n + 1;
        pr->w = pr->u + n;
        pr->v = pr->w + n;
        if ((pr->rest & 1 && pr->x[0] != 0.0) || (pr->rest & 2 && pr->x[n] != 0.0) || (pr->rest == 3 && n < 2))
            return IRB_BAD_ARGUMENT;
        *used = size;
    } else {
        return IRB_BAD_ARGUMENT;
    }
    return IRB_OK;
}

/* The interval of s among n + 1 increasing points x: bisect_right(x, s) - 1, clamped to [0, n - 1]. */
static int interval_of(const double *x, int n, double s)
{
    int lo = 0, hi = n + 1;
    while (lo < hi) {
        const int mid = (lo + hi) / 2;
        if (s < x[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    const int k = lo - 1;
    return k < 0 ? 0 : (k > n - 1 ? n - 1 : k);
}

static const double *points_of(const irb_profile *pr)
{
    return pr->kind == IRB_PROFILE_SPLINE ? pr->knots : pr->g;
}

double irb_profile_start(const irb_profile *pr)
{
    return points_of(pr)[0];
}

double irb_profile_end(const irb_profile *pr)
{
    return points_of(pr)[pr->n];
}

static double clamp(double s, double lo, double hi)
{
    s = lo > s ? lo : s;
    return hi < s ? hi : s;
}

/* ---- splines ------------------------------------------------------------------------------- */

/* h and h' on piece k at s (Horner). */
static void spline_piece(const irb_profile *pr, int k, double s, double *h, double *dh)
{
    const double *c = pr->coef + 4 * k, t = s - pr->knots[k];
    *h = ((c[0] * t + c[1]) * t + c[2]) * t + c[3];
    if (dh)
        *dh = (3.0 * c[0] * t + 2.0 * c[1]) * t + c[2];
}

static void spline_evaluate(const irb_profile *pr, double s, double *h, double *dh)
{
    s = clamp(s, pr->knots[0], pr->knots[pr->n]);
    spline_piece(pr, interval_of(pr->knots, pr->n, s), s, h, dh);
}

static double spline_rate(const irb_profile *pr, double s, double floor)
{
    double h;
    spline_evaluate(pr, s, &h, NULL);
    return h > floor ? h : floor;
}

static double spline_advance(const irb_profile *pr, double s, double dt, double floor)
{
    const double end = pr->knots[pr->n];
    const double k1 = spline_rate(pr, s, floor);
    const double k2 = spline_rate(pr, s + 0.5 * dt * k1, floor);
    const double k3 = spline_rate(pr, s + 0.5 * dt * k2, floor);
    const double k4 = spline_rate(pr, s + dt * k3, floor);
    const double next = s + dt * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    return end < next ? end : next;
}

/* Gauss-Kronrod 7-15 (QUADPACK's qk15): the Kronrod nodes on [-1, 1] (the odd ones Gauss's),
   their weights, and the Gauss weights of nodes 1, 3, 5, 7. */
static const double XGK[8] = {0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                              0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                              0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                              0.207784955007898467600689403773245, 0.0};
static const double WGK[8] = {0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                              0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                              0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                              0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
static const double WG[4] = {0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                             0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

/* The Kronrod estimate of integral dx / h over [a, b] on spline piece k, and its error estimate
   (the difference from Gauss's). */
static double kronrod(const irb_profile *pr, int k, double a, double b, double *error)
{
    const double centre = 0.5 * (a + b), half = 0.5 * (b - a);
    double h, gauss = 0.0, sum;
    spline_piece(pr, k, centre, &h, NULL);
    sum = WGK[7] / h;
    gauss = WG[3] / h;
    for (int j = 0; j < 7; j++) {
        double h1, h2;
        spline_piece(pr, k, centre - half * XGK[j], &h1, NULL);
        spline_piece(pr, k, centre + half * XGK[j], &h2, NULL);
        const double pair = 1.0 / h1 + 1.0 / h2;
        sum += WGK[j] * pair;
        if (j % 2 == 1)
            gauss += WG[j / 2] * pair;
    }
    *error = fabs((sum - gauss) * half);
    return sum * half;
}

/* integral dx / h over [a, b] on piece k, bisected where the estimate's error exceeds the
   relative tolerance (at most 200 subintervals, as scipy's quad by default: the worst are
   split first). */
static double spline_piece_time(const irb_profile *pr, int k, double a, double b)
{
    enum { LIMIT = 200 };
    double lo[LIMIT], hi[LIMIT], value[LIMIT], error[LIMIT];
    int count = 1;
    lo[0] = a, hi[0] = b;
    value[0] = kronrod(pr, k, a, b, &error[0]);
    for (;;) {
        double total = 0.0, total_error = 0.0;
        int worst = 0;
        for (int i = 0; i < count; i++) {
            total += value[i];
            total_error += error[i];
            if (error[i] > error[worst])
                worst = i;
        }
        if (total_error <= 1e-12 * fabs(total) || count >= LIMIT || !isfinite(total))
            return total;
        const double mid = 0.5 * (lo[worst] + hi[worst]);
        lo[count] = mid, hi[count] = hi[worst];
        value[count] = kronrod(pr, k, mid, hi[worst], &error[count]);
        hi[worst] = mid;
        value[worst] = kronrod(pr, k, lo[worst], mid, &error[worst]);
        count++;
    }
}

static double spline_period(const irb_profile *pr, double lo, double hi)
{
    const double *x = pr->knots;
    double total = 0.0, a = lo;
    for (int i = 0; i <= pr->n; i++) {
        double b;
        if (i < pr->n && x[i] > lo && x[i] < hi)
            b = x[i];
        else if (i == pr->n)
            b = hi;
        else
            continue;
        if (b > a)
            total += spline_piece_time(pr, interval_of(x, pr->n, 0.5 * (a + b)), a, b);
        a = b;
    }
    return total;
}

/* ---- optimal profiles ------------------------------------------------------------------------ */

static int is_rest(const irb_profile *pr, int k)
{
    return (k == 0 && (pr->rest & 1)) || (k == pr->n - 1 && (pr->rest & 2));
}

/* A rest interval's x at its far end, its length and a = 2 x / (3 D), the magnitude of sdd there. */
static void rest_top(const irb_profile *pr, int k, double *top, double *span, double *a)
{
    *top = k == 0 ? pr->x[1] : pr->x[pr->n - 1];
    *span = pr->g[k + 1] - pr->g[k];
    *a = 2.0 * *top / (3.0 * *span);
}

/* (x(s), sdd(s)) on interval k. */
static void optimal_state(const irb_profile *pr, int k, double s, double *xs, double *sdd)
{
    const double *g = pr->g, span = g[k + 1] - g[k];
    if (is_rest(pr, k)) {
        const int first = k == 0;
        double top, d_, a;
        rest_top(pr, k, &top, &d_, &a);
        const double theta = clamp((first ? (s - g[0]) : (g[pr->n] - s)) / span, 0.0, 1.0);
        const double cube = cbrt(theta);
        const double xr = top * theta * cube;
        *xs = 0.0 > xr ? 0.0 : xr;
        *sdd = (first ? a : -a) * cube;
        return;
    }
    const double d = s - g[k], u = pr->u[k], w = pr->w[k], c = pr->v[k];
    const double t = d - 0.5 * span;
    double xv;
    if (c == 0.0) {
        xv = pr->x[k] + 2.0 * u * d + w * (d * d - span * d);
        *sdd = u + w * t;
    } else {
        const double sq = span * span;
        const double x2 = 2.0 * ((t * t * t + sq * span / 8.0) / 3.0 - sq * d / 12.0);
        xv = pr->x[k] + 2.0 * u * d + w * (d * d - span * d) + c * x2;
        *sdd = u + w * t + c * (t * t - sq / 12.0);
    }
    *xs = 0.0 > xv ? 0.0 : xv;
}

static double optimal_rate(const irb_profile *pr, int k, double p)
{
    double xs, sdd;
    optimal_state(pr, k, p, &xs, &sdd);
    return sqrt(xs);
}

/* Position and velocity after t under sdd = a + w (s' - s) from (s, v) (exact). */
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

/* The time from s to the end of interval k under sdd linear in s; -1 where that lies beyond
   horizon (bisection, then Newton: sd > 0 on the way). */
static double crossing(const irb_profile *pr, int k, double s, double h, double sdd, double horizon)
{
    const double end = pr->g[k + 1], w = pr->w[k];
    double pos, vel;
    linear_ode(s, h, sdd, w, horizon, &pos, &vel);
    if (pos < end)
        return -1.0;
    double lo = 0.0, hi = horizon, t = 0.5 * horizon;
    const double aend = fabs(end), scale = 1.0 > aend ? 1.0 : aend;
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

/* s after dt of ds/dt = sqrt(x(s)) under interval k's cubic x (continued past its end), by
   classical Runge-Kutta steps of at most IRB_CURVED_STEP. */
static double curved_steps(const irb_profile *pr, int k, double s, double dt)
{
    const double steps = ceil(dt / IRB_CURVED_STEP);
    const long n = steps > 1.0 ? (long)steps : 1;
    const double h = dt / (double)n;
    for (long i = 0; i < n; i++) {
        const double k1 = optimal_rate(pr, k, s);
        const double k2 = optimal_rate(pr, k, s + 0.5 * h * k1);
        const double k3 = optimal_rate(pr, k, s + 0.5 * h * k2);
        const double k4 = optimal_rate(pr, k, s + h * k3);
        s = s + h * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
    }
    return s;
}

/* s after dt of s'' = sdd(s) from (s, sqrt(x(s))) on interval k (curved, at rest at an end), by
   classical Runge-Kutta steps of at most IRB_REST_STEP: 1 with the position in *out, 0 where the
   motion reaches the interval's end (or rest) within dt. */
static int rest_steps(const irb_profile *pr, int k, double s, double dt, double *out)
{
    double xs, a1, a2, a3, a4;
    const double end = pr->g[k + 1];
    const double steps = ceil(dt / IRB_REST_STEP);
    const long n = steps > 1.0 ? (long)steps : 1;
    const double h = dt / (double)n;
    optimal_state(pr, k, s, &xs, &a1);
    double p = s, v = sqrt(xs);
    for (long i = 0; i < n; i++) {
        optimal_state(pr, k, p, &xs, &a1);
        const double p2 = p + 0.5 * h * v, v2 = v + 0.5 * h * a1;
        optimal_state(pr, k, p2, &xs, &a2);
        const double p3 = p + 0.5 * h * v2, v3 = v + 0.5 * h * a2;
        optimal_state(pr, k, p3, &xs, &a3);
        const double p4 = p + h * v3, v4 = v + h * a3;
        optimal_state(pr, k, p4, &xs, &a4);
        const double pn = p + h * (v + 2.0 * (v2 + v3) + v4) / 6.0;
        v = v + h * (a1 + 2.0 * (a2 + a3) + a4) / 6.0;
        p = pn;
        if (p >= end || v < 0.0)
            return 0;
    }
    *out = p;
    return 1;
}

/* integral ds / sqrt(x(s)) over [a, b] within interval k (not a rest interval): 2 (b - a) /
   (sd_a + sd_b) where sdd is constant; else Gauss-Legendre from each end to the middle with
   s = end +- ((b - a) / 2) t^2, exact where x vanishes like the distance to an end. */
static double interval_time(const irb_profile *pr, int k, double a, double b)
{
    double xa, xb, sdd;
    if (pr->w[k] == 0.0 && pr->v[k] == 0.0) {
        optimal_state(pr, k, a, &xa, &sdd);
        optimal_state(pr, k, b, &xb, &sdd);
        return 2.0 * (b - a) / (sqrt(xa) + sqrt(xb));
    }
    const double half = 0.5 * (b - a);
    double sum = 0.0;
    for (int j = 0; j < 12; j++) {
        const double node = half * IRB_GAUSS_T[j] * IRB_GAUSS_T[j];
        const double weight = IRB_GAUSS_W[j] * 2.0 * half * IRB_GAUSS_T[j];
        optimal_state(pr, k, a + node, &xa, &sdd);
        sum += weight / sqrt(xa);
        optimal_state(pr, k, b - node, &xb, &sdd);
        sum += weight / sqrt(xb);
    }
    return sum;
}

/* A rest interval's time from a to b: x = top (d / D)^(4/3), integrated in closed form. */
static double rest_time(const irb_profile *pr, int k, double a, double b)
{
    double top, span, acc;
    rest_top(pr, k, &top, &span, &acc);
    const double *g = pr->g;
    const double da = k == 0 ? a - g[0] : g[pr->n] - b, db = k == 0 ? b - g[0] : g[pr->n] - a;
    return 3.0 * pow(span, 2.0 / 3.0) * (cbrt(db) - cbrt(da)) / sqrt(top);
}

static double time_within(const irb_profile *pr, int k, double a, double b)
{
    if (b <= a)
        return 0.0;
    return is_rest(pr, k) ? rest_time(pr, k, a, b) : interval_time(pr, k, a, b);
}

/* Where the time law is dt seconds after s inside interval k, which it does not leave in that
   time: the root p of time(s, p) = dt by Brent's method (bracketed on [s, end]). */
static double reached_at(const irb_profile *pr, int k, double s, double dt)
{
    double a = s, b = pr->g[k + 1];
    double fa = -dt, fb = time_within(pr, k, s, b) - dt;
    if (!(fb > 0.0))
        return b;
    double c = a, fc = fa, d = b - a, e = d;
    for (int iter = 0; iter < 200; iter++) {
        if ((fb > 0.0) == (fc > 0.0)) {
            c = a, fc = fa;
            d = e = b - a;
        }
        if (fabs(fc) < fabs(fb)) {
            a = b, b = c, c = a;
            fa = fb, fb = fc, fc = fa;
        }
        const double tol = 2.0 * 1e-15 * fabs(b) + 0.5e-15;
        const double m = 0.5 * (c - b);
        if (fabs(m) <= tol || fb == 0.0)
            return b;
        if (fabs(e) < tol || fabs(fa) <= fabs(fb)) {
            d = e = m;
        } else {
            double p, q, r;
            const double ss = fb / fa;
            if (a == c) {
                p = 2.0 * m * ss;
                q = 1.0 - ss;
            } else {
                q = fa / fc;
                r = fb / fc;
                p = ss * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0));
                q = (q - 1.0) * (r - 1.0) * (ss - 1.0);
            }
            if (p > 0.0)
                q = -q;
            else
                p = -p;
            if (2.0 * p < 3.0 * m * q - fabs(tol * q) && p < fabs(0.5 * e * q)) {
                e = d;
                d = p / q;
            } else {
                d = e = m;
            }
        }
        a = b, fa = fb;
        b += fabs(d) > tol ? d : (m > 0.0 ? tol : -tol);
        fb = time_within(pr, k, s, b) - dt;
    }
    return b;
}

static void optimal_evaluate(const irb_profile *pr, double s, double *xs, double *sdd)
{
    s = clamp(s, pr->g[0], pr->g[pr->n]);
    optimal_state(pr, interval_of(pr->g, pr->n, s), s, xs, sdd);
}

static double optimal_advance(const irb_profile *pr, double s, double dt, double floor)
{
    const double *g = pr->g, *xl = pr->x;
    const int n = pr->n;
    s = clamp(s, g[0], g[n]);
    double left = dt;
    while (left > 0.0 && s < g[n]) {
        const int k = interval_of(g, n, s);
        if (is_rest(pr, k) && xl[k == 0 ? 1 : n - 1] > 0.0) { /* s - s_0 = J t^3 / 6 from rest, or to rest */
            double top, span, a;
            rest_top(pr, k, &top, &span, &a);
            const double jerk = sqrt(pow(a, 3.0) / (6.0 * span));
            if (k == 0) {
                const double t_now = pow(6.0 * (s - g[0]) / jerk, 1.0 / 3.0);
                const double t_end = pow(6.0 * (g[1] - g[0]) / jerk, 1.0 / 3.0);
                if (t_end - t_now > left) {
                    const double at = g[0] + jerk * pow(t_now + left, 3.0) / 6.0;
                    return g[1] < at ? g[1] : at;
                }
                s = g[1];
                left = left - (t_end - t_now);
                continue;
            }
            const double to_go = pow(6.0 * (g[n] - s) / jerk, 1.0 / 3.0);
            if (to_go <= left)
                return g[n];
            const double at = g[n] - jerk * pow(to_go - left, 3.0) / 6.0;
            return s > at ? s : at;
        }
        double xs, sdd;
        optimal_state(pr, k, s, &xs, &sdd);
        const double h = sqrt(xs);
        if (h <= 0.0 && sdd <= 0.0) {
            const double at = s + floor * left;
            return g[n] < at ? g[n] : at;
        }
        const double w = pr->w[k];
        double span;
        if (pr->v[k] != 0.0 && (xl[k] <= 0.0 || xl[k + 1] <= 0.0)) {
            /* Curved and at rest at an end, where ds/dt = sqrt(x) is singular: s'' = sdd(s), smooth;
               where that reaches the interval's end, the exact time to it. */
            double reached;
            if (rest_steps(pr, k, s, left, &reached))
                return reached;
            const double to_end = time_within(pr, k, s, g[k + 1]);
            if (to_end > left) /* the steps' error put the end within reach; it is not */
                return reached_at(pr, k, s, left);
            s = g[k + 1];
            left = left - to_end;
            continue;
        }
        if (pr->v[k] != 0.0) { /* sdd quadratic in s */
            const double reached = curved_steps(pr, k, s, left);
            if (reached < g[k + 1])
                return reached;
            span = interval_time(pr, k, s, g[k + 1]);
        } else if (w == 0.0) {
            const double u = pr->u[k];
            const double h_next = sqrt(0.0 > xl[k + 1] ? 0.0 : xl[k + 1]);
            span = u != 0.0 ? (h_next - h) / u : (g[k + 1] - s) / h;
            if (span > left) {
                const double at = s + h * left + 0.5 * u * left * left;
                return g[k + 1] < at ? g[k + 1] : at;
            }
        } else {
            span = crossing(pr, k, s, h, sdd, left);
            if (span == -1.0) {
                double pos, vel;
                linear_ode(s, h, sdd, w, left, &pos, &vel);
                if (vel < 0.0) /* at rest within dt and turned back: the interval's end, where x = 0 */
                    return xl[k + 1] <= 0.0 ? g[k + 1] : (s > pos ? s : pos);
                return g[k + 1] < pos ? g[k + 1] : pos;
            }
        }
        s = g[k + 1];
        left = left - span;
    }
    return s;
}

static double optimal_period(const irb_profile *pr, double lo, double hi)
{
    const double *g = pr->g;
    double total = 0.0, a = lo;
    for (int i = 0; i <= pr->n; i++) {
        double b;
        if (i < pr->n && g[i] > lo && g[i] < hi)
            b = g[i];
        else if (i == pr->n)
            b = hi;
        else
            continue;
        if (b > a)
            total += time_within(pr, interval_of(g, pr->n, 0.5 * (a + b)), a, b);
        a = b;
    }
    return isfinite(total) ? total : INFINITY;
}

/* ---- both kinds ------------------------------------------------------------------------------ */

void irb_profile_evaluate(const irb_profile *pr, double s, double *h, double *dh)
{
    if (pr->kind == IRB_PROFILE_SPLINE) {
        spline_evaluate(pr, s, h, dh);
        return;
    }
    double xs, sdd;
    optimal_evaluate(pr, s, &xs, &sdd);
    *h = sqrt(xs);
    *dh = *h > 0.0 ? sdd / *h : 0.0;
}

void irb_profile_state(const irb_profile *pr, double s, double *h, double *sdd)
{
    if (pr->kind == IRB_PROFILE_SPLINE) {
        double dh;
        spline_evaluate(pr, s, h, &dh);
        *sdd = *h * dh;
        return;
    }
    double xs;
    optimal_evaluate(pr, s, &xs, sdd);
    *h = sqrt(xs);
}

void irb_profile_square_state(const irb_profile *pr, double s, double *square, double *sdd)
{
    if (pr->kind == IRB_PROFILE_SPLINE) {
        double h, dh;
        spline_evaluate(pr, s, &h, &dh);
        *square = h * h;
        *sdd = h * dh;
        return;
    }
    optimal_evaluate(pr, s, square, sdd);
}

double irb_profile_advance(const irb_profile *pr, double s, double dt, double floor)
{
    return pr->kind == IRB_PROFILE_SPLINE ? spline_advance(pr, s, dt, floor) : optimal_advance(pr, s, dt, floor);
}

double irb_profile_period(const irb_profile *pr, double lo, double hi)
{
    if (!(hi > lo))
        return 0.0;
    return pr->kind == IRB_PROFILE_SPLINE ? spline_period(pr, lo, hi) : optimal_period(pr, lo, hi);
}
