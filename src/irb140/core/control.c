/* The control laws (control.h). */

#include "control.h"

#include <string.h>

void irb_orbital_model(irb_orbital_config *cfg, const double *p35)
{
    double with_unit[IRB_PARAMETERS], k1[IRB140_HOISTED];
    const double ones[3] = {1.0, 1.0, 1.0};
    irb_model_constants(p35, cfg->k);
    irb_model_parameters(p35, 1.0, ones, 1.0, with_unit);
    irb_model_constants(with_unit, k1);
    for (int i = 0; i < IRB140_HOISTED; i++)
        cfg->k_unit[i] = k1[i] - cfg->k[i];
    cfg->arm = irb_arm_of(p35);
}

void irb_orbital_start(irb_orbital_state *st)
{
    memset(st, 0, sizeof *st);
}

/* m^-1 b for a 3 x 3 m (row major) by Cramer's rule. */
static void solve3(const double *m, const double *b, double *x)
{
    const double a00 = m[0], a01 = m[1], a02 = m[2], a10 = m[3], a11 = m[4], a12 = m[5], a20 = m[6], a21 = m[7],
                 a22 = m[8];
    const double c00 = a11 * a22 - a12 * a21, c01 = a12 * a20 - a10 * a22, c02 = a10 * a21 - a11 * a20;
    const double det = a00 * c00 + a01 * c01 + a02 * c02;
    x[0] = (b[0] * c00 + b[1] * (a02 * a21 - a01 * a22) + b[2] * (a01 * a12 - a02 * a11)) / det;
    x[1] = (b[0] * c01 + b[1] * (a00 * a22 - a02 * a20) + b[2] * (a02 * a10 - a00 * a12)) / det;
    x[2] = (b[0] * c02 + b[1] * (a01 * a20 - a00 * a21) + b[2] * (a00 * a11 - a01 * a10)) / det;
}

/* Remove from v the part of its tool acceleration along the path (direction d in joint space)
   beyond limit (m/s^2). */
static void limit_tangential(const irb_arm *arm, const double *q, const double *d, double *v, double limit)
{
    double j[3][3], t[3], jv[3];
    irb_jacobian(arm, q, j);
    for (int r = 0; r < 3; r++) {
        t[r] = j[r][0] * d[0] + j[r][1] * d[1] + j[r][2] * d[2];
        jv[r] = j[r][0] * v[0] + j[r][1] * v[1] + j[r][2] * v[2];
    }
    const double norm = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    if (norm == 0.0)
        return;
    const double a = (jv[0] * t[0] + jv[1] * t[1] + jv[2] * t[2]) / norm;
    if (fabs(a) <= limit)
        return;
    const double excess = (a - copysign(limit, a)) / norm; /* J d / norm is the unit tangent */
    for (int i = 0; i < 3; i++)
        v[i] -= excess * d[i];
}

/* The payload estimate after one more interval's evidence, and the fit's sums. */
static double fit_payload(const irb_orbital_config *cfg, const irb_orbital_state *st, const double *q, const double *qd,
                          double dt, double *fit)
{
    double payload = st->has_payload ? st->payload : cfg->payload;
    fit[0] = st->fit[0], fit[1] = st->fit[1];
    if (!(cfg->payload_window > 0.0 && st->has_measured && st->n_torques > cfg->loop_delay))
        return payload;
    const double *applied = st->torques[0]; /* the torque that acted between the two measurements */
    const double *pq = st->measured, *pqd = st->measured + 3;
    double qm[3], qdm[3], acc[3], base[3], unit[3], fr[3];
    for (int i = 0; i < 3; i++) {
        qm[i] = 0.5 * (pq[i] + q[i]);
        qdm[i] = 0.5 * (pqd[i] + qd[i]);
        acc[i] = (qd[i] - pqd[i]) / dt;
    }
    irb_torque(cfg->k, qm, qdm, qdm, acc, base);
    irb_torque(cfg->k_unit, qm, qdm, qdm, acc, unit);
    irb_friction(cfg->fc, cfg->beta, qdm, fr);
    const double forget = exp(-dt / cfg->payload_window);
    double syy = forget * fit[0], syr = forget * fit[1];
    for (int i = 0; i < 3; i++) {
        if (pqd[i] * qd[i] > 0.0 && fabs(qd[i]) > IRB_SLIDING && fabs(pqd[i]) > IRB_SLIDING) {
            syy += unit[i] * unit[i];
            syr += unit[i] * (applied[i] - base[i] - fr[i]);
        }
    }
    if (syy >= IRB_PAYLOAD_EVIDENCE) { /* else too little evidence: the estimate holds */
        payload = syr / syy;
        payload = payload > 0.0 ? payload : 0.0;
        payload = payload < IRB_PAYLOAD_MAX ? payload : IRB_PAYLOAD_MAX;
    }
    fit[0] = syy, fit[1] = syr;
    return payload;
}

/* The torque within the actuators' limits, which joints were cut, and the feedback the cut
   torque gives, v + M^(q)^-1 (tau_cut - tau). */
static void saturate(const irb_orbital_config *cfg, double payload, const double *q, double *tau, double *v,
                     int *saturated)
{
    double cut[3] = {0.0, 0.0, 0.0};
    int any = 0;
    for (int i = 0; i < 3; i++) {
        saturated[i] = 0;
        const double limit = cfg->tau_max[i];
        if (limit > 0.0 && fabs(tau[i]) > limit) {
            const double clipped = copysign(limit, tau[i]);
            cut[i] = clipped - tau[i];
            tau[i] = clipped;
            saturated[i] = any = 1;
        }
    }
    if (!any)
        return;
    const double zero[3] = {0.0, 0.0, 0.0};
    double m[9], bias[3], dv[3];
    irb_mass_matrix_and_bias(cfg->k, q, zero, m, bias);
    if (payload != 0.0) {
        double m1[9];
        irb_mass_matrix_and_bias(cfg->k_unit, q, zero, m1, bias);
        for (int i = 0; i < 9; i++)
            m[i] += payload * m1[i];
    }
    solve3(m, cut, dv);
    for (int i = 0; i < 3; i++)
        v[i] += dv[i];
}

void irb_orbital_torque(const irb_orbital_config *cfg, const irb_orbital_state *in, const double *q, const double *qd,
                        const double *q_ref, const double *qd_ref, const double *qdd_ref, const double *ff, double dt,
                        double *tau, irb_orbital_state *out)
{
    const int delay = cfg->loop_delay;
    double fit[2], qf[3];
    const double payload = fit_payload(cfg, in, q, qd, dt, fit);
    const double gain = cfg->position_filter;
    for (int i = 0; i < 3; i++)
        qf[i] = q[i];
    if (gain < 1.0 && in->has_q_hat) {
        const double half = 0.5 * dt;
        for (int i = 0; i < 3; i++) {
            const double p = in->q_hat[i] + half * (in->qd_last[i] + qd[i]);
            qf[i] = p + gain * (q[i] - p);
        }
    }
    double y[3], yp[3], ydp[3], xp[3], v[3];
    for (int i = 0; i < 3; i++) {
        y[i] = qf[i] - q_ref[i];
        yp[i] = y[i];
        ydp[i] = qd[i] - qd_ref[i];
        xp[i] = in->xi[i];
    }
    /* The error where the torque acts: the unit double integrator stepped with the commands in flight. */
    const double half_dt2 = 0.5 * dt * dt;
    for (int c = 0; c < in->n_history; c++) {
        const double *u = in->history[c];
        for (int i = 0; i < 3; i++) {
            xp[i] = xp[i] + dt * yp[i];
            yp[i] = yp[i] + dt * ydp[i] + half_dt2 * u[i];
            ydp[i] = ydp[i] + dt * u[i];
        }
    }
    for (int i = 0; i < 3; i++)
        v[i] = -cfg->wp[i] * yp[i] - cfg->wd[i] * ydp[i] - cfg->wi[i] * xp[i];
    /* The model where the torque acts, at the motion generator's reference for that interval. */
    const double *ra = ff ? ff : q_ref, *rda = ff ? ff + 3 : qd_ref, *aa = ff ? ff + 6 : qdd_ref;
    double qp[3], qdp[3], acc[3];
    for (int i = 0; i < 3; i++) {
        qp[i] = ra[i] + yp[i];
        qdp[i] = rda[i] + ydp[i];
    }
    if (cfg->tangential_max > 0.0)
        limit_tangential(&cfg->arm, qp, rda, v, cfg->tangential_max);
    for (int i = 0; i < 3; i++)
        acc[i] = aa[i] + v[i];
    irb_torque(cfg->k, qp, qdp, rda, acc, tau);
    if (payload != 0.0) {
        double extra[3];
        irb_torque(cfg->k_unit, qp, qdp, rda, acc, extra);
        for (int i = 0; i < 3; i++)
            tau[i] += payload * extra[i];
    }
    if (cfg->friction_compensation) {
        double fr[3];
        irb_friction(cfg->fc, cfg->beta, rda, fr);
        for (int i = 0; i < 3; i++)
            tau[i] += fr[i];
    }
    int saturated[3] = {0, 0, 0};
    saturate(cfg, payload, qp, tau, v, saturated);
    irb_orbital_state next = *in;
    for (int i = 0; i < 3; i++) {
        double xn = saturated[i] ? in->xi[i] : in->xi[i] + dt * y[i]; /* anti-windup */
        if (cfg->wi[i] > 0.0) {
            const double bound = cfg->integral_max / cfg->wi[i];
            xn = xn < -bound ? -bound : (xn > bound ? bound : xn);
        }
        next.xi[i] = xn;
    }
    if (delay) { /* the commands in flight: the last `delay` of them */
        int n = in->n_history;
        if (n == delay) {
            memmove(next.history[0], in->history[1], (size_t)(n - 1) * sizeof next.history[0]);
            n--;
        }
        memcpy(next.history[n], v, sizeof v);
        next.n_history = n + 1;
    } else {
        next.n_history = 0;
    }
    if (cfg->payload_window > 0.0) {
        int n = in->n_torques;
        if (n == delay + 1) {
            memmove(next.torques[0], in->torques[1], (size_t)(n - 1) * sizeof next.torques[0]);
            n--;
        }
        memcpy(next.torques[n], tau, 3 * sizeof(double));
        next.n_torques = n + 1;
    } else {
        next.n_torques = 0;
    }
    next.has_q_hat = 1;
    for (int i = 0; i < 3; i++) {
        next.q_hat[i] = qf[i];
        next.qd_last[i] = qd[i];
        next.measured[i] = q[i];
        next.measured[3 + i] = qd[i];
        next.v[i] = v[i];
    }
    next.has_measured = 1;
    next.has_payload = 1;
    next.payload = payload;
    next.fit[0] = fit[0], next.fit[1] = fit[1];
    *out = next;
}

void irb_pd_torque(const double *k, const double *fc, const double *beta, const double *kp, const double *kd,
                   int friction_compensation, const double *q, const double *qd, const double *q_ref,
                   const double *qd_ref, double *tau)
{
    const double zero[3] = {0.0, 0.0, 0.0};
    double g[3], f[3] = {0.0, 0.0, 0.0};
    irb_torque(k, q, zero, zero, zero, g);
    if (friction_compensation)
        irb_friction(fc, beta, qd_ref, f);
    for (int i = 0; i < 3; i++)
        tau[i] = g[i] + f[i] + kp[i] * (q_ref[i] - q[i]) + kd[i] * (qd_ref[i] - qd[i]);
}
