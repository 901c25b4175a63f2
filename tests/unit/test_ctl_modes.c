/*
 * test_ctl_modes.c — firmware/core/ctl_modes.c: the Ch.5 regulators S21 (mode 9) and S25
 * (mode 10) configured from the parameter table and refused with the parameter named; the law
 * that runs in each mode (S25 never reads q̇, S21 does; the published velocity estimate is the
 * S25 observer's θ); the slide trajectory with bk_legs (back and forth, then the hold); the
 * contour reference (mode_ref = 1): bumpless start, inward offset, stall.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "ctl.h"
#include "ctl_modes.h"
#include "fixconv.h"
#include "params_gen.h"

static void config_default(ctl_config_t *c)
{
    params_t p;
    params_defaults(&p);
    ctl_cfg_error_t e;
    assert_int_equal(ctl_config_from_params(&p, c, &e), 0);
}

/* The table's S21/S25 rows reach the modules in their formats; bad combinations are refused
 * with the parameter that names them. */
static void regulators_config(void **state)
{
    (void)state;
    static ctl_config_t c;
    config_default(&c);
    assert_int_equal(c.modes.reg[0].variant, MODE5_S21);
    assert_int_equal(c.modes.reg[1].variant, MODE5_S25);
    assert_int_equal(c.modes.reg[0].kpp, 20000 * 4096); /* N/m Q15.16 → Q19.12 */
    assert_int_equal(c.modes.reg[1].kpp, 20000 * 4096);
    assert_int_equal(c.modes.reg[1].alpha1, 300 * 65536);
    assert_int_equal(c.modes.legs, 1);

    params_t p;
    params_defaults(&p);
    ctl_modes_config_t mc;
    ctl_modes_err_t e;
    memset(&e, 0, sizeof e);
    /* 10 ms period: α1·T = 3 breaks S25's forward-Euler filters (S26 kept valid: k_O = 10) */
    p.m5_ko = 10 * 65536;
    assert_int_equal(ctl_modes_config(&p, &c.kin, 1000U, &mc, &e), 0);
    assert_int_equal(ctl_modes_config(&p, &c.kin, 10000U, &mc, &e), -1);
    assert_int_equal(e.param, PARAM_M25_ALPHA1);
    assert_int_equal(e.value, p.m25_alpha1);
    assert_non_null(e.reason);
    /* k_Dp = 0 (below the table's range, i.e. a struct filled by hand) is refused for S21 */
    params_defaults(&p);
    p.m21_kdp = 0;
    assert_int_equal(ctl_modes_config(&p, &c.kin, 1000U, &mc, &e), -1);
    assert_int_equal(e.param, PARAM_M21_KPP);
    params_defaults(&p);
    p.m25_kdp = 0;
    assert_int_equal(ctl_modes_config(&p, &c.kin, 1000U, &mc, &e), -1);
    assert_int_equal(e.param, PARAM_M25_ALPHA1);
}

/* Fixed inputs at a pose in the workspace: q = (0.3, 1.5) rad, 10 N along n = +x. */
static ctl_modes_in_t fixed_in(const ctl_config_t *c)
{
    ctl_modes_in_t in;
    memset(&in, 0, sizeof in);
    in.q[0] = fixconv_bang(0.3);
    in.q[1] = fixconv_bang(1.5);
    in.qd[0] = fixconv_q24(0.01);
    in.qd[1] = fixconv_q24(-0.02);
    in.f[0] = fixconv_q16(10.0);
    in.cn = (q30_t)1 << 30;
    in.sn = 0;
    in.fbar = fixconv_q16(20.0);
    in.vt_set = fixconv_q24(0.01);
    in.vt_step = fixconv_q24(0.1 * 0.001); /* 0.1 m/s² */
    in.dt_q32 = c->modes.reg[0].arm.dt_q32;
    return in;
}

static void run_ticks(const ctl_config_t *c, ctl_modes_state_t *ms, uint8_t mode, bool garbage_qd,
                      int n, q16_t tau[2], ctl_modes_tm_t *tm)
{
    ctl_modes_in_t in = fixed_in(c);
    const q24_t pe[2] = {fixconv_q24(0.45), fixconv_q24(0.2)};
    ctl_modes_start(&c->modes, ms, mode, pe, in.cn, in.sn, fixconv_q16(10.0));
    bool done = false;
    for (int k = 0; k < n; k++) {
        in.ticks = (uint32_t)k;
        if (garbage_qd) {
            in.qd[0] = (int32_t)(0x7fff0000 - k * 977);
            in.qd[1] = (int32_t)(-0x7fff0000 + k * 1313);
        }
        (void)ctl_modes_step(&c->modes, ms, &in, tau, tm, &done);
    }
}

/* Mode 10 runs S25 (no q̇: garbage q̇ gives the same torque; the estimate published is θ),
 * mode 9 runs S21 (its damping reads q̇). */
static void regulators_wired(void **state)
{
    (void)state;
    static ctl_config_t c;
    config_default(&c);
    static ctl_modes_state_t a, b;
    q16_t ta[2], tb[2];
    ctl_modes_tm_t ma, mb;
    run_ticks(&c, &a, CTL_MODES_OUTPUT_FB_LIN, false, 50, ta, &ma);
    run_ticks(&c, &b, CTL_MODES_OUTPUT_FB_LIN, true, 50, tb, &mb);
    assert_int_equal(ta[0], tb[0]);
    assert_int_equal(ta[1], tb[1]);
    assert_true(ta[0] != 0 || ta[1] != 0);
    assert_int_equal(ma.vhat[0], a.law.reg.t5.theta[0]);
    assert_int_equal(ma.vhat[1], a.law.reg.t5.theta[1]);
    assert_int_equal(ma.law.tau[0], ta[0]);
    assert_int_equal(ma.law.ve[0], 0); /* S25: no J q̇ */
    run_ticks(&c, &a, CTL_MODES_REGULATOR, false, 50, ta, &ma);
    run_ticks(&c, &b, CTL_MODES_REGULATOR, true, 50, tb, &mb);
    assert_true(ta[0] != tb[0] || ta[1] != tb[1]);
    assert_int_equal(ma.vhat[0], 0);
    assert_int_equal(ma.vhat[1], 0);
    assert_true(ma.law.ve[0] != 0 || ma.law.ve[1] != 0);
}

/* bk_legs: L legs of trk_len along t0, back and forth from rest to rest, then the hold of
 * bk_press_s at the last end point (s = trk_len for odd L, 0 for even L). */
static void slide_legs(void **state)
{
    (void)state;
    for (int32_t legs = 1; legs <= 4; legs++) {
        params_t p;
        params_defaults(&p);
        p.bk_legs = legs;
        p.bk_press_s = 65536 / 10; /* 0.1 s */
        static ctl_config_t c;
        ctl_cfg_error_t e;
        assert_int_equal(ctl_config_from_params(&p, &c, &e), 0);
        ctl_modes_in_t in = fixed_in(&c);
        in.trk_len = fixconv_q24(0.005);
        const q24_t pe[2] = {fixconv_q24(0.45), fixconv_q24(0.2)};
        static ctl_modes_state_t ms;
        ctl_modes_start(&c.modes, &ms, CTL_MODES_REGULATOR, pe, in.cn, in.sn, fixconv_q16(10.0));
        bool done = false;
        double smax = 0.0, smin = 1.0;
        int ends = 0; /* times the slide came to rest at an end */
        double last_sd = 0.0;
        int k = 0;
        for (; k < 20000 && !done; k++) {
            in.ticks = (uint32_t)k;
            q16_t tau[2];
            ctl_modes_tm_t tm;
            (void)ctl_modes_step(&c.modes, &ms, &in, tau, &tm, &done);
            const double s = fixconv_from_q24(tm.s);
            const double sd = fixconv_from_q24(ms.sd);
            if (k > (int)c.modes.press_ticks) {
                smax = s > smax ? s : smax;
                smin = s < smin ? s : smin;
            }
            if (last_sd != 0.0 && sd == 0.0) {
                ends++;
            }
            last_sd = sd;
        }
        assert_true(done);
        const double s_end = (double)ms.s / 281474976710656.0; /* Q16.48 */
        print_message("  bk_legs %d: %d ticks, s in [%.6f, %.6f] m, end s = %.6f m, %d stops\n",
                      (int)legs, k, smin, smax, s_end, ends);
        assert_true(fabs(smax - 0.005) < 2e-5); /* each leg reaches trk_len */
        assert_true(fabs(s_end - ((legs % 2) ? 0.005 : 0.0)) < 2e-5);
        assert_int_equal(ends, legs);
        if (legs > 1) {
            assert_true(smin < 2e-5); /* the odd legs come back to s = 0 */
        }
        assert_int_equal(ms.leg, (uint32_t)(legs - 1));
    }
}

/* The contour reference (mode_ref = 1, mode_contour.h) inside ctl_modes: S8 starts bumpless
 * (p_d = p_e + f/K_P n at the first tick: its force is the contact force), p_d sits
 * f_d (1/ct_k + 1/K_P) inside the estimated surface after the press, and a probe that does not
 * move (a law that cannot overcome friction) lets the reference lead by ct_lead only; after a
 * window of ct_stall_s with less than a tenth of the slide accepted the tracking phase ends
 * (stalled). With mode_ref = 0 the same run does not end (the straight p_d runs on). */
static void contour_reference(void **state)
{
    (void)state;
    for (int ref = 0; ref <= 1; ref++) {
        params_t p;
        params_defaults(&p);
        p.mode_ref = ref;
        p.bk_press_s = 65536; /* 1 s: d ramps 5 → 10.04 mm at 10 mm/s in 0.5 s */
        p.ct_stall_s = 65536; /* 1 s */
        static ctl_config_t c;
        ctl_cfg_error_t e;
        assert_int_equal(ctl_config_from_params(&p, &c, &e), 0);
        ctl_modes_in_t in = fixed_in(&c);
        in.trk_len = fixconv_q24(0.1);
        in.contact = true;
        in.fn = fixconv_q16(10.0);
        in.pe[0] = fixconv_q24(0.45);
        in.pe[1] = fixconv_q24(0.2);
        static ctl_modes_state_t ms;
        ctl_modes_start(&c.modes, &ms, CTL_MODES_COMPLIANCE, in.pe, in.cn, in.sn, in.fn);
        bool done = false;
        int k = 0;
        double pd0 = 0.0, pd_press = 0.0, s_end = 0.0;
        for (; k < 6000 && !done; k++) {
            in.ticks = (uint32_t)k;
            q16_t tau[2];
            ctl_modes_tm_t tm;
            (void)ctl_modes_step(&c.modes, &ms, &in, tau, &tm, &done);
            if (k == 0) {
                pd0 = fixconv_from_q24(tm.pd[0]) - 0.45;
            }
            if (k == 999) {
                pd_press = fixconv_from_q24(tm.pd[0]) - 0.45;
            }
            s_end = fixconv_from_q24(tm.s);
        }
        print_message("  mode_ref %d: %d ticks, p_d - p_e along n at tick 0 %.6f m, at the press "
                      "%.6f m, s %.6f m, stalled %d\n",
                      ref, k, pd0, pd_press, s_end, (int)ms.stalled);
        if (ref == 0) {
            assert_false(done); /* the straight slide runs on (0.1 m at 10 mm/s) */
            assert_false(ms.stalled);
            continue;
        }
        /* tick 0: 10 N / 2000 N/m = 5 mm (the surface term 10/k cancels: p_e − f/k n + f/k n) */
        assert_true(fabs(pd0 - 10.0 / 2000) < 1e-6);
        /* after the press: d = 20 N (1/2.5e5 + 1/2000) from the surface p_e − 10 N/k n */
        assert_true(fabs(pd_press - (20.0 / 250000 + 20.0 / 2000 - 10.0 / 250000)) < 2e-6);
        assert_true(done);
        assert_true(ms.stalled);
        assert_true(fabs(s_end - 0.002) < 1e-6); /* the reference went its lead only */
        assert_true(k > 2000 && k < 3200);       /* the press, then one or two 1-s windows */
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(regulators_config),
        cmocka_unit_test(regulators_wired),
        cmocka_unit_test(slide_legs),
        cmocka_unit_test(contour_reference),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
