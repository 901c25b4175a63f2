/*
 * test_ilc_front.c — the ILC learner's front end (firmware/core/ilc.h: phase lead L and
 * Q-filter M, docs/ilc.md §6):
 *  - the lead: the error of tick t is learned for the position of tick t − L (ring), and in
 *    the next repetition the correction arrives L ticks before the place where it was measured;
 *  - the Q-filter: gain and phase of the triangular FIR as designed (|H(f)| =
 *    |sin(πfM/fs)/(M sin(πf/fs))|², zero phase after the delay compensation), a smooth error
 *    passes, a fast one is attenuated by the designed factor, a tick-by-tick alternation is
 *    removed;
 *  - lead and filter against the references (tests/ref/ilc_dense.cc): bit-identical to the dense
 *    layout's direct window sums, within 1e-3 N of the double-precision law;
 *  - a plant that answers the set-point D ticks late: with L = D the learner cancels a sharp
 *    repeatable error, with L = 0 it leaves more;
 *  - bad values refused with the field, the value and the range (ilc_config_check and the
 *    parameter table through ctl_config_from_params).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "ctl.h"
#include "fixconv.h"
#include "ilc.h"
#include "ilc_dense.h"
#include "params_gen.h"

static const double kPi = 3.14159265358979323846;

static ilc_config_t front_cfg(double lambda, uint16_t lead, uint16_t qf)
{
    ilc_config_t c = ilc_paper_config((int32_t)llround(lambda * 65536.0));
    c.lead = lead;
    c.qf_len = qf;
    return c;
}

/* ---- the ring: which tick's position a sample belongs to --------------------------------- */

static void test_front_sample_position_and_values(void **unused)
{
    (void)unused;
    const uint16_t leads[3] = {0, 7, ILC_LEAD_MAX};
    const uint16_t qfs[3] = {1, 5, ILC_QF_MAX};
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            if (leads[a] == 0 && qfs[b] == 1) {
                continue; /* the paper's path does not use the ring */
            }
            const ilc_config_t c = front_cfg(1.0, leads[a], qfs[b]);
            assert_int_equal(ilc_config_check(&c, NULL), ILC_OK);
            assert_true(ilc_front_active(&c));
            ilc_state_t *st = calloc(1, sizeof *st);
            const uint32_t delay = leads[a] + qfs[b] - 1u;
            uint32_t samples = 0;
            for (uint32_t t = 0; t < 600; ++t) {
                /* position = tick number; u = 3 N + tick·1 LSB, e = −tick LSB: linear, so the
                 * symmetric filter returns the centre value exactly (away from the start) */
                ilc_sample_t s;
                const bool got = ilc_front_push(&c, &st->front, t, 1000u + t,
                                                3 * FIX_Q16_ONE + (int32_t)t, -(int32_t)t, true, &s);
                assert_int_equal(got, t >= delay);
                if (!got) {
                    continue;
                }
                samples++;
                assert_int_equal(s.q2, t - delay);
                assert_int_equal(s.thetar, 1000u + t - delay);
                if (t >= delay + qfs[b]) { /* full windows */
                    assert_int_equal(s.df, 3 * FIX_Q16_ONE + (int32_t)(t - delay));
                    assert_int_equal(s.e, -(int32_t)(t - delay + leads[a]));
                }
            }
            assert_int_equal(samples, 600u - delay);
            /* an invalid tick at the position or at the error's centre: no sample */
            ilc_front_reset(st);
            uint32_t none = 0;
            for (uint32_t t = 0; t < 600; ++t) {
                ilc_sample_t s;
                const bool valid = t != 300u;
                if (ilc_front_push(&c, &st->front, t, t, 0, 0, valid, &s)) {
                    assert_true(s.q2 != 300u);                   /* not for the invalid position */
                    assert_true(s.q2 + leads[a] != 300u);        /* nor with its error */
                } else if (t >= delay) {
                    none++;
                }
            }
            assert_int_equal(none, leads[a] == 0 ? 1u : 2u);
            free(st);
        }
    }
}

/* ---- the Q-filter's gain and phase --------------------------------------------------------- */

static double design_gain(double f_hz, int m)
{
    const double x = kPi * f_hz / 1000.0;
    const double h = sin(x * m) / (m * sin(x));
    return h * h;
}

/* amplitude of the filtered error relative to the input, and the largest deviation from
 * H·A·sin(ω s) at the sample's own position s (zero phase after the delay compensation) */
static void filter_response(int m, uint16_t lead, double f_hz, double *gain, double *phase_err)
{
    const ilc_config_t c = front_cfg(1.0, lead, (uint16_t)m);
    ilc_state_t *st = calloc(1, sizeof *st);
    const double amp = 4.0;
    const double h = design_gain(f_hz, m);
    double num = 0, den = 0, worst = 0;
    for (uint32_t t = 0; t < 4000; ++t) {
        const double e = amp * sin(2 * kPi * f_hz * t / 1000.0);
        ilc_sample_t s;
        if (!ilc_front_push(&c, &st->front, t, t, 0, fixconv_q16(e), true, &s) ||
            t < 1000u) {
            continue; /* skip the start, where the windows are cut */
        }
        const double ref = amp * sin(2 * kPi * f_hz * (double)(s.q2 + lead) / 1000.0);
        const double out = fixconv_from_q16(s.e);
        num += out * ref;
        den += ref * ref;
        const double dev = fabs(out - h * ref);
        worst = dev > worst ? dev : worst;
    }
    *gain = num / den;
    *phase_err = worst / amp;
    free(st);
}

static void test_qfilter_gain_and_zero_phase(void **unused)
{
    (void)unused;
    const int m = 50;
    const double fs[5] = {0.5, 2.0, 8.0, 30.0, 45.0};
    printf("   M = %d (%d taps): f [Hz], measured gain, designed gain\n", m, 2 * m - 1);
    for (int k = 0; k < 5; ++k) {
        double g, ph;
        filter_response(m, 13, fs[k], &g, &ph);
        const double h = design_gain(fs[k], m);
        printf("   %5.1f  %.4f  %.4f  (max deviation from H·e at the centre %.1e of A)\n", fs[k],
               g, h, ph);
        assert_true(fabs(g - h) < 2e-4);
        assert_true(ph < 2e-4); /* no phase shift: the delay M − 1 is compensated exactly */
    }
    /* a smooth error passes (≥ 0.99 below 1 Hz), 8 Hz is cut to 0.57, 30 Hz to 0.045 */
    assert_true(design_gain(0.5, m) > 0.99);
    assert_true(fabs(design_gain(8.0, m) - 0.573) < 0.005);
    assert_true(design_gain(30.0, m) < 0.05);

    /* a tick-by-tick alternation (the checkerboard of a 1 kHz signal): gain (1/M)² for odd M,
     * exactly 0 for even M */
    for (int mm = 50; mm <= 51; ++mm) {
        const ilc_config_t c = front_cfg(1.0, 0, (uint16_t)mm);
        ilc_state_t *st = calloc(1, sizeof *st);
        double worst = 0;
        for (uint32_t t = 0; t < 1000; ++t) {
            ilc_sample_t s;
            const q16_t e = (t & 1u) ? 2 * FIX_Q16_ONE : -2 * FIX_Q16_ONE;
            if (ilc_front_push(&c, &st->front, t, t, 0, e, true, &s) && t > 300u) {
                const double v = fabs(fixconv_from_q16(s.e));
                worst = v > worst ? v : worst;
            }
        }
        printf("   +-2 N alternating every tick, M = %d: |filtered| <= %.2e N (design %.2e)\n", mm,
               worst, 2.0 / ((double)mm * mm) * (mm & 1));
        assert_true(worst <= 2.0 / ((double)mm * mm) * (mm & 1) + 2e-5);
        free(st);
    }
}

/* ---- lead and filter through ilc_step and the tables --------------------------------------- */

/* q2 fixed at a cell centre, θr moving one column per `per` ticks */
static void pos_at(const ilc_config_t *c, uint32_t t, uint32_t per, bang_t *q2, bang_t *tr)
{
    const uint64_t span = (uint64_t)(c->q2_max - c->q2_min);
    *q2 = (bang_t)(c->q2_min + (int32_t)(span * 350u / c->n1));
    *tr = (bang_t)(((uint64_t)t << 32) / ((uint64_t)c->n2 * per) + (1u << 20));
}

/* centroid (ticks) of the correction in repetition 2, after repetition 1 saw a 1 N error
 * pulse at ticks [400, 440) */
static double pulse_centroid(uint16_t lead, uint16_t qf)
{
    const ilc_config_t c = front_cfg(0.0, lead, qf);
    ilc_state_t *st = calloc(1, sizeof *st);
    ilc_init(&c, st);
    for (uint32_t t = 0; t < 2000; ++t) {
        bang_t q2, tr;
        pos_at(&c, t, 20, &q2, &tr);
        const q16_t fn = (t >= 400 && t < 440) ? 19 * FIX_Q16_ONE : 20 * FIX_Q16_ONE;
        q16_t d;
        assert_int_equal(ilc_step(&c, st, q2, tr, fn, true, &d), ILC_OK);
    }
    ilc_end_repetition(&c, st, false);
    double s0 = 0, s1 = 0;
    for (uint32_t t = 0; t < 2000; ++t) {
        bang_t q2, tr;
        pos_at(&c, t, 20, &q2, &tr);
        q16_t d;
        ilc_step(&c, st, q2, tr, 20 * FIX_Q16_ONE, false, &d);
        s0 += fixconv_from_q16(d);
        s1 += fixconv_from_q16(d) * t;
    }
    free(st);
    /* g·e: 0.5 N over 40 ticks = 20 N·tick in all (the cell interpolation only spreads it) */
    assert_true(fabs(s0 - 20.0) < 0.5);
    return s1 / s0;
}

static void test_lead_moves_the_correction_earlier(void **unused)
{
    (void)unused;
    const uint16_t leads[4] = {0, 30, 70, ILC_LEAD_MAX};
    for (int k = 0; k < 4; ++k) {
        const double c1 = pulse_centroid(leads[k], 1);
        const double c2 = pulse_centroid(leads[k], 25);
        printf("   lead %3u: correction centred at tick %.1f (no filter), %.1f (M = 25); "
               "error pulse centred at 419.5\n",
               leads[k], c1, c2);
        /* the cell grid (20 ticks per column) spreads the pulse symmetrically */
        assert_true(fabs(c1 - (419.5 - leads[k])) < 1.0);
        assert_true(fabs(c2 - (419.5 - leads[k])) < 1.0);
    }
}

/* ---- against the references on the six workpieces ------------------------------------------ */

static double disturbance(double q2, double tr)
{
    return 2.0 + 1.5 * sin(3.0 * q2) * cos(tr) + 0.8 * sin(2.0 * tr + 0.3);
}

static void test_front_matches_dense_and_double(void **unused)
{
    (void)unused;
    const uint16_t cfgs[3][2] = {{40, 1}, {0, 30}, {25, 50}};
    for (int s = 0; s < ILC_SHAPE_COUNT; ++s) {
        for (int k = 0; k < 3; ++k) {
            const double lam = k == 1 ? 1.0 : 0.25;
            const ilc_config_t c = front_cfg(lam, cfgs[k][0], cfgs[k][1]);
            ilc_state_t *st = calloc(1, sizeof *st);
            ilc_init(&c, st);
            ilc_dense_t *dn = ilc_dense_new(&c);
            ilc_sums_t *sm = ilc_sums_new(&c, 0.5, lam, 20.0);
            uint64_t rng = 99u + (uint64_t)s;
            size_t mism = 0;
            double worst = 0, corr = 0;
            q16_t prev = 0;
            for (uint32_t rep = 1; rep <= 3; ++rep) {
                ilc_path_t p = ilc_path_make((ilc_shape_t)s, rep, 0.0003, 0.005, 1.0);
                for (size_t t = 0; t < p.n; ++t) {
                    const bang_t q2 = fixconv_bang(p.q2[t]);
                    const bang_t tr = fixconv_bang(p.thetar[t]);
                    /* the plant answers the previous tick's correction */
                    const double fn = 20.0 + fixconv_from_q16(prev) -
                                      disturbance(p.q2[t], p.thetar[t]) +
                                      0.2 * ilc_ref_gauss(&rng);
                    const q16_t fnq = fixconv_q16(fn);
                    const bool learn = (t % 997u) != 500u; /* a few gaps in the learning */
                    q16_t d;
                    ilc_step(&c, st, q2, tr, fnq, learn, &d);
                    const q16_t dd = ilc_dense_step(dn, q2, tr, fnq, learn);
                    const double ds = ilc_sums_step(sm, fixconv_rad_s32((int32_t)q2),
                                                    fixconv_rad(tr), 20.0, fixconv_from_q16(fnq),
                                                    learn);
                    mism += dd != d;
                    const double diff = fabs(ds - fixconv_from_q16(d));
                    worst = diff > worst ? diff : worst;
                    corr = fabs(fixconv_from_q16(d)) > corr ? fabs(fixconv_from_q16(d)) : corr;
                    prev = d;
                }
                ilc_path_free(&p);
                assert_false(st->full);
                ilc_end_repetition(&c, st, rep == 2 && k == 2); /* one faulted repetition */
                ilc_dense_end_repetition(dn, rep == 2 && k == 2);
                ilc_sums_end_repetition(sm, rep == 2 && k == 2);
                prev = 0;
            }
            if (s == ILC_SHAPE_D_COMPLEX) {
                printf("   %s, lead %u, M %u: %zu ticks differ from the dense layout, "
                       "max |fixed - double| %.2e N (largest correction %.2f N)\n",
                       ilc_shape_name((ilc_shape_t)s), c.lead, c.qf_len, mism, worst, corr);
            }
            assert_int_equal(mism, 0);
            assert_true(worst < 1e-3);
            assert_true(corr > 0.5); /* it learned */
            /* and every stored cell is the dense layout's */
            uint32_t n = 0;
            for (uint32_t sl = 0; sl < ILC_SLOTS; ++sl) {
                if (st->slot[sl].key == 0u) {
                    continue;
                }
                n++;
                const uint32_t key = st->slot[sl].key - 1u;
                const ilc_cell_t dc = ilc_dense_cell(dn, key / c.n2, key % c.n2, true);
                assert_int_equal(dc.df, st->slot[sl].prev.df);
                assert_int_equal(dc.e, st->slot[sl].prev.e);
                assert_int_equal(dc.w, st->slot[sl].prev.w);
            }
            assert_int_equal(n, ilc_dense_cells_used(dn));
            ilc_dense_free(dn);
            ilc_sums_free(sm);
            free(st);
        }
    }
}

/* ---- a plant that answers the set-point late ------------------------------------------------ */

/* rms of the error at repetition `reps` over that of repetition 1; the plant answers the
 * correction `delay` ticks late; the repeatable error has sharp dips (0.1 s wide) */
static double delayed_plant_ratio(uint16_t lead, uint16_t qf, uint32_t delay, int reps)
{
    const ilc_config_t c = front_cfg(0.25, lead, qf);
    ilc_state_t *st = calloc(1, sizeof *st);
    ilc_init(&c, st);
    q16_t hist[256];
    uint64_t rng = 5;
    double first = 0, last = 0;
    for (int rep = 1; rep <= reps; ++rep) {
        memset(hist, 0, sizeof hist);
        ilc_path_t p = ilc_path_make(ILC_SHAPE_D_COMPLEX, (uint32_t)rep, 0.0001, 0.002, 1.0);
        double se = 0;
        for (size_t t = 0; t < p.n; ++t) {
            /* dips of 3 N at six places of the contour (θr-periodic), σ ≈ 50 ms at 20 mm/s */
            const double ph = fmod(p.thetar[t] * 6.0 / (2 * kPi) + 10.0, 1.0) - 0.5;
            const double d = 3.0 * exp(-ph * ph / (2 * 0.03 * 0.03));
            const double applied = fixconv_from_q16(hist[(t + 256u - delay) & 255u]);
            const double fn = 20.0 + applied - d + 0.05 * ilc_ref_gauss(&rng);
            q16_t dfn;
            ilc_step(&c, st, fixconv_bang(p.q2[t]), fixconv_bang(p.thetar[t]), fixconv_q16(fn),
                     true, &dfn);
            hist[t & 255u] = dfn;
            se += (20.0 - fn) * (20.0 - fn);
        }
        const double rms = sqrt(se / (double)p.n);
        if (rep == 1) {
            first = rms;
        }
        last = rms;
        ilc_path_free(&p);
        ilc_end_repetition(&c, st, false);
    }
    free(st);
    return last / first;
}

static void test_lead_cancels_a_plant_delay(void **unused)
{
    (void)unused;
    const uint32_t delay = 60;
    const double r0 = delayed_plant_ratio(0, 1, delay, 8);
    const double rl = delayed_plant_ratio((uint16_t)delay, 1, delay, 8);
    const double rq = delayed_plant_ratio((uint16_t)delay, 10, delay, 8);
    printf("   plant delay %u ticks, 8 repetitions, rms_8/rms_1: lead 0: %.3f, lead %u: %.3f, "
           "lead %u + M 10: %.3f\n",
           delay, r0, delay, rl, delay, rq);
    assert_true(rl < 0.5 * r0);
    assert_true(rq < 0.5 * r0);
}

/* ---- bad values ----------------------------------------------------------------------------- */

static void test_bad_values_refused(void **unused)
{
    (void)unused;
    ilc_cfg_error_t e;
    ilc_config_t c = front_cfg(1.0, ILC_LEAD_MAX + 1u, 1);
    assert_int_equal(ilc_config_check(&c, &e), ILC_ERR_RANGE);
    assert_string_equal(e.field, "lead");
    assert_int_equal(e.value, ILC_LEAD_MAX + 1);
    assert_int_equal(e.min, 0);
    assert_int_equal(e.max, ILC_LEAD_MAX);
    c = front_cfg(1.0, 0, ILC_QF_MAX + 1u);
    assert_int_equal(ilc_config_check(&c, &e), ILC_ERR_RANGE);
    assert_string_equal(e.field, "qf_len");
    assert_int_equal(e.value, ILC_QF_MAX + 1);
    assert_int_equal(e.max, ILC_QF_MAX);
    c = front_cfg(1.0, ILC_LEAD_MAX, ILC_QF_MAX);
    assert_int_equal(ilc_config_check(&c, &e), ILC_OK);
    c = front_cfg(1.0, 0, 0);
    assert_int_equal(ilc_config_check(&c, &e), ILC_OK);
    assert_false(ilc_front_active(&c)); /* 0 and 1: no filter */

    /* the parameter table has the same ranges and names the parameter */
    const char *names[2] = {"ilc_lead", "ilc_qf_len"};
    const int32_t bad[2] = {(int32_t)ILC_LEAD_MAX + 1, (int32_t)ILC_QF_MAX + 1};
    for (int k = 0; k < 2; ++k) {
        const int id = params_find(names[k]);
        assert_true(id >= 0);
        const param_meta_t *m = params_meta((unsigned)id);
        assert_int_equal(m->min, 0);
        assert_int_equal(m->max, k == 0 ? (int32_t)ILC_LEAD_MAX : (int32_t)ILC_QF_MAX);
        params_t p;
        params_defaults(&p);
        params_set(&p, (unsigned)id, bad[k]);
        ctl_config_t cfg;
        ctl_cfg_error_t err;
        assert_int_not_equal(ctl_config_from_params(&p, &cfg, &err), 0);
        assert_int_equal(err.param, id);
        assert_int_equal(err.value, bad[k]);
        params_set(&p, (unsigned)id, m->max);
        assert_int_equal(ctl_config_from_params(&p, &cfg, &err), 0);
        assert_int_equal(k == 0 ? cfg.ilc.lead : cfg.ilc.qf_len, (uint16_t)m->max);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_front_sample_position_and_values),
        cmocka_unit_test(test_qfilter_gain_and_zero_phase),
        cmocka_unit_test(test_lead_moves_the_correction_earlier),
        cmocka_unit_test(test_front_matches_dense_and_double),
        cmocka_unit_test(test_lead_cancels_a_plant_delay),
        cmocka_unit_test(test_bad_values_refused),
    };
    return cmocka_run_group_tests_name("ilc_front", tests, NULL, NULL);
}
