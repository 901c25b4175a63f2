/*
 * test_ilc.c — the ILC's equations one by one (eqs. 7–15 of the seed paper, firmware/core/ilc.h),
 * the store's behaviour (bounded probing, full, compaction) and the config check.
 * Paths over the six workpieces and the convergence laws: test_ilc_paths.c.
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

static ilc_config_t paper_cfg(void)
{
    return ilc_paper_config(FIX_Q16_ONE);
}

static ilc_state_t *new_state(const ilc_config_t *c)
{
    ilc_state_t *st = malloc(sizeof *st);
    assert_non_null(st);
    assert_int_equal(ilc_init(c, st), ILC_OK);
    return st;
}

/* the smallest binary angle whose grid coordinate (eq. 7, in cell units) is ≥ qt (q2) or tt (θr),
 * so that integer coordinates land exactly on cell centres */
static bang_t q2_at(const ilc_config_t *c, double qt)
{
    const double span = (double)c->q2_max - (double)c->q2_min;
    return (bang_t)(int32_t)ceil((double)c->q2_min + qt / c->n1 * span);
}
static bang_t tr_at(const ilc_config_t *c, double tt)
{
    double t = fmod(tt, (double)c->n2);
    if (t < 0) {
        t += c->n2;
    }
    return (bang_t)(uint32_t)ceil(t / c->n2 * FIXCONV_TWO_POW32);
}

static uint64_t rng = 0x1234567887654321ull;
static uint32_t rnd32(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}

/* ---- eqs. 10–11 ---- */

static void test_weights_sum_to_one_and_match_double(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    double max_err = 0;
    for (int n = 0; n < 200000; ++n) {
        const bang_t q2 = (bang_t)(rnd32() % (uint32_t)c.q2_max);
        const bang_t tr = rnd32();
        ilc_where_t wh;
        ilc_locate(&c, q2, tr, &wh);
        uint32_t sum = 0;
        for (int k = 0; k < 4; ++k) {
            sum += wh.w[k];
        }
        assert_int_equal(sum, 65536u); /* Σw = 1 exactly (eq. 11) */
        double wd[4];
        ilc_sums_weights(&c, fixconv_rad_s32((int32_t)q2), fixconv_rad(tr), wd);
        for (int k = 0; k < 4; ++k) {
            const double e = fabs(wh.w[k] / 65536.0 - wd[k]);
            max_err = e > max_err ? e : max_err;
        }
    }
    /* floor + one rounded sqrt per corner: a few LSB of Q16 */
    assert_true(max_err < 8.0 / 65536.0);
}

static void test_weights_vanish_beyond_one_cell(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_where_t wh;
    /* at a cell centre: all weight on that cell, the three others are at distance ≥ 1 */
    ilc_locate(&c, q2_at(&c, 100.0), tr_at(&c, 50.0), &wh);
    assert_int_equal(wh.i, 100);
    assert_int_equal(wh.j, 50);
    assert_int_equal(wh.w[0], 65536u);
    assert_int_equal(wh.w[1], 0u);
    assert_int_equal(wh.w[2], 0u);
    assert_int_equal(wh.w[3], 0u);
    /* half way along q2 on a row of centres: two cells at 0.5, the diagonal ones at 1.118 */
    ilc_locate(&c, q2_at(&c, 100.5), tr_at(&c, 50.0), &wh);
    assert_true(abs((int)wh.w[0] - 32768) <= 1);
    assert_true(abs((int)wh.w[2] - 32768) <= 1);
    assert_int_equal(wh.w[1], 0u);
    assert_int_equal(wh.w[3], 0u);
    /* every corner at distance ≥ 1 has weight exactly 0, and weight decreases with distance */
    for (int n = 0; n < 100000; ++n) {
        ilc_locate(&c, (bang_t)(rnd32() % (uint32_t)c.q2_max), rnd32(), &wh);
        for (int k = 0; k < 4; ++k) {
            if (wh.d[k] >= 65536u) {
                assert_int_equal(wh.w[k], 0u);
            } else {
                assert_true(wh.w[k] > 0u || wh.d[k] > 65000u);
            }
            for (int m = 0; m < 4; ++m) {
                if (wh.d[k] + 2u < wh.d[m]) {
                    assert_true(wh.w[k] + 1u >= wh.w[m]);
                }
            }
        }
    }
    /* learning at one point touches only the cells of positive weight */
    ilc_state_t *st = new_state(&c);
    q16_t dfn;
    ilc_locate(&c, q2_at(&c, 200.3), tr_at(&c, 10.2), &wh);
    ilc_step(&c, st, q2_at(&c, 200.3), tr_at(&c, 10.2), 15 * FIX_Q16_ONE, true, &dfn);
    uint32_t expect = 0;
    for (int k = 0; k < 4; ++k) {
        expect += wh.w[k] != 0u;
        const int32_t s = ilc_find(st, ilc_key(&c, wh.ci[k], wh.cj[k]));
        assert_true((wh.w[k] != 0u) == (s >= 0));
    }
    assert_int_equal(st->cells_used, expect);
    free(st);
}

/* ---- eqs. 7–9 ---- */

static void test_thetar_wraps_across_zero(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_where_t wh;
    ilc_locate(&c, q2_at(&c, 300.5), UINT32_MAX, &wh); /* θr just below 2π */
    assert_int_equal(wh.j, 359);
    assert_int_equal(wh.cj[0], 359);
    assert_int_equal(wh.cj[1], 0); /* j̃ + 1 wraps */
    assert_true(wh.w[1] > 30000u); /* the cell across 0 gets ~half the weight */
    /* θ − q1 wraps for free in binary angles: θ = 1°, q1 = 3° gives θr = 358° */
    const bang_t tr = FIX_BANG_RATIO(1, 360) - FIX_BANG_RATIO(3, 360);
    ilc_locate(&c, q2_at(&c, 300.5), tr, &wh);
    assert_int_equal(wh.j, 358);
    /* learn at θr = 359.7°, read back at 0.3° and 359.7°: continuous across the seam */
    ilc_state_t *st = new_state(&c);
    q16_t dfn;
    for (int n = 0; n < 100; ++n) {
        ilc_step(&c, st, q2_at(&c, 300.0), tr_at(&c, 359.7), 16 * FIX_Q16_ONE, true, &dfn);
        ilc_step(&c, st, q2_at(&c, 300.0), tr_at(&c, 0.3), 16 * FIX_Q16_ONE, true, &dfn);
    }
    ilc_end_repetition(&c, st, false);
    q16_t a, b;
    ilc_step(&c, st, q2_at(&c, 300.0), tr_at(&c, 359.9), 20 * FIX_Q16_ONE, false, &a);
    ilc_step(&c, st, q2_at(&c, 300.0), tr_at(&c, 0.1), 20 * FIX_Q16_ONE, false, &b);
    /* e = 4 N everywhere, Δf = 0 in rep 1, g = 0.5 → 2 N on both sides of θr = 0 */
    assert_true(abs(a - 2 * FIX_Q16_ONE) <= 2);
    assert_true(abs(b - 2 * FIX_Q16_ONE) <= 2);
    free(st);
}

static void test_q2_clamped_at_bounds(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_where_t wh;
    ilc_locate(&c, (bang_t)c.q2_max, tr_at(&c, 10.5), &wh); /* exactly q2max: q̃2 = N1 */
    assert_int_equal(wh.i, 700);
    assert_int_equal(wh.fx, 0);
    assert_int_equal(wh.w[2], 0u); /* row N1 + 1 is at distance ≥ 1 */
    assert_int_equal(wh.w[3], 0u);
    ilc_locate(&c, (bang_t)(c.q2_max + 1000000), tr_at(&c, 10.5), &wh); /* beyond: clamped */
    assert_int_equal(wh.i, 700);
    assert_int_equal(wh.fx, 0);
    ilc_locate(&c, fix_bang_from_s32(-1000000), tr_at(&c, 10.5), &wh); /* below q2min */
    assert_int_equal(wh.i, 0);
    assert_int_equal(wh.fx, 0);
    /* negative grid bounds work the same (elbow on the other side) */
    ilc_config_t n = c;
    n.q2_min = -(int32_t)FIX_BANG_RATIO(170, 360);
    n.q2_max = 0;
    ilc_locate(&n, fix_bang_from_s32(n.q2_min / 2), tr_at(&n, 0.0), &wh);
    assert_int_equal(wh.i, 350);
    /* learning at the bound never creates a cell in row N1 + 1 */
    ilc_state_t *st = new_state(&c);
    q16_t dfn;
    for (int n2 = 0; n2 < 360; ++n2) {
        ilc_step(&c, st, (bang_t)(c.q2_max + 5000), tr_at(&c, n2 + 0.5), 15 * FIX_Q16_ONE, true,
                 &dfn);
    }
    for (uint32_t j = 0; j < 360; ++j) {
        assert_int_equal(ilc_find(st, ilc_key(&c, 701, j)), -1);
        assert_true(ilc_find(st, ilc_key(&c, 700, j)) >= 0);
    }
    free(st);
}

/* ---- eqs. 12–15 ---- */

static void test_empty_cells_read_zero(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_state_t *st = new_state(&c);
    q16_t dfn = 123;
    for (int n = 0; n < 1000; ++n) { /* empty tables: no correction anywhere */
        ilc_step(&c, st, (bang_t)(rnd32() % (uint32_t)c.q2_max), rnd32(), 10 * FIX_Q16_ONE, false,
                 &dfn);
        assert_int_equal(dfn, 0);
    }
    /* learn at one cell centre; a point whose 2×2 holds it with weight w reads w·value, a
     * far point reads 0 (the cell's neighbours are empty, not unknown) */
    ilc_step(&c, st, q2_at(&c, 50.0), tr_at(&c, 50.0), 16 * FIX_Q16_ONE, true, &dfn);
    ilc_end_repetition(&c, st, false);
    ilc_step(&c, st, q2_at(&c, 50.0), tr_at(&c, 50.0), 20 * FIX_Q16_ONE, false, &dfn);
    assert_int_equal(dfn, 2 * FIX_Q16_ONE); /* 0 + 0.5·4 N */
    ilc_step(&c, st, q2_at(&c, 50.5), tr_at(&c, 50.0), 20 * FIX_Q16_ONE, false, &dfn);
    assert_true(abs(dfn - FIX_Q16_ONE) <= 1); /* weight 0.5 on the learned cell */
    assert_int_equal(st->last_hits, 1);
    ilc_step(&c, st, q2_at(&c, 52.0), tr_at(&c, 50.0), 20 * FIX_Q16_ONE, false, &dfn);
    assert_int_equal(dfn, 0);
    assert_int_equal(st->last_hits, 0);
    free(st);
}

static void test_averages_of_repeated_visits(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_state_t *st = new_state(&c);
    const bang_t q2 = q2_at(&c, 123.0), tr = tr_at(&c, 77.0);
    const uint32_t key = ilc_key(&c, 123, 77);
    q16_t dfn;
    /* one repetition: errors 1, 2, 6 N at the same cell centre → E/W = 3 N */
    ilc_step(&c, st, q2, tr, 19 * FIX_Q16_ONE, true, &dfn);
    ilc_step(&c, st, q2, tr, 18 * FIX_Q16_ONE, true, &dfn);
    ilc_step(&c, st, q2, tr, 14 * FIX_Q16_ONE, true, &dfn);
    int32_t s = ilc_find(st, key);
    assert_true(s >= 0);
    assert_true(abs(st->slot[s].cur.e - 3 * FIX_Q24_ONE) <= 2);
    assert_int_equal(st->slot[s].cur.w, 3u * 65536u);
    assert_int_equal(st->slot[s].prev.w, 0u); /* rep 1 does not read what it writes */
    ilc_end_repetition(&c, st, false);
    /* rep 2: correction = 0 + 0.5·3 = 1.5 N; visit twice with error 1 N */
    ilc_step(&c, st, q2, tr, 19 * FIX_Q16_ONE, true, &dfn);
    assert_true(abs(dfn - FIX_Q16_RATIO(3, 2)) <= 1);
    ilc_step(&c, st, q2, tr, 19 * FIX_Q16_ONE, true, &dfn);
    ilc_end_repetition(&c, st, false);
    /* λ = 1: averages over both repetitions, weighted by W:
     *   E/W = (1 + 2 + 6 + 1 + 1)/5 = 2.2 N, ΔF/W = (0 + 0 + 0 + 1.5 + 1.5)/5 = 0.6 N */
    s = ilc_find(st, key);
    assert_true(fabs(fixconv_from_q24(st->slot[s].prev.e) - 2.2) < 1e-6);
    assert_true(fabs(fixconv_from_q24(st->slot[s].prev.df) - 0.6) < 1e-6);
    assert_int_equal(st->slot[s].prev.w, 5u * 65536u);
    ilc_step(&c, st, q2, tr, 20 * FIX_Q16_ONE, false, &dfn); /* eq. 13: 0.6 + 0.5·2.2 */
    assert_true(fabs(fixconv_from_q16(dfn) - 1.7) < 2e-5);
    free(st);
}

static void test_lambda_memory(void **unused)
{
    (void)unused;
    ilc_config_t c = paper_cfg();
    const bang_t q2 = q2_at(&c, 10.0), tr = tr_at(&c, 10.0);
    const double lam[3] = {0.0, 0.5, 1.0};
    for (int L = 0; L < 3; ++L) {
        c.lambda = (int32_t)(lam[L] * 65536);
        ilc_state_t *st = new_state(&c);
        q16_t dfn;
        ilc_step(&c, st, q2, tr, 16 * FIX_Q16_ONE, true, &dfn); /* rep 1: e = 4, Δf = 0 */
        ilc_end_repetition(&c, st, false);
        ilc_step(&c, st, q2, tr, 19 * FIX_Q16_ONE, true, &dfn); /* rep 2: e = 1, Δf = 2 */
        assert_int_equal(dfn, 2 * FIX_Q16_ONE);
        ilc_end_repetition(&c, st, false);
        const ilc_cell_t *p = &st->slot[ilc_find(st, ilc_key(&c, 10, 10))].prev;
        /* sums: E = λ·4 + 1, W = λ + 1 → E/W; ΔF = λ·0 + 2 */
        const double W = lam[L] + 1, E = (lam[L] * 4 + 1) / W, D = 2 / W;
        assert_true(fabs(p->w / 65536.0 - W) < 1e-4);
        assert_true(fabs(fixconv_from_q24(p->e) - E) < 1e-6);
        assert_true(fabs(fixconv_from_q24(p->df) - D) < 1e-6);
        /* λ = 0 is eq. 3: Δf³ = Δf² + g·e² = 2 + 0.5 */
        ilc_step(&c, st, q2, tr, 20 * FIX_Q16_ONE, false, &dfn);
        assert_true(fabs(fixconv_from_q16(dfn) - (D + 0.5 * E)) < 2e-5);
        /* a repetition that does not visit the cell: λ = 0 forgets it, the others keep it */
        ilc_end_repetition(&c, st, false);
        assert_true((ilc_find(st, ilc_key(&c, 10, 10)) < 0) == (L == 0));
        free(st);
    }
}

static void test_learning_gates_and_faulted_repetition(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_state_t *st = new_state(&c);
    const bang_t q2 = q2_at(&c, 400.25), tr = tr_at(&c, 200.75);
    q16_t dfn;
    ilc_step(&c, st, q2, tr, 16 * FIX_Q16_ONE, false, &dfn); /* learn_enable false */
    assert_int_equal(st->cells_used, 0);
    assert_false(st->last_learned);
    ilc_step(&c, st, q2, tr, FIX_Q16_ONE, true, &dfn); /* 1 N < contact threshold 2 N */
    assert_int_equal(st->cells_used, 0);
    ilc_step(&c, st, q2, tr, 16 * FIX_Q16_ONE, true, &dfn); /* in contact: learned */
    assert_true(st->last_learned);
    assert_int_equal(st->last_err, 4 * FIX_Q16_ONE); /* vs the NOMINAL 20 N */
    assert_int_equal(st->cells_used, 3);             /* (401, 200) is at distance 1.06: weight 0 */
    ilc_end_repetition(&c, st, false);
    ilc_state_t *snap = malloc(sizeof *snap);
    memcpy(snap, st, sizeof *st);
    /* rep 2 learns elsewhere and here, then faults: nothing of it is kept */
    for (int n = 0; n < 50; ++n) {
        ilc_step(&c, st, q2_at(&c, 10 + n), tr_at(&c, 3 * n), 5 * FIX_Q16_ONE, true, &dfn);
        ilc_step(&c, st, q2, tr, 10 * FIX_Q16_ONE, true, &dfn);
        /* the error uses the nominal set-point even though the applied one is 20 + Δf */
        assert_int_equal(st->last_err, 10 * FIX_Q16_ONE);
    }
    assert_true(st->cells_used > 4);
    ilc_end_repetition(&c, st, true);
    assert_int_equal(st->reps_faulted, 1);
    assert_int_equal(st->reps_learned, 1);
    assert_int_equal(st->cells_used, 3);
    assert_memory_equal(st->slot, snap->slot, sizeof st->slot);
    free(snap);
    free(st);
}

static void test_correction_clamped(void **unused)
{
    (void)unused;
    ilc_config_t c = paper_cfg();
    c.corr_limit = 3 * FIX_Q16_ONE;
    ilc_state_t *st = new_state(&c);
    q16_t dfn;
    ilc_step(&c, st, q2_at(&c, 5), tr_at(&c, 5), 0 + 3 * FIX_Q16_ONE, true, &dfn); /* e = 17 */
    ilc_end_repetition(&c, st, false);
    ilc_step(&c, st, q2_at(&c, 5), tr_at(&c, 5), 20 * FIX_Q16_ONE, true, &dfn);
    assert_int_equal(dfn, 3 * FIX_Q16_ONE); /* 8.5 N clamped to 3 N, and 3 N is what is stored */
    const int32_t s = ilc_find(st, ilc_key(&c, 5, 5));
    assert_int_equal(st->slot[s].cur.df, 3 * FIX_Q24_ONE);
    free(st);
}

/* ---- the representation: bounded, the same law ---- */

static void test_merge_saturates_weight_not_average(void **unused)
{
    (void)unused;
    ilc_cell_t a = {FIX_Q24_ONE, -FIX_Q24_ONE, UINT32_MAX - 10u};
    assert_true(ilc_cell_merge(&a, 3 * FIX_Q24_ONE, FIX_Q24_ONE, 65536u));
    assert_int_equal(a.w, UINT32_MAX);
    /* the new sample counts w/(W + w) ≈ 1/65536 */
    assert_true(a.df > FIX_Q24_ONE && a.df < FIX_Q24_ONE + 2 * FIX_Q24_ONE / 60000);
    /* extreme averages never overflow */
    ilc_cell_t b = {INT32_MAX, INT32_MIN, 1u};
    assert_false(ilc_cell_merge(&b, INT32_MIN, INT32_MAX, UINT32_MAX - 1u));
    /* the Q30 fraction w/(W+w) is floored: ≤ |difference|·2^-30 = 4 LSB at full scale */
    assert_true(b.df <= INT32_MIN + 5);
    assert_true(b.e >= INT32_MAX - 5);
    /* a million repetitions at one cell: W saturates, the value keeps the law's average */
    ilc_cell_t c = {0, 0, 0};
    uint32_t sat = 0;
    for (int k = 0; k < 1000000; ++k) {
        sat += ilc_cell_merge(&c, (k & 1) ? 2 * FIX_Q24_ONE : 0, FIX_Q24_ONE, 200u * 65536u);
    }
    assert_true(sat > 0);
    assert_int_equal(c.w, UINT32_MAX);
    assert_true(fabs(fixconv_from_q24(c.df) - 1.0) < 0.01);
    assert_true(fabs(fixconv_from_q24(c.e) - 1.0) < 1e-6);
}

/* ---- the store ---- */

static void test_store_full_keeps_learned_cells(void **unused)
{
    (void)unused;
    const ilc_config_t c = paper_cfg();
    ilc_state_t *st = new_state(&c);
    ilc_dense_t *d = ilc_dense_new(&c);
    q16_t dfn;
    /* learn at cell centres of distinct cells until the store refuses new ones */
    uint32_t n = 0;
    for (uint32_t i = 0; i < 700 && !st->full; i += 2) {
        for (uint32_t j = 0; j < 360 && !st->full; j += 3) {
            const q16_t f = (q16_t)(FIX_Q16_ONE * (10 + (int)((i + j) % 7)));
            ilc_step(&c, st, q2_at(&c, i), tr_at(&c, j), f, true, &dfn);
            (void)ilc_dense_step(d, q2_at(&c, i), tr_at(&c, j), f, true);
            n++;
        }
    }
    assert_true(st->full);
    assert_int_equal(st->samples_dropped, 1);
    printf("   store full after %u cells of %u slots (%.1f %%)\n", st->cells_used,
           (unsigned)ILC_SLOTS, 100.0 * st->cells_used / ILC_SLOTS);
    assert_true(st->cells_used > (ILC_SLOTS * 3u) / 4u); /* bounded probing fills ≥ 75 % */
    ilc_state_t *snap = malloc(sizeof *snap);
    memcpy(snap, st, sizeof *st);
    /* keep trying new cells: none is added, none of the learned cells changes */
    for (uint32_t k = 0; k < 5000; ++k) {
        ilc_step(&c, st, q2_at(&c, 1 + 2 * (k % 349)), tr_at(&c, 1 + 3 * (k % 119)),
                 FIX_Q16_ONE * 5, true, &dfn);
    }
    assert_int_equal(st->cells_used, snap->cells_used);
    assert_true(st->samples_dropped > 1000);
    for (uint32_t s = 0; s < ILC_SLOTS; ++s) {
        assert_int_equal(st->slot[s].key, snap->slot[s].key);
        assert_memory_equal(&st->slot[s].cur, &snap->slot[s].cur, sizeof(ilc_cell_t));
        /* and what it kept is what the dense layout has for that cell */
        if (st->slot[s].key != 0) {
            const uint32_t key = st->slot[s].key - 1;
            const ilc_cell_t dc = ilc_dense_cell(d, key / 360, key % 360, false);
            assert_memory_equal(&dc, &st->slot[s].cur, sizeof dc);
        }
    }
    /* the end of the repetition clears the flag; the cells stay */
    ilc_end_repetition(&c, st, false);
    assert_false(st->full);
    assert_int_equal(st->samples_dropped, 0);
    assert_int_equal(st->cells_used, snap->cells_used);
    assert_true(st->dropped_total > 1000);
    free(snap);
    ilc_dense_free(d);
    free(st);
}

static void test_store_compaction_keeps_every_cell_findable(void **unused)
{
    (void)unused;
    ilc_config_t c = paper_cfg();
    c.lambda = 0; /* every repetition forgets the cells it did not visit */
    ilc_state_t *st = new_state(&c);
    static uint8_t present[702 * 360];
    q16_t dfn;
    for (int rep = 0; rep < 30; ++rep) {
        memset(present, 0, sizeof present);
        const uint32_t base = (uint32_t)rep * 17u;
        for (int n = 0; n < 200; ++n) { /* ≤ 800 cells, + as many from the last repetition */
            const uint32_t i = (base + rnd32() % 60u) % 700u, j = rnd32() % 360u;
            const bang_t q2 = q2_at(&c, i + 0.01 * (rnd32() % 100u));
            const bang_t tr = tr_at(&c, j + 0.01 * (rnd32() % 100u));
            ilc_step(&c, st, q2, tr, 15 * FIX_Q16_ONE, true, &dfn);
            ilc_where_t wh;
            ilc_locate(&c, q2, tr, &wh);
            for (int k = 0; k < 4; ++k) {
                if (wh.w[k] != 0u) {
                    present[wh.ci[k] * 360u + wh.cj[k]] = 1;
                }
            }
        }

        assert_false(st->full);
        ilc_end_repetition(&c, st, false);
        uint32_t count = 0;
        for (uint32_t k = 0; k < 702u * 360u; ++k) {
            if (present[k]) {
                count++;
                assert_true(ilc_find(st, k + 1) >= 0);
            }
        }
        assert_int_equal(st->cells_used, count);
        /* probe invariant: every key within ILC_PROBE_MAX of home, no hole in between */
        for (uint32_t s = 0; s < ILC_SLOTS; ++s) {
            if (st->slot[s].key == 0) {
                continue;
            }
            const uint32_t h = ilc_home(st->slot[s].key);
            assert_true(h <= s && s - h < ILC_PROBE_MAX);
            for (uint32_t t = h; t < s; ++t) {
                assert_int_not_equal(st->slot[t].key, 0);
            }
        }
    }
    free(st);
}

static void test_commit_spread_over_ticks_is_identical(void **unused)
{
    (void)unused;
    const uint32_t chunks[3] = {1, 7, 100};
    ilc_config_t c = paper_cfg();
    c.lambda = 16384; /* 0.25: merges, scaling and removals all happen */
    ilc_state_t *ref = new_state(&c);
    ilc_state_t *st = malloc(sizeof *st);
    q16_t dfn;
    /* two repetitions over partly different cells, then the one to close */
    for (int rep = 0; rep < 12; ++rep) {
        for (int n = 0; n < 300; ++n) {
            ilc_step(&c, ref, q2_at(&c, 100 + (rep * 7 + n) % 40 + 0.3), tr_at(&c, n * 1.3),
                     (q16_t)(FIX_Q16_ONE * (15 + n % 5)), true, &dfn);
        }
        if (rep < 11) {
            ilc_end_repetition(&c, ref, false);
        }
    }
    for (int k = 0; k < 3; ++k) {
        memcpy(st, ref, sizeof *st);
        assert_int_equal(ilc_end_repetition_begin(&c, st, false), ILC_OK);
        assert_int_equal(ilc_end_repetition_begin(&c, st, false), ILC_ERR_BUSY);
        uint32_t ticks = 0;
        while (!ilc_commit_step(&c, st, chunks[k])) {
            ticks++;
            assert_true(ilc_committing(st));
            dfn = 123;
            /* meanwhile: no correction, nothing learned, no save */
            assert_int_equal(
                ilc_step(&c, st, q2_at(&c, 110), tr_at(&c, 5), 10 * FIX_Q16_ONE, true, &dfn),
                ILC_ERR_BUSY);
            assert_int_equal(dfn, 0);
            assert_true(ticks <= 2 * ILC_SLOTS + 2);
        }
        assert_int_equal(ticks + 1, (2 * ILC_SLOTS + 2 + chunks[k] - 1) / chunks[k]);
        ilc_state_t *blk = malloc(sizeof *blk);
        memcpy(blk, ref, sizeof *blk);
        ilc_end_repetition(&c, blk, false);
        blk->last_learned = false; /* the only difference: the BUSY steps' telemetry */
        assert_memory_equal(st, blk, sizeof *st);
        free(blk);
    }
    free(st);
    free(ref);
}

/* ---- config ---- */

static void test_config_check_names_the_field(void **unused)
{
    (void)unused;
    const ilc_config_t good = paper_cfg();
    ilc_cfg_error_t err;
    assert_int_equal(ilc_config_check(&good, &err), ILC_OK);
    assert_null(err.field);
    static const char *const fields[] = {
        "gain",   "gain",       "lambda",         "lambda",     "n1",      "n1",     "n2",
        "q2_max", "fn_nominal", "fn_contact_min", "corr_limit", "link1_m", "link2_m"};
    for (size_t k = 0; k < sizeof fields / sizeof fields[0]; ++k) {
        ilc_config_t bad = good;
        switch (k) {
        case 0: bad.gain = -1; break;
        case 1: bad.gain = 3 * FIX_Q16_ONE; break;
        case 2: bad.lambda = 65537; break;
        case 3: bad.lambda = -1; break;
        case 4: bad.n1 = 0; break;
        case 5: bad.n1 = 5000; break;
        case 6: bad.n2 = 3; break;
        case 7: bad.q2_max = bad.q2_min; break;
        case 8: bad.fn_nominal = 0; break;
        case 9: bad.fn_contact_min = 21 * FIX_Q16_ONE; break;
        case 10: bad.corr_limit = 0; break;
        case 11: bad.link1_m = 0; break;
        default: bad.link2_m = -5; break;
        }
        assert_int_equal(ilc_config_check(&bad, &err), ILC_ERR_RANGE);
        assert_string_equal(err.field, fields[k]);
        assert_true(err.value < err.min || err.value > err.max);
    }
    assert_int_equal(ilc_config_check(NULL, &err), ILC_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_weights_sum_to_one_and_match_double),
        cmocka_unit_test(test_weights_vanish_beyond_one_cell),
        cmocka_unit_test(test_thetar_wraps_across_zero),
        cmocka_unit_test(test_q2_clamped_at_bounds),
        cmocka_unit_test(test_empty_cells_read_zero),
        cmocka_unit_test(test_averages_of_repeated_visits),
        cmocka_unit_test(test_lambda_memory),
        cmocka_unit_test(test_learning_gates_and_faulted_repetition),
        cmocka_unit_test(test_correction_clamped),
        cmocka_unit_test(test_merge_saturates_weight_not_average),
        cmocka_unit_test(test_store_full_keeps_learned_cells),
        cmocka_unit_test(test_store_compaction_keeps_every_cell_findable),
        cmocka_unit_test(test_commit_spread_over_ticks_is_identical),
        cmocka_unit_test(test_config_check_names_the_field),
    };
    return cmocka_run_group_tests_name("ilc", tests, NULL, NULL);
}
