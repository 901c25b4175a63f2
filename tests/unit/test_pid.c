/* test_pid.c — PID/PI: terms, anti-windup under a saturated output, preset (bumpless). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "fixconv.h"
#include "pid.h"

static pid_config_t cfg_f(double umax)
{
    pid_config_t c = {4294967U, 1000U, 16U, fixconv_q16(umax), 1 << 22};
    return c;
}

/* P and I terms against the textbook values: I after 1000 ticks of e = 2 N at ki = 15/s is
 * 30 N (within 1e-4 N: the Q32 integrator does not random-walk). */
static void terms(void **state)
{
    (void)state;
    const pid_config_t c = cfg_f(100);
    pid_state_t st;
    pid_reset(&st);
    q16_t u = 0;
    for (int n = 0; n < 1000; n++) {
        u = pid_step(&c, &st, fixconv_q16(0.3), fixconv_q16(15), 0, fixconv_q16(2.0), 0);
    }
    assert_true(fabs(fixconv_from_q16(st.p) - 0.6) < 2e-5);
    assert_true(fabs(fixconv_from_q16(st.i) - 30.0) < 1e-4);
    assert_true(fabs(fixconv_from_q16(u) - 30.6) < 1e-4);
    assert_false(st.sat);
    /* derivative on the measurement: meas rising 1 mm/s per tick at kd = 2 → D = −2 N */
    pid_config_t cv = {4294967U, 1000U, 24U, fixconv_q16(100), 1 << 30};
    pid_state_t sv;
    pid_reset(&sv);
    for (int n = 0; n < 5; n++) {
        (void)pid_step(&cv, &sv, 0, 0, fixconv_q16(2.0), 0, fixconv_q24(0.001 * n));
    }
    assert_true(fabs(fixconv_from_q16(sv.d) + 2.0) < 1e-3);
}

/* Anti-windup: a large error for 5 s with the output clamped at 10 N. Without anti-windup the
 * integrator would hold 15·20·5 = 1500 N; with it, I stops at the headroom u_max − P, and the
 * output leaves saturation in the very tick the error reverses. */
static void anti_windup(void **state)
{
    (void)state;
    const pid_config_t c = cfg_f(10);
    pid_state_t st;
    pid_reset(&st);
    const int32_t kp = fixconv_q16(0.3), ki = fixconv_q16(15);
    int frozen = 0;
    for (int n = 0; n < 5000; n++) {
        const q16_t u = pid_step(&c, &st, kp, ki, 0, fixconv_q16(20.0), 0);
        assert_true(u <= c.u_max);
        frozen += st.frozen;
    }
    assert_true(st.sat);
    assert_true(frozen > 4000);
    assert_true(st.i <= c.u_max);
    /* I stops exactly at the headroom u_max − P = 10 − 0.3·20 = 4 N */
    assert_true(fabs(fixconv_from_q16(st.i) - 4.0) < 1e-4);
    /* error reverses: the output drops below the limit at once (P jumps), no wind-down delay */
    const q16_t u = pid_step(&c, &st, kp, ki, 0, fixconv_q16(-1.0), 0);
    assert_false(st.sat);
    assert_true(fixconv_from_q16(u) < 4.0);
    /* and the negative side */
    for (int n = 0; n < 5000; n++) {
        (void)pid_step(&c, &st, kp, ki, 0, fixconv_q16(-30.0), 0);
    }
    assert_true(st.u == -c.u_max && st.i >= -c.u_max);
    /* huge inputs saturate instead of overflowing */
    const q16_t u2 = pid_step(&c, &st, INT32_MAX, INT32_MAX, 0, INT32_MAX, 0);
    assert_true(u2 == c.u_max);
}

/* pid_preset: the next output equals the target (bumpless transfer), clamped to ±u_max. */
static void preset(void **state)
{
    (void)state;
    const pid_config_t c = cfg_f(40);
    pid_state_t st;
    pid_reset(&st);
    const int32_t kp = fixconv_q16(0.5);
    const q16_t e = fixconv_q16(1.0);
    pid_preset(&c, &st, fixconv_q16(12.0), fix_mul(kp, e, 16U), 0);
    const q16_t u = pid_step(&c, &st, kp, 0, 0, e, 0);
    assert_int_equal(u, fixconv_q16(12.0));
    pid_preset(&c, &st, fixconv_q16(500.0), 0, 0);
    assert_int_equal(st.i, c.u_max);
}

/* The 96-bit multiply of the integrator increment against exact long double products. */
static void mul_q32(void **state)
{
    (void)state;
    const int64_t a[] = {1, -1, 123456789012345LL, -987654321098765LL, INT64_MAX / 3, (int64_t)1 << 61};
    const uint32_t b[] = {1U, 4294967U, 0xFFFFFFFFU};
    for (size_t i = 0; i < sizeof a / sizeof a[0]; i++) {
        for (size_t j = 0; j < 3; j++) {
            for (unsigned s = 32; s <= 48; s += 8) {
                const long double exact = (long double)a[i] * b[j] / powl(2.0L, s);
                const long double got = (long double)pid_mul_q32(a[i], b[j], s);
                assert_true(fabsl(got - exact) <= 0.5L + 1e-6L * fabsl(exact) * 0);
            }
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(terms),
        cmocka_unit_test(anti_windup),
        cmocka_unit_test(preset),
        cmocka_unit_test(mul_q32),
    };
    return cmocka_run_group_tests_name("pid", tests, NULL, NULL);
}
