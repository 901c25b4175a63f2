/* test_jdamp.c — joint damping about the commanded joint velocity (jdamp.h): the law against a
 * double model, the output clamp, the low-pass's frequency response and the refused cut-off. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "fixconv.h"
#include "jdamp.h"

/* Without a filter: τ_j = −d_j (q̇_j − q̇_c,j), for random velocities, within 2 LSB of Q16. */
static void law_unfiltered(void **state)
{
    (void)state;
    jdamp_config_t c;
    jdamp_state_t st;
    assert_int_equal(jdamp_config_init(&c, fixconv_q16(40.0), fixconv_q16(25.5), 0, 1000U,
                                       fixconv_q16(90.0)),
                     0);
    jdamp_reset(&st);
    double worst = 0;
    uint32_t rng = 12345U;
    for (int k = 0; k < 20000; k++) {
        double v[4];
        for (int i = 0; i < 4; i++) {
            rng = rng * 1664525U + 1013904223U;
            v[i] = ((double)(rng >> 8) / 16777216.0 - 0.5) * 1.0; /* ±0.5 rad/s */
        }
        const int32_t qd[2] = {fixconv_q24(v[0]), fixconv_q24(v[1])};
        const int32_t qc[2] = {fixconv_q24(v[2]), fixconv_q24(v[3])};
        q16_t tau[2];
        jdamp_step(&c, &st, qd, qc, tau);
        const double want0 = -40.0 * (fixconv_from_q24(qd[0]) - fixconv_from_q24(qc[0]));
        const double want1 = -25.5 * (fixconv_from_q24(qd[1]) - fixconv_from_q24(qc[1]));
        worst = fmax(worst, fabs(fixconv_from_q16(tau[0]) - want0));
        worst = fmax(worst, fabs(fixconv_from_q16(tau[1]) - want1));
        assert_int_equal(tau[0], st.tau[0]);
    }
    print_message("jdamp unfiltered worst error %.3g N.m\n", worst);
    assert_true(worst < 2.0 / 65536.0);
}

/* The output is clamped to ±tau_max, also at the saturating end of the velocity range. */
static void clamp(void **state)
{
    (void)state;
    jdamp_config_t c;
    jdamp_state_t st;
    assert_int_equal(jdamp_config_init(&c, fixconv_q16(1000.0), fixconv_q16(1000.0), 0, 1000U,
                                       fixconv_q16(5.0)),
                     0);
    jdamp_reset(&st);
    const int32_t qd[2] = {INT32_MAX, INT32_MIN};
    const int32_t qc[2] = {INT32_MIN, INT32_MAX};
    q16_t tau[2];
    jdamp_step(&c, &st, qd, qc, tau);
    assert_int_equal(tau[0], -fixconv_q16(5.0));
    assert_int_equal(tau[1], fixconv_q16(5.0));
    /* zero deviation gives exactly zero torque */
    const int32_t z[2] = {fixconv_q24(0.3), fixconv_q24(-0.2)};
    jdamp_reset(&st);
    jdamp_step(&c, &st, z, z, tau);
    assert_int_equal(tau[0], 0);
    assert_int_equal(tau[1], 0);
}

/* With the low-pass: gain at DC 1 (d·e), at the cut-off within 2 % of the discrete first-order
 * low-pass |(1−a)/(1 − a z⁻¹)| (−3 dB for fc ≪ fs), and the double recursion tick by tick. */
static void lowpass_response(void **state)
{
    (void)state;
    const double fc = 40.0, dt = 1e-3, d = 50.0;
    jdamp_config_t c;
    assert_int_equal(jdamp_config_init(&c, fixconv_q16(d), fixconv_q16(d), fixconv_q16(fc), 1000U,
                                       fixconv_q16(90.0)),
                     0);
    const double a = exp(-2.0 * FIXCONV_PI * fc * dt);
    assert_true(fabs((double)c.lp_a / 1073741824.0 - a) < 1e-4);
    const double freqs[3] = {1.0, 40.0, 120.0};
    for (int fi = 0; fi < 3; fi++) {
        const double f = freqs[fi];
        jdamp_state_t st;
        jdamp_reset(&st);
        double y_ref = 0, worst = 0, si = 0, co = 0;
        const int n = 4000;
        for (int k = 0; k < n; k++) {
            const double e = 0.1 * sin(2.0 * FIXCONV_PI * f * k * dt);
            const int32_t qd[2] = {fixconv_q24(e), fixconv_q24(-e)};
            const int32_t qc[2] = {0, 0};
            q16_t tau[2];
            jdamp_step(&c, &st, qd, qc, tau);
            y_ref += (1.0 - a) * (fixconv_from_q24(qd[0]) - y_ref);
            worst = fmax(worst, fabs(fixconv_from_q16(tau[0]) + d * y_ref));
            assert_int_equal(tau[1], -tau[0]);
            if (k >= n / 2) {
                si += fixconv_from_q16(tau[0]) * sin(2.0 * FIXCONV_PI * f * k * dt);
                co += fixconv_from_q16(tau[0]) * cos(2.0 * FIXCONV_PI * f * k * dt);
            }
        }
        const double gain = 2.0 * sqrt(si * si + co * co) / (n / 2) / (0.1 * d);
        const double w = 2.0 * FIXCONV_PI * f * dt;
        const double want = (1.0 - a) / sqrt(1.0 - 2.0 * a * cos(w) + a * a);
        print_message("jdamp lp %.0f Hz: gain %.4f (discrete model %.4f), worst vs double %.3g N.m\n",
                      f, gain, want, worst);
        assert_true(fabs(gain - want) < 0.02 * want);
        assert_true(worst < 1e-3);
    }
}

/* A cut-off at or above a fifth of the tick rate is refused. */
static void refuses_cutoff(void **state)
{
    (void)state;
    jdamp_config_t c;
    assert_int_equal(jdamp_config_init(&c, 0, 0, fixconv_q16(200.0), 1000U, fixconv_q16(1.0)), -1);
    assert_int_equal(jdamp_config_init(&c, 0, 0, fixconv_q16(199.0), 1000U, fixconv_q16(1.0)), 0);
    assert_int_equal(jdamp_config_init(&c, 0, 0, fixconv_q16(50.0), 5000U, fixconv_q16(1.0)), -1);
    assert_int_equal(jdamp_config_init(&c, 0, 0, fixconv_q16(0.5), 1000U, fixconv_q16(1.0)), -1);
    assert_int_equal(jdamp_config_init(&c, 0, 0, 0, 1000U, fixconv_q16(1.0)), 0);
    assert_int_equal(c.lp_a, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(law_unfiltered),
        cmocka_unit_test(clamp),
        cmocka_unit_test(lowpass_response),
        cmocka_unit_test(refuses_cutoff),
    };
    return cmocka_run_group_tests_name("jdamp", tests, NULL, NULL);
}
