/* test_params.c — the generated parameter table: defaults in range, metadata consistent with
 * the struct, lookup by name, the range check catching each field. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>

#include "ctl.h"
#include "fixconv.h"
#include "params_gen.h"

static void defaults_and_meta(void **state)
{
    (void)state;
    params_t p;
    memset(&p, 0x5A, sizeof p);
    params_defaults(&p);
    unsigned bad = 999;
    assert_int_equal(params_check(&p, &bad), 0);
    assert_int_equal(sizeof(params_t), (size_t)PARAM_COUNT * sizeof(int32_t));
    for (unsigned i = 0; i < (unsigned)PARAM_COUNT; i++) {
        const param_meta_t *m = params_meta(i);
        assert_non_null(m);
        assert_int_equal(params_find(m->name), (int)i);
        assert_true(m->min <= m->def && m->def <= m->max);
        assert_int_equal(params_get(&p, i), m->def);
        assert_int_equal(m->offset, i * sizeof(int32_t));
    }
    assert_null(params_meta(PARAM_COUNT));
    assert_int_equal(params_find("no_such_parameter"), -1);
    assert_int_equal(params_find("fn_se"), -1);
    /* a few defaults in their physical units (docs/parameters.md) */
    assert_int_equal(p.fn_set, fixconv_q16(20.0));
    assert_int_equal(p.vt_set, fixconv_q24(0.02));
    assert_int_equal(p.enc_ppr, 2000);
    assert_int_equal(p.q2_min, (int32_t)fixconv_bang(10.0 * FIXCONV_PI / 180.0));
    assert_int_equal(p.vel_lp_zeta, FIX_Q16_ONE);
}

/* Every field below its min and above its max is caught and named. */
static void range_check_each(void **state)
{
    (void)state;
    for (unsigned i = 0; i < (unsigned)PARAM_COUNT; i++) {
        const param_meta_t *m = params_meta(i);
        params_t p;
        params_defaults(&p);
        unsigned bad = 999;
        if (m->min > INT32_MIN) {
            params_set(&p, i, m->min - 1);
            assert_int_equal(params_check(&p, &bad), -1);
            assert_int_equal(bad, i);
            ctl_config_t c;
            ctl_cfg_error_t e;
            assert_int_equal(ctl_config_from_params(&p, &c, &e), -1);
            assert_int_equal(e.param, (int)i);
        }
        params_defaults(&p);
        if (m->max < INT32_MAX) {
            params_set(&p, i, m->max + 1);
            assert_int_equal(params_check(&p, &bad), -1);
            assert_int_equal(bad, i);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(defaults_and_meta),
        cmocka_unit_test(range_check_each),
    };
    return cmocka_run_group_tests_name("params", tests, NULL, NULL);
}
