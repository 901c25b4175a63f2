/* test_tframe.c — task frame: gating on |F|, hysteresis, hold on contact loss, rate limit. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "fixconv.h"
#include "tframe.h"

static tframe_config_t cfg(void)
{
    /* on 3 N, off 1.5 N, 10 rad/s at 1 kHz = 0.01 rad per tick */
    tframe_config_t c = {fixconv_q16(3.0), fixconv_q16(1.5), (int32_t)fixconv_bang(0.01)};
    return c;
}

static void step_polar(const tframe_config_t *c, tframe_state_t *st, double mag, double ang)
{
    (void)tframe_step(c, st, fixconv_q16(mag * cos(ang)), fixconv_q16(mag * sin(ang)));
}

/* Below f_on nothing is updated; above it θ = atan2(fy, fx) (within 1e-6 rad). */
static void gating(void **state)
{
    (void)state;
    const tframe_config_t c = cfg();
    tframe_state_t st;
    tframe_reset(&st, fixconv_bang(0.5));
    step_polar(&c, &st, 2.9, 0.52);
    assert_false(st.contact);
    assert_int_equal(st.theta, fixconv_bang(0.5));
    step_polar(&c, &st, 3.1, 0.505);
    assert_true(st.contact);
    assert_true(fabs(fixconv_angle_err(fixconv_rad(st.theta), 0.505)) < 1e-6);
    /* the sign convention: a force pointing in −x gives θ = π */
    tframe_reset(&st, fixconv_bang(0.1));
    tframe_config_t fast = c;
    fast.rate_max_bang = INT32_MAX;
    (void)tframe_step(&fast, &st, fixconv_q16(-20), 0);
    assert_int_equal(st.theta, FIX_BANG_HALF);
}

/* Hysteresis: between f_off and f_on the state is kept in both directions. */
static void hysteresis(void **state)
{
    (void)state;
    const tframe_config_t c = cfg();
    tframe_state_t st;
    tframe_reset(&st, 0);
    step_polar(&c, &st, 2.0, 0);
    assert_false(st.contact); /* 2 N rising: not yet */
    step_polar(&c, &st, 3.5, 0);
    assert_true(st.contact);
    step_polar(&c, &st, 2.0, 0.005);
    assert_true(st.contact); /* 2 N falling: still in contact, θ still updated */
    assert_true(fabs(fixconv_rad(st.theta) - 0.005) < 1e-5); /* fy = 0.01 N in Q16 */
    step_polar(&c, &st, 1.4, 0.009);
    assert_false(st.contact);
}

/* Hold: after contact loss θ keeps its last value whatever the (noise) force direction. */
static void hold(void **state)
{
    (void)state;
    const tframe_config_t c = cfg();
    tframe_state_t st;
    tframe_reset(&st, 0);
    for (int n = 0; n < 100; n++) {
        step_polar(&c, &st, 20, 0.3);
    }
    const bang_t held = st.theta;
    for (int n = 0; n < 100; n++) {
        step_polar(&c, &st, 1.0, 0.37 * n); /* below f_off, random directions */
        assert_int_equal(st.theta, held);
        assert_false(st.contact);
    }
}

/* Rate limit: a 90° corner is followed at 0.01 rad per tick, then exactly; across ±π the
 * shortest way is taken. */
static void rate_limit(void **state)
{
    (void)state;
    const tframe_config_t c = cfg();
    tframe_state_t st;
    tframe_reset(&st, 0);
    step_polar(&c, &st, 20, 0);
    int ticks = 0;
    while (fabs(fixconv_angle_err(fixconv_rad(st.theta), FIXCONV_PI / 2)) > 1e-9 && ticks < 1000) {
        const double before = fixconv_rad(st.theta);
        step_polar(&c, &st, 20, FIXCONV_PI / 2);
        assert_true(fixconv_angle_err(fixconv_rad(st.theta), before) <= 0.01 + 1e-9);
        ticks++;
    }
    assert_int_equal(ticks, 158); /* ceil((π/2) / 0.01) */
    assert_false(st.rate_limited);
    tframe_reset(&st, fixconv_bang(3.1));
    step_polar(&c, &st, 20, -3.1); /* 0.083 rad away through π, not 6.2 rad the other way */
    assert_true(st.rate_limited);
    assert_true(fabs(fixconv_angle_err(fixconv_rad(st.theta), 3.11)) < 1e-6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(gating),
        cmocka_unit_test(hysteresis),
        cmocka_unit_test(hold),
        cmocka_unit_test(rate_limit),
    };
    return cmocka_run_group_tests_name("tframe", tests, NULL, NULL);
}
