/* Velocity profiles sd = h(s) along a path: their evaluation, their time law and their period.

   Two kinds, each packed as doubles (irb_spline_pack, irb_optimal_pack) and read back without
   copying (irb_profile_unpack):

   - a spline: cubic pieces between knots s_0 < ... < s_n, piece k's coefficients
     (c3, c2, c1, c0) in powers of s - s_k (scipy's PPoly layout, one row per piece);
   - a time-optimal (or jerk-limited) profile, sd = sqrt(x(s)): on interval k (length D, middle
     m, d = s - s_k, t = s - m) sdd(s) = u_k + w_k t + v_k (t^2 - D^2 / 12) with
     u_k = (x_k+1 - x_k) / (2 D) its mean, so x is cubic; a rest interval (bit 1: the first,
     bit 2: the last) leaves or reaches rest under a constant path jerk,
     x = x_top (d / D)^(4/3) (mirrored at the end).

   The time law advance(s, dt) is where the planned motion sd = max(h(s), floor) is dt seconds
   after s: one classical Runge-Kutta step for a spline; exact on every interval of an optimal
   profile (closed forms for constant and linear sdd, Runge-Kutta steps of at most
   IRB_CURVED_STEP where sdd is quadratic, of s'' = sdd(s) near rest). The period is
   integral ds / h(s): adaptive Gauss-Kronrod quadrature (relative tolerance 1e-12) on a spline,
   2 D / (sd_k + sd_k+1) or Gauss-Legendre from both ends of an optimal profile's interval. */

#ifndef IRB140_PROFILE_H
#define IRB140_PROFILE_H

#include "core.h"

enum { IRB_PROFILE_SPLINE = 1, IRB_PROFILE_OPTIMAL = 2 };

/* The longest Runge-Kutta steps of an optimal profile's time law (s). */
#define IRB_CURVED_STEP 2e-3
#define IRB_REST_STEP 1e-3

typedef struct {
    int kind, n, rest, curved;            /* n intervals; rest a bit mask; curved: some v != 0 */
    const double *knots, *coef;           /* spline: n + 1 knots, 4 n coefficients */
    const double *g, *x, *u, *w, *v;      /* optimal: n + 1 gridpoints and x; n of u, w, v */
} irb_profile;

/* Pack a profile into out (NULL: only the size); returns the number of doubles. */
size_t irb_spline_pack(int n, const double *knots, const double *coef, double *out);
/* x is clipped at zero; u is made from g and x. */
size_t irb_optimal_pack(int n, const double *g, const double *x, const double *w, const double *v, int rest,
                        double *out);

/* Read a packed profile of at most len doubles (its pointers point into `in`); *used is its
   length. IRB_BAD_ARGUMENT for a malformed one. */
int irb_profile_unpack(const double *in, size_t len, irb_profile *pr, size_t *used);

/* The first and last path coordinates. */
double irb_profile_start(const irb_profile *pr);
double irb_profile_end(const irb_profile *pr);

/* (h(s), h'(s)), s clamped to the range (h' = 0 where h = 0). */
void irb_profile_evaluate(const irb_profile *pr, double s, double *h, double *dh);

/* (h(s), sdd(s) = h h'), s clamped to the range. */
void irb_profile_state(const irb_profile *pr, double s, double *h, double *sdd);

/* (sd^2, sdd) at s, clamped to the range: an optimal profile's x(s) itself, a spline's h^2. */
void irb_profile_square_state(const irb_profile *pr, double s, double *square, double *sdd);

/* The planned time law dt seconds (s) after s; it creeps at `floor` (path units/s) where the
   profile is slower (a spline) or at rest and not accelerating (an optimal profile); it stops at
   the end of the range. */
double irb_profile_advance(const irb_profile *pr, double s, double dt, double floor);

/* Planned traversal time from lo to hi (s); infinite where the profile rests inside. */
double irb_profile_period(const irb_profile *pr, double lo, double hi);

/* The 12-point Gauss-Legendre nodes and weights on [0, 1] the optimal profiles integrate with. */
extern const double IRB_GAUSS_T[12], IRB_GAUSS_W[12];

#endif
