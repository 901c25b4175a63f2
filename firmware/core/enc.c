/* enc.c — incremental encoder decoding (see enc.h). */
#include "enc.h"

bool enc_config_init(enc_config_t *cfg, uint32_t ppr, uint32_t quad, uint32_t gear,
                     uint32_t counter_bits, int32_t dir, bang_t zero)
{
    const uint64_t cpr = (uint64_t)ppr * quad * gear;
    if (cpr == 0U || cpr > ((uint64_t)1 << 29) || counter_bits < 8U || counter_bits > 32U ||
        (dir != 1 && dir != -1)) {
        return false;
    }
    cfg->counts_per_rev = (uint32_t)cpr;
    cfg->bang_per_count_q16 = (((uint64_t)1 << 48) + cpr / 2U) / cpr;
    cfg->counter_mask = (counter_bits == 32U) ? UINT32_MAX : (((uint32_t)1 << counter_bits) - 1U);
    cfg->counter_half = (uint32_t)1 << (counter_bits - 1U);
    cfg->dir = dir;
    cfg->zero = zero;
    return true;
}

void enc_reset(enc_state_t *st)
{
    st->raw_prev = 0U;
    st->pos = 0U;
    st->init = false;
}

/* pos + d modulo cpr, for any d (the fast path without a loop covers |d| < cpr). */
static uint32_t wrap_add(uint32_t pos, int64_t d, uint32_t cpr)
{
    int64_t p = (int64_t)pos + d;
    if (p >= (int64_t)cpr || p < 0) {
        p %= (int64_t)cpr;
        if (p < 0) {
            p += (int64_t)cpr;
        }
    }
    return (uint32_t)p;
}

int32_t enc_step(const enc_config_t *cfg, enc_state_t *st, uint32_t raw, bang_t *q)
{
    raw &= cfg->counter_mask;
    int32_t delta = 0;
    if (!st->init) {
        /* the counter's zero is the encoder's zero: pos = dir · raw modulo cpr */
        const int64_t r = (raw >= cfg->counter_half) ? (int64_t)raw - (int64_t)cfg->counter_mask - 1
                                                     : (int64_t)raw;
        st->pos = wrap_add(0U, (cfg->dir > 0) ? r : -r, cfg->counts_per_rev);
        st->init = true;
    } else {
        const uint32_t d = (raw - st->raw_prev) & cfg->counter_mask;
        /* sign-extend from `bits` without converting an out-of-range value to int32 */
        const int64_t sd =
            (d >= cfg->counter_half) ? (int64_t)d - (int64_t)cfg->counter_mask - 1 : (int64_t)d;
        const int64_t dd = (cfg->dir > 0) ? sd : -sd;
        st->pos = wrap_add(st->pos, dd, cfg->counts_per_rev);
        /* |dd| ≤ 2^31; +2^31 only for dir −1 and sd = −2^31: saturate */
        delta = (dd > INT32_MAX) ? INT32_MAX : (int32_t)dd;
    }
    st->raw_prev = raw;
    *q = enc_angle(cfg, st);
    return delta;
}

bang_t enc_angle(const enc_config_t *cfg, const enc_state_t *st)
{
    const uint64_t a = ((uint64_t)st->pos * cfg->bang_per_count_q16 + ((uint64_t)1 << 15)) >> 16;
    return cfg->zero + (bang_t)a; /* modulo 2^32 */
}
