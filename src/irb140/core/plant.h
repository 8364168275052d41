/* The arm as a plant: M q'' + C q' + G + F(q') = tau, with exact stick-slip friction and hard
   joint stops.

   Each joint is in a friction mode: +1 / -1 slipping (friction +-F_c + beta q', smooth while the
   mode holds) or 0 stuck (q' = q'' = 0, friction whatever holds it, up to F_c). Inside a mode
   the dynamics are integrated by classical fourth-order Runge-Kutta sub-steps; a mode ends at an
   event (a slipping joint's velocity reaches zero, a stuck joint's holding torque reaches F_c, a
   joint reaches a stop), located inside the sub-step by regula falsi (Illinois; Newton's steps on
   a slipping joint's velocity), where the modes are settled again. A joint that reaches a stop
   is stopped by a perfectly inelastic impact (the impulse through M that zeroes its velocity)
   and held there while the drive pushes into it; it leaves when the drive pulls away by more
   than F_c. */

#ifndef IRB140_PLANT_H
#define IRB140_PLANT_H

#include "robot.h"

typedef struct {
    double k[IRB140_HOISTED];   /* the true arm's dynamics constants (payload and scales in) */
    double fc[3], beta[3];      /* Coulomb (N m) and viscous (N m s/rad) friction */
    double lo[3], hi[3];        /* the stops (rad) */
    double tau_max[3];          /* actuator limits (N m); <= 0: none */
    int friction, joint_limits;
    int substeps;               /* Runge-Kutta sub-steps per communication step */
} irb_plant_config;

typedef struct {
    double q[3], qd[3];         /* rad, rad/s */
    int modes[3];               /* +1 / -1 slipping, 0 stuck or at a stop */
    int stops[3];               /* +1 held at the upper stop, -1 at the lower, 0 free */
    int limit_hit;              /* the first stop reached: +j upper, -j lower (1-based j), 0 none */
} irb_plant_state;

/* The state at q0, qd0 (joints at rest start stuck); IRB_BAD_ARGUMENT where a joint starts
   beyond its stops (with joint limits). */
int irb_plant_initial(const irb_plant_config *cfg, const double *q0, const double *qd0, irb_plant_state *state);

/* The torque the actuators apply (N m): tau within tau_max. */
void irb_plant_saturate(const irb_plant_config *cfg, const double *tau, double *out);

/* Advance the state over dt seconds with tau (N m) held (saturated first). IRB_CHATTER where
   events do not end within 1000 per sub-step. */
int irb_plant_step(const irb_plant_config *cfg, irb_plant_state *state, const double *tau, double dt);

/* The accelerations (rad/s^2) of the modes and stops at (q, qd) under the applied torque tau,
   and the torques friction or a stop must supply to hold each held joint at rest (N m). */
void irb_plant_accelerations(const irb_plant_config *cfg, const double *q, const double *qd, const double *tau,
                             const int *modes, const int *stops, double *qdd, double *holding);

/* The velocities after a perfectly inelastic impact that brings the joints at a stop (stops
   non-zero) to rest: the impulse on those joints through M; the others keep their momentum. */
void irb_plant_impact(const irb_plant_config *cfg, const double *q, double *qd, const int *stops);

#endif
