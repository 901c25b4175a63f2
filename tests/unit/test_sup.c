/* test_sup.c — supervisor primitives: every check trips, latches the first reason, and only a
 * reset clears it. (That each limit gives zero torque in the same tick is tested through
 * ctl_step in test_ctl.c.) */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "fixconv.h"
#include "sup.h"

static sup_config_t cfg(void)
{
    sup_config_t c = {fixconv_q16(60), {fixconv_q16(80), fixconv_q16(36)}, fixconv_q24(3),
                      {(int32_t)fixconv_bang(-2.9), (int32_t)fixconv_bang(0.17)},
                      {(int32_t)fixconv_bang(2.9), (int32_t)fixconv_bang(2.88)}, 3U, 2U, 2U};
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(limits),
        cmocka_unit_test(inputs),
        cmocka_unit_test(drive_on),
    };
    return cmocka_run_group_tests_name("sup", tests, NULL, NULL);
}
