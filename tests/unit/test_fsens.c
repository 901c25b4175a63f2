/* test_fsens.c — force sensor scaling, sign convention and tare. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "fixconv.h"
#include "fsens.h"

/* One count is 65/32768 N (the DBC and the plant use the same scale); fs_sign −1 turns the
 * force ON the probe (what the sensor reports) into the force the probe exerts. */
static void scale_and_sign(void **state)
{
    (void)state;
    fsens_config_t c;
    assert_true(fsens_config_init(&c, fixconv_q16(65), -1, 256));
    const int16_t raws[] = {0, 1, -1, 10082, -10082, 32767, -32768};
    for (size_t k = 0; k < sizeof raws / sizeof raws[0]; k++) {
        const double expect = -raws[k] * 65.0 / 32768.0;
        assert_true(fabs(fixconv_from_q16(fsens_scale(&c, raws[k])) - expect) <= 0.5 / 65536 + 1e-12);
    }
    /* pushing the probe in +x against a wall: the sensor reads fx < 0, the controller +x */
    assert_true(fsens_scale(&c, -10082) > 0);
    assert_true(fsens_config_init(&c, fixconv_q16(65), 1, 256));
    assert_true(fsens_scale(&c, -10082) < 0);
    assert_false(fsens_config_init(&c, 0, 1, 256));
    assert_false(fsens_config_init(&c, fixconv_q16(65), 0, 256));
    assert_false(fsens_config_init(&c, fixconv_q16(65), 1, 0));
    assert_false(fsens_config_init(&c, fixconv_q16(65), 1, 5000));
}

/* Tare: the mean of the next N fresh samples becomes the bias; stale samples do not count;
 * afterwards the output is the force minus the bias. */
static void tare(void **state)
{
    (void)state;
    fsens_config_t c;
    assert_true(fsens_config_init(&c, fixconv_q16(65), -1, 4));
    fsens_state_t st;
    fsens_reset(&st);
    q16_t f[2];
    const int16_t raw_a[2] = {400, -250};
    const int16_t raw_b[2] = {404, -246};
    fsens_tare_start(&st);
    assert_false(fsens_step(&c, &st, raw_a, true, f));
    assert_false(fsens_step(&c, &st, raw_b, false, f)); /* not fresh: not counted */
    assert_false(fsens_step(&c, &st, raw_b, true, f));
    assert_false(fsens_step(&c, &st, raw_a, true, f));
    assert_true(fsens_step(&c, &st, raw_b, true, f));
    assert_false(st.taring);
    const double bias_x = -402 * 65.0 / 32768.0, bias_y = 248 * 65.0 / 32768.0;
    assert_true(fabs(fixconv_from_q16(st.bias[0]) - bias_x) < 2e-5);
    assert_true(fabs(fixconv_from_q16(st.bias[1]) - bias_y) < 2e-5);
    /* in the completing tick the bias is already applied: (404 − 402) counts */
    assert_true(fabs(fixconv_from_q16(f[0]) - (-2 * 65.0 / 32768.0)) < 2e-5);
    const int16_t raw_c[2] = {402 - 10082, -248};
    assert_false(fsens_step(&c, &st, raw_c, true, f));
    assert_true(fabs(fixconv_from_q16(f[0]) - 10082 * 65.0 / 32768.0) < 2e-5);
    assert_true(fabs(fixconv_from_q16(f[1])) < 2e-5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(scale_and_sign),
        cmocka_unit_test(tare),
    };
    return cmocka_run_group_tests_name("fsens", tests, NULL, NULL);
}
