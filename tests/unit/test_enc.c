/* test_enc.c — encoder decoding: counts → joint angle, counter wrap, direction. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "enc.h"
#include "fixconv.h"

/* 800 000 counts per joint turn: angle = zero + counts · 2π/800000 within 1.5e-8 rad (a count
 * is 7.9e-6 rad). */
static void scale_and_zero(void **state)
{
    (void)state;
    enc_config_t c;
    assert_true(enc_config_init(&c, 2000, 4, 100, 32, 1, fixconv_bang(0.5)));
    assert_int_equal(c.counts_per_rev, 800000);
    enc_state_t st;
    enc_reset(&st);
    bang_t q;
    const uint32_t raws[] = {0U, 200000U, 123457U, 799999U, 800000U, 4000000U};
    for (size_t k = 0; k < sizeof raws / sizeof raws[0]; k++) {
        enc_reset(&st);
        assert_int_equal(enc_step(&c, &st, raws[k], &q), 0);
        const double expect = 0.5 + 2 * FIXCONV_PI * fmod((double)raws[k], 800000.0) / 800000.0;
        assert_true(fabs(fixconv_angle_err(fixconv_rad(q), expect)) < 1.5e-8); /* bang-per-count rounding: ≤ 7 bang */
    }
    /* negative counts (two's complement of the 32-bit counter) */
    enc_reset(&st);
    (void)enc_step(&c, &st, (uint32_t)-200000, &q);
    assert_true(fabs(fixconv_angle_err(fixconv_rad(q), 0.5 - FIXCONV_PI / 2)) < 1.5e-8); /* bang-per-count rounding: ≤ 7 bang */
}

/* A 16-bit counter wraps every 65 536 counts: moving 1000 counts per sample for 10 000 samples
 * (10 M counts, 152 wraps) accumulates exactly. Direction −1 mirrors it. */
static void wrap(void **state)
{
    (void)state;
    for (int dir = -1; dir <= 1; dir += 2) {
        enc_config_t c;
        assert_true(enc_config_init(&c, 2000, 4, 100, 16, dir, 0));
        enc_state_t st;
        enc_reset(&st);
        bang_t q;
        uint32_t raw = 65000U; /* near the wrap; starts at −536 counts as a signed 16-bit value */
        (void)enc_step(&c, &st, raw, &q);
        int64_t total = -536;
        for (int n = 0; n < 10000; n++) {
            raw = (raw + 1000U) & 0xFFFFU;
            const int32_t d = enc_step(&c, &st, raw | 0xABCD0000U, &q); /* high bits ignored */
            assert_int_equal(d, 1000 * dir);
            total += 1000;
        }
        const double expect = dir * 2 * FIXCONV_PI * (double)total / 800000.0;
        assert_true(fabs(fixconv_angle_err(fixconv_rad(q), expect)) < 1.5e-8); /* bang-per-count rounding: ≤ 7 bang */
        /* backwards across the wrap */
        const int32_t d = enc_step(&c, &st, (raw - 3000U) & 0xFFFFU, &q);
        assert_int_equal(d, -3000 * dir);
    }
    enc_config_t c;
    assert_false(enc_config_init(&c, 2000, 4, 100, 32, 0, 0));
    assert_false(enc_config_init(&c, 200000, 4, 1000, 32, 1, 0)); /* 8e8 > 2^29 */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(scale_and_zero),
        cmocka_unit_test(wrap),
    };
    return cmocka_run_group_tests_name("enc", tests, NULL, NULL);
}
