/*
 * test_fix.c — the fixed-point library (firmware/core/fix.h) against exact integer and
 * (extended-)double-precision oracles, over dense sweeps plus the edges.
 *
 * Bounds asserted (they are the ones documented in fix.h and docs/fixed-point.md):
 *   sat/add/sub/neg/abs/shift: exact; fix_mul, fix_div, fix_hypot: correctly rounded (≤ 0.5 LSB,
 *   ties away from zero); fix_isqrt64: exact floor (so within 1 LSB of √x);
 *   fix_sin/fix_cos: ≤ SINCOS_MAX_LSB LSB of Q30 (and the contract 1e-6);
 *   fix_atan2: ≤ ATAN2_MAX_RAD for every input (and the contract 1e-5 rad for |v| ≥ 16 LSB).
 */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "fix.h"
#include "fixconv.h"

#define SINCOS_MAX_LSB 4.0 /* documented bound, LSB of Q30 */
#define SINCOS_CONTRACT 1e-6
#define ATAN2_MAX_RAD 5e-8  /* documented bound, any input */
#define ATAN2_CONTRACT 1e-5 /* issue 2, for |v| ≥ 16 LSB */

/* deterministic xorshift64* so a failure can be reproduced */
static uint64_t rng_state = 0x9E3779B97F4A7C15ULL;
static uint64_t rng64(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 2685821657736338717ULL;
}
static int32_t rng_i32(void)
{
    return (int32_t)(uint32_t)(rng64() >> 32);
}
/* random int32 with a random magnitude (log-uniform-ish), so small values are covered too */
static int32_t rng_i32_scaled(void)
{
    const unsigned bits = (unsigned)(rng64() % 32U);
    const int64_t v = (int64_t)(rng64() >> (64U - bits - 1U)) - ((int64_t)1 << bits);
    return (int32_t)(v < INT32_MIN ? INT32_MIN : (v > INT32_MAX ? INT32_MAX : v));
}

static const int32_t EDGES[] = {INT32_MIN, INT32_MIN + 1, -65536,        -16,      -2, -1, 0, 1, 2,
                                16,        65536,         INT32_MAX - 1, INT32_MAX};
#define N_EDGES (sizeof EDGES / sizeof EDGES[0])

static int32_t clamp64(int64_t v)
{
    return v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : (int32_t)v);
}

/* long double holds any int64 product of two int32 exactly (64-bit significand on x86-64,
 * 113 on aarch64); the oracles below rely on it */
_Static_assert(LDBL_MANT_DIG >= 64,
               "the oracles of test_fix.c need a 64-bit long double significand");
static int32_t clamp_ld(long double v)
{
    if (v >= 2147483647.0L) {
        return INT32_MAX;
    }
    if (v <= -2147483648.0L) {
        return INT32_MIN;
    }
    return (int32_t)v;
}

/* ---- saturation and basic arithmetic ----------------------------------------------------- */

static void test_sat32_edges(void **state)
{
    (void)state;
    assert_int_equal(fix_sat32(0), 0);
    assert_int_equal(fix_sat32(INT32_MAX), INT32_MAX);
    assert_int_equal(fix_sat32((int64_t)INT32_MAX + 1), INT32_MAX);
    assert_int_equal(fix_sat32(INT64_MAX), INT32_MAX);
    assert_int_equal(fix_sat32(INT32_MIN), INT32_MIN);
    assert_int_equal(fix_sat32((int64_t)INT32_MIN - 1), INT32_MIN);
    assert_int_equal(fix_sat32(INT64_MIN), INT32_MIN);
    assert_int_equal(fix_sat32(-1), -1);
    assert_int_equal(fix_sat16(32767), 32767);
    assert_int_equal(fix_sat16(32768), 32767);
    assert_int_equal(fix_sat16(-32768), -32768);
    assert_int_equal(fix_sat16(-32769), -32768);
    assert_int_equal(fix_sat16(INT32_MIN), -32768);
    for (int i = 0; i < 200000; ++i) {
        const int64_t v = (int64_t)rng64() >> (rng64() % 40U);
        assert_int_equal(fix_sat32(v), clamp64(v));
    }
}

static void test_add_sub_sat(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_EDGES; ++i) {
        for (size_t j = 0; j < N_EDGES; ++j) {
            const int32_t a = EDGES[i];
            const int32_t b = EDGES[j];
            assert_int_equal(fix_add_sat(a, b), clamp64((int64_t)a + b));
            assert_int_equal(fix_sub_sat(a, b), clamp64((int64_t)a - b));
        }
    }
    /* saturation exact at both ends */
    assert_int_equal(fix_add_sat(INT32_MAX, 1), INT32_MAX);
    assert_int_equal(fix_add_sat(INT32_MIN, -1), INT32_MIN);
    assert_int_equal(fix_sub_sat(INT32_MIN, 1), INT32_MIN);
    assert_int_equal(fix_sub_sat(INT32_MAX, -1), INT32_MAX);
    assert_int_equal(fix_sub_sat(0, INT32_MIN), INT32_MAX);
    assert_int_equal(fix_add_sat(INT32_MAX - 1, 1), INT32_MAX);
    for (int i = 0; i < 500000; ++i) {
        const int32_t a = rng_i32();
        const int32_t b = (i & 1) ? rng_i32() : rng_i32_scaled();
        assert_int_equal(fix_add_sat(a, b), clamp64((int64_t)a + b));
        assert_int_equal(fix_sub_sat(a, b), clamp64((int64_t)a - b));
    }
}

static void test_neg_abs_sat(void **state)
{
    (void)state;
    assert_int_equal(fix_neg_sat(INT32_MIN), INT32_MAX);
    assert_int_equal(fix_neg_sat(INT32_MAX), -INT32_MAX);
    assert_int_equal(fix_neg_sat(0), 0);
    assert_int_equal(fix_neg_sat(-1), 1);
    assert_int_equal(fix_abs_sat(INT32_MIN), INT32_MAX);
    assert_int_equal(fix_abs_sat(INT32_MIN + 1), INT32_MAX);
    assert_int_equal(fix_abs_sat(-1), 1);
    assert_int_equal(fix_abs_sat(0), 0);
    assert_int_equal(fix_abs_sat(INT32_MAX), INT32_MAX);
    for (int i = 0; i < 200000; ++i) {
        const int32_t a = rng_i32();
        assert_int_equal(fix_neg_sat(a), clamp64(-(int64_t)a));
        assert_int_equal(fix_abs_sat(a), clamp64(a < 0 ? -(int64_t)a : a));
    }
}

/* oracle for the ties-away-from-zero rounding shift: long double, exact here */
static int64_t oracle_rshift(int64_t x, unsigned s)
{
    return (int64_t)roundl(ldexpl((long double)x, -(int)s));
}

static void test_rshift_round64(void **state)
{
    (void)state;
    assert_int_equal(fix_rshift_round64(3, 1), 2);   /* 1.5 → 2 */
    assert_int_equal(fix_rshift_round64(-3, 1), -2); /* −1.5 → −2 (ties away from zero) */
    assert_int_equal(fix_rshift_round64(1, 1), 1);   /* 0.5 → 1 */
    assert_int_equal(fix_rshift_round64(-1, 1), -1);
    assert_int_equal(fix_rshift_round64(5, 2), 1); /* 1.25 */
    assert_int_equal(fix_rshift_round64(-5, 2), -1);
    assert_int_equal(fix_rshift_round64(-7, 0), -7);
    assert_true(fix_rshift_round64(INT64_MIN, 62) == -2);
    assert_true(fix_rshift_round64(INT64_MIN, 63) == -2); /* clamped to 62 */
    assert_true(fix_rshift_round64(INT64_MAX, 62) == 2);
    for (int i = 0; i < 300000; ++i) {
        /* keep |x| < 2^63 − 2^62 so the long double oracle's rounding is exact */
        const int64_t x = (int64_t)rng64() >> (1U + rng64() % 60U);
        const unsigned s = (unsigned)(rng64() % 63U);
        assert_true(fix_rshift_round64(x, s) == oracle_rshift(x, s));
    }
}

static int32_t oracle_mul(int32_t a, int32_t b, unsigned shift)
{
    return clamp_ld(roundl(ldexpl((long double)a * (long double)b, -(int)shift)));
}

static void test_mul(void **state)
{
    (void)state;
    for (unsigned s = 0; s <= 62U; ++s) {
        for (size_t i = 0; i < N_EDGES; ++i) {
            for (size_t j = 0; j < N_EDGES; ++j) {
                const int32_t a = EDGES[i];
                const int32_t b = EDGES[j];
                if (fix_mul(a, b, s) != oracle_mul(a, b, s)) {
                    fail_msg("fix_mul(%d, %d, %u) = %d, oracle %d", a, b, s, fix_mul(a, b, s),
                             oracle_mul(a, b, s));
                }
            }
        }
    }
    /* the formats of the contract */
    assert_int_equal(fix_mul(FIX_Q16_ONE, FIX_Q16_ONE, 16), FIX_Q16_ONE);
    assert_int_equal(fix_mul(FIX_Q30_ONE, FIX_Q24_RATIO(33, 100), 30), FIX_Q24_RATIO(33, 100));
    assert_int_equal(fix_mul(INT32_MIN, INT32_MIN, 30), INT32_MAX); /* 4.0 in Q30 saturates */
    assert_int_equal(fix_mul(INT32_MIN, INT32_MAX, 31), INT32_MIN + 1);
    assert_int_equal(fix_mul(INT32_MIN, INT32_MIN, 62), 1);
    assert_int_equal(fix_mul(3, 1, 1), 2);   /* tie away from zero */
    assert_int_equal(fix_mul(-3, 1, 1), -2); /* symmetric */
    for (int i = 0; i < 500000; ++i) {
        const int32_t a = (i & 1) ? rng_i32() : rng_i32_scaled();
        const int32_t b = (i & 2) ? rng_i32() : rng_i32_scaled();
        const unsigned s = (unsigned)(rng64() % 63U);
        if (fix_mul(a, b, s) != oracle_mul(a, b, s)) {
            fail_msg("fix_mul(%d, %d, %u) = %d, oracle %d", a, b, s, fix_mul(a, b, s),
                     oracle_mul(a, b, s));
        }
        /* f(−a) = −f(a) when nothing saturates */
        if (a != INT32_MIN && fix_mul(a, b, s) != INT32_MIN && fix_mul(a, b, s) != INT32_MAX) {
            assert_int_equal(fix_mul(-a, b, s), -fix_mul(a, b, s));
        }
    }
}

static int32_t oracle_div(int32_t n, int32_t d, unsigned shift)
{
    if (d == 0) {
        return n >= 0 ? INT32_MAX : -INT32_MAX;
    }
    return clamp_ld(roundl(ldexpl((long double)n, (int)shift) / (long double)d));
}

static void test_div(void **state)
{
    (void)state;
    for (unsigned s = 0; s <= 32U; ++s) {
        for (size_t i = 0; i < N_EDGES; ++i) {
            for (size_t j = 0; j < N_EDGES; ++j) {
                const int32_t n = EDGES[i];
                const int32_t d = EDGES[j];
                if (fix_div(n, d, s) != oracle_div(n, d, s)) {
                    fail_msg("fix_div(%d, %d, %u) = %d, oracle %d", n, d, s, fix_div(n, d, s),
                             oracle_div(n, d, s));
                }
            }
        }
    }
    assert_int_equal(fix_div(5, 0, 16), INT32_MAX);
    assert_int_equal(fix_div(0, 0, 16), INT32_MAX);
    assert_int_equal(fix_div(-5, 0, 16), -INT32_MAX);
    assert_int_equal(fix_div(INT32_MIN, 0, 0), -INT32_MAX);
    assert_int_equal(fix_div(INT32_MIN, -1, 0), INT32_MAX); /* saturates, no trap */
    assert_int_equal(fix_div(INT32_MIN, 1, 0), INT32_MIN);
    assert_int_equal(fix_div(1, 3, 24), FIX_Q24_RATIO(1, 3));
    assert_int_equal(fix_div(-1, 3, 24), FIX_Q24_RATIO(-1, 3));
    assert_int_equal(fix_div(1, 2, 0), 1);          /* 0.5 → 1 */
    assert_int_equal(fix_div(-1, 2, 0), -1);        /* −0.5 → −1 */
    assert_int_equal(fix_div(1, 1, 33), INT32_MAX); /* shift clamped to 32: 2^32 saturates */
    for (int i = 0; i < 500000; ++i) {
        const int32_t n = (i & 1) ? rng_i32() : rng_i32_scaled();
        const int32_t d = (i & 2) ? rng_i32() : rng_i32_scaled();
        const unsigned s = (unsigned)(rng64() % 33U);
        if (fix_div(n, d, s) != oracle_div(n, d, s)) {
            fail_msg("fix_div(%d, %d, %u) = %d, oracle %d", n, d, s, fix_div(n, d, s),
                     oracle_div(n, d, s));
        }
    }
}

static void test_shift_sat(void **state)
{
    (void)state;
    assert_int_equal(fix_shift_sat(1, 30), 1 << 30);
    assert_int_equal(fix_shift_sat(2, 30), INT32_MAX);
    assert_int_equal(fix_shift_sat(-2, 30), INT32_MIN);
    assert_int_equal(fix_shift_sat(-3, 30), INT32_MIN);
    assert_int_equal(fix_shift_sat(-1, 31), INT32_MIN);
    assert_int_equal(fix_shift_sat(1, 31), INT32_MAX);
    assert_int_equal(fix_shift_sat(INT32_MIN, 0), INT32_MIN);
    assert_int_equal(fix_shift_sat(-384, -8), -2); /* −1.5 → −2 */
    assert_int_equal(fix_shift_sat(384, -8), 2);
    assert_int_equal(fix_shift_sat(INT32_MIN, -31), -1);
    assert_int_equal(fix_shift_sat(INT32_MIN, -32), -1); /* −0.5 → −1 */
    assert_int_equal(fix_shift_sat(INT32_MIN, -33), 0);
    for (int i = 0; i < 300000; ++i) {
        const int32_t x = (i & 1) ? rng_i32() : rng_i32_scaled();
        const int s = (int)(rng64() % 63U) - 31;
        const int32_t expect = clamp_ld(roundl(ldexpl((long double)x, s)));
        if (fix_shift_sat(x, s) != expect) {
            fail_msg("fix_shift_sat(%d, %d) = %d, oracle %d", x, s, fix_shift_sat(x, s), expect);
        }
    }
}

static void test_ratio_macros(void **state)
{
    (void)state;
    assert_int_equal(FIX_Q24_RATIO(33, 100), fixconv_q24(0.33));
    assert_int_equal(FIX_Q24_RATIO(-33, 100), fixconv_q24(-0.33));
    assert_int_equal(FIX_Q16_RATIO(1, 3), fixconv_q16(1.0 / 3.0));
    assert_int_equal(FIX_Q30_RATIO(1, 1), FIX_Q30_ONE);
    assert_int_equal(FIX_Q30_RATIO(-1, 1), -FIX_Q30_ONE);
    assert_int_equal(FIX_Q_RATIO(0, 3, 2), 2);   /* 1.5 → 2 */
    assert_int_equal(FIX_Q_RATIO(0, -3, 2), -2); /* −1.5 → −2 */
    assert_int_equal(FIX_BANG_RATIO(90, 360), FIX_BANG_QUARTER);
    assert_int_equal(FIX_BANG_RATIO(-90, 360), 3U * FIX_BANG_QUARTER);
    assert_int_equal(FIX_BANG_RATIO(450, 360), FIX_BANG_QUARTER); /* wraps */
    assert_int_equal(FIX_BANG_RATIO(1, 3), fixconv_bang(2.0 * FIXCONV_PI / 3.0));
    assert_int_equal(FIX_TWO_PI_Q28, (int32_t)llround(ldexp(2.0 * FIXCONV_PI, 28)));
    assert_int_equal(FIX_BANG_PER_RAD, (int32_t)llround(FIXCONV_TWO_POW32 / (2.0 * FIXCONV_PI)));
}

/* ---- binary angles ----------------------------------------------------------------------- */

static void test_bang_diff(void **state)
{
    (void)state;
    assert_int_equal(fix_bang_diff(1U, UINT32_MAX), 2);
    assert_int_equal(fix_bang_diff(UINT32_MAX, 1U), -2);
    assert_int_equal(fix_bang_diff(FIX_BANG_HALF, 0U), INT32_MIN); /* exactly π → −π */
    assert_int_equal(fix_bang_diff(0U, FIX_BANG_HALF), INT32_MIN);
    assert_int_equal(fix_bang_diff(FIX_BANG_HALF - 1U, 0U), INT32_MAX);
    assert_int_equal(fix_bang_diff(0U, 0U), 0);
    for (int i = 0; i < 300000; ++i) {
        const bang_t a = (bang_t)rng64();
        const bang_t b = (bang_t)rng64();
        const int32_t d = fix_bang_diff(a, b);
        /* oracle: the exact difference wrapped into [−2^31, 2^31) */
        int64_t e = (int64_t)a - (int64_t)b;
        if (e >= 2147483648LL) {
            e -= 4294967296LL;
        } else if (e < -2147483648LL) {
            e += 4294967296LL;
        }
        assert_true((int64_t)d == e);
        /* round trip: b + d = a modulo one turn */
        assert_true((bang_t)(b + fix_bang_from_s32(d)) == a);
    }
}

static void test_rad_conversions(void **state)
{
    (void)state;
    double max_rad_err = 0.0;
    double max_bang_err = 0.0;
    for (int i = 0; i < 300000; ++i) {
        const int32_t a = rng_i32();
        const double exact = fixconv_rad_s32(a);
        const double got = fixconv_from_q24(fix_s32_to_rad_q24(a));
        const double e = fabs(got - exact) * 16777216.0; /* LSB of Q24 */
        max_rad_err = e > max_rad_err ? e : max_rad_err;
        if (e > 0.52) {
            fail_msg("fix_s32_to_rad_q24(%d) = %d, error %.3f LSB > 0.52", a, fix_s32_to_rad_q24(a),
                     e);
        }
        const q24_t r = (i & 1) ? rng_i32() : (q24_t)(rng_i32() % (4 * FIX_Q24_ONE));
        const double rr = fixconv_from_q24(r);
        const double turn_err = fixconv_angle_err(fixconv_rad(fix_rad_q24_to_bang(r)), rr);
        const double lsb = fabs(turn_err) / (2.0 * FIXCONV_PI / FIXCONV_TWO_POW32);
        const double bound = 0.5 + 0.43 * fabs(rr) + 0.01; /* fix.h: 0.5 + 0.42·|r| LSB */
        max_bang_err = lsb > max_bang_err ? lsb : max_bang_err;
        if (lsb > bound) {
            fail_msg("fix_rad_q24_to_bang(%d) error %.3f LSB > %.3f", r, lsb, bound);
        }
    }
    assert_int_equal(fix_s32_to_rad_q24(INT32_MIN), -fixconv_q24(FIXCONV_PI));
    assert_int_equal(fix_rad_q24_to_bang(0), 0U);
    assert_int_equal(fix_rad_q24_to_bang(-FIX_Q24_ONE), 0U - (uint32_t)FIX_BANG_PER_RAD);
    /* −π/2 in Q24 is itself rounded (0.5 LSB of Q24 = 21 LSB of bang) */
    const int32_t d =
        fix_bang_diff(fix_rad_q24_to_bang(fixconv_q24(-FIXCONV_PI / 2.0)), 3U * FIX_BANG_QUARTER);
    assert_true(d >= -22 && d <= 22);
    print_message("  rad conversions: max %.3f LSB (q24), %.2f LSB (bang)\n", max_rad_err,
                  max_bang_err);
}

/* ---- square roots ------------------------------------------------------------------------ */

/* exact integer check: r = floor(√x) ⇔ r² ≤ x ≤ r² + 2r */
static int is_floor_sqrt(uint64_t x, uint32_t r)
{
    const uint64_t r2 = (uint64_t)r * r;
    return r2 <= x && x - r2 <= 2U * (uint64_t)r;
}

/* the digit-by-digit root fix_isqrt64 was before its fast path (the reference for same bits) */
static uint32_t isqrt64_old(uint64_t x)
{
    uint64_t rem = x;
    uint64_t root = 0U;
    uint64_t bit = (uint64_t)1 << 62;
    while (bit > rem) {
        bit >>= 2;
    }
    while (bit != 0U) {
        if (rem >= root + bit) {
            rem -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    return (uint32_t)root;
}

static void check_isqrt(uint64_t x)
{
    const uint32_t r = fix_isqrt64(x);
    if (r != isqrt64_old(x)) {
        fail_msg("fix_isqrt64(%llu) = %u, the digit-by-digit root gives %u", (unsigned long long)x,
                 r, isqrt64_old(x));
    }
    if (!is_floor_sqrt(x, r)) {
        fail_msg("fix_isqrt64(%llu) = %u is not floor(sqrt)", (unsigned long long)x, r);
    }
    /* and within 1 LSB of the long-double square root */
    if (fabsl((long double)r - sqrtl((long double)x)) >= 1.0L) {
        fail_msg("fix_isqrt64(%llu) = %u more than 1 LSB from sqrt", (unsigned long long)x, r);
    }
}

static void test_isqrt64(void **state)
{
    (void)state;
    assert_int_equal(fix_isqrt64(0), 0);
    assert_int_equal(fix_isqrt64(1), 1);
    assert_int_equal(fix_isqrt64(3), 1);
    assert_int_equal(fix_isqrt64(4), 2);
    assert_int_equal(fix_isqrt64(UINT64_MAX), UINT32_MAX);
    assert_int_equal(fix_isqrt64((uint64_t)UINT32_MAX * UINT32_MAX), UINT32_MAX);
    assert_int_equal(fix_isqrt64((uint64_t)UINT32_MAX * UINT32_MAX - 1U), UINT32_MAX - 1U);
    for (uint64_t x = 0; x <= (1U << 20); ++x) {
        check_isqrt(x);
    }
    for (int i = 0; i < 200000; ++i) {
        const uint32_t r = (uint32_t)(rng64() >> (32U + rng64() % 32U));
        const uint64_t r2 = (uint64_t)r * r;
        check_isqrt(r2);
        if (r2 > 0U) {
            check_isqrt(r2 - 1U);
        }
        check_isqrt(r2 + 1U);
        check_isqrt(r2 + 2U * (uint64_t)r); /* (r+1)² − 1 */
        check_isqrt(rng64() >> (rng64() % 64U));
    }
    for (int i = 0; i < 2000000; ++i) { /* every bit length, uniformly */
        check_isqrt(rng64() >> (i % 64));
    }
    for (unsigned k = 0; k < 64U; ++k) {
        const uint64_t p = (uint64_t)1 << k;
        check_isqrt(p);
        check_isqrt(p - 1U);
        check_isqrt(p + 1U);
    }
}

static void check_hypot(int32_t a, int32_t b)
{
    const int32_t h = fix_hypot(a, b);
    const long double exact = sqrtl((long double)a * a + (long double)b * b);
    if (exact > 2147483647.0L) {
        if (h != INT32_MAX) {
            fail_msg("fix_hypot(%d, %d) = %d, expected saturation", a, b, h);
        }
        return;
    }
    if (fabsl((long double)h - exact) > 0.5L + 1e-9L) {
        fail_msg("fix_hypot(%d, %d) = %d, exact %.6Lf", a, b, h, exact);
    }
}

static void test_hypot(void **state)
{
    (void)state;
    assert_int_equal(fix_hypot(3, 4), 5);
    assert_int_equal(fix_hypot(-3, -4), 5);
    assert_int_equal(fix_hypot(0, 0), 0);
    assert_int_equal(fix_hypot(INT32_MIN, 0), INT32_MAX); /* 2^31 saturates */
    assert_int_equal(fix_hypot(INT32_MAX, 0), INT32_MAX);
    assert_int_equal(fix_hypot(INT32_MIN, INT32_MIN), INT32_MAX);
    assert_int_equal(fix_hypot(1, 1), 1); /* 1.414 → 1 */
    assert_int_equal(fix_hypot(1, 2), 2); /* 2.236 → 2 */
    assert_int_equal(fix_hypot(2, 2), 3); /* 2.828 → 3 */
    for (size_t i = 0; i < N_EDGES; ++i) {
        for (size_t j = 0; j < N_EDGES; ++j) {
            check_hypot(EDGES[i], EDGES[j]);
        }
    }
    for (int32_t a = -300; a <= 300; ++a) {
        for (int32_t b = -300; b <= 300; b += 3) {
            check_hypot(a, b);
        }
    }
    for (int i = 0; i < 300000; ++i) {
        check_hypot((i & 1) ? rng_i32() : rng_i32_scaled(), (i & 2) ? rng_i32() : rng_i32_scaled());
    }
}

/* ---- sin, cos ---------------------------------------------------------------------------- */

typedef struct {
    double max_err;
    bang_t worst;
} err_track_t;

static void check_sincos(bang_t a, err_track_t *es, err_track_t *ec)
{
    q30_t s;
    q30_t c;
    fix_sincos(a, &s, &c);
    if (s != fix_sin(a) || c != fix_cos(a)) {
        fail_msg("fix_sincos(%u) differs from fix_sin/fix_cos", a);
    }
    /* oracle: exact angle a·2π/2^32, double sin/cos (error ~1e-16, negligible) */
    const double x = fixconv_rad(a);
    const double e_s = fabs(fixconv_from_q30(s) - sin(x));
    const double e_c = fabs(fixconv_from_q30(c) - cos(x));
    if (e_s > es->max_err) {
        es->max_err = e_s;
        es->worst = a;
    }
    if (e_c > ec->max_err) {
        ec->max_err = e_c;
        ec->worst = a;
    }
}

static void test_sin_cos(void **state)
{
    (void)state;
    err_track_t es = {0.0, 0U};
    err_track_t ec = {0.0, 0U};
    /* exact values at the axes */
    assert_int_equal(fix_sin(0U), 0);
    assert_int_equal(fix_cos(0U), FIX_Q30_ONE);
    assert_int_equal(fix_sin(FIX_BANG_QUARTER), FIX_Q30_ONE);
    assert_int_equal(fix_cos(FIX_BANG_QUARTER), 0);
    assert_int_equal(fix_sin(FIX_BANG_HALF), 0);
    assert_int_equal(fix_cos(FIX_BANG_HALF), -FIX_Q30_ONE);
    assert_int_equal(fix_sin(3U * FIX_BANG_QUARTER), -FIX_Q30_ONE);
    assert_int_equal(fix_cos(3U * FIX_BANG_QUARTER), 0);
    /* edges: every multiple of π/4, ±0..3 LSB */
    for (uint32_t k = 0; k < 8U; ++k) {
        for (int d = -3; d <= 3; ++d) {
            check_sincos((bang_t)(k * (1U << 29) + (uint32_t)d), &es, &ec);
        }
    }
    /* dense sweep: 2^21 evenly spaced angles with a moving sub-step offset, plus random */
    for (uint32_t i = 0; i < (1U << 21); ++i) {
        check_sincos((bang_t)((i << 11) + (i * 2654435761U >> 21)), &es, &ec);
    }
    for (int i = 0; i < 200000; ++i) {
        check_sincos((bang_t)rng64(), &es, &ec);
    }
    /* symmetries that hold exactly by construction */
    for (int i = 0; i < 100000; ++i) {
        const bang_t a = (bang_t)rng64();
        assert_int_equal(fix_sin(a + FIX_BANG_QUARTER), fix_cos(a));
        assert_int_equal(fix_sin(a + FIX_BANG_HALF), -fix_sin(a));
    }
    print_message("  sin: max error %.3g (%.2f LSB Q30) at %u; cos: %.3g (%.2f LSB) at %u\n",
                  es.max_err, es.max_err * 1073741824.0, es.worst, ec.max_err,
                  ec.max_err * 1073741824.0, ec.worst);
    assert_true(es.max_err <= SINCOS_CONTRACT);
    assert_true(ec.max_err <= SINCOS_CONTRACT);
    assert_true(es.max_err * 1073741824.0 <= SINCOS_MAX_LSB);
    assert_true(ec.max_err * 1073741824.0 <= SINCOS_MAX_LSB);
}

/* ---- atan2 ------------------------------------------------------------------------------- */

typedef struct {
    double max_err;
    int32_t y, x;
} atan_track_t;

static void check_atan2(int32_t y, int32_t x, atan_track_t *t)
{
    const bang_t a = fix_atan2(y, x);
    if (x == 0 && y == 0) {
        assert_int_equal(a, 0U);
        return;
    }
    const double err = fabs(fixconv_angle_err(fixconv_rad(a), atan2((double)y, (double)x)));
    if (err > t->max_err) {
        t->max_err = err;
        t->y = y;
        t->x = x;
    }
    if (err > ATAN2_MAX_RAD) {
        fail_msg("fix_atan2(%d, %d) = %u: error %.3g rad > %.1g", y, x, a, err, ATAN2_MAX_RAD);
    }
    const double mag = hypot((double)x, (double)y);
    if (mag >= 16.0 && err > ATAN2_CONTRACT) {
        fail_msg("fix_atan2(%d, %d): error %.3g rad > contract %.1g", y, x, err, ATAN2_CONTRACT);
    }
}

static void test_atan2_axes_quadrants(void **state)
{
    (void)state;
    atan_track_t t = {0.0, 0, 0};
    assert_int_equal(fix_atan2(0, 0), 0U);
    assert_int_equal(fix_atan2(0, 1), 0U);
    assert_int_equal(fix_atan2(0, INT32_MAX), 0U);
    assert_int_equal(fix_atan2(1, 0), FIX_BANG_QUARTER);
    assert_int_equal(fix_atan2(INT32_MAX, 0), FIX_BANG_QUARTER);
    assert_int_equal(fix_atan2(0, -1), FIX_BANG_HALF);
    assert_int_equal(fix_atan2(0, INT32_MIN), FIX_BANG_HALF);
    assert_int_equal(fix_atan2(-1, 0), 3U * FIX_BANG_QUARTER);
    assert_int_equal(fix_atan2(INT32_MIN, 0), 3U * FIX_BANG_QUARTER);
    /* the diagonals, one per quadrant */
    for (int q = 0; q < 4; ++q) {
        const int32_t sx = (q == 0 || q == 3) ? 1 : -1;
        const int32_t sy = (q < 2) ? 1 : -1;
        const bang_t expect = (bang_t)(1U << 29) + (bang_t)q * FIX_BANG_QUARTER;
        const int32_t mags[] = {1, 16, 1000, 1 << 24, INT32_MAX};
        for (size_t m = 0; m < sizeof mags / sizeof mags[0]; ++m) {
            const bang_t a = fix_atan2(sy * mags[m], sx * mags[m]);
            const int32_t d = fix_bang_diff(a, expect);
            if (d < -2 || d > 2) {
                fail_msg("fix_atan2 on diagonal %d of magnitude %d: off by %d LSB", q, mags[m], d);
            }
        }
        assert_true(fix_atan2(sy * INT32_MAX, sx * INT32_MAX) == fix_atan2(sy, sx));
    }
    for (size_t i = 0; i < N_EDGES; ++i) {
        for (size_t j = 0; j < N_EDGES; ++j) {
            check_atan2(EDGES[i], EDGES[j], &t);
        }
    }
    print_message("  atan2 edges: max error %.3g rad\n", t.max_err);
}

static void test_atan2_sweeps(void **state)
{
    (void)state;
    atan_track_t t = {0.0, 0, 0};
    /* every input with |x|, |y| ≤ 64, including those below 16 LSB */
    for (int32_t y = -64; y <= 64; ++y) {
        for (int32_t x = -64; x <= 64; ++x) {
            check_atan2(y, x, &t);
        }
    }
    /* dense angle sweeps at radii from 16 LSB to full scale */
    const double radii[] = {16.0,    17.5,       100.0,        12345.0,
                            65536.0, 16777216.0, 1073741824.0, 2147483000.0};
    for (size_t r = 0; r < sizeof radii / sizeof radii[0]; ++r) {
        const int n = 1 << 17;
        for (int k = 0; k < n; ++k) {
            const double phi = 2.0 * FIXCONV_PI * ((double)k + 0.37) / n;
            check_atan2((int32_t)lround(radii[r] * sin(phi)), (int32_t)lround(radii[r] * cos(phi)),
                        &t);
        }
    }
    /* random inputs of random magnitude */
    for (int i = 0; i < 400000; ++i) {
        check_atan2((i & 1) ? rng_i32() : rng_i32_scaled(), (i & 2) ? rng_i32() : rng_i32_scaled(),
                    &t);
    }
    print_message("  atan2: max error %.3g rad at (y=%d, x=%d)\n", t.max_err, t.y, t.x);
}

/* atan2 and sin/cos are inverse: atan2(sin a, cos a) = a within the sum of the bounds */
static void test_atan2_of_sincos(void **state)
{
    (void)state;
    for (int i = 0; i < 200000; ++i) {
        const bang_t a = (bang_t)rng64();
        q30_t s;
        q30_t c;
        fix_sincos(a, &s, &c);
        const int32_t d = fix_bang_diff(fix_atan2(s, c), a);
        /* 5e-8 rad + ~4 LSB of Q30 on a unit vector ≈ 4e-9 rad: ≤ 40 LSB of bang */
        if (d < -40 || d > 40) {
            fail_msg("atan2(sincos(%u)) off by %d LSB", a, d);
        }
    }
}

/* exp(−y) in fixed point against exp over 0 … 30 (the hump's decay) */
static void test_exp_neg(void **state)
{
    (void)state;
    double worst = 0;
    for (double y = 0; y <= 30.0; y += 0.000977) {
        const q16_t yq = fixconv_q16(y);
        const double got = (double)fix_exp_neg(yq) / 1073741824.0;
        worst = fmax(worst, fabs(got - exp(-fixconv_from_q16(yq))));
    }
    print_message("exp(-y) worst error %.3g\n", worst);
    assert_true(worst < 2e-6);
    assert_int_equal(fix_exp_neg(0), 1 << 30);
    assert_int_equal(fix_exp_neg(-5), 1 << 30);
    assert_int_equal(fix_exp_neg(INT32_MAX), 0);
    /* monotone non-increasing */
    q30_t prev = fix_exp_neg(0);
    for (q16_t y = 1; y < 24 * 65536; y += 97) {
        const q30_t e = fix_exp_neg(y);
        assert_true(e <= prev);
        prev = e;
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sat32_edges),  cmocka_unit_test(test_add_sub_sat),
        cmocka_unit_test(test_neg_abs_sat),  cmocka_unit_test(test_rshift_round64),
        cmocka_unit_test(test_mul),          cmocka_unit_test(test_div),
        cmocka_unit_test(test_shift_sat),    cmocka_unit_test(test_ratio_macros),
        cmocka_unit_test(test_bang_diff),    cmocka_unit_test(test_rad_conversions),
        cmocka_unit_test(test_isqrt64),      cmocka_unit_test(test_hypot),
        cmocka_unit_test(test_sin_cos),      cmocka_unit_test(test_atan2_axes_quadrants),
        cmocka_unit_test(test_atan2_sweeps), cmocka_unit_test(test_atan2_of_sincos),
        cmocka_unit_test(test_exp_neg),
    };
    return cmocka_run_group_tests_name("fix", tests, NULL, NULL);
}
