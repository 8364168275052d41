/* The arm's kinematics, its model constants and friction (robot.h). */

#define IRB140_DYNAMICS_IMPLEMENTATION
#include "robot.h"

#include <string.h>

const char *irb_status_text(int status)
{
    switch (status) {
    case IRB_OK:
        return "ok";
    case IRB_UNREACHABLE:
        return "the tool point is out of the arm's reach";
    case IRB_SINGULAR:
        return "the Jacobian is singular there";
    case IRB_CHATTER:
        return "plant: too many friction or stop events in one step (stick-slip chatter)";
    case IRB_BAD_ARGUMENT:
        return "a value outside what the core accepts";
    case IRB_DIVISION:
        return "the profile is at rest where a time to cross it is needed";
    default:
        return "unknown status";
    }
}

irb_arm irb_arm_of(const double *p35)
{
    irb_arm arm = {p35[0], p35[1], p35[2], p35[3]};
    return arm;
}

void irb_fk(const irb_arm *arm, const double *q, double *p)
{
    const double r = arm->a1 + arm->a2 * sin(q[1]) + arm->a3 * cos(q[1] + q[2]);
    p[0] = r * cos(q[0]);
    p[1] = r * sin(q[0]);
    p[2] = arm->d1 + arm->a2 * cos(q[1]) - arm->a3 * sin(q[1] + q[2]);
}

/* r, z's partial derivatives in q2, q3 from the angles' sines and cosines (m, m/rad). */
typedef struct {
    double s1, c1, r, r2, r3, z2, z3;
} partials;

static void planar_partials(const irb_arm *arm, double s1, double c1, double s2, double c2, double s23, double c23,
                            partials *pp)
{
    pp->s1 = s1;
    pp->c1 = c1;
    const double u = arm->a3 * c23, w = arm->a3 * s23;
    pp->r = arm->a1 + arm->a2 * s2 + u;
    pp->r2 = arm->a2 * c2 - w;
    pp->r3 = -w;
    pp->z2 = -arm->a2 * s2 - u;
    pp->z3 = -u;
}

void irb_jacobian(const irb_arm *arm, const double *q, double j[3][3])
{
    partials pp;
    planar_partials(arm, sin(q[0]), cos(q[0]), sin(q[1]), cos(q[1]), sin(q[1] + q[2]), cos(q[1] + q[2]), &pp);
    j[0][0] = -pp.s1 * pp.r, j[0][1] = pp.c1 * pp.r2, j[0][2] = pp.c1 * pp.r3;
    j[1][0] = pp.c1 * pp.r, j[1][1] = pp.s1 * pp.r2, j[1][2] = pp.s1 * pp.r3;
    j[2][0] = 0.0, j[2][1] = pp.z2, j[2][2] = pp.z3;
}

/* dJ/dt along the joint rates v from the planar partials: the partials' own rates are
   d(r) = r2 v2 + r3 v3, d(r2) = z2 v2 + z3 v3, d(r3) = z3 (v2 + v3), d(z2) = -(r2 v2 + r3 v3),
   d(z3) = -r3 (v2 + v3). */
static void jacobian_rate(const partials *pp, const double *v, double jd[3][3])
{
    const double s1 = pp->s1, c1 = pp->c1, r = pp->r, r2 = pp->r2, r3 = pp->r3, z2 = pp->z2, z3 = pp->z3;
    const double v1 = v[0], v2 = v[1], v3 = v[2];
    const double rd = r2 * v2 + r3 * v3, r2d = z2 * v2 + z3 * v3, r3d = z3 * (v2 + v3);
    const double z2d = -(r2 * v2 + r3 * v3), z3d = -r3 * (v2 + v3);
    jd[0][0] = -c1 * v1 * r - s1 * rd, jd[0][1] = -s1 * v1 * r2 + c1 * r2d, jd[0][2] = -s1 * v1 * r3 + c1 * r3d;
    jd[1][0] = -s1 * v1 * r + c1 * rd, jd[1][1] = c1 * v1 * r2 + s1 * r2d, jd[1][2] = c1 * v1 * r3 + s1 * r3d;
    jd[2][0] = 0.0, jd[2][1] = z2d, jd[2][2] = z3d;
}

void irb_jacobian_dot(const irb_arm *arm, const double *q, const double *qd, double jd[3][3])
{
    partials pp;
    planar_partials(arm, sin(q[0]), cos(q[0]), sin(q[1]), cos(q[1]), sin(q[1] + q[2]), cos(q[1] + q[2]), &pp);
    jacobian_rate(&pp, qd, jd);
}

/* J dq = dp and J ddq = ddp - J'(dq) dq from the planar partials, in closed form: the component
   across the arm plane moves q1 alone, the in-plane ones solve the 2 x 2 system of the partials. */
static int rates_of(const partials *pp, const double *dp, const double *ddp, double *dq, double *ddq)
{
    const double s1 = pp->s1, c1 = pp->c1, r = pp->r, r2 = pp->r2, r3 = pp->r3, z2 = pp->z2, z3 = pp->z3;
    const double det2 = r2 * z3 - r3 * z2;
    const double det = -r * det2;
    const double terms[8] = {fabs(s1 * r), fabs(c1 * r), fabs(c1 * r2), fabs(c1 * r3), fabs(s1 * r2), fabs(s1 * r3),
                             fabs(z2), fabs(z3)};
    double scale = terms[0];
    for (int i = 1; i < 8; i++)
        if (terms[i] > scale)
            scale = terms[i];
    if (scale == 0.0 || fabs(det) <= 1e-12 * (scale * scale * scale))
        return IRB_SINGULAR;
    {
        const double radial = c1 * dp[0] + s1 * dp[1];
        dq[0] = (c1 * dp[1] - s1 * dp[0]) / r;
        dq[1] = (radial * z3 - r3 * dp[2]) / det2;
        dq[2] = (r2 * dp[2] - z2 * radial) / det2;
    }
    double jd[3][3];
    jacobian_rate(pp, dq, jd);
    const double v1 = dq[0], v2 = dq[1], v3 = dq[2];
    const double b0 = ddp[0] - (jd[0][0] * v1 + jd[0][1] * v2 + jd[0][2] * v3);
    const double b1 = ddp[1] - (jd[1][0] * v1 + jd[1][1] * v2 + jd[1][2] * v3);
    const double b2 = ddp[2] - (jd[2][1] * v2 + jd[2][2] * v3);
    {
        const double radial = c1 * b0 + s1 * b1;
        ddq[0] = (c1 * b1 - s1 * b0) / r;
        ddq[1] = (radial * z3 - r3 * b2) / det2;
        ddq[2] = (r2 * b2 - z2 * radial) / det2;
    }
    return IRB_OK;
}

int irb_path_rates(const irb_arm *arm, const double *q, const double *dp, const double *ddp, double *dq, double *ddq)
{
    partials pp;
    planar_partials(arm, sin(q[0]), cos(q[0]), sin(q[1]), cos(q[1]), sin(q[1] + q[2]), cos(q[1] + q[2]), &pp);
    return rates_of(&pp, dp, ddp, dq, ddq);
}

/* The inverse kinematics and the sines and cosines the rates need (of q1, q2 and q2 + q3). */
static int ik_terms(const irb_arm *arm, int up, const double *p, double *q, partials *pp)
{
    const double x = p[0], y = p[1], z = p[2];
    if (!(isfinite(x) && isfinite(y) && isfinite(z)))
        return IRB_UNREACHABLE;
    const double a1 = arm->a1, a2 = arm->a2, a3 = arm->a3;
    const double horizontal = hypot(x, y);
    if (horizontal < 1e-9)
        return IRB_UNREACHABLE; /* on the base axis, where q1 is undefined */
    q[0] = atan2(y, x);
    const double rho = horizontal - a1;
    const double hh = z - arm->d1;
    const double cos_psi = (rho * rho + hh * hh - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
    if (fabs(cos_psi) > 1.0 + 1e-12)
        return IRB_UNREACHABLE;
    const double clipped = 1.0 < cos_psi ? 1.0 : cos_psi;
    const double cp = clipped < -1.0 ? -1.0 : clipped;
    double psi = acos(cp), sp = sqrt((1.0 - cp) * (1.0 + cp)); /* sin psi, without sin(acos) */
    if (up)
        psi = -psi, sp = -sp;
    /* phi2 = A - B with A = atan2(hh, rho), B = atan2(a3 sin psi, a2 + a3 cos psi): its sine and
       cosine from the two vectors (q2 = pi/2 - phi2, q2 + q3 = -(phi2 + psi) modulo 2 pi). */
    const double bx = a2 + a3 * cp, by = a3 * sp;
    const double la = sqrt(rho * rho + hh * hh), lb = sqrt(bx * bx + by * by);
    if (!(la > 0.0 && lb > 0.0))
        return IRB_UNREACHABLE;
    const double ca = rho / la, sa = hh / la, cb = bx / lb, sb = by / lb;
    const double cphi = ca * cb + sa * sb, sphi = sa * cb - ca * sb;
    q[1] = remainder(M_PI / 2 - atan2(sphi, cphi), 2.0 * M_PI);
    q[2] = -psi - M_PI / 2;
    if (pp)
        planar_partials(arm, y / horizontal, x / horizontal, cphi, sphi, -(sphi * cp + cphi * sp),
                        cphi * cp - sphi * sp, pp);
    return IRB_OK;
}

int irb_ik(const irb_arm *arm, int up, const double *p, double *q)
{
    return ik_terms(arm, up, p, q, NULL);
}

int irb_joint_point(const irb_arm *arm, int up, const double *p, const double *dp, const double *ddp,
                    double *q, double *dq, double *ddq)
{
    partials pp;
    const int status = ik_terms(arm, up, p, q, &pp);
    return status != IRB_OK ? status : rates_of(&pp, dp, ddp, dq, ddq);
}

void irb_model_parameters(const double *base, double inertia_scale, const double *mass_scale, double payload,
                          double *out)
{
    memcpy(out, base, IRB_PARAMETERS * sizeof(double));
    for (int link = 0; link < 3; link++) {
        double *l = out + 5 + 10 * link; /* m, cx, cy, cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz */
        const double f = inertia_scale * mass_scale[link];
        l[0] *= f;
        for (int i = 4; i < 10; i++)
            l[i] *= f;
    }
    if (!(payload > 0.0))
        return;
    double *l = out + 25;
    const double m3 = l[0], c3[3] = {l[1], l[2], l[3]}, tool[3] = {out[2], 0.0, 0.0};
    const double total = m3 + payload;
    double com[3], inertia[3][3] = {{l[4], l[5], l[6]}, {l[5], l[7], l[8]}, {l[6], l[8], l[9]}};
    for (int i = 0; i < 3; i++)
        com[i] = (m3 * c3[i] + payload * tool[i]) / total;
    const double masses[2] = {m3, payload};
    const double *points[2] = {c3, tool};
    for (int b = 0; b < 2; b++) { /* parallel axes: m (|r|^2 I - r r^T), r from the new centre */
        double r[3];
        for (int i = 0; i < 3; i++)
            r[i] = points[b][i] - com[i];
        const double rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                inertia[i][j] += masses[b] * ((i == j ? rr : 0.0) - r[i] * r[j]);
    }
    l[0] = total;
    l[1] = com[0], l[2] = com[1], l[3] = com[2];
    l[4] = inertia[0][0], l[5] = inertia[0][1], l[6] = inertia[0][2];
    l[7] = inertia[1][1], l[8] = inertia[1][2], l[9] = inertia[2][2];
}

void irb_model_constants(const double *p35, double *k)
{
    irb140_hoisted_constants(p35, k);
}

void irb_mass_matrix_and_bias(const double *k, const double *q, const double *qd, double *m9, double *bias)
{
    double m[6];
    irb140_mass_matrix_and_bias_k(k, q, qd, m, bias);
    m9[0] = m[0], m9[1] = m[1], m9[2] = m[2];
    m9[3] = m[1], m9[4] = m[3], m9[5] = m[4];
    m9[6] = m[2], m9[7] = m[4], m9[8] = m[5];
}

void irb_torque(const double *k, const double *q, const double *qd, const double *w, const double *a, double *tau)
{
    irb140_torque_k(k, q, qd, w, a, tau);
}

void irb_friction(const double *fc, const double *beta, const double *qd, double *out)
{
    for (int i = 0; i < 3; i++) {
        const double v = qd[i];
        const int sign = (v > 0.0) - (v < 0.0);
        out[i] = fc[i] * sign + beta[i] * v;
    }
}

void irb_solve_spd3(const double *m, const double *r, double *out)
{
    const double a = m[0], d = m[1], e = m[2], f = m[3], g = m[4], kk = m[5];
    const double c0 = f * kk - g * g, c1 = e * g - d * kk, c2 = d * g - e * f;
    const double det = a * c0 + d * c1 + e * c2;
    const double c4 = a * kk - e * e, c5 = d * e - a * g, c8 = a * f - d * d;
    const double inv = 1.0 / det;
    out[0] = (c0 * r[0] + c1 * r[1] + c2 * r[2]) * inv;
    out[1] = (c1 * r[0] + c4 * r[1] + c5 * r[2]) * inv;
    out[2] = (c2 * r[0] + c5 * r[1] + c8 * r[2]) * inv;
}
