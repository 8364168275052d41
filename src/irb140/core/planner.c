/* The time-optimal planner's hot passes (planner.h). */

#include "planner.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "robot.h"

/* numpy's minimum and maximum of two values: NaN wins. */
static double nan_min(double m, double v) { return (isnan(m) || v < m || isnan(v)) ? (isnan(m) ? m : v) : m; }
static double nan_max(double m, double v) { return (isnan(m) || v > m || isnan(v)) ? (isnan(m) ? m : v) : m; }

static void shape_terms(double d, double span, double *x1, double *y1, double *x2, double *y2)
{
    const double t = d - 0.5 * span, tt = t * t, sq = span * span;
    *x1 = d * (d - span);
    *y1 = t;
    *x2 = (2.0 / 3.0) * (tt * t) + (sq * span) / 12.0 - (sq / 6.0) * d;
    *y2 = tt - sq / 12.0;
}

static double newton_edge(const double *cu, const double *au, int nu, const double *cl, const double *al, int nl,
                          double x, double direction, const irb_tolerances *t)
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

static void stage_of(const double *a, const double *b, const double *c, long R, double two_d, const irb_tolerances *t,
                     Stage *st)
{
    double z_hi = INFINITY, z_lo = -INFINITY;
    int nu = 0, nl = 0, empty = 0;
    for (long r = 0; r < R; r++) {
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

long irb_planner_backward(const double *a, const double *b, const double *c, const double *td, long n, long R,
                          double lo_end, double hi_end, const irb_tolerances *t, double *lo, double *hi)
{
    double *scratch = malloc(8 * (size_t)(R > 0 ? R : 1) * sizeof(double));
    if (scratch == NULL)
        return -2;
    Stage st = {scratch, scratch + R, scratch + 2 * R, scratch + 3 * R, scratch + 4 * R, scratch + 5 * R,
                scratch + 6 * R, scratch + 7 * R, 0, 0, 0, 0.0, 0.0, 0.0, 0.0};
    double lo_n = lo_end, hi_n = hi_end;
    lo[n] = lo_n, hi[n] = hi_n;
    long failed = -1;
    for (long i = n - 1; i >= 0; i--) {
        stage_of(a + i * R, b + i * R, c + i * R, R, td[i], t, &st);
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
        const int ok = st.b_max <= hi_n * (1.0 + t->step_rel) + t->step_abs
                       && st.b_min >= lo_n * (1.0 - t->step_rel) - t->step_abs;
        if (!(ok && lower <= upper * (1.0 + t->set_rel) + t->set_abs)) {
            failed = i;
            break;
        }
        lo_n = lower, hi_n = upper > lower ? upper : lower;
        lo[i] = lo_n, hi[i] = hi_n;
    }
    free(scratch);
    return failed;
}

void irb_planner_forward(const double *a, const double *b, const double *c, const double *td, long n, long R,
                         const double *lo, const double *hi, double x0, double eps, double *xs)
{
    double x = x0;
    xs[0] = x;
    for (long i = 0; i < n; i++) {
        double u = INFINITY;
        const double *ai = a + i * R, *bi = b + i * R, *ci = c + i * R;
        for (long r = 0; r < R; r++) {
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
}

static long first_least(const double *v, long n) /* np.argmin */
{
    long best = 0;
    for (long i = 0; i < n; i++) {
        if (isnan(v[i]))
            return i;
        if (v[i] < v[best])
            best = i;
    }
    return best;
}

int irb_planner_binding_limits(const double *slack, const double *codes, const double *tpos, const double *vel,
                               long n, long R, long F, long T, long k, double active, long *lim, long *kind)
{
    const long blocks = F * k;
    double *worst = malloc(sizeof(double) * (size_t)(2 * F + T + 1));
    if (worst == NULL)
        return -1;
    double *mean = worst + F, *tw = mean + F;
    for (long i = 0; i < n; i++) {
        const double *row = slack + i * R;
        const double *code = codes + i * F;
        int any_finite = 0;
        for (long j = 0; j < F; j++) {
            const long family = j / 3, column = j % 3;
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
        long best = any_finite ? first_least(mean, F) : first_least(worst, F);
        int bound = worst[best] <= active;
        long kd = code[best] == 1.0 ? 1 : (code[best] == -1.0 ? -1 : 0);
        if (T > 0) {
            for (long c = 0; c < T; c++)
                tw[c] = tpos[i * T + c] != 0.0 ? row[blocks + c] : INFINITY;
            const long at = first_least(tw, T);
            if (!bound && tw[at] <= active && vel[i] != 0.0) {
                best = at % 3;
                kd = 0;
                bound = 1;
            }
        }
        lim[i] = bound ? best : -1;
        kind[i] = bound ? kd : 0;
    }
    /* An interval no row of its own binds is on the braking arc of a later stage: it follows that
       arc's limit (from the last such interval back to the first). */
    long last = -1;
    for (long i = 0; i + 1 < n; i++)
        if (lim[i] < 0 && lim[i + 1] >= 0 && kind[i + 1] < 0)
            last = i;
    for (long i = last; i >= 0; i--) {
        const long next = lim[i + 1];
        if (lim[i] < 0 && next >= 0 && kind[i + 1] < 0 && codes[i * F + next] == -1.0) {
            lim[i] = next;
            kind[i] = -1;
        }
    }
    free(worst);
    return 0;
}

/* The envelope of interval i's binding limits at its sample s (switches._envelopes). */
static double envelope_at(const double *a, const double *q, const double *c, const double *codes, const double *kind,
                          long i, long s, long k, long F, long row_stride, double x)
{
    double up = INFINITY, lo = -INFINITY, xo = INFINITY;
    for (long f = 0; f < F / 3; f++)
        for (int col = 0; col < 3; col++) {
            const long at = i * row_stride + f * 3 * k + 3 * s + col; /* (i, f, s, col) */
            const double code = codes[i * F + 3 * f + col];
            const double b = (c[at] - a[at] * x) / q[at];
            up = nan_min(up, code == 1.0 ? b : INFINITY);
            lo = nan_max(lo, code == -1.0 ? b : -INFINITY);
            xo = nan_min(xo, code == 2.0 && a[at] > 0.0 ? c[at] / a[at] : INFINITY);
        }
    return kind[i] > 0.0 ? up : (kind[i] < 0.0 ? lo : xo);
}

void irb_planner_envelopes(const double *a, const double *q, const double *c, const double *xs, const double *codes,
                           const double *limit, const double *kind, long n, long k, long F, double *env)
{
    for (long i = 0; i < n; i++)
        for (long s = 0; s < k; s++) {
            const double e = envelope_at(a, q, c, codes, kind, i, s, k, F, F * k, xs[i * k + s]);
            env[i * k + s] = limit[i] >= 0.0 && isfinite(e) ? e : NAN;
        }
}

static int fit3_one(const double *dp, const double *yp, long k, double *out)
{
    double A[3][4];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double sum = 0.0;
            for (long r = 0; r < k; r++)
                sum += dp[r * 3 + i] * dp[r * 3 + j];
            A[i][j] = sum;
        }
        double sum = 0.0;
        for (long r = 0; r < k; r++)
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

int irb_planner_fit3(const double *d, const double *y, long m, long k, double *out)
{
    for (long p = 0; p < m; p++)
        if (fit3_one(d + p * k * 3, y + p * k, k, out + p * 3))
            return -1;
    return 0;
}

/* Whether sdd shaped by (w, v) on an interval of length span keeps a motion at rest at an end
   (x = sd^2 at its ends x0, x1): sdd <= 0 at a start from rest, >= 0 at an end at rest, or x = 0
   at both ends; sdd at the interval's start and end. */
static int rest_held(double x0, double x1, double w, double v, double span, double *sdd_start, double *sdd_end)
{
    const double u = (x1 - x0) / (2.0 * span);
    *sdd_start = u - 0.5 * w * span + v * span * span / 6.0;
    *sdd_end = u + 0.5 * w * span + v * span * span / 6.0;
    const int starts = x0 <= 0.0, ends = x1 <= 0.0;
    return (starts && ends) || (starts && !(*sdd_start > 0.0)) || (ends && !(*sdd_end < 0.0));
}

void irb_planner_rest_held(const double *x, const double *w, const double *v, const double *span, long n,
                           double *held, double *sdd_start, double *sdd_end)
{
    for (long i = 0; i < n; i++)
        held[i] = rest_held(x[i], x[i + 1], w[i], v[i], span[i], sdd_start + i, sdd_end + i) ? 1.0 : 0.0;
}

int irb_planner_shapes_fit(const double *a, const double *q, const double *c, long blocks, long k, const double *xs,
                           const double *codes, const double *limit, const double *kind, const double *x,
                           const double *off_all, const double *grid, long n, long R, long F, double *out_w,
                           double *out_v)
{
    (void)blocks;
    for (long i = 0; i < n; i++) {
        out_v[i] = 0.0;
        /* next to an interval bound by nothing the envelope is no arc's: the fallback there */
        if (limit[i] < 0.0 || (i > 0 && limit[i - 1] < 0.0) || (i + 1 < n && limit[i + 1] < 0.0))
            continue;
        double env[64] = {0.0};
        int finite = 1;
        for (long s = 0; s < k; s++) {
            env[s] = envelope_at(a, q, c, codes, kind, i, s, k, F, R, xs[i * k + s]);
            finite &= isfinite(env[s]) != 0;
        }
        if (!finite)
            continue;
        const double *d = off_all + i * k, span = grid[i + 1] - grid[i];
        const double chord = (env[k - 1] - env[0]) / (d[k - 1] - d[0]);
        const int starts = x[i] <= 0.0, ends = x[i + 1] <= 0.0;
        double design[64 * 3], coef[3];
        if (kind[i] == 0.0) { /* x = A + B d + C d^2 along the velocity limit: sdd = B / 2 + C d */
            for (long s = 0; s < k; s++)
                design[3 * s] = 1.0, design[3 * s + 1] = d[s], design[3 * s + 2] = d[s] * d[s];
            if (fit3_one(design, env, k, coef))
                return -1;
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
                return -1;
            const double w = coef[1], v = coef[2];
            /* at rest at an end the curved sdd must leave (reach) rest there */
            double sdd_start, sdd_end;
            const int held = rest_held(x[i], x[i + 1], w, v, span, &sdd_start, &sdd_end);
            out_w[i] = held ? chord : w;
            out_v[i] = held ? 0.0 : v;
        }
    }
    return 0;
}

void irb_planner_path_dynamics(const double *k, const double *q, const double *dq, const double *ddq, long n,
                               double *out)
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    for (long i = 0; i < n; i++) {
        const double *qi = q + 3 * i, *v = dq + 3 * i, *acc = ddq + 3 * i;
        double m[9], b[3], g[3];
        irb_mass_matrix_and_bias(k, qi, v, m, b);
        irb_torque(k, qi, zero, zero, zero, g); /* G(q) */
        double *alpha = out + 3 * i, *beta = out + 3 * (n + i), *gamma = out + 3 * (2 * n + i);
        for (int j = 0; j < 3; j++) {
            alpha[j] = m[3 * j] * v[0] + m[3 * j + 1] * v[1] + m[3 * j + 2] * v[2];
            beta[j] = m[3 * j] * acc[0] + m[3 * j + 1] * acc[1] + m[3 * j + 2] * acc[2] + b[j] - g[j];
            gamma[j] = g[j];
        }
    }
}

static void overshoot_rows(const double *a, const double *b, const double *c, const double *sc, const double *x,
                           const double *grid, long n, long R, long k, long width, double *out, double *g)
{
    memset(out, 0, sizeof(double) * (size_t)(n * R));
    double *per = g + k;
    const long families = width / (3 * k);
    for (long i = 0; i < n; i++) {
        const double u = (x[i + 1] - x[i]) / (2.0 * (grid[i + 1] - grid[i]));
        const long base = i * R;
        for (long f = 0; f < families; f++)
            for (int col = 0; col < 3; col++) {
                for (long s = 0; s < k; s++) { /* (stage, family, sample, joint) */
                    const long at = base + f * 3 * k + 3 * s + col;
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
                    const long at = base + f * 3 * k + 3 * s + col;
                    out[at] = per[s] / sc[at];
                }
            }
    }
}

int irb_planner_overshoot(const double *a, const double *b, const double *c, const double *sc, const double *x,
                          const double *grid, long n, long R, long k, long width, double *out)
{
    double *g = malloc(sizeof(double) * (size_t)(2 * k));
    if (g == NULL)
        return -1;
    overshoot_rows(a, b, c, sc, x, grid, n, R, k, width, out, g);
    free(g);
    return 0;
}

int irb_planner_excess(const double *a, const double *b, const double *c, const double *sc, const double *lim,
                       const double *x, const double *grid, long n, long R, long k, long width, double margin, double *e)
{
    double *over = malloc(sizeof(double) * (size_t)(n * R + 2 * k + 3 * n));
    if (over == NULL)
        return -1;
    double *g = over + n * R, *in_x = g + 2 * k;
    overshoot_rows(a, b, c, sc, x, grid, n, R, k, width, over, g);
    int any = 0;
    for (long at = 0; at < n * R; at++) { /* e0: 1.25 overshoot where it exceeds, in over */
        const int bad = over[at] * sc[at] > 0.5 * margin * lim[at];
        any |= bad;
        over[at] = bad ? 1.25 * over[at] : 0.0;
    }
    if (!any) {
        free(over);
        return 0;
    }
    for (long i = 0; i < n; i++) /* spread to the neighbouring stages (from e0 on both sides) */
        for (long r = 0; r < R; r++) {
            double v = over[i * R + r];
            if (i > 0)
                v = nan_max(v, over[(i - 1) * R + r]);
            if (i + 1 < n)
                v = nan_max(v, over[(i + 1) * R + r]);
            e[i * R + r] = v;
        }
    const long between = 3 * (k - 1);
    if (width + between <= R) { /* optimal._tighten_between */
        int cut_any = 0;
        for (long i = 0; i < n; i++)
            for (int j = 0; j < 3; j++) {
                double m = 0.0;
                for (long s = 0; s < k; s++) {
                    const long at = i * R + 3 * s + j;
                    const double cut = e[at] * sc[at], phi2 = a[at] * sc[at];
                    const double val = cut > 0.0 ? cut / phi2 : 0.0;
                    m = s == 0 ? val : nan_max(m, val);
                }
                in_x[3 * i + j] = isfinite(m) ? m : 0.0;
                cut_any |= in_x[3 * i + j] != 0.0;
            }
        if (cut_any)
            for (long i = 0; i < n; i++)
                for (long t = 0; t < between; t++) {
                    const long at = i * R + width + t;
                    e[at] = nan_max(e[at], in_x[3 * i + t % 3] / sc[at]);
                }
    }
    free(over);
    return 1;
}

void irb_planner_row_codes(const double *q, const double *a, long blocks, long k, double x_row, long n, long R, long F,
                           long T, double *codes, double *tpos, double *vel)
{
    for (long i = 0; i < n; i++) {
        for (long j = 0; j < F; j++) {
            const long family = j / 3, column = j % 3;
            int up = 1, dn = 1, xq = 1, xa = 1;
            for (long s = 0; s < k; s++) {
                const long at = i * R + family * 3 * k + 3 * s + column;
                up &= q[at] > x_row;
                dn &= q[at] < -x_row;
                xq &= fabs(q[at]) <= x_row;
                xa &= a[at] > 0.0;
            }
            codes[i * F + j] = up ? 1.0 : (dn ? -1.0 : (xq && xa ? 2.0 : 0.0));
        }
        for (long c = 0; c < T; c++)
            tpos[i * T + c] = a[i * R + blocks + c] > 0.0 ? 1.0 : 0.0;
        vel[i] = (codes[i * F] == 2.0 && codes[i * F + 1] == 2.0 && codes[i * F + 2] == 2.0) ? 1.0 : 0.0;
    }
}

int irb_planner_stage_assemble(const double *fine, const double *grid, long n, long m, const double *P,
                               const double *Q, const double *Rf, const double *L, long F, const double *dq,
                               const double *ddq, const double *vmax, double null_scale, double null_row, double *A,
                               double *B, double *C, double *S, double *LIM, double *OFF, double *CC, double *SDD,
                               double *SLOPE, double *CURVE)
{
    const long nf = n * m + 1, k = m + 1, blocks = F * 3 * k, T = 3 * m, R = blocks + T + 2;
    double *curve_h = malloc(sizeof(double) * (size_t)T);
    if (curve_h == NULL)
        return -1;
    for (long i = 0; i < n; i++) {
        double *a = A + i * R, *b = B + i * R, *c = C + i * R, *lim = LIM + i * R, *off = OFF + i * R;
        for (long f = 0; f < F; f++) /* (family, sample, column) */
            for (long j = 0; j < k; j++) {
                const long fi = i * m + j;
                const double d = fine[fi] - grid[i];
                for (int col = 0; col < 3; col++) {
                    const long at = f * 3 * k + 3 * j + col, src = (f * nf + fi) * 3 + col;
                    a[at] = P[src];
                    b[at] = 2.0 * d * P[src] + Q[src];
                    c[at] = L[f * 3 + col] - Rf[src];
                    lim[at] = L[f * 3 + col];
                    off[at] = d;
                }
            }
        for (long j = 0; j < m; j++) { /* the velocity rows between sub-samples j and j + 1 */
            const long lo = i * m + j;
            const double s0 = fine[lo], s1 = fine[lo + 1];
            for (int col = 0; col < 3; col++) {
                const double q0 = dq[lo * 3 + col], q1 = dq[(lo + 1) * 3 + col];
                const double f0 = vmax[col] / (q0 * q0), f1 = vmax[col] / (q1 * q1);
                const double d0 = -2.0 * f0 * ddq[lo * 3 + col] / q0, d1 = -2.0 * f1 * ddq[(lo + 1) * 3 + col] / q1;
                const double s_star = (f1 - f0 + d0 * s0 - d1 * s1) / (d0 - d1);
                const double value = f0 + d0 * (s_star - s0);
                const int valid = isfinite(value) && isfinite(s_star) && d0 < d1 && s_star > s0 && s_star < s1
                                  && value > 0.5 * (f1 < f0 ? f1 : f0);
                const long at = blocks + 3 * j + col;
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
        for (long r = 0; r < R; r++) { /* scaled to |a| + |b| = 1; rows without (x, u) terms keep c */
            double s = fabs(a[r]) + fabs(b[r]);
            if (s <= null_scale || fabs(c[r]) * null_row >= s) {
                a[r] = 0.0, b[r] = 0.0, s = 1.0;
            }
            sc[r] = s;
            a[r] /= s, b[r] /= s, c[r] /= s;
        }
        for (long t = 0; t < T; t++)
            CC[i * T + t] = curve_h[t] / sc[blocks + t];
        const double span = grid[i + 1] - grid[i];
        for (long r = 0; r < R; r++) { /* sdd_coefficient and shift_basis, from the scaled rows */
            const double d = off[r], q = b[r] - 2.0 * d * a[r];
            double x1, y1, x2, y2;
            shape_terms(d, span, &x1, &y1, &x2, &y2);
            SDD[i * R + r] = q;
            SLOPE[i * R + r] = a[r] * x1 + q * y1;
            CURVE[i * R + r] = a[r] * x2 + q * y2;
        }
    }
    free(curve_h);
    return 0;
}

long irb_planner_ratio_count(const double *qdd_max, const double *tau_max, double tool_speed_max,
                              double tool_acceleration_max)
{
    return 3 * (1 + (qdd_max != NULL) + (tau_max != NULL)) + (tool_speed_max > 0.0) + (tool_acceleration_max > 0.0);
}

void irb_planner_ratios(const irb_profile *pr, const double *s, const double *dq, const double *ddq,
                        const double *dyn, const double *fc, const double *bv, const double *qd_max,
                        const double *qdd_max, const double *tau_max, const double *tdp, const double *tddp,
                        double v_tool, double a_tool, long n, double *out)
{
    const int acc = qdd_max != NULL, trq = tau_max != NULL, fric = fc != NULL;
    const int tv = tdp != NULL && v_tool > 0.0, ta = tdp != NULL && a_tool > 0.0;
    for (long i = 0; i < n; i++) {
        double xs, sdd;
        irb_profile_square_state(pr, s[i], &xs, &sdd);
        const double h = sqrt(xs), hh = h * h;
        for (int j = 0; j < 3; j++) {
            const double d1 = dq[3 * i + j], qd = d1 * h;
            long row = 0;
            out[(row++ * 3 + j) * n + i] = fabs(qd) / qd_max[j];
            if (acc)
                out[(row++ * 3 + j) * n + i] = fabs(ddq[3 * i + j] * hh + d1 * sdd) / qdd_max[j];
            if (trq) {
                double tau = dyn[3 * i + j] * sdd + dyn[3 * (n + i) + j] * hh + dyn[3 * (2 * n + i) + j];
                if (fric) /* Coulomb with the sign of the motion (also its limit at rest, h -> 0+) */
                    tau = tau + fc[j] * (double)((d1 > 0.0) - (d1 < 0.0)) + bv[j] * qd;
                out[(row * 3 + j) * n + i] = fabs(tau) / tau_max[j];
            }
        }
        long row = 3 * (1 + acc + trq); /* the tool's speed |p' sd| and acceleration |p' sdd + p'' sd^2| */
        if (tv || ta) {
            const double *d1 = tdp + 3 * i, *d2 = tddp + 3 * i;
            if (tv)
                out[row++ * n + i] = sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]) * h / v_tool;
            if (ta) {
                const double e0 = d1[0] * sdd + d2[0] * hh, e1 = d1[1] * sdd + d2[1] * hh, e2 = d1[2] * sdd + d2[2] * hh;
                out[row * n + i] = sqrt(e0 * e0 + e1 * e1 + e2 * e2) / a_tool;
            }
        }
    }
}

void irb_planner_interval_peaks(const double *ratios, long L, long n, long points, double *out)
{
    const long per = points + 1, intervals = n / per;
    for (long iv = 0; iv < intervals; iv++) {
        double worst = -INFINITY;
        for (long l = 0; l < L; l++)
            for (long p = 0; p < per; p++)
                worst = nan_max(worst, ratios[l * n + iv * per + p]);
        if (!isnan(worst))
            for (long l = 0; l < L; l++) {
                const double *g = ratios + l * n + iv * per;
                for (long p = 1; p + 1 < per; p++) { /* the quadratic through points p - 1, p, p + 1 */
                    const double g0 = g[p - 1], g1 = g[p], g2 = g[p + 1];
                    const double curv = g0 - 2.0 * g1 + g2, d = g2 - g0;
                    /* with its vertex within one spacing of p, |d| < 2 |curv|: the peak is below g1 + |d| / 4
                       (a triple that cannot raise the worst is skipped) */
                    if (curv < 0.0 && g1 + 0.25 * fabs(d) > worst && fabs((g0 - g2) / (2.0 * curv)) < 1.0)
                        worst = nan_max(worst, g1 - d * d / (8.0 * curv));
                }
            }
        out[iv] = worst;
    }
}

void irb_planner_profile_slack(const double *a, const double *b, const double *c, const double *cc, long blocks,
                               const double *slope, const double *curve, const double *x, const double *w,
                               const double *v, const double *grid, const double *off, long n, long R, long T,
                               long k, double *slack, double *xs)
{
    const int curved = cc != NULL, has_v = v != NULL;
    for (long i = 0; i < n; i++) {
        const double span = grid[i + 1] - grid[i];
        const double u = (x[i + 1] - x[i]) / (2.0 * span), wi = w[i], vi = has_v ? v[i] : 0.0;
        const int shaped = curved && (wi != 0.0 || vi != 0.0);
        for (long r = 0; r < R; r++) {
            const long at = i * R + r;
            double lhs = a[at] * x[i] + b[at] * u + wi * slope[at];
            if (has_v)
                lhs = lhs + vi * curve[at];
            const double rhs = (shaped && r >= blocks && r < blocks + T) ? cc[i * T + r - blocks] : c[at];
            slack[at] = rhs - lhs;
        }
        for (long j = 0; j < k; j++) {
            const double d = off[i * k + j];
            double x1, y1, x2, y2;
            shape_terms(d, span, &x1, &y1, &x2, &y2);
            double value = x[i] + 2.0 * u * d + wi * x1;
            if (has_v)
                value = value + vi * x2;
            xs[i * k + j] = value;
        }
    }
}

void irb_planner_shifted_c(const double *c, const double *cc, long blocks, const double *slope, const double *curve,
                           const double *w, const double *v, long n, long R, long T, double *out)
{
    const int curved = cc != NULL, has_v = v != NULL;
    for (long i = 0; i < n; i++) {
        const double wi = w[i], vi = has_v ? v[i] : 0.0;
        const int shaped = curved && (wi != 0.0 || vi != 0.0);
        for (long r = 0; r < R; r++) {
            const long at = i * R + r;
            double shift = wi * slope[at];
            if (has_v)
                shift = shift + vi * curve[at];
            out[at] = ((shaped && r >= blocks && r < blocks + T) ? cc[i * T + r - blocks] : c[at]) - shift;
        }
    }
}

static double row_bound_at(const double *a, const double *q, const double *c, long R, long k, long i,
                           long limit, double kind, long s, double xv)
{
    const long at = i * R + (limit / 3) * 3 * k + 3 * s + limit % 3;
    return kind == 0.0 ? c[at] / a[at] : (c[at] - a[at] * xv) / q[at];
}

static double continued_x(const double *x, const double *w, const double *v, const double *grid, long i, double s)
{
    const double span = grid[i + 1] - grid[i], u = (x[i + 1] - x[i]) / (2.0 * span), d = s - grid[i];
    double x1, y1, x2, y2;
    shape_terms(d, span, &x1, &y1, &x2, &y2);
    return x[i] + 2.0 * u * d + w[i] * x1 + (v == NULL ? 0.0 : v[i] * x2);
}

static int quadratic_roots(const double *z, const double *g, double *roots);

int irb_planner_quadratic_roots(const double *z, const double *g, double *roots)
{
    return quadratic_roots(z, g, roots);
}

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

long irb_planner_switch_points(const double *a, const double *q, const double *c, long k, const double *lim,
                               const double *kind, const double *x, const double *w, const double *v,
                               const double *grid, const double *off, long n, long R, double *out)
{
    long count_out = 0;
    double pts[3 * 64], gap[3 * 64], xe[3 * 64];
    long prev = -1;
    for (long j = 0; j < n; j++) {
        if (lim[j] < 0.0)
            continue;
        const long i = prev;
        prev = j;
        if (i < 0 || j - i > 2 || lim[i] == lim[j])
            continue; /* (one unbound interval between is the switch's own: its sdd fits neither arc) */
        const double ka = kind[i], kb = kind[j];
        long m = 0; /* the samples of intervals i..j, shared ends once */
        for (long t = i; t <= j; t++)
            for (long s = t == i ? 0 : 1; s < k; s++)
                pts[m++] = grid[t] + off[t * k + s];
        const long left = (i >= 1 && lim[i - 1] == lim[i]) ? i - 1 : i;
        const long right = (j + 1 <= n - 1 && lim[j + 1] == lim[j]) ? j + 1 : j;
        /* Each arc: 0 its x continued (from `from`), 1 a bound (limit, kind) with x = xe, 2 a bound on x. */
        int kind_a, kind_b;
        long from_a = 0, from_b = 0;
        if (ka == kb && ka != 0.0) {
            kind_a = kind_b = 1;
            const long from = ka > 0.0 ? left : right;
            for (long p = 0; p < m; p++)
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
        for (long p = 0; p < m; p++) {
            /* the interval holding sample p (a shared end belongs to the earlier one) and its sample index */
            const long r = p == 0 ? 0 : (p - 1) / (k - 1), t = i + r;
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
        long at = -1, changes = 0;
        for (long p = 0; p + 1 < m; p++) {
            const double s0 = (gap[p] > 0.0) - (gap[p] < 0.0), s1 = (gap[p + 1] > 0.0) - (gap[p + 1] < 0.0);
            if (s0 * s1 < 0.0)
                at = p, changes++;
        }
        if (changes != 1)
            continue;
        const double root = pts[at] + (pts[at + 1] - pts[at]) * gap[at] / (gap[at] - gap[at + 1]);
        long lo = at - 1 < 0 ? 0 : at - 1;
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
        out[count_out++] = inside == 1 ? found : root;
    }
    return count_out;
}
