/* Task-space paths p(s): circle arcs and straight lines (thesis Sections 4.1-4.3).

   A circle arc is p(s) = c + R (cos s u + sin s v), u the direction of s = 0 and v = n x u in
   the circle's plane (s in rad); a line is p(s) = a + (s - s0) p' (s in m, or the thesis's
   s = x). The projection s = Pr(p) is closed form: on an arc the angle of p about the centre in
   the turn nearest a previous s (continuous across +-pi), on a line the foot of the
   perpendicular; neither is clamped to the range. */

#ifndef IRB140_PATH_H
#define IRB140_PATH_H

#include "core.h"

enum { IRB_PATH_CIRCLE = 1, IRB_PATH_LINE = 2 };

/* Doubles of a path's packed form (irb_path_pack / irb_path_unpack). */
#define IRB_PATH_DOUBLES 13

typedef struct {
    int kind;
    double o[3];      /* circle: centre; line: start point (m) */
    double e1[3];     /* circle: u, unit; line: p' (m per path unit) */
    double e2[3];     /* circle: v = n x u, unit; line: unused */
    double radius;    /* circle: R (m) */
    double s0, s1;    /* the path coordinate's range */
} irb_path;

/* A circle arc from its centre (m), radius (m), unit basis u, v of its plane and range (rad). */
irb_path irb_circle(const double *centre, double radius, const double *u, const double *v, double s0, double s1);

/* A line through start (m) with p' = dp at s = s0, on the range [s0, s1]. */
irb_path irb_line(const double *start, const double *dp, double s0, double s1);

/* p(s), p'(s), p''(s) (m, m per path unit, m per path unit^2); any output may be NULL. */
void irb_path_derivatives(const irb_path *path, double s, double *p, double *dp, double *ddp);

/* p'''(s) (m per path unit^3). */
void irb_path_third(const irb_path *path, double s, double *dddp);

/* |p'(s)| (m per path unit). */
double irb_path_speed(const irb_path *path, double s);

/* The path coordinate of the point of the path nearest p (m). On an arc, the angle in the turn
   nearest `near` (rad); has_near 0 takes the middle of the range. */
double irb_path_project(const irb_path *path, const double *p, double near, int has_near);

/* The path as IRB_PATH_DOUBLES doubles, and back (IRB_BAD_ARGUMENT for an unknown kind). */
void irb_path_pack(const irb_path *path, double *out);
int irb_path_unpack(const double *in, irb_path *path);

#endif
