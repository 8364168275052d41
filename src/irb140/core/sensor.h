/* Joint sensing: encoder quantisation, Gaussian noise, velocity by differencing, delay.

   Each sample turns the true (q, qd) into a measurement: positions quantised to the encoder's
   resolution (mid-tread, resolution * round(q / resolution), half to even), plus Gaussian noise
   of standard deviation noise_q; velocities measured (qd plus noise of deviation noise_qd) or
   differenced from the measured positions, (q_k - q_k-1) / dt; the whole measurement delayed by
   delay_steps samples (the first samples repeat the first measurement).

   The noise: xoshiro256** seeded through splitmix64 with `seed`; uniform doubles
   (x >> 11) 2^-53; standard normals by Box-Muller, a pair from two uniforms u1, u2:
   sqrt(-2 ln(1 - u1)) (cos 2 pi u2, sin 2 pi u2). Every sample draws six normals, whatever is
   measured: the first three for q, the last three for qd. */

#ifndef IRB140_SENSOR_H
#define IRB140_SENSOR_H

#include <stdint.h>

#include "core.h"

/* The longest delay (samples). */
#define IRB_SENSOR_MAX_DELAY 250

typedef struct {
    double resolution, noise_q, noise_qd;  /* rad, rad, rad/s */
    uint64_t seed;
    int differenced, delay_steps;
} irb_sensor_config;

typedef struct {
    uint64_t rng[4];
    int has_noise;                 /* the present sample's noise is drawn */
    double noise[6];
    int has_previous;              /* previous: the last sample's measured position */
    double previous[3];
    int line_count, line_start;    /* the delay line, a ring of undelayed measurements */
    double line[IRB_SENSOR_MAX_DELAY][6];
    int has_last;                  /* last: the measurement of the last sample ended */
    double last[6];
} irb_sensor_state;

/* The encoder's reading of q: resolution * round(q / resolution), half to even (q itself for
   resolution 0). */
double irb_sensor_quantise(double resolution, double q);

/* The state before the first sample. */
void irb_sensor_start(const irb_sensor_config *cfg, irb_sensor_state *st);

/* The measurement (q, qd) of the present sample into out[6], without ending it: reading it again
   gives the same numbers. dt (s) is the time since the last sample, for differencing. */
void irb_sensor_sample(const irb_sensor_config *cfg, irb_sensor_state *st, const double *q, const double *qd,
                       double dt, double *out);

/* End the present sample with the true state it was taken at. */
void irb_sensor_commit(const irb_sensor_config *cfg, irb_sensor_state *st, const double *q, const double *qd, double dt);

#endif
