/* The time-optimal planner's hot passes (irb140.planning.topp): plain arrays in, plain arrays out.

   The discretised problem: stage i's rows a x_i + b u_i <= c (x_i = sd^2 at gridpoint i, u_i =
   sdd on interval i), x_i+1 = x_i + two_d_i u_i, the rows of every stage in one n x R array
   (row major). The block rows come first: per limit family, per sub-sample (k of them), per
   column (3); then the velocity rows between sub-samples (3 (k - 1)), then the two rows x >= 0.
   The Python planner builds the problem and reads the results; what runs here is every pass
   whose cost grows with the grid: the stage rows, the backward and forward passes, the binding
   limits' selection, envelopes and shapes, the switches, the refinement's overshoot and
   tightening, the path dynamics on a grid and the dense check of a profile.

   Functions returning int return 0, or -1 where memory runs out (the planner's working arrays
   are its own: malloc and free). NaN follows numpy's rules where the Python planner relies on
   them: a NaN is the least in a minimum and the first in an argmin. */

#ifndef IRB140_PLANNER_H
#define IRB140_PLANNER_H

#include "profile.h"

/* The passes' tolerances (irb140.tolerances): see reachability.py. */
typedef struct {
    double eps, set_rel, set_abs, step_rel, step_abs, empty_row, newton_rel, newton_x;
} irb_tolerances;

/* The backward pass: the controllable sets [lo_i, hi_i] (n + 1 each) from the end set
   [lo_end, hi_end]. Returns -1, the stage whose set is empty, or -2 out of memory. */
long irb_planner_backward(const double *a, const double *b, const double *c, const double *two_d, long n, long R,
                          double lo_end, double hi_end, const irb_tolerances *t, double *lo, double *hi);

/* The greedy forward pass from x0: the largest sdd each interval's up rows allow, landing in
   the next set; x (n + 1). */
void irb_planner_forward(const double *a, const double *b, const double *c, const double *two_d, long n, long R,
                         const double *lo, const double *hi, double x0, double eps, double *x);

/* Which limit binds each interval (limit: family * 3 + column, -1 none; kind: +1 an upper
   bound on sdd, -1 a lower one, 0 a bound on x alone), from the rows' slack at the profile
   (n x R), the block limits' codes (n x F: 1 upper, -1 lower, 2 x alone, 0 neither), the
   velocity rows between sub-samples that bound x (n x T) and whether every velocity limit of the
   interval bounds x alone (n); samples k, a limit counting as active within `active`. */
int irb_planner_binding_limits(const double *slack, const double *codes, const double *tangent_positive,
                               const double *velocity_only, long n, long R, long F, long T, long k, double active,
                               long *limit, long *kind);

/* At every interval's samples the envelope of the limits that bind it (n x k, NaN where none
   binds): the least upper bound (c - a x) / q where an upper bound binds, the greatest lower
   where a lower does, the least c / a on x alone; a, q, c the block rows (n x F k). */
void irb_planner_envelopes(const double *a, const double *q, const double *c, const double *xs, const double *codes,
                           const double *limit, const double *kind, long n, long k, long F, double *env);

/* Least squares design c = y for m stacked problems (design m x k x 3, values m x k, out m x 3)
   by the normal equations with partial pivoting; -1 where one is singular. */
int irb_planner_fit3(const double *design, const double *values, long m, long k, double *out);

/* Per interval (n; x has n + 1 points), whether sdd shaped by (w, v) keeps a motion at rest at an
   end (1.0) or not (0.0), and sdd at the interval's start and end. */
void irb_planner_rest_held(const double *x, const double *w, const double *v, const double *span, long n,
                           double *held, double *sdd_start, double *sdd_end);

/* The slope w and curvature v of sdd on each interval from the envelope of its binding limits
   (switches.binding_shapes); out_w holds the fallback slopes on entry. -1 where a fit is
   singular. k at most 64. */
int irb_planner_shapes_fit(const double *a, const double *q, const double *c, long blocks, long k, const double *xs,
                           const double *codes, const double *limit, const double *kind, const double *x,
                           const double *offsets, const double *grid, long n, long R, long F, double *out_w,
                           double *out_v);

/* alpha = M(q) dq, beta = M(q) ddq + C(q, dq) dq, gamma = G(q) at n points (q, dq, ddq n x 3)
   into out (3 x n x 3), from the model's constants k. */
void irb_planner_path_dynamics(const double *k, const double *q, const double *dq, const double *ddq, long n,
                               double *out);

/* How far each sampled limit rises above its bound between sub-samples (n x R, zero beyond the
   first `width` columns): the quadratic through three consecutive sub-samples. */
int irb_planner_overshoot(const double *a, const double *b, const double *c, const double *scale, const double *x,
                          const double *grid, long n, long R, long k, long width, double *out);

/* The rows' tightening where a limit rises above its planned bound between sub-samples by more
   than margin / 2 of it (optimal._excess): 1 with e set, 0 where nothing exceeds, -1 out of
   memory. */
int irb_planner_excess(const double *a, const double *b, const double *c, const double *scale, const double *limit,
                       const double *x, const double *grid, long n, long R, long k, long width, double margin,
                       double *e);

/* The rows' selection codes (StageRows.selection_codes) from their sdd and x coefficients. */
void irb_planner_row_codes(const double *q, const double *a, long blocks, long k, double x_row, long n, long R, long F,
                           long T, double *codes, double *tangent_positive, double *velocity_only);

/* The stage rows from the limit families p x + q sdd + r <= lim at the n m + 1 sub-samples
   `fine` (families x (n m + 1) x 3; lim families x 3), the velocity rows between sub-samples
   from Phi' and Phi'' (dq, ddq) and v_max, and the two rows x >= 0, scaled, into a, b, c, scale,
   limit, offset (n x R, R = F 3 (m + 1) + 3 m + 2), curved_c (n x 3 m), and the rows' sdd
   coefficient and shift basis. -1 out of memory. */
int irb_planner_stage_assemble(const double *fine, const double *grid, long n, long m, const double *p,
                               const double *q, const double *r, const double *lim, long F, const double *dq,
                               const double *ddq, const double *v_max, double null_scale, double null_row, double *a,
                               double *b, double *c, double *scale, double *limit, double *offset, double *curved_c,
                               double *sdd, double *slope, double *curve);

/* The ratio of every limit to its bound along a profile at n path coordinates s, into out
   (L x n, limit by limit): joint velocity |Phi' sd| / qd_max (3 rows); with qdd_max, joint
   acceleration |Phi'' sd^2 + Phi' sdd| / qdd_max; with tau_max, torque |alpha sdd + beta sd^2 +
   gamma (+ F_c sgn Phi' + beta_v Phi' sd with coulomb, viscous)| / tau_max (dynamics 3 x n x 3);
   then the tool's speed |p' sd| and acceleration |p' sdd + p'' sd^2| over their bounds (a bound
   <= 0: not there; tool_dp, tool_ddp n x 3). irb_planner_ratio_count gives L. */
long irb_planner_ratio_count(const double *qdd_max, const double *tau_max, double tool_speed_max,
                              double tool_acceleration_max);
void irb_planner_ratios(const irb_profile *profile, const double *s, const double *dq, const double *ddq,
                        const double *dynamics, const double *coulomb, const double *viscous, const double *qd_max,
                        const double *qdd_max, const double *tau_max, const double *tool_dp, const double *tool_ddp,
                        double tool_speed_max, double tool_acceleration_max, long n, double *out);

/* Per interval of points + 1 consecutive coordinates, the largest of L limits' ratios (L x n) at
   the points and between them: each limit's quadratic through every three consecutive points,
   its vertex where that is a maximum between the outer two. */
void irb_planner_interval_peaks(const double *ratios, long L, long n, long points, double *out);

/* Every row's slack at the profile (x, w, v; v NULL: zero) into slack (n x R), and x at the
   sub-samples (offsets n x k) into xs; curved_c (n x T) NULL: never taken. */
void irb_planner_profile_slack(const double *a, const double *b, const double *c, const double *curved_c, long blocks,
                               const double *slope, const double *curve, const double *x, const double *w,
                               const double *v, const double *grid, const double *offsets, long n, long R, long T,
                               long k, double *slack, double *xs);

/* The right-hand sides of the rows shaped by (w, v) (reachability.with_slopes) into out. */
void irb_planner_shifted_c(const double *c, const double *curved_c, long blocks, const double *slope,
                           const double *curve, const double *w, const double *v, long n, long R, long T, double *out);

/* The switches between binding limits (switches.switch_points): at most n into out; returns
   their number. k from 3 to 64. */
long irb_planner_switch_points(const double *a, const double *q, const double *c, long k, const double *limit,
                               const double *kind, const double *x, const double *w, const double *v,
                               const double *grid, const double *offsets, long n, long R, double *out);

/* The real roots of the quadratic through (z_m, g_m), m = 0, 1, 2 (Newton's divided differences,
   the stable form of the quadratic formula; the line's root where it is one): their number. */
int irb_planner_quadratic_roots(const double *z, const double *g, double *roots);

#endif
