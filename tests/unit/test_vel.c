/* test_vel.c — velocity estimate: the 2nd-order low-pass (design, step response, gain at fc)
 * and the differentiation of encoder counts. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <complex.h>
#include <math.h>

#include "ctl_ref.h"
#include "fixconv.h"
#include "vel.h"

/* Coefficients within 1e-8 of the analytic design (fix_sincos is accurate to a few Q30 LSB, so
 * K = tan(π fc/fs) is good to ~2e-7 relative at 10 Hz) (ζ = 1 and Butterworth); the ζ = 1 values
 * also match paper-notes §6.3 to the 6 digits printed there. */
static void design_matches_reference(void **state)
{
    (void)state;
    const double zetas[] = {1.0, 0.70710678, 0.5, 2.0};
    const double fcs[] = {100, 10, 250, 300};
    for (int z = 0; z < 4; z++) {
        for (int f = 0; f < 4; f++) {
            lpf2_config_t c;
            assert_true(lpf2_design(&c, fixconv_q16(fcs[f]), fixconv_q16(zetas[z]), 1000));
            double r[5];
            ctl_ref_lpf2_design(fixconv_from_q16(fixconv_q16(fcs[f])),
                                fixconv_from_q16(fixconv_q16(zetas[z])), 1000.0, r);
            const int32_t got[5] = {c.b0, c.b1, c.b2, c.a1, c.a2};
            for (int k = 0; k < 5; k++) {
                if (fabs(fixconv_from_q30(got[k]) - r[k]) >= 1e-8) print_message("zeta %g fc %g k %d err %g\n", zetas[z], fcs[f], k, fixconv_from_q30(got[k]) - r[k]);
                assert_true(fabs(fixconv_from_q30(got[k]) - r[k]) < 1e-8);
            }
        }
    }
    lpf2_config_t c;
    assert_true(lpf2_design(&c, fixconv_q16(100), fixconv_q16(1.0), 1000));
    assert_true(fabs(fixconv_from_q30(c.b0) - 0.060141) < 1e-6);
    assert_true(fabs(fixconv_from_q30(c.a1) + 1.019051) < 1e-6);
    assert_true(fabs(fixconv_from_q30(c.a2) - 0.259616) < 1e-6);
    /* refused: above 0.3 fs, zero frequency, damping out of range */
    assert_false(lpf2_design(&c, fixconv_q16(301), fixconv_q16(1.0), 1000));
    assert_false(lpf2_design(&c, 0, fixconv_q16(1.0), 1000));
    assert_false(lpf2_design(&c, fixconv_q16(100), fixconv_q16(0.05), 1000));
}

/* Step response of the ζ = 1 filter: no overshoot (critically damped), settles to the step
 * within 2 LSB, and follows the double-precision filter within 4 LSB of Q24 on the way. The
 * Butterworth variant overshoots by ~4 % (why ζ = 1 is the default). */
static void step_response(void **state)
{
    (void)state;
    const double zetas[2] = {1.0, 0.70710678};
    for (int z = 0; z < 2; z++) {
        lpf2_config_t c;
        assert_true(lpf2_design(&c, fixconv_q16(100), fixconv_q16(zetas[z]), 1000));
        double r[5];
        ctl_ref_lpf2_design(100, fixconv_from_q16(fixconv_q16(zetas[z])), 1000, r);
        lpf2_state_t st;
        lpf2_reset(&st, 0);
        const double u = 2.5; /* rad/s */
        double x1 = 0, x2 = 0, y1 = 0, y2 = 0, peak = 0, worst = 0;
        int32_t y = 0;
        for (int n = 0; n < 200; n++) {
            y = lpf2_step(&c, &st, fixconv_q24(u));
            const double yr = r[0] * u + r[1] * x1 + r[2] * x2 - r[3] * y1 - r[4] * y2;
            x2 = x1;
            x1 = u;
            y2 = y1;
            y1 = yr;
            worst = fmax(worst, fabs(fixconv_from_q24(y) - yr));
            peak = fmax(peak, fixconv_from_q24(y));
        }
        assert_true(worst < 4.0 / (1 << 24));
        assert_true(fabs(fixconv_from_q24(y) - u) <= 2.0 / (1 << 24));
        if (z == 0) {
            assert_true(peak <= u + 2.0 / (1 << 24)); /* no overshoot */
        } else {
            assert_true(peak > u * 1.03 && peak < u * 1.06); /* Butterworth: ~4.3 % */
        }
    }
}

/* Gain at 100 Hz measured from a simulated sine: 1/(2ζ) = 0.5 (−6.02 dB) for ζ = 1 and
 * 0.7071 (−3.01 dB) for the Butterworth; 1.0 at DC; ≤ 0.11 at 300 Hz. */
static double gain_at(double f, double zeta)
{
    lpf2_config_t c;
    lpf2_design(&c, fixconv_q16(100), fixconv_q16(zeta), 1000);
    lpf2_state_t st;
    lpf2_reset(&st, 0);
    double acc_s = 0, acc_c = 0;
    const int n0 = 2000, n1 = 12000;
    for (int n = 0; n < n1; n++) {
        const double x = sin(2 * FIXCONV_PI * f * n / 1000.0);
        const double y = fixconv_from_q24(lpf2_step(&c, &st, fixconv_q24(x)));
        if (n >= n0) {
            acc_s += y * sin(2 * FIXCONV_PI * f * n / 1000.0);
            acc_c += y * cos(2 * FIXCONV_PI * f * n / 1000.0);
        }
    }
    return 2.0 * hypot(acc_s, acc_c) / (n1 - n0);
}

static void gain_at_cutoff(void **state)
{
    (void)state;
    const double g1 = gain_at(100, 1.0), gb = gain_at(100, 0.70710678);
    print_message("gain at 100 Hz: zeta 1: %.5f (%.2f dB), Butterworth: %.5f (%.2f dB)\n", g1,
                  20 * log10(g1), gb, 20 * log10(gb));
    assert_true(fabs(g1 - 0.5) < 1e-3);
    assert_true(fabs(gb - 0.70710678) < 1e-3);
    assert_true(fabs(gain_at(1, 1.0) - 1.0) < 1e-3);
    assert_true(gain_at(300, 1.0) < 0.11);
}

/* Counts → rad/s: one count per tick at 800 000 counts/rev and 1 kHz is 2π·1000/800000 rad/s;
 * a gap of 2 missing samples divides the accumulated delta by 3. */
static void differentiation(void **state)
{
    (void)state;
    vel_config_t c;
    assert_true(vel_config_init(&c, fixconv_q16(100), fixconv_q16(1.0), 1000, 800000, 3));
    vel_state_t st;
    vel_reset(&st);
    int32_t raw = 0, y = 0;
    for (int n = 0; n < 300; n++) {
        y = vel_step(&c, &st, 10, true, &raw);
    }
    const double expect = 10 * 2 * FIXCONV_PI * 1000 / 800000;
    assert_true(fabs(fixconv_from_q24(raw) - expect) < 2e-5);
    assert_true(fabs(fixconv_from_q24(y) - expect) < 2e-5);
    /* two missing samples: the held raw value is used, then 30 counts over 3 ticks */
    (void)vel_step(&c, &st, 0, false, &raw);
    assert_true(fabs(fixconv_from_q24(raw) - expect) < 2e-5);
    (void)vel_step(&c, &st, 0, false, &raw);
    (void)vel_step(&c, &st, 30, true, &raw);
    assert_true(fabs(fixconv_from_q24(raw) - expect) < 2e-5);
    /* a glitch of 2^31 counts saturates instead of overflowing */
    y = vel_step(&c, &st, INT32_MAX, true, &raw);
    assert_true(raw > 0 && y > 0);
    assert_false(vel_config_init(&c, fixconv_q16(100), fixconv_q16(1.0), 1000, 4, 3));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(design_matches_reference),
        cmocka_unit_test(step_response),
        cmocka_unit_test(gain_at_cutoff),
        cmocka_unit_test(differentiation),
    };
    return cmocka_run_group_tests_name("vel", tests, NULL, NULL);
}
