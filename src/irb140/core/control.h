/* The control laws: orbital stabilisation (thesis (5.9)) and PD with gravity compensation.

   The orbital law keeps (5.9)'s structure, model feed-forward plus feedback on y = q - q* and
   y' = qd - qd*, the feedback shaped by the model's inertia:

       tau = M^(q^) (qdd*^ + v) + C^(q^, qd^) qd*^ + G^(q^) + F^(qd*^),
       v   = -Lp y^ - Ld y^' - Li xi^

   with the error predicted where the torque acts: a torque computed from a measurement acts
   loop_delay samples later (1 under a Jacobi master, plus the measurement's own delay), so the
   unit double integrator y'' = v is stepped with the loop_delay commands in flight, and the
   feed-forward (q*^, qd*^, qdd*^) is the motion generator's reference where the torque acts,
   q^ = q*^ + y^. Further: a position filter q^_k = p + L (q_k - p), p = q^_k-1 + dt (qd_k-1 + qd_k) / 2
   (L = 1: none); the feedback's tool acceleration along the path bounded by tangential_max
   (m/s^2); the integral's contribution |Li xi| bounded by integral_max; a payload m^ in the model
   (M^ + m^ M_1 and so on, M_1 of 1 kg at the tool point alone) fitted to what each interval's
   torque did on the joints that slide, exponentially forgotten over payload_window seconds (held
   while that evidence is below IRB_PAYLOAD_EVIDENCE);
   actuator limits tau_max, the prediction then using the feedback the saturated torque gives and
   a saturated joint's integral standing still (anti-windup). */

#ifndef IRB140_CONTROL_H
#define IRB140_CONTROL_H

#include "robot.h"

/* The longest loop delay (samples): a Jacobi master's one plus 8 of the measurement's. */
#define IRB_MAX_LOOP_DELAY 9
/* Joint speed above which a joint counts as sliding in the payload fit (rad/s). */
#define IRB_SLIDING 0.02
/* The evidence sum(Y^2) below which the payload fit holds its estimate ((N m/kg)^2): with at least
   this much, a torque residual of 1 N m moves the estimate by at most 0.5 kg. A sliver of motion
   (one joint creeping past IRB_SLIDING under velocity noise, Y^2 = 0.02) otherwise gave 17 kg. */
#define IRB_PAYLOAD_EVIDENCE 4.0
/* Largest payload the fit reports (kg). */
#define IRB_PAYLOAD_MAX 30.0

typedef struct {
    double k[IRB140_HOISTED];       /* the model's dynamics constants, without payload */
    double k_unit[IRB140_HOISTED];  /* those of 1 kg at the tool point alone */
    irb_arm arm;
    double fc[3], beta[3];          /* the model's friction */
    double wp[3], wd[3], wi[3];     /* 1/s^2, 1/s, 1/s^3 */
    int loop_delay;                 /* samples, 0 to IRB_MAX_LOOP_DELAY */
    double integral_max, tangential_max, position_filter;
    double tau_max[3];              /* N m; 0: none */
    double payload, payload_window; /* kg, s */
    int friction_compensation;
} irb_orbital_config;

typedef struct {
    double xi[3];                                /* the integral of y (rad s) */
    int n_history;                               /* the commands in flight, oldest first (rad/s^2) */
    double history[IRB_MAX_LOOP_DELAY][3];
    int has_q_hat;
    double q_hat[3], qd_last[3];                 /* the filter's last estimate, the last velocity */
    int n_torques;                               /* the last loop_delay + 1 torques, oldest first */
    double torques[IRB_MAX_LOOP_DELAY + 1][3];
    int has_measured;
    double measured[6];                          /* the last measurement (q, qd) */
    int has_payload;
    double payload;                              /* kg */
    double fit[2];                               /* the fit's forgotten sums (sum Y^2, sum Y r) */
    double v[3];                                 /* the last command's feedback, as applied */
} irb_orbital_state;

/* The constants of a model of 35 parameters (irb_model_parameters' vector) for the orbital law. */
void irb_orbital_model(irb_orbital_config *cfg, const double *p35);

/* The state before the first sample. */
void irb_orbital_start(irb_orbital_state *st);

/* The torque (N m) for the measured q, qd (rad, rad/s), the reference at the measurement
   q_ref, qd_ref, qdd_ref and where the torque acts, ff = (q, qd, qdd) (NULL: the measurement's),
   dt (s) after the last sample; *out is the memory after this sample (it may be *in). */
void irb_orbital_torque(const irb_orbital_config *cfg, const irb_orbital_state *in, const double *q, const double *qd,
                        const double *q_ref, const double *qd_ref, const double *qdd_ref, const double *ff, double dt,
                        double *tau, irb_orbital_state *out);

/* PD with gravity compensation ((2.32), erratum 5): G^(q) + Kp (q* - q) + Kd (qd* - qd)
   [+ F^(qd*)] (N m), from the model's constants k and friction. */
void irb_pd_torque(const double *k, const double *fc, const double *beta, const double *kp, const double *kd,
                   int friction_compensation, const double *q, const double *qd, const double *q_ref,
                   const double *qd_ref, double *tau);

#endif
