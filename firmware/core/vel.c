/* vel.c — velocity estimate: differentiation + 2nd-order low-pass (see vel.h). */
#include "vel.h"

#include <stddef.h>

#define LPF2_IN_MAX ((int32_t)1 << 30) /* ±64 in Q24 */

bool lpf2_design(lpf2_config_t *cfg, int32_t fc_hz_q16, int32_t zeta_q16, uint32_t tick_us)
{
    if (tick_us == 0U || fc_hz_q16 <= 0 || zeta_q16 < FIX_Q16_RATIO(1, 10) ||
        zeta_q16 > 2 * FIX_Q16_ONE) {
        return false;
    }
    /* fc/fs = fc · tick_us / 1e6 ≤ 0.3 */
    const int64_t ratio_num = (int64_t)fc_hz_q16 * (int64_t)tick_us; /* Q16 · 1e6 */
    if (ratio_num > (int64_t)3 * 100000 * 65536) {
        return false;
    }
    /* π fc/fs as a binary angle: (fc/fs) · 2^31 */
    const bang_t w = (bang_t)fix_div_round64(ratio_num * ((int64_t)1 << 15), 1000000);
    q30_t s;
    q30_t c;
    fix_sincos(w, &s, &c);
    const int64_t k = fix_div_round64((int64_t)s << 30, c);        /* Q30, ≤ 1.38 */
    const int64_t k2 = fix_rshift_round64(k * k, 30U);             /* Q30, ≤ 1.9 */
    const int64_t zk2 = fix_rshift_round64(2 * k * zeta_q16, 16U); /* 2ζK, Q30, ≤ 5.5 */
    const int64_t one = (int64_t)1 << 30;
    /* every numerator below is < 2^32 in magnitude, so · 2^30 stays < 2^62 */
    const int64_t d = one + zk2 + k2;
    cfg->b0 = (int32_t)fix_div_round64(k2 << 30, d);
    cfg->b1 = (int32_t)fix_div_round64((2 * k2) << 30, d);
    cfg->b2 = cfg->b0;
    cfg->a1 = (int32_t)fix_div_round64((2 * (k2 - one)) * ((int64_t)1 << 30), d);
    cfg->a2 = (int32_t)fix_div_round64((one - zk2 + k2) * ((int64_t)1 << 30), d);
    return true;
}

void lpf2_reset(lpf2_state_t *st, int32_t value_q24)
{
    st->x1 = value_q24;
    st->x2 = value_q24;
    st->y1 = value_q24;
    st->y2 = value_q24;
}

int32_t lpf2_step(const lpf2_config_t *cfg, lpf2_state_t *st, int32_t x_q24)
{
    if (x_q24 > LPF2_IN_MAX) {
        x_q24 = LPF2_IN_MAX;
    } else if (x_q24 < -LPF2_IN_MAX) {
        x_q24 = -LPF2_IN_MAX;
    }
    const int64_t acc = (int64_t)cfg->b0 * x_q24 + (int64_t)cfg->b1 * st->x1 +
                        (int64_t)cfg->b2 * st->x2 - (int64_t)cfg->a1 * st->y1 -
                        (int64_t)cfg->a2 * st->y2;
    const int32_t y = fix_sat32(fix_rshift_round64(acc, 30U));
    st->x2 = st->x1;
    st->x1 = x_q24;
    st->y2 = st->y1;
    st->y1 = y;
    return y;
}

bool vel_config_init(vel_config_t *cfg, int32_t fc_hz_q16, int32_t zeta_q16, uint32_t tick_us,
                     uint32_t counts_per_rev, uint32_t max_gap)
{
    if (counts_per_rev == 0U || !lpf2_design(&cfg->lp, fc_hz_q16, zeta_q16, tick_us)) {
        return false;
    }
    /* 2π · (1e6 / tick_us) / cpr · 2^32 = 2π in Q28 · 2^4 · 1e6 / (tick_us · cpr) */
    const int64_t num = (int64_t)FIX_TWO_PI_Q28 * 16 * 1000000;
    const int64_t v = fix_div_round64(num, (int64_t)tick_us * (int64_t)counts_per_rev);
    if (v > INT32_MAX) {
        return false; /* one count per tick would exceed 0.5 rad/s in Q32: too coarse an encoder */
    }
    cfg->rad_s_per_count_q32 = (int32_t)v;
    cfg->max_gap = (max_gap == 0U) ? 1U : max_gap;
    return true;
}

void vel_reset(vel_state_t *st)
{
    lpf2_reset(&st->lp, 0);
    st->raw_q24 = 0;
    st->gap = 1U;
}

int32_t vel_step(const vel_config_t *cfg, vel_state_t *st, int32_t delta, bool fresh,
                 int32_t *raw_q24)
{
    if (fresh) {
        int64_t r = fix_rshift_round64((int64_t)delta * cfg->rad_s_per_count_q32, 8U);
        if (st->gap > 1U) {
            /* counts accumulated over `gap` ticks (bounded by max_gap + 1) */
            const uint32_t g = (st->gap > cfg->max_gap + 1U) ? cfg->max_gap + 1U : st->gap;
            r = fix_div_round64(r, (int64_t)g);
        }
        st->raw_q24 = fix_sat32(r);
        st->gap = 1U;
    } else if (st->gap < UINT32_MAX) {
        st->gap++;
    }
    const int32_t y = lpf2_step(&cfg->lp, &st->lp, st->raw_q24);
    if (raw_q24 != NULL) {
        *raw_q24 = st->raw_q24;
    }
    return y;
}
