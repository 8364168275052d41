/* The plant (plant.h). */

#include "plant.h"


static int any_stop(const int *stops)
{
    return stops[0] || stops[1] || stops[2];
}

static int sign_of(double v)
{
    return v > 0.0 ? 1 : (v < 0.0 ? -1 : 0);
}

int irb_plant_initial(const irb_plant_config *cfg, const double *q0, const double *qd0, irb_plant_state *state)
{
    for (int i = 0; i < 3; i++) {
        if (cfg->joint_limits && !(cfg->lo[i] <= q0[i] && q0[i] <= cfg->hi[i]))
            return IRB_BAD_ARGUMENT;
        state->q[i] = q0[i];
        state->qd[i] = qd0[i];
        state->modes[i] = cfg->friction ? sign_of(qd0[i]) : 1;
        state->stops[i] = 0;
    }
    state->limit_hit = 0;
    return IRB_OK;
}

void irb_plant_saturate(const irb_plant_config *cfg, const double *tau, double *out)
{
    for (int i = 0; i < 3; i++) {
        const double lim = cfg->tau_max[i];
        double v = tau[i];
        if (lim > 0.0)
            v = v < -lim ? -lim : (v > lim ? lim : v);
        out[i] = v;
    }
}

void irb_plant_accelerations(const irb_plant_config *cfg, const double *q, const double *qd, const double *tau,
                             const int *modes, const int *stops, double *qdd, double *holding)
{
    double m[9], bias[3], drive[3], rhs[3], m6[6];
    irb_mass_matrix_and_bias(cfg->k, q, qd, m, bias);
    int free[3], n = 0;
    for (int i = 0; i < 3; i++) {
        drive[i] = tau[i] - bias[i];
        qdd[i] = holding[i] = 0.0;
        if (!stops[i] && (!cfg->friction || modes[i] != 0))
            free[n++] = i;
    }
    for (int r = 0; r < n; r++) {
        const int i = free[r];
        rhs[r] = cfg->friction ? drive[i] - cfg->fc[i] * modes[i] - cfg->beta[i] * qd[i] : drive[i];
    }
    if (n == 3) {
        m6[0] = m[0], m6[1] = m[1], m6[2] = m[2], m6[3] = m[4], m6[4] = m[5], m6[5] = m[8];
        irb_solve_spd3(m6, rhs, qdd);
        return;
    }
    if (n == 1) {
        qdd[free[0]] = rhs[0] / m[4 * free[0]];
    } else if (n == 2) {
        const int i = free[0], j = free[1];
        const double a = m[3 * i + i], b = m[3 * i + j], c = m[3 * j + i], d = m[3 * j + j];
        const double det = a * d - b * c;
        qdd[i] = (d * rhs[0] - b * rhs[1]) / det;
        qdd[j] = (a * rhs[1] - c * rhs[0]) / det;
    }
    for (int i = 0; i < 3; i++)
        if (stops[i] || (cfg->friction && modes[i] == 0))
            holding[i] = drive[i] - (m[3 * i] * qdd[0] + m[3 * i + 1] * qdd[1] + m[3 * i + 2] * qdd[2]);
}

/* One Runge-Kutta step of length h in fixed modes; held joints end it at rest. */
static void rk4(const irb_plant_config *cfg, const double *q, const double *v, const double *tau, const int *modes,
                const int *stops, double h, double *qn, double *vn)
{
    double a[3], b[3], c[3], e[3], p[3], u[3], r[3], w[3], s[3], z[3], hold[3];
    const double g = 0.5 * h;
    irb_plant_accelerations(cfg, q, v, tau, modes, stops, a, hold);
    for (int i = 0; i < 3; i++)
        p[i] = q[i] + g * v[i], u[i] = v[i] + g * a[i];
    irb_plant_accelerations(cfg, p, u, tau, modes, stops, b, hold);
    for (int i = 0; i < 3; i++)
        r[i] = q[i] + g * u[i], w[i] = v[i] + g * b[i];
    irb_plant_accelerations(cfg, r, w, tau, modes, stops, c, hold);
    for (int i = 0; i < 3; i++)
        s[i] = q[i] + h * w[i], z[i] = v[i] + h * c[i];
    irb_plant_accelerations(cfg, s, z, tau, modes, stops, e, hold);
    const double kh = h / 6.0;
    for (int i = 0; i < 3; i++) {
        qn[i] = q[i] + kh * (v[i] + 2.0 * (u[i] + w[i]) + z[i]);
        vn[i] = v[i] + kh * (a[i] + 2.0 * (b[i] + c[i]) + e[i]);
        if (stops[i] || (cfg->friction && modes[i] == 0))
            vn[i] = 0.0;
    }
}

/* Signed distances to the end of the current modes (positive inside): 0-2 a slipping joint's
   modes_i qd_i, a stuck one's F_c - |holding|, one at a stop F_c + stop holding; 3-5 a moving
   joint's distance to its nearer stop. Joints in the bit mask quiet, and inactive entries, 1. */
static void events(const irb_plant_config *cfg, const double *q, const double *qd, const double *tau,
                   const int *modes, int quiet, const int *stops, double *g)
{
    for (int i = 0; i < 3; i++) {
        const double up = cfg->hi[i] - q[i], down = q[i] - cfg->lo[i];
        g[3 + i] = (cfg->joint_limits && !stops[i]) ? (up < down ? up : down) : 1.0;
    }
    const int stopped = any_stop(stops);
    if (!stopped && !cfg->friction) {
        g[0] = g[1] = g[2] = 1.0;
        return;
    }
    if (!stopped && modes[0] && modes[1] && modes[2]) {
        for (int i = 0; i < 3; i++)
            g[i] = modes[i] * qd[i];
        return;
    }
    double qdd[3], holding[3];
    irb_plant_accelerations(cfg, q, qd, tau, modes, stops, qdd, holding);
    for (int i = 0; i < 3; i++) {
        const double fc = cfg->friction ? cfg->fc[i] : 0.0;
        if ((quiet >> i) & 1)
            g[i] = 1.0;
        else if (stops[i])
            g[i] = fc + stops[i] * holding[i];
        else if (!cfg->friction)
            g[i] = 1.0;
        else if (modes[i] != 0)
            g[i] = modes[i] * qd[i];
        else
            g[i] = fc - fabs(holding[i]);
    }
}

/* How far a held joint's holding torque exceeds what keeps it at rest (> 1: it moves). */
static double release_ratio(const irb_plant_config *cfg, int i, double holding, int stop)
{
    const double fc = cfg->friction ? cfg->fc[i] : 0.0;
    if (stop * holding > 0.0) /* pushing into the stop: the stop holds it */
        return 0.0;
    if (fc > 0.0)
        return fabs(holding) / fc;
    return holding != 0.0 ? INFINITY : 0.0;
}

typedef struct {
    const irb_plant_config *cfg;
    const double *q, *qd, *tau;
    int modes[3], held[3], settled;
} settling;

static void still(const settling *st, int *out)
{
    for (int k = 0; k < 3; k++)
        out[k] = st->modes[k] == 0 ? st->held[k] : 0;
}

/* How far a released joint's acceleration may point against its direction and still count as
   consistent (rad/s^2): at a break-away the holding torque has just reached F_c, so the slipping
   acceleration is zero but for rounding, and the joint starts the way its holding torque pushes. */
#define RELEASE_TOLERANCE 1e-9

/* Release joint i in direction sign if it then accelerates that way, else the other way (never
   into a stop), else it stays held and settled. */
static void release(settling *st, int i, int sign)
{
    const int stop = st->held[i];
    const int directions[2] = {sign, -sign};
    for (int d = 0; d < 2; d++) {
        const int direction = directions[d];
        if (stop && direction == stop)
            continue;
        st->modes[i] = direction;
        int stops[3];
        double qdd[3], holding[3];
        still(st, stops);
        irb_plant_accelerations(st->cfg, st->q, st->qd, st->tau, st->modes, stops, qdd, holding);
        if (direction * qdd[i] > -RELEASE_TOLERANCE)
            return;
    }
    st->modes[i] = 0;
    st->settled |= 1 << i;
}

static int is_held(const settling *st, int i)
{
    return st->modes[i] == 0 && (st->cfg->friction || st->held[i] != 0);
}

/* Consistent friction modes for a state: moving joints keep their velocity's sign; joints at
   rest start held, and while some held joint needs more than F_c to stay (one at a stop: pulled
   away by more than F_c) the one that exceeds it most is released in its holding torque's
   direction (released: joints known to break away, with their direction; pinned: a bit mask of
   joints at rest that stay stuck). A joint at a stop released has mode +-1: release_stops. */
static void settle_modes(const irb_plant_config *cfg, const double *q, const double *qd, const double *tau,
                         const int *released, int pinned, const int *stops, int *modes)
{
    const int stopped = any_stop(stops);
    int any_released = released && (released[0] || released[1] || released[2]);
    if (!cfg->friction && !stopped) {
        modes[0] = modes[1] = modes[2] = 1;
        return;
    }
    settling st = {cfg, q, qd, tau, {1, 1, 1}, {stops[0], stops[1], stops[2]}, pinned};
    if (cfg->friction) {
        for (int i = 0; i < 3; i++)
            st.modes[i] = sign_of(qd[i]);
        if (!stopped && !any_released && !pinned && st.modes[0] && st.modes[1] && st.modes[2]) {
            for (int i = 0; i < 3; i++)
                modes[i] = st.modes[i];
            return;
        }
    }
    for (int i = 0; i < 3; i++) {
        if (stops[i])
            st.modes[i] = 0;
        if ((pinned >> i) & 1 && qd[i] == 0.0)
            st.modes[i] = 0;
    }
    if (released)
        for (int i = 0; i < 3; i++)
            if (released[i] && !((pinned >> i) & 1))
                release(&st, i, released[i]);
    for (;;) {
        if (!(is_held(&st, 0) || is_held(&st, 1) || is_held(&st, 2)))
            break;
        int s3[3];
        double qdd[3], holding[3];
        still(&st, s3);
        irb_plant_accelerations(cfg, q, qd, tau, st.modes, s3, qdd, holding);
        int worst = -1;
        double excess = 1.0;
        for (int i = 0; i < 3; i++) {
            if (is_held(&st, i) && !((st.settled >> i) & 1)) {
                const double ratio = release_ratio(cfg, i, holding[i], st.held[i]);
                if (ratio > excess)
                    worst = i, excess = ratio;
            }
        }
        if (worst < 0)
            break;
        release(&st, worst, holding[worst] > 0.0 ? 1 : -1);
    }
    for (int i = 0; i < 3; i++)
        modes[i] = (!cfg->friction && st.modes[i] == 0 && !st.held[i]) ? 1 : st.modes[i];
}

static void release_stops(int *stops, const int *modes)
{
    for (int i = 0; i < 3; i++)
        if (modes[i] != 0)
            stops[i] = 0;
}

/* The impulse on the stopped joints for which qd+ = qd + M^-1 E lambda has E^T qd+ = 0. */
void irb_plant_impact(const irb_plant_config *cfg, const double *q, double *qd, const int *stops)
{
    double m[9], bias[3], inv[9];
    const double zero[3] = {0.0, 0.0, 0.0};
    irb_mass_matrix_and_bias(cfg->k, q, zero, m, bias);
    const double c00 = m[4] * m[8] - m[5] * m[7], c01 = m[5] * m[6] - m[3] * m[8], c02 = m[3] * m[7] - m[4] * m[6];
    const double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
    inv[0] = c00 / det, inv[1] = (m[2] * m[7] - m[1] * m[8]) / det, inv[2] = (m[1] * m[5] - m[2] * m[4]) / det;
    inv[3] = c01 / det, inv[4] = (m[0] * m[8] - m[2] * m[6]) / det, inv[5] = (m[2] * m[3] - m[0] * m[5]) / det;
    inv[6] = c02 / det, inv[7] = (m[1] * m[6] - m[0] * m[7]) / det, inv[8] = (m[0] * m[4] - m[1] * m[3]) / det;
    int locked[3], n = 0;
    for (int i = 0; i < 3; i++)
        if (stops[i])
            locked[n++] = i;
    double lam[3] = {0.0, 0.0, 0.0};
    if (n == 1) {
        lam[0] = -qd[locked[0]] / inv[4 * locked[0]];
    } else if (n == 2) {
        const int i = locked[0], j = locked[1];
        const double a = inv[3 * i + i], b = inv[3 * i + j], c = inv[3 * j + i], d = inv[3 * j + j];
        const double dt = a * d - b * c, r0 = -qd[i], r1 = -qd[j];
        lam[0] = (d * r0 - b * r1) / dt;
        lam[1] = (a * r1 - c * r0) / dt;
    } else if (n == 3) {
        qd[0] = qd[1] = qd[2] = 0.0;
        return;
    }
    double out[3];
    for (int r = 0; r < 3; r++) {
        out[r] = qd[r];
        for (int c = 0; c < n; c++)
            out[r] += inv[3 * r + locked[c]] * lam[c];
    }
    for (int r = 0; r < 3; r++)
        qd[r] = stops[r] ? 0.0 : out[r];
}

/* The earliest event time in (0, hh] (theta), the state there and the events that hold there
   (a bit mask of the six event functions). */
static double locate_event(const irb_plant_config *cfg, const double *q, const double *qd, const double *tau,
                           const int *modes, double hh, const double *g_end, int quiet, const int *stops,
                           double *q_e, double *v_e, int *hit)
{
    double g0[6], qc[3], vc[3], gc_all[6];
    events(cfg, q, qd, tau, modes, quiet, stops, g0);
    int moving[3];
    for (int i = 0; i < 3; i++)
        moving[i] = !stops[i] && (!cfg->friction || modes[i] != 0);
    double best = hh;
    for (int i = 0; i < 6; i++) {
        if (!(g_end[i] <= 0.0))
            continue;
        double a = 0.0, fa = g0[i] > 0.0 ? g0[i] : 0.0, b = hh, fb = g_end[i];
        if (fa == 0.0) {
            best = 0.0;
            continue;
        }
        const double scale = i < 3 && cfg->fc[i] > 1.0 ? cfg->fc[i] : 1.0;
        const double tol = i >= 3 ? 1e-13 : (moving[i] ? 1e-13 : 1e-11 * scale);
        double theta = a - fa * (b - a) / (fb - fa), gc = 0.0;
        int side = 0;
        for (int it = 0; it < 50; it++) {
            rk4(cfg, q, qd, tau, modes, stops, theta, qc, vc);
            events(cfg, qc, vc, tau, modes, quiet, stops, gc_all);
            gc = gc_all[i];
            if (gc > 0.0) {
                a = theta, fa = gc;
                if (side == -1)
                    fb *= 0.5;
                side = -1;
            } else {
                b = theta, fb = gc;
                if (side == 1)
                    fa *= 0.5;
                side = 1;
            }
            if (fabs(gc) <= tol || b - a <= 1e-14 * hh)
                break;
            if (i < 3 && moving[i] && cfg->friction) {
                double qdd[3], holding[3];
                irb_plant_accelerations(cfg, qc, vc, tau, modes, stops, qdd, holding);
                const double slope = modes[i] * qdd[i];
                const double newton = slope != 0.0 ? theta - gc / slope : -1.0;
                theta = (a < newton && newton < b) ? newton : a - fa * (b - a) / (fb - fa);
            } else {
                theta = a - fa * (b - a) / (fb - fa);
            }
        }
        const double at = (fabs(gc) <= tol || gc <= 0.0) ? theta : b;
        if (at < best)
            best = at;
    }
    if (best > 0.0) {
        rk4(cfg, q, qd, tau, modes, stops, best, q_e, v_e);
    } else {
        for (int i = 0; i < 3; i++)
            q_e[i] = q[i], v_e[i] = qd[i];
    }
    double ge[6];
    events(cfg, q_e, v_e, tau, modes, quiet, stops, ge);
    *hit = 0;
    int first = -1;
    for (int i = 0; i < 6; i++) {
        if (!(g_end[i] <= 0.0))
            continue;
        if (first < 0)
            first = i;
        const double scale = i < 3 && cfg->fc[i] > 1.0 ? cfg->fc[i] : 1.0;
        const double bound = i >= 3 ? 1e-12 : (moving[i] ? 1e-9 : 1e-9 * scale);
        if (ge[i] <= bound)
            *hit |= 1 << i;
    }
    if (!*hit && first >= 0)
        *hit = 1 << first;
    return best;
}

int irb_plant_step(const irb_plant_config *cfg, irb_plant_state *state, const double *tau_in, double dt)
{
    double tau[3], q[3], qd[3];
    irb_plant_saturate(cfg, tau_in, tau);
    int stops[3], modes[3], limit_hit = state->limit_hit;
    for (int i = 0; i < 3; i++) {
        q[i] = state->q[i];
        qd[i] = state->qd[i];
        stops[i] = state->stops[i];
    }
    if (cfg->friction || any_stop(stops)) {
        settle_modes(cfg, q, qd, tau, NULL, 0, stops, modes);
        release_stops(stops, modes);
    } else {
        modes[0] = modes[1] = modes[2] = 1;
    }
    const double h = dt / (double)cfg->substeps;
    double remaining = dt;
    long guard = 0;
    int instant[6] = {0, 0, 0, 0, 0, 0}; /* zero-length events per event function in this step */
    int pinned = 0;
    while (remaining > 1e-15 * dt) {
        if (++guard > 1000L * cfg->substeps)
            return IRB_CHATTER;
        const double hh = h < remaining ? h : remaining;
        double q_new[3], v_new[3], g_new[6];
        rk4(cfg, q, qd, tau, modes, stops, hh, q_new, v_new);
        events(cfg, q_new, v_new, tau, modes, pinned, stops, g_new);
        double least = g_new[0];
        for (int i = 1; i < 6; i++)
            least = g_new[i] < least ? g_new[i] : least;
        if (least > 0.0) {
            for (int i = 0; i < 3; i++)
                q[i] = q_new[i], qd[i] = v_new[i];
            remaining -= hh;
            continue;
        }
        int hit;
        double q_e[3], v_e[3];
        const double theta = locate_event(cfg, q, qd, tau, modes, hh, g_new, pinned, stops, q_e, v_e, &hit);
        for (int i = 0; i < 3; i++)
            q[i] = q_e[i], qd[i] = v_e[i];
        if (theta <= 1e-12 * hh) {
            /* A joint that keeps ending its mode at once sits exactly on the stick-slip boundary:
               hold it stuck for the rest of the step instead of cycling. */
            pinned = 0;
            for (int i = 0; i < 6; i++) {
                if ((hit >> i) & 1)
                    instant[i]++;
                if (i < 3 && instant[i] >= 3)
                    pinned |= 1 << i;
            }
        }
        const int limit_joints = (hit >> 3) & 7;
        if (limit_joints) {
            for (int j = 0; j < 3; j++) {
                if (!((limit_joints >> j) & 1))
                    continue;
                const int side = q[j] >= 0.5 * (cfg->lo[j] + cfg->hi[j]) ? 1 : -1;
                q[j] = side > 0 ? cfg->hi[j] : cfg->lo[j];
                stops[j] = side;
                if (!limit_hit)
                    limit_hit = side * (j + 1);
            }
            irb_plant_impact(cfg, q, qd, stops);
            for (int i = 0; i < 3; i++)
                if (stops[i])
                    modes[i] = 0;
        }
        int released[3] = {0, 0, 0};
        for (int i = 0; i < 3; i++)
            if ((hit >> i) & 1 && !stops[i] && modes[i] != 0)
                qd[i] = 0.0; /* the slipping joint stops exactly; the modes decide stick or reverse */
        double qdd[3], holding[3];
        irb_plant_accelerations(cfg, q, qd, tau, modes, stops, qdd, holding);
        for (int i = 0; i < 3; i++) {
            const int held = stops[i] || (cfg->friction && modes[i] == 0);
            if ((hit >> i) & 1 && held && !((limit_joints >> i) & 1))
                released[i] = holding[i] > 0.0 ? 1 : -1; /* break-away in the holding torque's direction */
        }
        remaining -= theta;
        for (int i = 0; i < 3; i++)
            if ((pinned >> i) & 1)
                qd[i] = 0.0;
        settle_modes(cfg, q, qd, tau, released, pinned, stops, modes);
        release_stops(stops, modes);
        /* A joint left stuck although its holding torque exceeds F_c (no direction of motion is
           consistent through the coupling of M) stays stuck until the end of the step. */
        irb_plant_accelerations(cfg, q, qd, tau, modes, stops, qdd, holding);
        for (int i = 0; i < 3; i++)
            if (cfg->friction && !stops[i] && modes[i] == 0 && fabs(holding[i]) >= cfg->fc[i])
                pinned |= 1 << i;
    }
    for (int i = 0; i < 3; i++) {
        state->q[i] = q[i];
        state->qd[i] = qd[i];
        state->modes[i] = modes[i];
        state->stops[i] = stops[i];
    }
    state->limit_hit = limit_hit;
    return IRB_OK;
}
