/* ret.c — the retracing return (see ret.h). */
#include "ret.h"

#include <stddef.h>

static int64_t sq64(int32_t a)
{
    return (int64_t)a * a;
}

/* the path holds only its origin: waypoint 0 at the pose (q, x, y), arc length 0 */
static void set_origin(ret_state_t *st, const bang_t q[2], q24_t x, q24_t y)
{
    st->pt[0].q[0] = q[0];
    st->pt[0].q[1] = q[1];
    st->pt[0].x = x;
    st->pt[0].y = y;
    st->pt[0].s = 0;
    st->n = 1U;
}

void ret_path_start(const ret_config_t *cfg, ret_state_t *st, const bang_t q[2], q24_t x, q24_t y)
{
    set_origin(st, q, x, y);
    st->step = cfg->step;
    st->skipped = 0U;
    st->halvings = 0U;
    st->compact = 0U;
    st->done = false;
    st->v = 0;
    st->u = 0;
    st->done_ticks = 0U;
}

/*
 * The halving: keep waypoints 0, 2, 4, …, RET_PATH_MAX − 2 and the newest; double the step.
 * It is spread over the ticks that follow (a copy of 127 waypoints in one tick was the worst
 * tick of the PIL bench): halve_start makes the path what the one-shot halving made, except
 * that pt[1 .. half − 1] and pt[half] are not yet in place; halve_work moves RET_HALVE_CHUNK of
 * them a call, in increasing order (pt[k] = pt[2k]: a source is never overwritten before it is
 * read), and lays the kept newest at pt[half] last (pt[half] is the source of pt[half / 2]).
 * pt[half + 1 ..] (the waypoints laid after the halving) and the step are final at once, so
 * ret_record reads only final waypoints; a waypoint laid on a slot still to be read (pt[n] with
 * n / 2 ≥ the next k) first moves up to it; ret_begin and a second halving finish it all.
 */
static void halve_start(ret_state_t *st)
{
    const uint32_t half = RET_PATH_MAX / 2U;
    st->compact_newest = st->pt[RET_PATH_MAX - 1U];
    st->compact = 1U;
    st->n = half + 1U;
    st->step = (st->step > INT32_MAX / 2) ? INT32_MAX : 2 * st->step;
    st->halvings++;
}

static void halve_work(ret_state_t *st, uint32_t chunk)
{
    const uint32_t half = RET_PATH_MAX / 2U;
    if (st->compact == 0U) {
        return;
    }
    uint32_t k = st->compact;
    for (uint32_t m = 0U; m < chunk && k < half; m++, k++) {
        st->pt[k] = st->pt[(size_t)2U * k];
    }
    if (k >= half) {
        st->pt[half] = st->compact_newest;
        k = 0U;
    }
    st->compact = k;
}

bool ret_record(const ret_config_t *cfg, ret_state_t *st, q24_t x, q24_t y, q30_t cn, q30_t sn)
{
    if (st->n == 0U) {
        return false; /* no start pose: nothing to return to */
    }
    halve_work(st, RET_HALVE_CHUNK);
    const q24_t ox = fix_sub_sat(x, fix_mul(cfg->clear, cn, 30U));
    const q24_t oy = fix_sub_sat(y, fix_mul(cfg->clear, sn, 30U));
    const ret_point_t *last = &st->pt[st->n - 1U];
    const int32_t dx = fix_sub_sat(ox, last->x);
    const int32_t dy = fix_sub_sat(oy, last->y);
    if (sq64(dx) + sq64(dy) < sq64(st->step)) {
        return false;
    }
    bang_t q1;
    bang_t q2;
    if (kin_ik(&cfg->kin, ox, oy, cfg->elbow, &q1, &q2) != KIN_OK) {
        st->skipped++;
        return false;
    }
    const int32_t qs[2] = {fix_bang_diff(q1, 0U), fix_bang_diff(q2, 0U)};
    for (unsigned j = 0; j < 2U; j++) {
        if (qs[j] < cfg->q_min[j] || qs[j] > cfg->q_max[j]) {
            st->skipped++;
            return false;
        }
    }
    const q24_t s = fix_add_sat(last->s, fix_hypot(dx, dy));
    if (st->n >= RET_PATH_MAX) {
        halve_work(st, RET_PATH_MAX); /* a halving still pending (not reached: 127 waypoints) */
        halve_start(st);
    }
    if (st->compact != 0U && st->n / 2U >= st->compact) {
        /* pt[n] is a pending halving's source (pt[n / 2] = pt[n]): move up to it first */
        halve_work(st, st->n / 2U + 1U - st->compact);
    }
    ret_point_t *p = &st->pt[st->n];
    p->q[0] = q1;
    p->q[1] = q2;
    p->x = ox;
    p->y = oy;
    p->s = s;
    st->n++;
    return true;
}

/* The segment from joint angles `from` to waypoint `to`, `len` long [m]. */
static void seg_set(ret_state_t *st, const bang_t from[2], uint32_t to, q24_t len)
{
    st->target = to;
    st->seg_len = (len < 1) ? 1 : len;
    st->seg_inv = fix_div_round64((int64_t)1 << 54, st->seg_len);
    for (unsigned j = 0; j < 2U; j++) {
        st->from_q[j] = from[j];
        st->seg_dq[j] = fix_bang_diff(st->pt[to].q[j], from[j]);
        st->seg_g[j] = fix_sat32(fix_div_round64(
            (int64_t)fix_s32_to_rad_q24(st->seg_dq[j]) * ((int64_t)1 << 24), st->seg_len));
    }
}

void ret_begin(const ret_config_t *cfg, ret_state_t *st, const bang_t q[2], q24_t x, q24_t y)
{
    st->done = false;
    st->done_ticks = 0U;
    st->v = 0;
    st->u = 0;
    halve_work(st, RET_PATH_MAX); /* a pending halving, finished */
    if (st->n == 0U) {
        /* never started: hold the pose */
        set_origin(st, q, x, y);
    }
    const uint32_t last = st->n - 1U;
    const ret_point_t *nw = &st->pt[last];
    st->shortcut = (last >= 1U) ? last - 1U : 0U;
    st->shortcut_len = (last >= 1U) ? fix_sub_sat(nw->s, st->pt[last - 1U].s) : 0;
    /* the earliest waypoint within `clear` of the newest one (a lap's end near its start) */
    const int64_t c2 = sq64(cfg->clear);
    for (uint32_t i = 0U; i + 1U < last && i < RET_PATH_MAX; i++) {
        const int32_t dx = fix_sub_sat(st->pt[i].x, nw->x);
        const int32_t dy = fix_sub_sat(st->pt[i].y, nw->y);
        if (sq64(dx) + sq64(dy) < c2) {
            st->shortcut = i;
            st->shortcut_len = fix_hypot(dx, dy);
            break;
        }
    }
    seg_set(st, q, last, fix_hypot(fix_sub_sat(nw->x, x), fix_sub_sat(nw->y, y)));
    st->first = true;
}

/* Path length from waypoint `target` to the start pose, along the plan. */
static q24_t tail(const ret_state_t *st)
{
    if (st->target == st->n - 1U && st->target > 0U) {
        return fix_add_sat(st->shortcut_len, st->pt[st->shortcut].s);
    }
    return st->pt[st->target].s;
}

q24_t ret_remaining(const ret_state_t *st)
{
    if (st->done || st->n == 0U) {
        return 0;
    }
    return fix_add_sat(fix_sub_sat(st->seg_len, st->u), tail(st));
}

void ret_ref(const ret_config_t *cfg, ret_state_t *st, bang_t q_ref[2], int32_t qd_ref[2])
{
    if (!st->done && st->n > 0U) {
        /* speed: up to vmax, down when the stopping distance v²/(2a) reaches what is left.
         * v² Q48 against 2·a[Q16]·rem[Q24] << 8: both < 2^60 for v ≤ 0.1 m/s, a ≤ 10, rem < 128 m */
        const q24_t rem = st->first ? fix_sub_sat(st->seg_len, st->u) : ret_remaining(st);
        const int64_t stop = ((int64_t)cfg->acc * rem * 2) << 8;
        if (sq64(st->v) >= stop) {
            st->v = (st->v - cfg->dv < cfg->dv) ? cfg->dv : st->v - cfg->dv;
        } else {
            st->v = (st->v + cfg->dv > cfg->vmax) ? cfg->vmax : st->v + cfg->dv;
        }
        int32_t ds = (int32_t)fix_rshift_round64((int64_t)st->v * cfg->dt_q32, 32U);
        if (ds < 1) {
            ds = 1;
        }
        st->u = fix_add_sat(st->u, ds);
        /* at most a few waypoints per tick (ds ≤ 0.1 mm; only a shortcut chord can be shorter) */
        for (unsigned k = 0; k < 4U && st->u >= st->seg_len; k++) {
            st->u -= st->seg_len;
            const uint32_t at = st->target;
            if (at == 0U) {
                st->done = true;
                st->u = 0;
                st->v = 0;
                break;
            }
            const bool first = (at == st->n - 1U);
            st->first = false;
            const uint32_t next = first ? st->shortcut : at - 1U;
            const q24_t len =
                first ? st->shortcut_len : fix_sub_sat(st->pt[at].s, st->pt[at - 1U].s);
            seg_set(st, st->pt[at].q, next, len);
        }
    } else if (st->done_ticks < UINT32_MAX) {
        st->done_ticks++;
    }
    if (st->done || st->n == 0U) {
        q_ref[0] = st->pt[0].q[0];
        q_ref[1] = st->pt[0].q[1];
        qd_ref[0] = 0;
        qd_ref[1] = 0;
        return;
    }
    /* fraction u / len in Q30: u < len, so u · round(2^54 / len) < 2^54 + u */
    const int64_t frac = fix_rshift_round64((int64_t)st->u * st->seg_inv, 24U);
    for (unsigned j = 0; j < 2U; j++) {
        const int64_t dq = fix_rshift_round64((int64_t)st->seg_dq[j] * frac, 30U);
        q_ref[j] = st->from_q[j] + (bang_t)(uint32_t)(int32_t)dq; /* |dq| ≤ |Δ|: wraps exactly */
        qd_ref[j] = fix_mul(st->seg_g[j], st->v, 24U);
    }
}
