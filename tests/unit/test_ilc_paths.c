/*
 * test_ilc_paths.c — the ILC over contour paths of the paper's six workpieces (tests/ref/
 * ilc_dense.cc: IK of a 0.33/0.33 m arm, jitter between repetitions):
 *  - the firmware's sparse store gives bit-identical corrections and tables to the plain dense
 *    layout, repetition after repetition (with λ = 1, 0.5, 0 and a faulted repetition);
 *  - the fixed-point averages are the paper's literal sums (double-precision oracle);
 *  - λ = 1 reproduces the literal law's 0.5, 0.375, 0.3125, …, 0.185 on a constant disturbance,
 *    λ = 0 reproduces eq. 3's 0.5^(k−1);
 *  - with a (q2, θr)-dependent disturbance and noise: λ = 0 reaches ≤ 10 % RMS by repetition 10,
 *    λ = 1 follows the averaging law, neither grows over 50 repetitions.
 * The plant is the ideal one of the paper's argument: the force loop leaves an error d(q2, θr)
 * that repeats, fn = f̄n + Δf̄n − d + noise.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "fixconv.h"
#include "ilc.h"
#include "ilc_dense.h"

static ilc_config_t paper_cfg(double lambda)
{
    return ilc_paper_config((int32_t)llround(lambda * 65536.0));
}

typedef enum { DIST_CONST, DIST_MAP } dist_t;

static double disturbance(dist_t k, double q2, double tr)
{
    if (k == DIST_CONST) {
        return 4.0;
    }
    return 2.0 + 1.5 * sin(3.0 * q2) * cos(tr) + 0.8 * sin(2.0 * tr + 0.3);
}

typedef struct {
    ilc_state_t *st; /* firmware */
    ilc_dense_t *dn; /* dense fixed point (may be NULL) */
    ilc_sums_t *sm;  /* double sums (may be NULL) */
    const ilc_config_t *cfg;
    dist_t dist;
    double noise_n; /* σ of the force noise [N] */
    uint64_t rng;
    /* results of the last repetition */
    double rms;          /* RMS of e = f̄n − fn (firmware) [N] */
    size_t mismatches;   /* ticks where firmware ≠ dense */
    double max_sum_diff; /* max |Δf firmware − Δf double sums| [N] */
} run_t;

static void run_rep(run_t *r, const ilc_path_t *p)
{
    double se = 0.0;
    r->mismatches = 0;
    r->max_sum_diff = 0.0;
    for (size_t k = 0; k < p->n; ++k) {
        const bang_t q2 = fixconv_bang(p->q2[k]);
        const bang_t tr = fixconv_bang(p->thetar[k]);
        const double d = disturbance(r->dist, p->q2[k], p->thetar[k]);
        const double nz = r->noise_n > 0 ? r->noise_n * ilc_ref_gauss(&r->rng) : 0.0;
        /* Δf̄n comes from the (k−1)-th tables only, so a step without learning gives the value
         * the learning step applies; the plant answers to it within the same tick (the real loop
         * answers one tick later) */
        q16_t dfn = 0, dfn_d = 0;
        ilc_step(r->cfg, r->st, q2, tr, 0, false, &dfn);
        const double fn = 20.0 + fixconv_from_q16(dfn) - d + nz;
        const q16_t fnq = fixconv_q16(fn);
        q16_t again;
        ilc_step(r->cfg, r->st, q2, tr, fnq, true, &again);
        assert_int_equal(again, dfn);
        if (r->dn != NULL) {
            dfn_d = ilc_dense_step(r->dn, q2, tr, fnq, true);
            if (dfn_d != dfn) {
                r->mismatches++;
            }
        }
        if (r->sm != NULL) {
            const double ds = ilc_sums_step(r->sm, fixconv_rad_s32((int32_t)q2), fixconv_rad(tr),
                                            20.0, fixconv_from_q16(fnq), true);
            const double diff = fabs(ds - fixconv_from_q16(dfn));
            r->max_sum_diff = diff > r->max_sum_diff ? diff : r->max_sum_diff;
        }
        const double e = 20.0 - fixconv_from_q16(fnq);
        se += e * e;
    }
    r->rms = sqrt(se / (double)p->n);
}

static void end_rep(run_t *r, bool faulted)
{
    ilc_end_repetition(r->cfg, r->st, faulted);
    if (r->dn != NULL) {
        ilc_dense_end_repetition(r->dn, faulted);
    }
    if (r->sm != NULL) {
        ilc_sums_end_repetition(r->sm, faulted);
    }
}

/* every cell of the firmware store equals the dense layout's, and both hold the same cells */
static void assert_tables_equal(const ilc_config_t *c, const ilc_state_t *st, const ilc_dense_t *dn)
{
    uint32_t n = 0;
    for (uint32_t s = 0; s < ILC_SLOTS; ++s) {
        if (st->slot[s].key == 0u) {
            continue;
        }
        n++;
        const uint32_t key = st->slot[s].key - 1u;
        const ilc_cell_t dc = ilc_dense_cell(dn, key / c->n2, key % c->n2, true);
        assert_int_equal(dc.df, st->slot[s].prev.df);
        assert_int_equal(dc.e, st->slot[s].prev.e);
        assert_int_equal(dc.w, st->slot[s].prev.w);
    }
    assert_int_equal(n, ilc_dense_cells_used(dn));
    assert_int_equal(n, st->cells_used);
}

static void test_sparse_bit_identical_to_dense_six_shapes(void **unused)
{
    (void)unused;
    const double lambdas[3] = {1.0, 0.5, 0.0};
    for (int s = 0; s < ILC_SHAPE_COUNT; ++s) {
        for (int L = 0; L < 3; ++L) {
            const ilc_config_t c = paper_cfg(lambdas[L]);
            run_t r;
            memset(&r, 0, sizeof r);
            r.cfg = &c;
            r.st = malloc(sizeof *r.st);
            ilc_init(&c, r.st);
            r.dn = ilc_dense_new(&c);
            r.dist = DIST_MAP;
            r.noise_n = 0.2;
            r.rng = 0x5EEDu + (uint64_t)s;
            uint32_t peak = 0;
            double len = 0;
            for (uint32_t rep = 1; rep <= 3; ++rep) {
                ilc_path_t p = ilc_path_make((ilc_shape_t)s, rep, 0.0003, 0.005, 1.0);
                len = p.length_m;
                run_rep(&r, &p);
                ilc_path_free(&p);
                assert_int_equal(r.mismatches, 0);
                assert_false(r.st->full); /* identity is claimed only while nothing dropped */
                peak = r.st->cells_used > peak ? r.st->cells_used : peak;
                end_rep(&r, L == 1 && rep == 2); /* λ = 0.5: the 2nd repetition faults */
                assert_tables_equal(&c, r.st, r.dn);
            }
            if (L == 0) {
                printf("   %-14s %6.0f mm  %4u cells during a repetition (%.1f cells/mm)\n",
                       ilc_shape_name((ilc_shape_t)s), len * 1000, peak, peak / (len * 1000));
            }
            ilc_dense_free(r.dn);
            free(r.st);
        }
    }
}

/* the expected e_k/e_1 of the literal tables on a constant disturbance: u_{k+1} =
 * mean(u_1..u_k) + g·mean(e_1..e_k), e = d − u (ilc.h) */
static void literal_law(double g, int n, double *ratio)
{
    double su = 0, se = 0, u = 0;
    for (int k = 1; k <= n; ++k) {
        const double e = 1.0 - u;
        ratio[k - 1] = e;
        su += u;
        se += e;
        u = su / k + g * se / k;
    }
}

static void test_constant_disturbance_literal_and_eq3(void **unused)
{
    (void)unused;
    double law[10];
    literal_law(0.5, 10, law);
    assert_true(fabs(law[1] - 0.5) < 1e-12 && fabs(law[2] - 0.375) < 1e-12);
    assert_true(fabs(law[3] - 0.3125) < 1e-12);
    for (int L = 0; L < 2; ++L) {
        const double lam = L == 0 ? 1.0 : 0.0;
        const ilc_config_t c = paper_cfg(lam);
        run_t r;
        memset(&r, 0, sizeof r);
        r.cfg = &c;
        r.st = malloc(sizeof *r.st);
        ilc_init(&c, r.st);
        r.sm = ilc_sums_new(&c, 0.5, lam, 20.0);
        r.dist = DIST_CONST;
        /* a 45 mm disk, no jitter (any path gives the sequence; a short one is faster) */
        ilc_path_t p = ilc_path_make(ILC_SHAPE_C_DISK90, 0, 0, 0, 0.5);
        double first = 0;
        printf("   lambda = %.0f: e_k/e_1 =", lam);
        for (int k = 1; k <= 10; ++k) {
            run_rep(&r, &p);
            end_rep(&r, false);
            if (k == 1) {
                first = r.rms;
            }
            const double ratio = r.rms / first;
            const double expect = L == 0 ? law[k - 1] : pow(0.5, k - 1);
            printf(" %.4f", ratio);
            assert_true(fabs(ratio - expect) < 2e-5); /* Q16 force rounding: 1.5e-5 N / 4 N */
            assert_true(r.max_sum_diff < 2e-5);       /* the same law as the double sums */
        }
        printf("\n");
        ilc_path_free(&p);
        ilc_sums_free(r.sm);
        free(r.st);
    }
}

static void test_averages_are_the_sums_law_with_jitter(void **unused)
{
    (void)unused;
    const double lambdas[3] = {1.0, 0.7, 0.0};
    for (int L = 0; L < 3; ++L) {
        const ilc_config_t c = paper_cfg(lambdas[L]);
        run_t r;
        memset(&r, 0, sizeof r);
        r.cfg = &c;
        r.st = malloc(sizeof *r.st);
        ilc_init(&c, r.st);
        r.sm = ilc_sums_new(&c, 0.5, lambdas[L], 20.0);
        r.dist = DIST_MAP;
        r.noise_n = 0.3;
        r.rng = 77;
        double worst = 0;
        for (uint32_t rep = 1; rep <= 5; ++rep) {
            ilc_path_t p = ilc_path_make(ILC_SHAPE_D_COMPLEX, rep, 0.0003, 0.005, 0.6);
            run_rep(&r, &p);
            end_rep(&r, false);
            ilc_path_free(&p);
            worst = r.max_sum_diff > worst ? r.max_sum_diff : worst;
        }
        printf("   lambda = %.1f: max |firmware - double sums| = %.2e N\n", lambdas[L], worst);
        /* weights differ by a few Q16 LSB (ilc_locate), values by Q24 rounding */
        assert_true(worst < 1e-3);
        ilc_sums_free(r.sm);
        free(r.st);
    }
}

static void test_map_disturbance_with_noise_converges(void **unused)
{
    (void)unused;
    double law[50];
    literal_law(0.5, 50, law);
    for (int L = 0; L < 2; ++L) {
        const double lam = L == 0 ? 0.0 : 1.0;
        const ilc_config_t c = paper_cfg(lam);
        run_t r;
        memset(&r, 0, sizeof r);
        r.cfg = &c;
        r.st = malloc(sizeof *r.st);
        ilc_init(&c, r.st);
        r.dist = DIST_MAP;
        r.noise_n = 0.1;
        r.rng = 4242;
        double rms[50];
        for (uint32_t rep = 1; rep <= 50; ++rep) {
            /* the F rectangle at half size (60 × 40 mm) keeps 50 repetitions quick */
            ilc_path_t p = ilc_path_make(ILC_SHAPE_F_RECT, rep, 0.0003, 0.005, 0.5);
            run_rep(&r, &p);
            end_rep(&r, false);
            ilc_path_free(&p);
            rms[rep - 1] = r.rms;
            if (getenv("ILC_TEST_VERBOSE")) {
                printf("   k=%u rms %.4f\n", rep, r.rms);
            }
        }
        printf("   lambda = %.0f: RMS/RMS_1 at k = 2, 5, 10, 20, 50: %.3f %.3f %.3f %.3f %.3f"
               " (law %.3f %.3f %.3f %.3f %.3f)\n",
               lam, rms[1] / rms[0], rms[4] / rms[0], rms[9] / rms[0], rms[19] / rms[0],
               rms[49] / rms[0], L ? law[1] : 0.5, L ? law[4] : pow(0.5, 4),
               L ? law[9] : pow(0.5, 9), L ? law[19] : pow(0.5, 19), L ? law[49] : pow(0.5, 49));
        if (L == 0) {
            assert_true(rms[9] <= 0.10 * rms[0]);
        } else {
            /* the averaging law, plus the noise floor (σ/RMS_1 ≈ 0.05, added in quadrature) */
            for (int k = 1; k < 50; ++k) {
                const double floor_ = 0.1 / rms[0];
                const double expect = sqrt(law[k] * law[k] + floor_ * floor_);
                assert_true(fabs(rms[k] / rms[0] - expect) < 0.02 + 0.1 * expect);
            }
        }
        /* neither grows: no upward drift (mean of 41–50 ≤ 1.05 × mean of 11–20) and no
         * repetition after the 10th beyond 2 × that mean (an unstable learner fails both).
         * λ = 0 has isolated spikes (here 1.6× at k = 21): it forgets every cell the previous
         * repetition did not visit, and jitter visits some (docs/ilc.md, the λ choice). */
        double m_early = 0, m_late = 0;
        for (int k = 10; k < 20; ++k) {
            m_early += rms[k] / 10;
        }
        for (int k = 40; k < 50; ++k) {
            m_late += rms[k] / 10;
        }
        assert_true(m_late <= 1.05 * m_early);
        for (int k = 10; k < 50; ++k) {
            assert_true(rms[k] <= 2.0 * m_early);
        }
        free(r.st);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sparse_bit_identical_to_dense_six_shapes),
        cmocka_unit_test(test_constant_disturbance_literal_and_eq3),
        cmocka_unit_test(test_averages_are_the_sums_law_with_jitter),
        cmocka_unit_test(test_map_disturbance_with_noise_converges),
    };
    return cmocka_run_group_tests_name("ilc_paths", tests, NULL, NULL);
}
