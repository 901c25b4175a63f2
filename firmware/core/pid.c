/* pid.c — PID/PI with anti-windup (see pid.h). */
#include "pid.h"

void pid_reset(pid_state_t *st)
{
    st->i_q32 = 0;
    st->meas_prev = 0;
    st->init = false;
    st->p = 0;
    st->i = 0;
    st->d = 0;
    st->u = 0;
    st->sat = false;
    st->frozen = false;
}

int64_t pid_mul_q32(int64_t a, uint32_t b, unsigned s)
{
    const bool neg = a < 0;
    const uint64_t m = neg ? (uint64_t)0 - (uint64_t)a : (uint64_t)a;
    /* m · b = hi · 2^32 + lo, hi < 2^63 */
    const uint64_t lo = (m & 0xFFFFFFFFU) * b;
    const uint64_t hi = (m >> 32) * b + (lo >> 32);
    const uint64_t lo32 = lo & 0xFFFFFFFFU;
    /* (hi · 2^32 + lo32 + 2^(s−1)) >> s, with 32 ≤ s ≤ 95 (clamped) */
    const unsigned s2 = (s < 32U) ? 0U : ((s > 95U) ? 63U : s - 32U);
    uint64_t r;
    if (s2 == 0U) {
        r = hi + (lo32 >> 31);
    } else {
        const uint64_t half = (uint64_t)1 << (s2 - 1U);
        r = (hi >> s2) + (((hi & (((uint64_t)1 << s2) - 1U)) + half) >> s2);
        (void)lo32; /* below the rounding position: ties resolved by hi's bits only */
    }
    if (r > (uint64_t)INT64_MAX) {
        r = (uint64_t)INT64_MAX;
    }
    return neg ? -(int64_t)r : (int64_t)r;
}

static int32_t clamp32(int32_t x, int32_t lim)
{
    if (x > lim) {
        return lim;
    }
    if (x < -lim) {
        return -lim;
    }
    return x;
}

static int64_t clamp64(int64_t x, int64_t lim)
{
    if (x > lim) {
        return lim;
    }
    if (x < -lim) {
        return -lim;
    }
    return x;
}

q16_t pid_step(const pid_config_t *cfg, pid_state_t *st, int32_t kp, int32_t ki, int32_t kd,
               int32_t err, int32_t meas)
{
    const int32_t e = clamp32(err, cfg->e_max);
    const int64_t umax_q32 = (int64_t)cfg->u_max << 16;
    /* P: Q16 · Q(e_frac) → Q16 */
    st->p = fix_mul(kp, e, cfg->e_frac);
    /* D on the measurement */
    q16_t d = 0;
    if (st->init && kd != 0) {
        /* Δmeas clamped to one unit per tick and |kd| to 2^26 (1024 in Q16): the exact product
         * kd · Δmeas · fs < 2^26 · 2^24 · 2^12 = 2^62, one rounding */
        const int32_t one = (int32_t)1 << cfg->e_frac;
        const int32_t dm = clamp32(fix_sub_sat(meas, st->meas_prev), one);
        const int32_t kdc = clamp32(kd, (int32_t)1 << 26);
        const int64_t v = (int64_t)kdc * dm * (int64_t)cfg->fs_hz; /* Q(16 + e_frac) */
        d = fix_sat32(-fix_rshift_round64(v, cfg->e_frac));
    }
    st->d = d;
    st->meas_prev = meas;
    st->init = true;
    /* integrator increment ki · e · dt in Q32 (96-bit intermediate) */
    const int64_t inc = pid_mul_q32((int64_t)ki * e, cfg->dt_q32, 16U + cfg->e_frac);
    /* clamping anti-windup, continuous in its inputs: the integrator may grow only up to the
     * headroom the other terms leave (u_max − P − D), never beyond ±u_max, and is never pulled
     * back by the clamp itself (a continuous rule, so that the fixed-point and the reference
     * take the same path at the limit) */
    const int64_t pd_q32 = ((int64_t)st->p + d) * 65536;
    const int64_t i_old = st->i_q32;
    int64_t i_new = i_old + inc;
    st->frozen = false;
    if (inc > 0) {
        const int64_t room = umax_q32 - pd_q32;
        if (i_new > room) {
            i_new = (i_old > room) ? i_old : room;
            st->frozen = true;
        }
    } else if (inc < 0) {
        const int64_t room = -umax_q32 - pd_q32;
        if (i_new < room) {
            i_new = (i_old < room) ? i_old : room;
            st->frozen = true;
        }
    }
    st->i_q32 = clamp64(i_new, umax_q32);
    st->i = (int32_t)fix_rshift_round64(st->i_q32, 16U);
    const int64_t u = (int64_t)st->p + st->i + d;
    st->sat = (u >= cfg->u_max) || (u <= -(int64_t)cfg->u_max); /* at or beyond the limit */
    st->u = (q16_t)clamp64(u, cfg->u_max);
    return st->u;
}

void pid_preset(const pid_config_t *cfg, pid_state_t *st, q16_t u_target, q16_t p, q16_t d)
{
    const int64_t i = (int64_t)u_target - p - d;
    st->i_q32 = clamp64(i, cfg->u_max) * 65536; /* Q16 → Q32 (a multiply: i may be negative) */
    st->i = (int32_t)fix_rshift_round64(st->i_q32, 16U);
}
