/* test_fric.c — friction compensation: Coulomb + viscous, linear ramp near zero velocity. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "fixconv.h"
#include "fric.h"

static double model(double fc, double fv, double eps, double qd)
{
    const double r = fmax(-1.0, fmin(1.0, qd / eps));
    return fc * r + fv * qd;
}

static void shape(void **state)
{
    (void)state;
    fric_config_t c;
    fric_config_init(&c, fixconv_q16(2.0), fixconv_q16(4.0), fixconv_q16(0.02));
    double worst = 0;
    for (double qd = -3.0; qd <= 3.0; qd += 0.000731) {
        const double got = fixconv_from_q16(fric_torque(&c, fixconv_q24(qd)));
        /* eps as stored (0.02 in Q16 is 0.0200043) */
        worst = fmax(worst, fabs(got - model(2.0, 4.0, fixconv_from_q16(fixconv_q16(0.02)), qd)));
    }
    print_message("friction worst error %.3g N.m\n", worst);
    assert_true(worst < 3e-5);
    /* odd, zero at rest, continuous through zero (no sign-function jump) */
    assert_int_equal(fric_torque(&c, 0), 0);
    assert_int_equal(fric_torque(&c, fixconv_q24(0.01)), -fric_torque(&c, fixconv_q24(-0.01)));
    const double step = fixconv_from_q16(fric_torque(&c, 1)) - fixconv_from_q16(fric_torque(&c, -1));
    assert_true(fabs(step) < 1e-4);
    assert_true(fabs(fixconv_from_q16(fric_torque(&c, fixconv_q24(0.01))) - (1.0 + 0.04)) < 1e-3);
    /* huge velocities saturate instead of overflowing */
    assert_true(fric_torque(&c, INT32_MAX) > 0);
    assert_true(fric_torque(&c, INT32_MIN) < 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shape),
    };
    return cmocka_run_group_tests_name("fric", tests, NULL, NULL);
}
