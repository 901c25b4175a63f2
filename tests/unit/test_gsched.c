/* test_gsched.c — gain-schedule lookup: interpolation of the generated table against the
 * double interpolation of the same table, mirror symmetry for negative q2, periodicity in φ,
 * and the physics the table encodes (the normal at 90° to the forearm sees the heavy direction
 * near the stretched arm). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>

#include "ctl_ref.h"
#include "fixconv.h"
#include "gsched.h"

static uint64_t rng = 77;
static double urand(double lo, double hi)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return lo + (hi - lo) * (double)(rng >> 11) / 9007199254740992.0;
}

static void interpolation(void **state)
{
    (void)state;
    double worst = 0;
    for (int k = 0; k < 20000; k++) {
        const double q2 = urand(-FIXCONV_PI, FIXCONV_PI), phi = urand(-10, 10);
        const gsched_val_t g = gsched_lookup(fixconv_bang(q2), fixconv_bang(phi));
        double m, s;
        ctl_ref_gsched(q2, phi, &m, &s);
        worst = fmax(worst, fmax(fabs(fixconv_from_q16(g.m_ratio) - m), fabs(fixconv_from_q16(g.sqrt_ratio) - s)));
        assert_true(g.m_ratio >= FIX_Q16_ONE / 4 - 1 && g.m_ratio <= 4 * FIX_Q16_ONE + 1);
    }
    print_message("schedule interpolation worst %.3g\n", worst);
    assert_true(worst < 4e-5);
}

static void symmetry_and_physics(void **state)
{
    (void)state;
    for (int k = 0; k < 1000; k++) {
        const double q2 = urand(0.05, 3.1), phi = urand(0, 6.28);
        const gsched_val_t a = gsched_lookup(fixconv_bang(q2), fixconv_bang(phi));
        const gsched_val_t b = gsched_lookup(fixconv_bang(-q2), fixconv_bang(-phi));
        assert_true(abs(a.m_ratio - b.m_ratio) <= 2);
        const gsched_val_t c = gsched_lookup(fixconv_bang(q2), fixconv_bang(phi + 2 * FIXCONV_PI));
        assert_true(abs(a.m_ratio - c.m_ratio) <= 2);
    }
    /* at the grid nodes the √ column is the square root of the ratio column */
    for (unsigned i = 0; i < 32U; i++) {
        for (unsigned j = 0; j < 32U; j++) {
            const gsched_val_t g = gsched_lookup((bang_t)i << 26, (bang_t)j << 27);
            assert_true(fabs(pow(fixconv_from_q16(g.sqrt_ratio), 2) - fixconv_from_q16(g.m_ratio)) < 1e-4);
        }
    }
    /* mean over φ at q2 = 90° is 1 by construction (m_ref) */
    double mean = 0;
    for (int k = 0; k < 32; k++) {
        mean += fixconv_from_q16(gsched_lookup(FIX_BANG_QUARTER, (bang_t)k << 27).m_ratio) / 32;
    }
    assert_true(fabs(mean - 1.0) < 2e-3);
    /* near the stretched arm the inertia along the arm (φ ≈ 0, radial) is large: clamped at 4 */
    assert_int_equal(gsched_lookup(fixconv_bang(0.1), 0).m_ratio, 4 * FIX_Q16_ONE);
    assert_true(gsched_table_id() != 0U);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(interpolation),
        cmocka_unit_test(symmetry_and_physics),
    };
    return cmocka_run_group_tests_name("gsched", tests, NULL, NULL);
}
