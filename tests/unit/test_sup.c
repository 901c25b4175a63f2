/* test_sup.c — supervisor primitives: every check trips, latches the first reason, and only a
 * reset clears it. (That each limit gives zero torque in the same tick is tested through
 * ctl_step in test_ctl.c.) */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <math.h>
#include <stdint.h>
#include <cmocka.h>

#include "fixconv.h"
#include "sup.h"

static sup_config_t cfg(void)
{
    sup_config_t c = {.f_max = fixconv_q16(60),
                      .tau_max = {fixconv_q16(80), fixconv_q16(36)},
                      .qd_max = fixconv_q24(3),
                      .q_min = {(int32_t)fixconv_bang(-2.9), (int32_t)fixconv_bang(0.17)},
                      .q_max = {(int32_t)fixconv_bang(2.9), (int32_t)fixconv_bang(2.88)},
                      .stale_ticks = 3U,
                      .wd_ticks = 2U,
                      .drive_off_ticks = 2U,
                      .enc_jump = (uint32_t)fixconv_bang(0.012),
                      .rate_max = fixconv_q16(1.5),
                      .fs_sat = 32440U,
                      .rate_shift = 3U,
                      .rate_settle = 300U,
                      .horizon = 20U,
                      .lost_dist = fixconv_q24(0.005),
                      .ret_f_max = fixconv_q16(5)};
    return c;
}

static void limits(void **state)
{
    (void)state;
    const sup_config_t c = cfg();
    sup_state_t st;
    const bang_t qok[2] = {fixconv_bang(0.2), fixconv_bang(1.5)};
    const int32_t qd0[2] = {0, 0};
    sup_reset(&st);
    sup_check_limits(&c, &st, 1, fixconv_q16(59.9), qok, qd0);
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    sup_check_limits(&c, &st, 2, fixconv_q16(60.1), qok, qd0);
    assert_int_equal(st.fault, SUP_FAULT_FORCE);
    assert_int_equal(st.value, fixconv_q16(60.1));
    assert_int_equal(st.tick_fault, 2);
    /* latched: a later, different violation does not overwrite the reason */
    const int32_t qdbad[2] = {0, fixconv_q24(-3.5)};
    sup_check_limits(&c, &st, 3, 0, qok, qdbad);
    assert_int_equal(st.fault, SUP_FAULT_FORCE);
    sup_clear_fault(&st);
    sup_check_limits(&c, &st, 4, 0, qok, qdbad);
    assert_int_equal(st.fault, SUP_FAULT_VELOCITY);
    assert_int_equal(st.joint, 1);
    sup_clear_fault(&st);
    const bang_t qbad[2] = {fixconv_bang(0.2), fixconv_bang(0.1)}; /* q2 below 0.17 rad */
    sup_check_limits(&c, &st, 5, 0, qbad, qd0);
    assert_int_equal(st.fault, SUP_FAULT_WORKSPACE);
    assert_int_equal(st.joint, 1);
    sup_clear_fault(&st);
    const bang_t qneg[2] = {fixconv_bang(-3.0), fixconv_bang(1.0)};
    sup_check_limits(&c, &st, 6, 0, qneg, qd0);
    assert_int_equal(st.fault, SUP_FAULT_WORKSPACE);
    assert_int_equal(st.joint, 0);
    sup_clear_fault(&st);
    const q16_t tau[2] = {fixconv_q16(10), fixconv_q16(-36.01)};
    sup_check_torque(&c, &st, 7, tau);
    assert_int_equal(st.fault, SUP_FAULT_TORQUE);
    assert_int_equal(st.joint, 1);
    assert_int_equal(st.value, tau[1]);
}

static void inputs(void **state)
{
    (void)state;
    const sup_config_t c = cfg();
    sup_state_t st;
    sup_reset(&st);
    /* increments of 1 and 2 are fine, across the 2^32 wrap too */
    sup_check_inputs(&c, &st, UINT32_MAX - 1U, 7U);
    sup_check_inputs(&c, &st, UINT32_MAX, 7U);
    sup_check_inputs(&c, &st, 1U, 7U);
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    sup_check_inputs(&c, &st, 4U, 7U); /* jump of 3 */
    assert_int_equal(st.fault, SUP_FAULT_WATCHDOG);
    assert_int_equal(st.value, 3);
    sup_reset(&st);
    sup_check_inputs(&c, &st, 10U, 7U);
    sup_check_inputs(&c, &st, 10U, 7U); /* did not advance */
    assert_int_equal(st.fault, SUP_FAULT_WATCHDOG);
    assert_int_equal(st.value, 0);
    sup_reset(&st);
    sup_check_inputs(&c, &st, 10U, 7U);
    sup_check_inputs(&c, &st, 5U, 7U); /* backwards */
    assert_int_equal(st.fault, SUP_FAULT_WATCHDOG);
    assert_int_equal(st.value, -5);
    /* stale: 3 missing samples are tolerated, the 4th trips */
    sup_reset(&st);
    uint32_t t = 100U;
    sup_check_inputs(&c, &st, t++, 7U);
    for (int k = 0; k < 3; k++) {
        sup_check_inputs(&c, &st, t++, 7U & ~2U);
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    sup_check_inputs(&c, &st, t++, 7U & ~2U);
    assert_int_equal(st.fault, SUP_FAULT_STALE_ENC);
    assert_int_equal(st.joint, 1);
    assert_int_equal(st.value, 4);
    sup_reset(&st);
    for (int k = 0; k < 5; k++) {
        sup_check_inputs(&c, &st, t++, 3U);
    }
    assert_int_equal(st.fault, SUP_FAULT_STALE_FORCE);
    /* sup_trip latches only the first */
    sup_reset(&st);
    assert_true(sup_trip(&st, SUP_FAULT_DRIVE, 1, 0, 9));
    assert_false(sup_trip(&st, SUP_FAULT_FORCE, 0, 0, 10));
    assert_int_equal(st.fault, SUP_FAULT_DRIVE);
}

/* A drive commanded on (last tick) that reports off: drive_off_ticks (2) samples tolerated, the
 * third trips with the count; a missing sample holds the count, an "on" or no command clears it. */
static void drive_on(void **state)
{
    (void)state;
    const sup_config_t c = cfg();
    sup_state_t st;
    sup_reset(&st);
    sup_check_drive_on(&c, &st, 1, 0x3, 0x1, 0x7); /* drive 2 off: 1 */
    sup_check_drive_on(&c, &st, 2, 0x3, 0x1, 0x5); /* its sample missing: holds */
    sup_check_drive_on(&c, &st, 3, 0x3, 0x1, 0x7); /* 2 */
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    assert_int_equal(st.drive_off[1], 2);
    sup_check_drive_on(&c, &st, 4, 0x3, 0x1, 0x7); /* 3 > 2: trips */
    assert_int_equal(st.fault, SUP_FAULT_DRIVE_OFF);
    assert_int_equal(st.joint, 1);
    assert_int_equal(st.value, 3);
    assert_int_equal(st.tick_fault, 4);
    sup_reset(&st);
    assert_int_equal(st.drive_off[1], 0);
    for (uint32_t k = 0; k < 10; k++) {
        sup_check_drive_on(&c, &st, k, 0x0, 0x0, 0x7); /* not commanded: never counts */
        sup_check_drive_on(&c, &st, k, 0x3, (k % 2U) ? 0x3 : 0x0, 0x7); /* on every other tick */
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    sup_check_drive_on(&c, &st, 20, 0x3, 0x0, 0x7);
    sup_check_drive_on(&c, &st, 21, 0x3, 0x0, 0x7);
    sup_check_drive_on(&c, &st, 22, 0x2, 0x0, 0x7); /* drive 1 no longer commanded: cleared */
    assert_int_equal(st.drive_off[0], 0);
    assert_int_equal(st.drive_off[1], 3);
    assert_int_equal(st.fault, SUP_FAULT_DRIVE_OFF);
    assert_int_equal(st.joint, 1);
}

/* a tracking-like force: 20 N with a 3 N, 2 Hz ripple and the sensor noise's 0.05 N steps */
static q16_t contour_force(unsigned k)
{
    const double t = k * 1e-3;
    return fixconv_q16(20.0 + 3.0 * sin(2 * 3.14159265358979 * 2.0 * t) +
                       ((k % 7U) < 3U ? 0.05 : -0.05));
}

static void force_sensor(void **state)
{
    (void)state;
    const sup_config_t c = cfg();
    sup_state_t st;
    sup_reset(&st);
    /* a normal signal up to 64 N (below 99 % of the range) never trips */
    for (int r = -32439; r <= 32439; r += 97) {
        const int16_t raw[2] = {(int16_t)r, (int16_t)-r};
        sup_check_force_sensor(&c, &st, 1, raw, true);
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    const int16_t sat[2] = {100, INT16_MIN};
    sup_check_force_sensor(&c, &st, 2, sat, false); /* not fresh: not looked at */
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    sup_check_force_sensor(&c, &st, 3, sat, true);
    assert_int_equal(st.fault, SUP_FAULT_FORCE_SAT);
    assert_int_equal(st.joint, 1);
    assert_int_equal(st.value, INT16_MIN);
    assert_int_equal(st.tick_fault, 3);
    sup_clear_fault(&st);
    const int16_t pos[2] = {32440, 0};
    sup_check_force_sensor(&c, &st, 4, pos, true);
    assert_int_equal(st.fault, SUP_FAULT_FORCE_SAT);
    assert_int_equal(st.joint, 0);
}

static void enc_jump(void **state)
{
    (void)state;
    const sup_config_t c = cfg();
    sup_state_t st;
    sup_reset(&st);
    /* both joints at the velocity limit (3 rad/s: 0.003 rad a tick) across the ±π wrap */
    bang_t q[2] = {fixconv_bang(3.1), fixconv_bang(-0.5)};
    for (unsigned k = 0; k < 3000U; k++) {
        sup_check_enc_jump(&c, &st, k, q, 0x03U);
        q[0] += fixconv_bang(0.003);
        q[1] -= fixconv_bang(0.003);
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    /* a missed sample is no jump: the next fresh one is compared with the last fresh one */
    q[1] -= fixconv_bang(0.5);
    sup_check_enc_jump(&c, &st, 3000, q, 0x01U);
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    sup_check_enc_jump(&c, &st, 3001, q, 0x03U);
    assert_int_equal(st.fault, SUP_FAULT_ENC_JUMP);
    assert_int_equal(st.joint, 1);
    assert_true(st.value < -(int32_t)c.enc_jump);
    /* the first sample after a reset only initialises */
    sup_reset(&st);
    sup_check_enc_jump(&c, &st, 1, q, 0x03U);
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    q[0] += fixconv_bang(0.0125);
    sup_check_enc_jump(&c, &st, 2, q, 0x03U);
    assert_int_equal(st.fault, SUP_FAULT_ENC_JUMP);
    assert_int_equal(st.joint, 0);
}

static void collision(void **state)
{
    (void)state;
    const sup_config_t c = cfg();
    sup_state_t st;
    sup_reset(&st);
    /* the guarded move's contact step (not watched), then 10 s of contour force */
    sup_check_force_rate(&c, &st, 0, 0, false);
    sup_check_force_rate(&c, &st, 1, fixconv_q16(25), false);
    for (unsigned k = 0; k < 10000U; k++) {
        sup_check_force_rate(&c, &st, 2 + k, contour_force(k), true);
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    /* a step within the settle window does not trip */
    sup_reset(&st);
    sup_check_force_rate(&c, &st, 0, 0, true);
    sup_check_force_rate(&c, &st, 1, fixconv_q16(30), true);
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    /* armed: a ramp of 5 N a tick from 20 N trips COLLISION within a few ticks, before 60 N */
    sup_reset(&st);
    unsigned k = 0;
    for (; k < 400U; k++) {
        sup_check_force_rate(&c, &st, k, fixconv_q16(20), true);
    }
    q16_t f = fixconv_q16(20);
    while (st.fault == SUP_FAULT_NONE && k < 420U) {
        f += fixconv_q16(5);
        sup_check_force_rate(&c, &st, k++, f, true);
    }
    assert_int_equal(st.fault, SUP_FAULT_COLLISION);
    assert_true(st.tick_fault <= 402U); /* 5 N (1 − (7/8)^n) > 1.5 N from n = 3 */
    assert_true(st.value > c.rate_max);
    /* leaving the watched phases clears the filter */
    sup_check_force_rate(&c, &st, k, f, false);
    assert_int_equal(st.rate, 0);
}

static void prediction(void **state)
{
    (void)state;
    sup_config_t c = cfg();
    sup_state_t st;
    sup_reset(&st);
    /* a slow rise (1 N/s under rate_max: 1 mN a tick) up to 59.9 N: the prediction trips first,
     * when |F| + rate · 20 ticks passes 60 N, i.e. before |F| does */
    unsigned k = 0;
    for (; k < 400U; k++) {
        sup_check_force_rate(&c, &st, k, fixconv_q16(40), true);
    }
    q16_t f = fixconv_q16(40);
    while (st.fault == SUP_FAULT_NONE && f < fixconv_q16(60)) {
        f += fixconv_q16(1.2); /* 1200 N/s: under the 1500 N/s collision rate */
        sup_check_force_rate(&c, &st, k++, f, true);
    }
    assert_int_equal(st.fault, SUP_FAULT_FORCE_PRED);
    assert_true(f < fixconv_q16(60));
    assert_true(st.value > c.f_max);
    /* the contour force never predicts 60 N; a falling force predicts nothing */
    sup_reset(&st);
    for (k = 0; k < 10000U; k++) {
        sup_check_force_rate(&c, &st, k, contour_force(k), true);
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    sup_reset(&st);
    f = fixconv_q16(59);
    for (k = 0; k < 400U; k++) {
        sup_check_force_rate(&c, &st, k, f, true);
    }
    for (unsigned i = 0; i < 500U; i++) {
        f -= fixconv_q16(0.1);
        sup_check_force_rate(&c, &st, k++, f, true);
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    /* horizon 0: no prediction */
    c.horizon = 0U;
    c.rate_max = INT32_MAX;
    sup_reset(&st);
    f = 0;
    for (k = 0; k < 400U; k++) {
        f += fixconv_q16(0.14);
        sup_check_force_rate(&c, &st, k, f, true);
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
}

static void contact_lost(void **state)
{
    (void)state;
    const sup_config_t c = cfg();
    sup_state_t st;
    sup_reset(&st);
    const q24_t step = fixconv_q24(20e-6); /* 20 mm/s a tick */
    /* contact lost for 200 ticks (4 mm), regained, again: below 5 mm, no trip; not tracking
     * (the re-approach) does not count */
    for (unsigned r = 0; r < 5U; r++) {
        for (unsigned k = 0; k < 200U; k++) {
            sup_check_contact(&c, &st, k, true, false, step);
        }
        sup_check_contact(&c, &st, 200, true, true, step);
        for (unsigned k = 0; k < 1000U; k++) {
            sup_check_contact(&c, &st, k, false, false, step);
        }
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    unsigned k = 0;
    while (st.fault == SUP_FAULT_NONE && k < 1000U) {
        sup_check_contact(&c, &st, k++, true, false, step);
    }
    assert_int_equal(st.fault, SUP_FAULT_CONTACT_LOST);
    /* 20 µm is 336 LSB of Q7.24 (20.03 µm): 250 · 336 LSB > 5 mm */
    assert_int_equal(k, 250U);
    assert_true(st.value > c.lost_dist);
}

static void return_force(void **state)
{
    (void)state;
    const sup_config_t c = cfg();
    sup_state_t st;
    sup_reset(&st);
    /* tracking at 20 N and the sensor's noise in the return: nothing */
    for (unsigned k = 0; k < 1000U; k++) {
        sup_check_return_force(&c, &st, k, false, contour_force(k));
        sup_check_return_force(&c, &st, k, true, (k % 2U) ? fixconv_q16(0.3) : fixconv_q16(-0.3));
    }
    assert_int_equal(st.fault, SUP_FAULT_NONE);
    sup_check_return_force(&c, &st, 1000, true, fixconv_q16(5.01));
    assert_int_equal(st.fault, SUP_FAULT_RETURN_FORCE);
    assert_int_equal(st.value, fixconv_q16(5.01));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(limits),       cmocka_unit_test(inputs),
        cmocka_unit_test(drive_on),     cmocka_unit_test(force_sensor),
        cmocka_unit_test(enc_jump),     cmocka_unit_test(collision),
        cmocka_unit_test(prediction),   cmocka_unit_test(contact_lost),
        cmocka_unit_test(return_force),
    };
    return cmocka_run_group_tests_name("sup", tests, NULL, NULL);
}
