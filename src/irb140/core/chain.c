/* The exact optimum of the discretised time-optimal problem on a chain of stages (chain.h). */

#include "chain.h"

#include <math.h>
#include <stdlib.h>

double irb_chain_time(const double *span, long n, const double *x)
{
    double total = 0.0;
    for (long k = 0; k < n; k++)
        total += 2.0 * span[k] / (sqrt(x[k]) + sqrt(x[k + 1]));
    return total;
}

/* The traversal time's gradient g and Hessian (diagonal d, off-diagonal o: o[k] couples k and
   k + 1) in the x not held; zero where held. */
static void time_derivatives(const double *span, long n, const double *x, const unsigned char *held, double *g,
                             double *d, double *o)
{
    for (long k = 0; k <= n; k++)
        g[k] = d[k] = 0.0;
    for (long k = 0; k < n; k++) {
        const double ra = sqrt(x[k]), rb = sqrt(x[k + 1]), S = ra + rb, D = span[k];
        const double S2 = S * S, S3 = S2 * S;
        o[k] = 0.0;
        if (!held[k]) {
            g[k] += -D / (S2 * ra);
            d[k] += D * (1.0 / (S3 * x[k]) + 0.5 / (S2 * x[k] * ra));
        }
        if (!held[k + 1]) {
            g[k + 1] += -D / (S2 * rb);
            d[k + 1] += D * (1.0 / (S3 * x[k + 1]) + 0.5 / (S2 * x[k + 1] * rb));
        }
        if (!held[k] && !held[k + 1])
            o[k] = D / (S3 * ra * rb);
    }
}

/* Factor the tridiagonal (d, o) in place (Thomas: d becomes the pivots, o the multipliers'
   numerators are kept); 0 on success, -1 on a pivot that is not positive. */
static int factor(long size, double *d, const double *o, double *l)
{
    for (long k = 0; k < size; k++) {
        if (k > 0) {
            l[k - 1] = o[k - 1] / d[k - 1];
            d[k] -= l[k - 1] * o[k - 1];
        }
        if (!(d[k] > 0.0))
            return -1;
    }
    return 0;
}

static void substitute(long size, const double *d, const double *o, const double *l, double *r)
{
    for (long k = 1; k < size; k++)
        r[k] -= l[k - 1] * r[k - 1];
    r[size - 1] /= d[size - 1];
    for (long k = size - 2; k >= 0; k--)
        r[k] = (r[k] - o[k] * r[k + 1]) / d[k];
}

/* The largest step in (0, 1] keeping v + a dv > 0, with a fraction to the boundary. */
static double max_step(const double *v, const double *dv, long m, double fraction)
{
    double a = 1.0;
    for (long r = 0; r < m; r++)
        if (dv[r] < 0.0) {
            const double t = -fraction * v[r] / dv[r];
            if (t < a)
                a = t;
        }
    return a;
}

long irb_chain_optimum(const double *span, long n, const long *stage, const double *A, const double *B,
                       const double *C, long m, const unsigned char *held, double tol, long max_iter, double *x)
{
    const long size = n + 1;
    double *work = malloc(sizeof(double) * (size_t)(8 * size + 8 * m + 8));
    if (!work)
        return -1;
    double *g = work, *d = g + size, *o = d + size, *l = o + size, *rhs = l + size, *dx = rhs + size,
           *xn = dx + size, *pd = xn + size;
    double *a = pd + size, *b = a + m, *c = b + m, *s = c + m, *lam = s + m, *ds = lam + m, *dl = ds + m,
           *ds_aff = dl + m;
    long result = -2, live = 0;
    /* The held x move into the right-hand sides; rows on held x alone are constants. */
    for (long r = 0; r < m; r++) {
        const long k = stage[r];
        c[r] = C[r] - (held[k] ? A[r] * x[k] : 0.0) - (held[k + 1] ? B[r] * x[k + 1] : 0.0);
        a[r] = held[k] ? 0.0 : A[r];
        b[r] = held[k + 1] ? 0.0 : B[r];
        if (a[r] == 0.0 && b[r] == 0.0) {
            s[r] = 1.0, lam[r] = 0.0; /* inert */
            continue;
        }
        s[r] = c[r] - a[r] * x[k] - b[r] * x[k + 1];
        if (!(s[r] > 0.0)) {
            result = -1;
            goto done;
        }
        live++;
    }
    for (long k = 0; k < size; k++)
        if (!held[k] && !(x[k] > 0.0)) {
            result = -1;
            goto done;
        }
    if (!live) {
        result = 0;
        goto done;
    }
    {
        /* lam s = kappa on every row: kappa such that the tightest rows' multipliers are of the
           size of the time's gradient, which they balance at the optimum. */
        time_derivatives(span, n, x, held, g, d, o);
        double gmax = 0.0, smin = INFINITY;
        for (long k = 0; k < size; k++)
            if (fabs(g[k]) > gmax)
                gmax = fabs(g[k]);
        for (long r = 0; r < m; r++)
            if ((a[r] != 0.0 || b[r] != 0.0) && s[r] < smin)
                smin = s[r];
        const double kappa = gmax * smin;
        for (long r = 0; r < m; r++)
            if (a[r] != 0.0 || b[r] != 0.0)
                lam[r] = kappa / s[r];
    }
    for (long it = 0; it < max_iter; it++) {
        time_derivatives(span, n, x, held, g, d, o);
        double gmax = 0.0, rmax = 0.0, comp = 0.0;
        for (long k = 0; k < size; k++)
            if (fabs(g[k]) > gmax)
                gmax = fabs(g[k]);
        /* dual residual r_d = g + G^T lam (into pd) and the Newton matrix H + G^T (lam / s) G */
        for (long k = 0; k < size; k++)
            pd[k] = g[k];
        for (long r = 0; r < m; r++) {
            if (a[r] == 0.0 && b[r] == 0.0)
                continue;
            const long k = stage[r];
            const double w = lam[r] / s[r];
            pd[k] += a[r] * lam[r];
            pd[k + 1] += b[r] * lam[r];
            d[k] += w * a[r] * a[r];
            d[k + 1] += w * b[r] * b[r];
            o[k] += w * a[r] * b[r];
            comp += s[r] * lam[r];
        }
        for (long k = 0; k < size; k++)
            if (!held[k] && fabs(pd[k]) > rmax)
                rmax = fabs(pd[k]);
        const double T = irb_chain_time(span, n, x), mu = comp / (double)live;
        if (comp <= tol * T && rmax <= tol * gmax) {
            result = it;
            goto done;
        }
        for (long k = 0; k < size; k++)
            if (held[k]) {
                d[k] = 1.0;
                if (k > 0)
                    o[k - 1] = 0.0;
                if (k < n)
                    o[k] = 0.0;
            }
        if (factor(size, d, o, l)) {
            result = -2;
            goto done;
        }
        double alpha = 1.0;
        for (int pass = 0; pass < 2; pass++) {
            /* rhs = -r_d + G^T (rc / s), rc = lam s (predictor) or lam s + ds dl - sigma mu */
            double sigma_mu = 0.0;
            if (pass == 1) {
                double aff = 0.0;
                const double ap = max_step(s, ds_aff, m, 1.0), ad = max_step(lam, dl, m, 1.0);
                for (long r = 0; r < m; r++)
                    if (a[r] != 0.0 || b[r] != 0.0)
                        aff += (s[r] + ap * ds_aff[r]) * (lam[r] + ad * dl[r]);
                const double ratio = aff / (double)live / mu;
                sigma_mu = ratio * ratio * ratio * mu;
            }
            for (long k = 0; k < size; k++)
                rhs[k] = held[k] ? 0.0 : -pd[k];
            for (long r = 0; r < m; r++) {
                if (a[r] == 0.0 && b[r] == 0.0)
                    continue;
                const double rc = lam[r] * s[r] + (pass ? ds_aff[r] * dl[r] - sigma_mu : 0.0);
                const long k = stage[r];
                rhs[k] += a[r] * rc / s[r];
                rhs[k + 1] += b[r] * rc / s[r];
                dl[r] = rc; /* kept for the dual step */
            }
            for (long k = 0; k < size; k++)
                if (held[k])
                    rhs[k] = 0.0;
            substitute(size, d, o, l, rhs);
            for (long k = 0; k < size; k++)
                dx[k] = held[k] ? 0.0 : rhs[k];
            for (long r = 0; r < m; r++) {
                if (a[r] == 0.0 && b[r] == 0.0) {
                    ds[r] = dl[r] = 0.0;
                    continue;
                }
                const long k = stage[r];
                ds[r] = -(a[r] * dx[k] + b[r] * dx[k + 1]);
                dl[r] = (-dl[r] - lam[r] * ds[r]) / s[r];
            }
            if (pass == 0)
                for (long r = 0; r < m; r++)
                    ds_aff[r] = ds[r];
        }
        alpha = max_step(s, ds, m, 0.99);
        const double ad = max_step(lam, dl, m, 0.99);
        if (ad < alpha)
            alpha = ad;
        for (int tries = 0;; tries++) { /* keep the free x positive (the rows usually do) */
            int ok = 1;
            for (long k = 0; k < size; k++) {
                xn[k] = x[k] + alpha * dx[k];
                if (!held[k] && !(xn[k] > 0.0))
                    ok = 0;
            }
            if (ok)
                break;
            alpha *= 0.5;
            if (tries > 60) {
                result = -2;
                goto done;
            }
        }
        for (long k = 0; k < size; k++)
            x[k] = xn[k];
        for (long r = 0; r < m; r++) {
            if (a[r] == 0.0 && b[r] == 0.0)
                continue;
            const long k = stage[r];
            const double fresh = c[r] - a[r] * x[k] - b[r] * x[k + 1];
            s[r] = fresh > 0.0 ? fresh : s[r] + alpha * ds[r];
            lam[r] += alpha * dl[r];
        }
    }
done:
    free(work);
    return result;
}
