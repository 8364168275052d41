/* Circle arcs and lines (path.h). */

#include "path.h"

irb_path irb_circle(const double *centre, double radius, const double *u, const double *v, double s0, double s1)
{
    irb_path p = {IRB_PATH_CIRCLE, {centre[0], centre[1], centre[2]}, {u[0], u[1], u[2]}, {v[0], v[1], v[2]},
                  radius, s0, s1};
    return p;
}

irb_path irb_line(const double *start, const double *dp, double s0, double s1)
{
    irb_path p = {IRB_PATH_LINE, {start[0], start[1], start[2]}, {dp[0], dp[1], dp[2]}, {0.0, 0.0, 0.0}, 0.0, s0, s1};
    return p;
}

void irb_path_derivatives(const irb_path *path, double s, double *p, double *dp, double *ddp)
{
    const double *o = path->o, *u = path->e1, *v = path->e2;
    if (path->kind == IRB_PATH_CIRCLE) {
        const double cs = path->radius * cos(s), sn = path->radius * sin(s);
        for (int i = 0; i < 3; i++) {
            if (p)
                p[i] = o[i] + cs * u[i] + sn * v[i];
            if (dp)
                dp[i] = -sn * u[i] + cs * v[i];
            if (ddp)
                ddp[i] = -cs * u[i] - sn * v[i];
        }
        return;
    }
    const double t = s - path->s0;
    for (int i = 0; i < 3; i++) {
        if (p)
            p[i] = o[i] + t * u[i];
        if (dp)
            dp[i] = u[i];
        if (ddp)
            ddp[i] = 0.0;
    }
}

void irb_path_third(const irb_path *path, double s, double *dddp)
{
    double dp[3];
    if (path->kind == IRB_PATH_CIRCLE) {
        irb_path_derivatives(path, s, NULL, dp, NULL);
        for (int i = 0; i < 3; i++)
            dddp[i] = -dp[i];
        return;
    }
    dddp[0] = dddp[1] = dddp[2] = 0.0;
}

double irb_path_speed(const irb_path *path, double s)
{
    (void)s;
    if (path->kind == IRB_PATH_CIRCLE)
        return path->radius;
    const double *d = path->e1;
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

double irb_path_project(const irb_path *path, const double *p, double near, int has_near)
{
    const double d[3] = {p[0] - path->o[0], p[1] - path->o[1], p[2] - path->o[2]};
    const double *u = path->e1, *v = path->e2;
    if (path->kind == IRB_PATH_CIRCLE) {
        const double angle = atan2(d[0] * v[0] + d[1] * v[1] + d[2] * v[2], d[0] * u[0] + d[1] * u[1] + d[2] * u[2]);
        const double ref = has_near ? near : 0.5 * (path->s0 + path->s1);
        return angle + 2.0 * M_PI * nearbyint((ref - angle) / (2.0 * M_PI)); /* round half to even */
    }
    return path->s0 + (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]) / (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
}

void irb_path_pack(const irb_path *path, double *out)
{
    out[0] = (double)path->kind;
    for (int i = 0; i < 3; i++) {
        out[1 + i] = path->o[i];
        out[4 + i] = path->e1[i];
        out[7 + i] = path->e2[i];
    }
    out[10] = path->radius;
    out[11] = path->s0;
    out[12] = path->s1;
}

int irb_path_unpack(const double *in, irb_path *path)
{
    const int kind = (int)in[0];
    if (kind != IRB_PATH_CIRCLE && kind != IRB_PATH_LINE)
        return IRB_BAD_ARGUMENT;
    path->kind = kind;
    for (int i = 0; i < 3; i++) {
        path->o[i] = in[1 + i];
        path->e1[i] = in[4 + i];
        path->e2[i] = in[7 + i];
    }
    path->radius = in[10];
    path->s0 = in[11];
    path->s1 = in[12];
    return IRB_OK;
}
