/* The sensor (sensor.h). */

#include "sensor.h"

#include <string.h>

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

static uint64_t next(uint64_t *s) /* xoshiro256** */
{
    const uint64_t result = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

static double uniform(uint64_t *s)
{
    return (double)(next(s) >> 11) * 0x1.0p-53;
}

double irb_sensor_quantise(double resolution, double q)
{
    return resolution == 0.0 ? q : resolution * nearbyint(q / resolution);
}

void irb_sensor_start(const irb_sensor_config *cfg, irb_sensor_state *st)
{
    memset(st, 0, sizeof *st);
    uint64_t x = cfg->seed;
    for (int i = 0; i < 4; i++)
        st->rng[i] = splitmix64(&x);
}

static void draw(irb_sensor_state *st)
{
    for (int pair = 0; pair < 3; pair++) {
        const double u1 = uniform(st->rng), u2 = uniform(st->rng);
        const double radius = sqrt(-2.0 * log(1.0 - u1)), angle = 2.0 * M_PI * u2;
        st->noise[2 * pair] = radius * cos(angle);
        st->noise[2 * pair + 1] = radius * sin(angle);
    }
    st->has_noise = 1;
}

/* The undelayed measurement of the present sample. */
static void current(const irb_sensor_config *cfg, irb_sensor_state *st, const double *q, const double *qd, double dt,
                    double *out)
{
    if (!st->has_noise)
        draw(st);
    for (int i = 0; i < 3; i++) {
        out[i] = irb_sensor_quantise(cfg->resolution, q[i]) + cfg->noise_q * st->noise[i];
    }
    for (int i = 0; i < 3; i++) {
        if (cfg->differenced)
            out[3 + i] = (out[i] - (st->has_previous ? st->previous[i] : out[i])) / dt;
        else
            out[3 + i] = qd[i] + cfg->noise_qd * st->noise[3 + i];
    }
}

void irb_sensor_sample(const irb_sensor_config *cfg, irb_sensor_state *st, const double *q, const double *qd,
                       double dt, double *out)
{
    double now[6];
    current(cfg, st, q, qd, dt, now);
    /* d samples back: the oldest of the line, which holds at most d (with fewer, the first
       measurement); the present one without delay or before the first commit */
    const int d = cfg->delay_steps;
    memcpy(out, (d == 0 || st->line_count == 0) ? now : st->line[st->line_start], sizeof now);
}

void irb_sensor_commit(const irb_sensor_config *cfg, irb_sensor_state *st, const double *q, const double *qd, double dt)
{
    double now[6];
    irb_sensor_sample(cfg, st, q, qd, dt, st->last);
    st->has_last = 1;
    current(cfg, st, q, qd, dt, now);
    const int d = cfg->delay_steps;
    if (d > 0) {
        if (st->line_count < d) {
            memcpy(st->line[(st->line_start + st->line_count) % d], now, sizeof now);
            st->line_count++;
        } else {
            memcpy(st->line[st->line_start], now, sizeof now);
            st->line_start = (st->line_start + 1) % d;
        }
    }
    memcpy(st->previous, now, 3 * sizeof(double));
    st->has_previous = 1;
    st->has_noise = 0;
}
