/* test_fric.c — friction compensation: Coulomb + viscous, linear ramp near zero velocity; the
 * commanded joint velocity J⁻¹ v it can be computed from (fric_src = 1). */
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

/* Coulomb + Stribeck hump + viscous against the double model (the plant's Gaussian decay);
 * a negative hump is held at none; a zero hump is exactly the Coulomb + viscous form */
static void stribeck(void **state)
{
    (void)state;
    fric_config_t c, plain;
    fric_config_init(&c, fixconv_q16(3.0), fixconv_q16(6.0), fixconv_q16(0.002));
    fric_config_init(&plain, fixconv_q16(3.0), fixconv_q16(6.0), fixconv_q16(0.002));
    fric_config_stribeck(&c, fixconv_q16(1.5), fixconv_q16(0.02));
    const double eps = fixconv_from_q16(fixconv_q16(0.002)), vs = fixconv_from_q16(fixconv_q16(0.02));
    double worst = 0;
    for (double qd = -1.0; qd <= 1.0; qd += 0.0000731) {
        const double got = fixconv_from_q16(fric_torque(&c, fixconv_q24(qd)));
        const double want = model(3.0 + 1.5 * exp(-(qd / vs) * (qd / vs)), 6.0, eps, qd);
        worst = fmax(worst, fabs(got - want));
    }
    print_message("Stribeck friction worst error %.3g N.m\n", worst);
    assert_true(worst < 1e-4);
    /* the hump is there: at qd = eps the level is fc + (fs − fc)·exp(−0.01) ≈ 4.485, not 3 */
    assert_true(fabs(fixconv_from_q16(fric_torque(&c, fixconv_q24(0.002))) - (4.485 + 0.012)) < 2e-3);
    /* far above vs it is gone: the Coulomb + viscous value */
    assert_int_equal(fric_torque(&c, fixconv_q24(0.5)), fric_torque(&plain, fixconv_q24(0.5)));
    assert_int_equal(fric_torque(&c, 0), 0);
    assert_true(fric_torque(&c, INT32_MAX) > 0 && fric_torque(&c, INT32_MIN) < 0);
    /* a negative hump is held at none: bit-identical to the plain form */
    fric_config_stribeck(&c, fixconv_q16(-1.0), fixconv_q16(0.02));
    assert_int_equal(c.fh, 0);
    for (double qd = -0.1; qd <= 0.1; qd += 0.00037)
        assert_int_equal(fric_torque(&c, fixconv_q24(qd)), fric_torque(&plain, fixconv_q24(qd)));
}

/* J⁻¹ v against the double-precision inverse over random poses of the workspace and both
 * elbows, the round trip J (J⁻¹ v) = v, and a finite, saturated result at a singular pose. */
static void qd_from_task(void **state)
{
    (void)state;
    kin_config_t kc = {.l1 = fixconv_q24(0.33), .l2 = fixconv_q24(0.33), .sing_s2 = fixconv_q30(0.05)};
    uint64_t rs = 0x9E3779B97F4A7C15ULL;
    double worst = 0, worst_abs = 0, worst_rt = 0;
    for (int k = 0; k < 20000; k++) {
        rs ^= rs << 13;
        rs ^= rs >> 7;
        rs ^= rs << 17;
        const double u1 = (double)(rs & 0xFFFFFF) / 16777216.0;
        const double u2 = (double)((rs >> 24) & 0xFFFFFF) / 16777216.0;
        const double u3 = (double)((rs >> 48) & 0xFFFF) / 65536.0;
        const double q1 = (u1 - 0.5) * 2 * FIXCONV_PI;
        const double q2 = ((k & 1) ? 1 : -1) * (10.0 + 155.0 * u2) * FIXCONV_PI / 180.0;
        const double sp = 0.2 * u3, dir = 2 * FIXCONV_PI * u1 * u2;
        const q24_t vq[2] = {fixconv_q24(sp * cos(dir)), fixconv_q24(sp * sin(dir))};
        const double v[2] = {fixconv_from_q24(vq[0]), fixconv_from_q24(vq[1])}; /* as stored */
        kin_pose_t kp;
        kin_fk(&kc, fixconv_bang(q1), fixconv_bang(q2), &kp);
        int32_t qd[2];
        fric_qd_from_task(&kp, vq, qd);
        /* double: J = [-l1 s1 - l2 s12, -l2 s12; l1 c1 + l2 c12, l2 c12] */
        const double a = -0.33 * sin(q1) - 0.33 * sin(q1 + q2), b = -0.33 * sin(q1 + q2);
        const double c = 0.33 * cos(q1) + 0.33 * cos(q1 + q2), d = 0.33 * cos(q1 + q2);
        const double det = a * d - b * c;
        const double ref[2] = {(d * v[0] - b * v[1]) / det, (a * v[1] - c * v[0]) / det};
        for (int j = 0; j < 2; j++) {
            /* relative to the speed: the Jacobian's rounding (≈ 1e-7 m) over det J */
            /* relative to the speed (the Jacobian's rounding, ≈ 1e-7 m, over det J), and below
             * 0.01 rad/s absolute (the Q7.24 rounding of the result, 6e-8 rad/s) */
            const double err = fabs(fixconv_from_q24(qd[j]) - ref[j]);
            const double sp_q = fabs(ref[0]) + fabs(ref[1]);
            if (sp_q > 0.01) {
                worst = fmax(worst, err / sp_q);
            } else {
                worst_abs = fmax(worst_abs, err);
            }
        }
        q24_t back[2];
        kin_jv(&kp, qd, back);
        for (int j = 0; j < 2; j++) {
            worst_rt = fmax(worst_rt, fabs(fixconv_from_q24(back[j]) - fixconv_from_q24(vq[j])));
        }
    }
    print_message("J^-1 v against double: worst %.3g relative (|q̇| > 0.01 rad/s), %.3g rad/s "
                  "absolute below; round trip J J^-1 v %.3g m/s\n", worst, worst_abs, worst_rt);
    assert_true(worst < 1e-5);
    assert_true(worst_abs < 1.5e-7);
    assert_true(worst_rt < 3e-7);
    /* at the stretched pose det J = 0: held at FRIC_DET_MIN, finite and saturated, no trap */
    kin_pose_t kp;
    kin_fk(&kc, 0U, 0U, &kp);
    const q24_t vq[2] = {fixconv_q24(0.1), 0};
    int32_t qd[2];
    fric_qd_from_task(&kp, vq, qd);
    /* n1 = J22 vx = 0.033 m²/s, n2 = −J21 vx = −0.066 m²/s over 2^-10 m² */
    assert_true(fabs(fixconv_from_q24(qd[0]) - 0.033 * 1024.0) < 1e-3);
    assert_true(fabs(fixconv_from_q24(qd[1]) + 0.066 * 1024.0) < 1e-3);
    /* far beyond: saturated, not wrapped */
    const q24_t vbig[2] = {fixconv_q24(100.0), 0};
    fric_qd_from_task(&kp, vbig, qd);
    assert_int_equal(qd[0], INT32_MAX);
    assert_int_equal(qd[1], INT32_MIN);
    /* zero velocity in, zero out */
    const q24_t zero[2] = {0, 0};
    kin_fk(&kc, fixconv_bang(0.3), fixconv_bang(1.6), &kp);
    fric_qd_from_task(&kp, zero, qd);
    assert_int_equal(qd[0], 0);
    assert_int_equal(qd[1], 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shape),
        cmocka_unit_test(stribeck),
        cmocka_unit_test(qd_from_task),
    };
    return cmocka_run_group_tests_name("fric", tests, NULL, NULL);
}
