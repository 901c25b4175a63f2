/* test_kin.c — SCARA kinematics vs the double reference (tests/ref/ctl_ref.cc). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>

#include "ctl_ref.h"
#include "fixconv.h"
#include "kin.h"

static const double L1 = 0.33, L2 = 0.33;

static kin_config_t cfg(void)
{
    kin_config_t c = {fixconv_q24(L1), fixconv_q24(L2), fixconv_q30(0.05)};
    return c;
}

static uint64_t rng = 0x9E3779B97F4A7C15ULL;
static double urand(double lo, double hi)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return lo + (hi - lo) * (double)(rng >> 11) / 9007199254740992.0;
}

/* FK and J at 10 000 random poses: error below 3e-7 m (5 LSB of Q24) per entry. */
static void fk_random(void **state)
{
    (void)state;
    const kin_config_t c = cfg();
    double worst = 0;
    for (int k = 0; k < 10000; k++) {
        const double q1 = urand(-FIXCONV_PI, FIXCONV_PI), q2 = urand(-FIXCONV_PI, FIXCONV_PI);
        kin_pose_t p;
        kin_fk(&c, fixconv_bang(q1), fixconv_bang(q2), &p);
        double x, y, j[2][2];
        ctl_ref_fk(L1, L2, q1, q2, &x, &y, j);
        double e = fmax(fabs(fixconv_from_q24(p.x) - x), fabs(fixconv_from_q24(p.y) - y));
        for (int r = 0; r < 2; r++)
            for (int s = 0; s < 2; s++)
                e = fmax(e, fabs(fixconv_from_q24(p.j[r][s]) - j[r][s]));
        worst = fmax(worst, e);
        assert_int_equal(p.status, fabs(sin(q2)) < 0.05 - 1e-6 ? KIN_NEAR_SINGULAR : p.status);
    }
    print_message("fk/J worst error %.3g m\n", worst);
    assert_true(worst < 3e-7);
}

/* Jᵀ F and J q̇ against Eigen-free double products. */
static void jt_jv_random(void **state)
{
    (void)state;
    const kin_config_t c = cfg();
    double wt = 0, wv = 0;
    for (int k = 0; k < 10000; k++) {
        const double q1 = urand(-FIXCONV_PI, FIXCONV_PI), q2 = urand(-FIXCONV_PI, FIXCONV_PI);
        const double f[2] = {urand(-100, 100), urand(-100, 100)};
        const double qd[2] = {urand(-5, 5), urand(-5, 5)};
        kin_pose_t p;
        kin_fk(&c, fixconv_bang(q1), fixconv_bang(q2), &p);
        const q16_t ff[2] = {fixconv_q16(f[0]), fixconv_q16(f[1])};
        const int32_t qq[2] = {fixconv_q24(qd[0]), fixconv_q24(qd[1])};
        q16_t tau[2];
        q24_t v[2];
        kin_jt(&p, ff, tau);
        kin_jv(&p, qq, v);
        double x, y, j[2][2];
        ctl_ref_fk(L1, L2, q1, q2, &x, &y, j);
        const double fq[2] = {fixconv_from_q16(ff[0]), fixconv_from_q16(ff[1])};
        const double qdq[2] = {fixconv_from_q24(qq[0]), fixconv_from_q24(qq[1])};
        for (int r = 0; r < 2; r++) {
            const double t = j[0][r] * fq[0] + j[1][r] * fq[1];
            const double vv = j[r][0] * qdq[0] + j[r][1] * qdq[1];
            wt = fmax(wt, fabs(fixconv_from_q16(tau[r]) - t));
            wv = fmax(wv, fabs(fixconv_from_q24(v[r]) - vv));
        }
    }
    print_message("Jt F worst %.3g N.m, J qd worst %.3g m/s\n", wt, wv);
    assert_true(wt < 1e-4);  /* 100 N × 3e-7 m + 0.5 LSB */
    assert_true(wv < 5e-6);
}

/* IK inverts FK for both elbows, away from the singularity: < 5e-7/|sin q2| rad. */
static void ik_random(void **state)
{
    (void)state;
    const kin_config_t c = cfg();
    double worst = 0;
    for (int k = 0; k < 5000; k++) {
        const int elbow = (k & 1) ? 1 : -1;
        const double q1 = urand(-FIXCONV_PI, FIXCONV_PI), q2 = elbow * urand(0.2, FIXCONV_PI - 0.2);
        double x, y, j[2][2];
        ctl_ref_fk(L1, L2, q1, q2, &x, &y, j);
        bang_t a1, a2;
        const kin_status_t st = kin_ik(&c, fixconv_q24(x), fixconv_q24(y), elbow, &a1, &a2);
        assert_int_equal(st, KIN_OK);
        const double e = fmax(fabs(fixconv_angle_err(fixconv_rad(a1), q1)),
                              fabs(fixconv_angle_err(fixconv_rad(a2), q2)));
        /* the Q24 rounding of (x, y) (3e-8 m) moves q2 by ~1e-7/|sin q2| */
        worst = fmax(worst, e * fabs(sin(q2)));
        assert_true(e < 5e-7 / fabs(sin(q2)));
    }
    print_message("ik worst error x |sin q2|: %.3g rad\n", worst);
}

/* Near and at q2 = 0: no overflow, a clear status, values still right. */
static void singular(void **state)
{
    (void)state;
    const kin_config_t c = cfg();
    const double q2s[] = {0.0, 1e-9, -1e-9, 1e-4, 0.01, -0.01, 0.049, FIXCONV_PI, FIXCONV_PI - 1e-6};
    for (size_t k = 0; k < sizeof q2s / sizeof q2s[0]; k++) {
        kin_pose_t p;
        kin_fk(&c, fixconv_bang(0.3), fixconv_bang(q2s[k]), &p);
        assert_int_equal(p.status, KIN_NEAR_SINGULAR);
        double x, y, j[2][2];
        ctl_ref_fk(L1, L2, 0.3, q2s[k], &x, &y, j);
        assert_true(fabs(fixconv_from_q24(p.x) - x) < 3e-7);
        const q16_t f[2] = {fixconv_q16(20), fixconv_q16(-20)};
        q16_t tau[2];
        kin_jt(&p, f, tau);
        assert_true(fabs(fixconv_from_q16(tau[0]) - (j[0][0] * 20 - j[1][0] * 20)) < 1e-4);
    }
    kin_pose_t p;
    kin_fk(&c, fixconv_bang(0.3), fixconv_bang(0.06), &p);
    assert_int_equal(p.status, KIN_OK);
    /* IK at the stretched pose: reachable but singular; beyond: unreachable, clamped */
    bang_t a1, a2;
    assert_int_equal(kin_ik(&c, fixconv_q24(0.66), 0, 1, &a1, &a2), KIN_NEAR_SINGULAR);
    assert_true(fabs(fixconv_rad(a2)) < 2e-3);
    assert_int_equal(kin_ik(&c, fixconv_q24(0.70), 0, 1, &a1, &a2), KIN_UNREACHABLE);
    assert_true(fabs(fixconv_rad(a2)) < 1e-6 && fabs(fixconv_angle_err(fixconv_rad(a1), 0)) < 1e-6);
    assert_int_equal(kin_ik(&c, 0, 0, 1, &a1, &a2), KIN_NEAR_SINGULAR); /* folded: q2 = π */
    assert_int_equal(kin_ik(&c, INT32_MAX, INT32_MIN, -1, &a1, &a2), KIN_UNREACHABLE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fk_random),
        cmocka_unit_test(jt_jv_random),
        cmocka_unit_test(ik_random),
        cmocka_unit_test(singular),
    };
    return cmocka_run_group_tests_name("kin", tests, NULL, NULL);
}
