/*
 * fix_digest.c — see fix_digest.h. Plain C11, no libc: builds for the host and the target.
 */
#include "fix_digest.h"

#include "fix.h"

typedef struct {
    uint32_t hash;
    uint32_t rng;
} digest_t;

static void mix32(digest_t *d, uint32_t v)
{
    for (unsigned i = 0; i < 4U; ++i) {
        d->hash ^= (v >> (8U * i)) & 0xFFU;
        d->hash *= 16777619U;
    }
}

static void mix_s32(digest_t *d, int32_t v)
{
    mix32(d, (uint32_t)v);
}

static uint32_t next(digest_t *d)
{
    /* xorshift32 */
    uint32_t x = d->rng;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    d->rng = x;
    return x;
}

/* an int32 with a random magnitude, so that small and large values both occur */
static int32_t next_s32(digest_t *d)
{
    const uint32_t r = next(d);
    const uint32_t shift = next(d) & 31U;
    const uint32_t mag = r >> shift;
    return (r & 1U) ? -(int32_t)(mag >> 1) : (int32_t)(mag >> 1);
}

uint32_t fix_digest(uint32_t rounds)
{
    digest_t d = {2166136261U, 0x12345678U};
    for (uint32_t i = 0; i < rounds; ++i) {
        const int32_t a = next_s32(&d);
        const int32_t b = next_s32(&d);
        const bang_t ang = next(&d);
        const unsigned s = next(&d) % 63U;
        q30_t sn;
        q30_t cs;
        mix_s32(&d, fix_add_sat(a, b));
        mix_s32(&d, fix_sub_sat(a, b));
        mix_s32(&d, fix_neg_sat(a));
        mix_s32(&d, fix_abs_sat(b));
        mix_s32(&d, fix_mul(a, b, s));
        mix_s32(&d, fix_mul(a, b, 30U));
        mix_s32(&d, fix_div(a, b, s % 33U));
        mix_s32(&d, fix_shift_sat(a, (int)(s % 63U) - 31));
        mix_s32(&d, (int32_t)fix_rshift_round64((int64_t)a * b, s));
        mix32(&d, fix_isqrt64((uint64_t)next(&d) << (s % 33U)));
        mix_s32(&d, fix_hypot(a, b));
        fix_sincos(ang, &sn, &cs);
        mix_s32(&d, sn);
        mix_s32(&d, cs);
        mix_s32(&d, fix_sin(ang));
        mix_s32(&d, fix_cos(ang));
        mix32(&d, fix_atan2(a, b));
        mix_s32(&d, fix_bang_diff(ang, (bang_t)a));
        mix_s32(&d, fix_s32_to_rad_q24(a));
        mix32(&d, fix_rad_q24_to_bang(b));
        /* exp(−y), y over 0 … 32 */
        mix_s32(&d, fix_exp_neg((q16_t)(next(&d) >> 11)));
    }
    return d.hash;
}
