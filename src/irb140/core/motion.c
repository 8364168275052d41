/* The motion generator (motion.h). */

#include "motion.h"

/* The segment's path coordinate where the motion counts as finished: s_end, or
   IRB_END_TOLERANCE before it where the profile brakes to rest there. */
static double end_of_motion(const irb_segment *seg)
{
    double h, dh;
    irb_profile_evaluate(&seg->profile, seg->s_end, &h, &dh);
    if (h > 1.5 * IRB_CREEP_VELOCITY)
        return seg->s_end;
    return seg->s_end - IRB_END_TOLERANCE / irb_path_speed(&seg->path, seg->s_end);
}

static int segment_of(const double *in, size_t len, irb_segment *seg, size_t *used)
{
    if (len < IRB_PATH_DOUBLES + 7)
        return IRB_BAD_ARGUMENT;
    if (irb_path_unpack(in, &seg->path) != IRB_OK)
        return IRB_BAD_ARGUMENT;
    const double *a = in + IRB_PATH_DOUBLES;
    seg->arm.a1 = a[0], seg->arm.a2 = a[1], seg->arm.a3 = a[2], seg->arm.d1 = a[3];
    seg->up = a[4] != 0.0;
    seg->s_start = a[5];
    seg->s_end = a[6];
    if (!(seg->s_start < seg->s_end))
        return IRB_BAD_ARGUMENT;
    size_t profile_len;
    const size_t head = IRB_PATH_DOUBLES + 7;
    if (irb_profile_unpack(in + head, len - head, &seg->profile, &profile_len) != IRB_OK)
        return IRB_BAD_ARGUMENT;
    seg->end = end_of_motion(seg);
    *used = head + profile_len;
    return IRB_OK;
}

static int walk(const double *in, size_t len, irb_segment *segs, int max, int *n)
{
    if (len < 3 || in[0] != IRB_PLAN_MAGIC || in[1] != IRB_PLAN_VERSION || !(in[2] >= 1.0 && in[2] < 1e6))
        return IRB_BAD_ARGUMENT;
    const int count = (int)in[2];
    size_t at = 3;
    for (int i = 0; i < count; i++) {
        irb_segment seg;
        size_t used;
        if (segment_of(in + at, len - at, &seg, &used) != IRB_OK)
            return IRB_BAD_ARGUMENT;
        if (segs) {
            if (i >= max)
                return IRB_BAD_ARGUMENT;
            segs[i] = seg;
        }
        at += used;
    }
    if (at != len)
        return IRB_BAD_ARGUMENT;
    *n = count;
    return IRB_OK;
}

int irb_plan_segments(const double *in, size_t len)
{
    int n = 0;
    return walk(in, len, NULL, 0, &n) == IRB_OK ? n : -1;
}

int irb_plan_unpack(const double *in, size_t len, irb_segment *segs, int max, int *n)
{
    return walk(in, len, segs, max, n);
}

size_t irb_plan_pack_segment(const irb_path *path, const irb_arm *arm, int up, double s_start, double s_end,
                             const double *profile, size_t profile_len, double *out)
{
    const size_t size = IRB_PATH_DOUBLES + 7 + profile_len;
    if (out) {
        irb_path_pack(path, out);
        double *a = out + IRB_PATH_DOUBLES;
        a[0] = arm->a1, a[1] = arm->a2, a[2] = arm->a3, a[3] = arm->d1;
        a[4] = up ? 1.0 : 0.0;
        a[5] = s_start;
        a[6] = s_end;
        for (size_t i = 0; i < profile_len; i++)
            a[7 + i] = profile[i];
    }
    return size;
}

void irb_motion_start(const irb_segment *segs, irb_generator *g)
{
    g->segment = 0;
    g->s = segs[0].s_start;
    g->done = 0;
    g->timed = 0;
    g->s_ref = segs[0].s_start;
}

/* Phi, Phi', Phi'' of segment seg at s. */
static int joint_path(const irb_segment *seg, double s, double *q, double *dq, double *ddq)
{
    double p[3], dp[3], ddp[3];
    irb_path_derivatives(&seg->path, s, p, dp, ddp);
    return irb_joint_point(&seg->arm, seg->up, p, dp, ddp, q, dq, ddq);
}

int irb_motion_start_state(const irb_segment *segs, double *q, double *qd)
{
    double dq[3], ddq[3], h, dh;
    const int status = joint_path(&segs[0], segs[0].s_start, q, dq, ddq);
    if (status != IRB_OK)
        return status;
    irb_profile_evaluate(&segs[0].profile, segs[0].s_start, &h, &dh);
    for (int i = 0; i < 3; i++)
        qd[i] = dq[i] * h;
    return IRB_OK;
}

int irb_motion_point(const irb_segment *seg, double s, int rest, double *q, double *qd, double *qdd)
{
    double dq[3], ddq[3], h, sdd;
    const int status = joint_path(seg, s, q, dq, ddq);
    if (status != IRB_OK)
        return status;
    if (rest) {
        for (int i = 0; i < 3; i++)
            qd[i] = qdd[i] = 0.0;
        return IRB_OK;
    }
    irb_profile_state(&seg->profile, s, &h, &sdd);
    if (h < IRB_CREEP_VELOCITY) /* a profile at rest at an end: creep at the thesis's "zero" */
        h = IRB_CREEP_VELOCITY, sdd = 0.0;
    const double h2 = h * h;
    for (int i = 0; i < 3; i++) {
        qd[i] = dq[i] * h;
        qdd[i] = ddq[i] * h2 + dq[i] * sdd;
    }
    return IRB_OK;
}

void irb_motion_ahead(const irb_segment *segs, int n, int k, double s, double lead, int *k_out, double *s_out)
{
    const irb_segment *seg = &segs[k];
    while (lead > 0.0) {
        const double steps = ceil(lead / IRB_LEAD_STEP - 1e-9);
        const int m = steps > 1.0 ? (int)steps : 1;
        double next = s;
        for (int i = 0; i < m; i++)
            next = irb_profile_advance(&seg->profile, next, lead / m, IRB_CREEP_VELOCITY);
        if (next < seg->s_end || k == n - 1) {
            *k_out = k;
            *s_out = seg->s_end < next ? seg->s_end : next;
            return;
        }
        lead -= irb_profile_period(&seg->profile, s, seg->s_end);
        k += 1;
        seg = &segs[k];
        s = seg->s_start;
    }
    *k_out = k;
    *s_out = s;
}

int irb_motion_reference(const irb_segment *segs, int n, const irb_generator *state, const double *q, double dt,
                         double window, double lead, irb_reference *out, irb_generator *next)
{
    int k = state->segment, timed_before = state->timed;
    const int was_done = state->done;
    double s_prev_ref = state->s_ref;
    const irb_segment *seg = &segs[k];
    double point[3];
    irb_fk(&seg->arm, q, point);
    double s = irb_path_project(&seg->path, point, state->s, 1);
    while (s >= seg->s_end && k < n - 1) {
        k += 1;
        seg = &segs[k];
        irb_fk(&seg->arm, q, point);
        const double projected = irb_path_project(&seg->path, point, seg->s_start, 1);
        s = projected > seg->s_start ? projected : seg->s_start;
        timed_before = 0; /* the time law restarts from the arm on the new segment */
    }
    const double s_start = seg->s_start, s_end = seg->s_end;
    double s_arm = s > s_start ? s : s_start;
    s_arm = s_arm < s_end ? s_arm : s_end;
    const int timed = window > 0.0 && dt > 0.0;
    double s_ref = s_arm;
    if (timed) {
        const double s_law = timed_before ? irb_profile_advance(&seg->profile, s_prev_ref, dt, IRB_CREEP_VELOCITY)
                                          : s_arm;
        const double band = window / irb_path_speed(&seg->path, s_arm);
        const double low = s_arm - band, high = s_arm + band;
        s_ref = s_law > low ? s_law : low;
        s_ref = s_ref < high ? s_ref : high;
    }
    double s_eval = s_ref > s_start ? s_ref : s_start;
    s_eval = s_eval < s_end ? s_eval : s_end;
    /* The end: the arm within the end tolerance and, with a phase window, the time law arrived. */
    const double nearer = s < s_eval ? s : s_eval;
    const int done = was_done || (k == n - 1 && nearer >= seg->end && (s_eval >= s_end || !timed));
    if (done)
        s_eval = s_end;
    int status = irb_motion_point(seg, s_eval, done, out->q, out->qd, out->qdd);
    if (status != IRB_OK)
        return status;
    double h = 0.0, sdd = 0.0;
    if (!done) {
        irb_profile_state(&seg->profile, s_eval, &h, &sdd);
        if (h < IRB_CREEP_VELOCITY)
            h = IRB_CREEP_VELOCITY, sdd = 0.0;
    }
    if (lead > 0.0 && !done) {
        int k_ff;
        double s_ff;
        irb_motion_ahead(segs, n, k, s_eval, lead, &k_ff, &s_ff);
        status = irb_motion_point(&segs[k_ff], s_ff, 0, out->q_ff, out->qd_ff, out->qdd_ff);
        if (status != IRB_OK)
            return status;
    } else {
        for (int i = 0; i < 3; i++) {
            out->q_ff[i] = out->q[i];
            out->qd_ff[i] = out->qd[i];
            out->qdd_ff[i] = out->qdd[i];
        }
    }
    out->s = s;
    out->sd = h;
    out->sdd = sdd;
    out->segment = k;
    out->done = done;
    out->s_ref = s_eval;
    next->segment = k;
    next->s = s;
    next->done = done;
    next->timed = 1;
    next->s_ref = s_eval;
    return IRB_OK;
}
