/*
 * ilc_front.c — the paper's learner's front end: the lead L and the Q-filter of length M on the
 * ticks of a run, before eq. 15 (ilc.h: ilc_front_push; docs/ilc.md). Split from ilc.c (issue 16's
 * 500-line rule for firmware/core); the code is unchanged.
 */
#include "ilc.h"

#include <string.h>

/* ---- the learner's front end: lead and Q-filter ------------------------------------------- */

bool ilc_front_active(const ilc_config_t *cfg)
{
    return cfg->lead != 0u || cfg->qf_len > 1u;
}

void ilc_front_reset(ilc_state_t *st)
{
    if (st != NULL) {
        memset(&st->front, 0, sizeof st->front);
    }
}

/* the tick `age` ticks before the newest (age < ILC_RING) */
static const ilc_tick_t *front_at(const ilc_front_t *f, uint32_t age)
{
    return &f->ring[(f->head >= age) ? f->head - age : f->head + ILC_RING - age];
}

/* round(num/den) for den > 0, |num/den| < 2^31 */
static int32_t div_round(int64_t num, int64_t den)
{
    return fix_sat32(fix_div_round64(num, den));
}

/* ±(128 N − 1 LSB) in Q16: ×256 to Q24 cannot overflow */
static int32_t clamp_128n(int32_t x)
{
    const int32_t lim = (1 << 23) - 1;
    return (x > lim) ? lim : ((x < -lim) ? -lim : x);
}

bool ilc_front_push(const ilc_config_t *cfg, ilc_front_t *f, bang_t q2, bang_t thetar, q16_t u,
                    q16_t e, bool valid, ilc_sample_t *out)
{
    const uint32_t m = (cfg->qf_len > 1u) ? cfg->qf_len : 1u;
    const uint32_t lead = cfg->lead;
    f->head = (f->head + 1u < ILC_RING) ? f->head + 1u : 0u;
    ilc_tick_t *n = &f->ring[f->head];
    n->q2 = q2;
    n->thetar = thetar;
    n->u = clamp_128n(u);
    n->e = clamp_128n(e);
    n->v = valid ? 1u : 0u;
    if (f->count < ILC_RING) {
        f->count++;
    }
    /* x(t), x(t − M), x(t − 2M) for x = v·u, v·e, v; a tick before the reset counts 0 */
    const ilc_tick_t *tm = (m < f->count) ? front_at(f, m) : NULL;
    const ilc_tick_t *t2m = (2u * m < f->count) ? front_at(f, 2u * m) : NULL;
    const int64_t x0[3] = {n->v ? n->u : 0, n->v ? n->e : 0, n->v};
    const int64_t x1[3] = {(tm != NULL && tm->v) ? tm->u : 0, (tm != NULL && tm->v) ? tm->e : 0,
                           (tm != NULL) ? tm->v : 0u};
    const int64_t x2[3] = {(t2m != NULL && t2m->v) ? t2m->u : 0,
                           (t2m != NULL && t2m->v) ? t2m->e : 0, (t2m != NULL) ? t2m->v : 0u};
    for (uint32_t k = 0u; k < 3u; ++k) {
        f->d[k] += x0[k] - 2 * x1[k] + x2[k];
        f->t[k] += f->d[k];
    }
    n->fu = (f->t[2] > 0) ? div_round(f->t[0], f->t[2]) : 0;
    if (f->count < lead + m) {
        return false; /* the position L + M − 1 ticks ago is not in the ring yet */
    }
    const ilc_tick_t *ps = front_at(f, lead + m - 1u); /* position s = t − L − (M − 1) */
    const ilc_tick_t *pc = front_at(f, m - 1u);        /* s + L: centre of the error window */
    if (!ps->v || !pc->v) {
        return false;
    }
    out->q2 = ps->q2;
    out->thetar = ps->thetar;
    out->df = front_at(f, lead)->fu;      /* u filtered around s (computed L ticks ago) */
    out->e = div_round(f->t[1], f->t[2]); /* e filtered around s + L; t[2] ≥ M > 0 */
    return true;
}
