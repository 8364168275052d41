/* The motion generator: from the measured configuration to the reference (thesis Fig. 5.1).

   A plan is a chain of segments, each a path p(s), the arm and elbow its joint path
   Phi(s) = ik(p(s)) is taken with, a velocity profile h(s) and the range [s_start, s_end] the
   motion runs over. Every sample the generator projects the measured tool point onto the current
   segment's path, s = Pr(q) (continuous across an arc's +-pi), moves on to the next segment when
   s passes the end of this one, and returns

       sd = h(s*),  sdd = h'(s*) h(s*),
       q* = Phi(s*),  qd* = Phi'(s*) sd,  qdd* = Phi''(s*) sd^2 + Phi'(s*) sdd,

   with s* = Pr(q) (window 0: the thesis's law), or, with a phase window of w metres, s* the
   planned time law followed from the last sample, held within w of the arm's projection along
   the path. Where the profile is slower than IRB_CREEP_VELOCITY the reference creeps at that
   speed without acceleration. The feed-forward reference q_ff, qd_ff, qdd_ff is the same `lead`
   seconds later along the planned time law (across segment ends). The motion is done when the
   arm (and, with a window, the time law) reaches the end of the last segment, within
   IRB_END_TOLERANCE where the profile brakes to rest; the reference then holds the end point at
   rest.

   A plan packs into doubles: IRB_PLAN_MAGIC, its version, the number of segments, then per
   segment its path (IRB_PATH_DOUBLES), a1, a2, a3, d1 (m), elbow up (1) or down (0), s_start,
   s_end and its packed profile. */

#ifndef IRB140_MOTION_H
#define IRB140_MOTION_H

#include "path.h"
#include "profile.h"
#include "robot.h"

#define IRB_PLAN_MAGIC 140.0
#define IRB_PLAN_VERSION 1.0

/* The thesis's "zero" path velocity (path units/s): the generator never commands less. */
#define IRB_CREEP_VELOCITY 0.001
/* The default phase window (m). */
#define IRB_PHASE_WINDOW 5e-4
/* The end counts as reached within this distance along the path (m) where the profile brakes to rest. */
#define IRB_END_TOLERANCE 5e-5
/* The step (s) of the time law when the feed-forward looks ahead. */
#define IRB_LEAD_STEP 0.004

typedef struct {
    irb_path path;
    irb_arm arm;
    int up;
    irb_profile profile;
    double s_start, s_end;
    double end; /* where the motion counts as finished on this segment */
} irb_segment;

typedef struct {
    int segment;   /* 0-based */
    double s;      /* the last projection */
    int done;
    int timed;     /* s_ref holds the last reference's path coordinate */
    double s_ref;
} irb_generator;

typedef struct {
    double q[3], qd[3], qdd[3]; /* rad, rad/s, rad/s^2 */
    double s, sd, sdd;          /* Pr(q), h(s*), h'(s*) h(s*) */
    int segment, done;
    double s_ref;               /* s* */
    double q_ff[3], qd_ff[3], qdd_ff[3];
} irb_reference;

/* The number of segments of a packed plan of len doubles; -1 for a malformed one. */
int irb_plan_segments(const double *in, size_t len);

/* Read a packed plan into segs (at most max; their profiles point into `in`). */
int irb_plan_unpack(const double *in, size_t len, irb_segment *segs, int max, int *n);

/* Pack one segment (out NULL: only the size); returns the number of doubles. */
size_t irb_plan_pack_segment(const irb_path *path, const irb_arm *arm, int up, double s_start, double s_end,
                             const double *profile, size_t profile_len, double *out);

/* The generator at the start of the first segment. */
void irb_motion_start(const irb_segment *segs, irb_generator *g);

/* Phi(s_start) and Phi'(s_start) h(s_start) of the first segment (rad, rad/s). */
int irb_motion_start_state(const irb_segment *segs, double *q, double *qd);

/* Phi, Phi' sd, Phi'' sd^2 + Phi' sdd on segment seg at s (creeping where the profile is slower
   than IRB_CREEP_VELOCITY); at rest with `rest`. */
int irb_motion_point(const irb_segment *seg, double s, int rest, double *q, double *qd, double *qdd);

/* Where the planned time law is `lead` seconds after s on segment k: *k_out, *s_out. */
void irb_motion_ahead(const irb_segment *segs, int n, int k, double s, double lead, int *k_out, double *s_out);

/* The reference for the measured angles q (rad), dt seconds after the last sample, with a phase
   window (m) and the feed-forward `lead` seconds ahead; *next is the generator's memory after
   this sample (state and next may be the same). IRB_UNREACHABLE or IRB_SINGULAR where the
   joint path cannot be evaluated. */
int irb_motion_reference(const irb_segment *segs, int n, const irb_generator *state, const double *q, double dt,
                         double window, double lead, irb_reference *out, irb_generator *next);

#endif
