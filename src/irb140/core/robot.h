/* The arm: its kinematics (DH, Table 3.1), its dynamics constants and its friction.

   irb_arm holds the link lengths a1, a2, a3 and the base height d1 (m); the elbow is chosen per
   call (up: q3 in (-pi/2, pi/2)). The dynamics take the hoisted constants k of
   dynamics_generated.h, made from the 35 parameters (a1, a2, a3, d1, g, then per link its mass,
   centre of mass and inertia about it, in its own frame) by irb_model_constants. */

#ifndef IRB140_ROBOT_H
#define IRB140_ROBOT_H

#include "core.h"
#include "dynamics_generated.h"

#define IRB_PARAMETERS 35

typedef struct {
    double a1, a2, a3, d1;
} irb_arm;

/* The arm of a 35-parameter vector. */
irb_arm irb_arm_of(const double *p35);

/* Tool point p (m) of the joint angles q (rad). */
void irb_fk(const irb_arm *arm, const double *q, double *p);

/* Inverse kinematics of the tool point p: q (rad). IRB_UNREACHABLE for a point out of reach,
   on the base axis or not finite. */
int irb_ik(const irb_arm *arm, int up, const double *p, double *q);

/* Linear-velocity Jacobian at q, rows j[0..2] of 3 (m/rad). */
void irb_jacobian(const irb_arm *arm, const double *q, double j[3][3]);

/* dJ/dt = sum_k dJ/dq_k qd_k at q along the joint rates qd (m/(rad s)). */
void irb_jacobian_dot(const irb_arm *arm, const double *q, const double *qd, double jd[3][3]);

/* The joint path at one tool point: q = ik(p), J dq = dp, J ddq = ddp - J'(dq) dq (the path's
   derivatives dp, ddp per unit of the path coordinate, or per second). IRB_UNREACHABLE or
   IRB_SINGULAR where that cannot be done. */
int irb_joint_point(const irb_arm *arm, int up, const double *p, const double *dp, const double *ddp,
                    double *q, double *dq, double *ddq);

/* Joint rates at a configuration: J dq = dp, J ddq = ddp - J'(dq) dq; IRB_SINGULAR for a singular J. */
int irb_path_rates(const irb_arm *arm, const double *q, const double *dp, const double *ddp, double *dq, double *ddq);

/* The 35 parameters of the arm with every link's mass and inertia scaled by inertia_scale, each
   link's also by mass_scale[i] (its centre of mass kept), and a point mass payload (kg) at the
   tool point (the origin of frame 3, (a3, 0, 0) there) merged into link 3: its centre of mass the
   mass-weighted mean, its inertia about it by the parallel-axis theorem. */
void irb_model_parameters(const double *base, double inertia_scale, const double *mass_scale, double payload,
                          double *out);

/* The hoisted constants k of a 35-parameter vector (dynamics_generated.h's irb140_hoisted_constants). */
void irb_model_constants(const double *p35, double *k);

/* M(q) as a full 3 x 3 matrix (row major) and the bias C(q, qd) qd + G(q), from the constants k. */
void irb_mass_matrix_and_bias(const double *k, const double *q, const double *qd, double *m9, double *bias);

/* M(q) a + C(q, qd) w + G(q) (N m), from the constants k. */
void irb_torque(const double *k, const double *q, const double *qd, const double *w, const double *a, double *tau);

/* Friction F(qd) = fc sgn(qd) + beta qd (N m), sgn(0) = 0. */
void irb_friction(const double *fc, const double *beta, const double *qd, double *out);

/* m x = b for a symmetric positive definite 3 x 3 m (upper triangle m00, m01, m02, m11, m12, m22). */
void irb_solve_spd3(const double *m6, const double *b, double *x);

#endif
