/*
 * test_ilc_path.c — the contour-position ILC (firmware/core/ilc_path.h):
 *  - re-synchronisation: a repetition that starts 5 mm early or 5 mm late (and 20 µm beside the
 *    first one's path) reads the same cells at the same places; early, the ticks before the
 *    stored start are off path; 4.5 mm late one tick "seeking" moves the ±16-cell window; 5 mm
 *    and 30 mm late (beyond the window) the full re-search finds the place within 19 ticks;
 *  - no learning in the force ramp (learn = false) and a faulted repetition changes nothing;
 *  - the Q filter's frequency response against the double reference's |H(f)|;
 *  - fixed point against the double-precision reference (tests/ref/ilc_path_ref.cc) over 6
 *    closed-loop repetitions of a plant with a delay, a repeating disturbance and noise, within
 *    a stated bound; and the learning cuts the error;
 *  - the repeatability weight: a disturbance that changes sign every repetition is not learned;
 *  - the commit spread over ticks gives the same bits; the end of the store (uncorrected);
 *  - bad configurations refused naming the field;
 *  - the learners' fast arithmetic (ilc_arith.h) gives the general functions' results on
 *    edge and random inputs (the same bits);
 *  - persistence: round trip, the index mismatch refused both ways (image loaders and the
 *    POSIX file layer, with its message), another learner or geometry or a corrupt image
 *    refused, the state left empty.
 */
#define _XOPEN_SOURCE 700 /* POSIX 2008 and mrand48 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "fixconv.h"
#include "ilc_dense.h"
#include "ilc_arith.h"
#include "ilc_file.h"
#include "ilc_path.h"
#include "ilc_path_ref.h"
#include "ilc_persist.h"

static const double kPi = 3.14159265358979323846;

/* the circle the probe traces: centre (0.35, 0.10) m, radius 45 mm (disk C), 10 mm/s */
static const double kCx = 0.35, kCy = 0.10, kR = 0.045, kV = 0.01;
static const double kCell = 0.25e-3;
static double g_v = 0.01; /* probe speed of run_rep [m/s] */

static ilc_path_config_t path_cfg(double rep_floor)
{
    ilc_path_config_t c;
    memset(&c, 0, sizeof c);
    c.gain = fixconv_q16(0.5);
    c.fn_nominal = fixconv_q16(20.0);
    c.fn_contact_min = fixconv_q16(5.0);
    c.corr_limit = fixconv_q16(10.0);
    c.cell_m = fixconv_q24(kCell);
    c.tol_m = fixconv_q24(1e-3);
    c.lead_q8 = ilc_path_lead_q8(20u, fixconv_q24(kV), c.cell_m);
    c.qf_m = ilc_path_qf_m_from_cut(fixconv_q16(0.5), c.cell_m);
    c.rep_floor = fixconv_q16(rep_floor);
    c.link1_m = fixconv_q24(0.33);
    c.link2_m = fixconv_q24(0.33);
    return c;
}

static ilcp_ref_cfg_t ref_cfg(const ilc_path_config_t *c)
{
    ilcp_ref_cfg_t r;
    r.gain = fixconv_from_q16(c->gain);
    r.fn_nominal = fixconv_from_q16(c->fn_nominal);
    r.fn_min = fixconv_from_q16(c->fn_contact_min);
    r.corr_limit = fixconv_from_q16(c->corr_limit);
    r.cell = fixconv_from_q24(c->cell_m);
    r.tol = fixconv_from_q24(c->tol_m);
    r.lead = c->lead_q8 / 256.0;
    r.qf_m = c->qf_m;
    r.rep_floor = fixconv_from_q16(c->rep_floor);
    r.max_cells = (int)ILC_PATH_CELLS;
    r.window = (int)ILC_PATH_WINDOW;
    return r;
}

/* probe position at arc σ [m] from the first repetition's start, `lat` outward [m] */
static void circle(double sigma, double lat, q24_t *x, q24_t *y)
{
    const double ph = sigma / kR;
    *x = fixconv_q24(kCx + (kR + lat) * cos(ph));
    *y = fixconv_q24(kCy + (kR + lat) * sin(ph));
}

/* the repeating disturbance [N] at arc σ, and a deterministic noise */
static double disturbance(double sigma)
{
    return 2.0 * sin(2.0 * kPi * sigma / 0.020) + 1.5 * sin(2.0 * kPi * sigma / 0.007 + 0.4);
}

static double noise(unsigned *seed)
{
    *seed = *seed * 1103515245u + 12345u;
    return ((double)((*seed >> 8) & 0xFFFFu) / 65535.0 - 0.5) * 0.1; /* ±0.05 N */
}

#define DELAY 20 /* the plant answers the set-point 20 ticks late */
#define RAMP 200 /* force-ramp ticks: not learnable */

/* One closed-loop repetition on both learners: fn = fn_nom + u(t − DELAY) − d(σ) + noise;
 * returns the RMS error of the fixed learner after the ramp; *ref_rms the reference's. */
static double run_rep(const ilc_path_config_t *c, ilc_path_state_t *st, ilcp_ref_t *ref,
                      double start, double lat, int ticks, unsigned seed, double sign,
                      double *ref_rms)
{
    double uf[DELAY] = {0};
    double ur[DELAY] = {0};
    double se = 0.0, ser = 0.0;
    int ne = 0;
    ilc_path_run_start(st);
    if (ref != NULL) {
        ilcp_ref_run_start(ref);
    }
    for (int t = 0; t < ticks; ++t) {
        const double sigma = start + g_v * 1e-3 * t;
        q24_t x, y;
        circle(sigma, lat, &x, &y);
        const double nz = noise(&seed);
        const double d = sign * disturbance(sigma);
        const double fn = 20.0 + uf[t % DELAY] - d + nz;
        const bool learn = t >= RAMP;
        q16_t dfn = 0;
        assert_int_equal(ilc_path_step(c, st, x, y, fixconv_q16(fn), learn, &dfn), ILC_OK);
        uf[t % DELAY] = fixconv_from_q16(dfn);
        if (ref != NULL) {
            const double fnr = 20.0 + ur[t % DELAY] - d + nz;
            double s = 0.0;
            ur[t % DELAY] =
                ilcp_ref_step(ref, fixconv_from_q24(x), fixconv_from_q24(y), fnr, learn, &s);
            if (learn) {
                ser += (20.0 - fnr) * (20.0 - fnr);
            }
        }
        if (learn) {
            se += (20.0 - fn) * (20.0 - fn);
            ne++;
        }
    }
    if (ref_rms != NULL) {
        *ref_rms = sqrt(ser / ne);
    }
    return sqrt(se / ne);
}

/* ---- re-synchronisation ------------------------------------------------------------------ */

/* s seen at arc σ in a repetition that started at `start` (first tick ≥ σ) */
static void trace_s(const ilc_path_config_t *c, ilc_path_state_t *st, double start, double lat,
                    int ticks, int32_t *s_at, q16_t *u_at, uint8_t *where_at, int slots)
{
    ilc_path_run_start(st);
    for (int t = 0; t < ticks; ++t) {
        const double sigma = start + kV * 1e-3 * t;
        q24_t x, y;
        circle(sigma, lat, &x, &y);
        q16_t u = 0;
        assert_int_equal(ilc_path_step(c, st, x, y, fixconv_q16(20.0), false, &u), ILC_OK);
        const int k = (int)llround(sigma * 1e5); /* one slot per 10 µm of arc */
        const int slot = k + slots / 2;
        if (slot >= 0 && slot < slots) {
            s_at[slot] = st->last_s;
            u_at[slot] = u;
            where_at[slot] = st->last_where;
        }
    }
}

static void test_resync_early_late(void **unused)
{
    (void)unused;
    const ilc_path_config_t c = path_cfg(0.2);
    assert_int_equal(ilc_path_config_check(&c, NULL), ILC_OK);
    ilc_path_state_t *st = calloc(1, sizeof *st);
    ilc_path_init(st);
    /* repetition 1 lays 150 mm and learns the disturbance */
    (void)run_rep(&c, st, NULL, 0.0, 0.0, 15000, 1u, 1.0, NULL);
    assert_int_equal(ilc_path_end_repetition(&c, st, false), ILC_OK);
    assert_true(st->n_cells >= 599u && st->n_cells <= 601u);
    /* the cells are exactly one cell length apart */
    for (uint32_t i = 1; i < st->n_cells; ++i) {
        const double d = hypot(fixconv_from_q24(st->cell[i].x - st->cell[i - 1].x),
                               fixconv_from_q24(st->cell[i].y - st->cell[i - 1].y));
        assert_true(fabs(d - kCell) < 2e-7);
    }
    enum { SLOTS = 40000 };
    int32_t *s0 = calloc(SLOTS, sizeof *s0);
    int32_t *s1 = calloc(SLOTS, sizeof *s1);
    q16_t *u0 = calloc(SLOTS, sizeof *u0);
    q16_t *u1 = calloc(SLOTS, sizeof *u1);
    uint8_t *w0 = calloc(SLOTS, 1);
    uint8_t *w1 = calloc(SLOTS, 1);
    const double starts[2] = {-0.005, 0.005};
    for (int e = 0; e < 2; ++e) {
        /* 5 mm early / late, and 20 µm outside the first path */
        trace_s(&c, st, 0.0, 0.0, 14000, s0, u0, w0, SLOTS);
        trace_s(&c, st, starts[e], 20e-6, 14000, s1, u1, w1, SLOTS);
        int compared = 0;
        int before = 0;
        int off_start = 0; /* ticks off path in the first mm of a late start */
        for (int k = 0; k < SLOTS; ++k) {
            const double sigma = (k - SLOTS / 2) * 1e-5;
            if (sigma < starts[e] || sigma > starts[e] + 0.139) {
                continue;
            }
            off_start += (sigma < starts[e] + 1e-3 && w1[k] != ILC_PATH_ON);
            if (sigma < -2e-4) {
                before += (w1[k] == ILC_PATH_BEFORE); /* early: off path before the start */
                assert_int_not_equal(w1[k], ILC_PATH_ON);
                continue;
            }
            if (sigma < 1e-3 || sigma > 0.139 || sigma < starts[e] + 1e-3) {
                continue;
            }
            assert_int_equal(w1[k], ILC_PATH_ON);
            /* the same place reads the same cell: |Δs| ≤ 0.05 cell, the correction ≤ 5 mN */
            assert_true(labs((long)s1[k] - (long)s0[k]) <= 3277);
            assert_true(fabs(fixconv_from_q16(u1[k] - u0[k])) < 5e-3);
            /* and the index is the arc length from the first contact */
            assert_true(fabs(s0[k] / 65536.0 - sigma / kCell) < 0.1);
            compared++;
        }
        assert_true(compared > 10000);
        if (e == 0) {
            assert_true(before > 400);
        } else {
            /* 5 mm = 20 cells late, beyond the ±16-cell window and farther than tol_m from its
             * edge: lost, the full re-search (600 cells, 32 a tick) finds the place in 19 ticks */
            assert_true(off_start >= 1 && off_start <= 21);
        }
    }
    /* 4.5 mm late: the nearest point is the window's edge (4 mm), 0.5 mm away (≤ tol_m): one
     * tick "seeking" moves the window there, then the probe is on the path at the right cell */
    trace_s(&c, st, 0.0045, 0.0, 200, s1, u1, w1, SLOTS);
    {
        const int k0 = 450 + SLOTS / 2; /* the slot of the first tick */
        assert_int_equal(w1[k0], ILC_PATH_SEEKING);
        assert_int_equal(w1[k0 + 1], ILC_PATH_ON);
        assert_true(fabs(s1[k0 + 1] / 65536.0 - 0.00451 / kCell) < 0.1);
    }
    /* 30 mm late: beyond the ±16-cell window; the full re-search finds the place */
    trace_s(&c, st, 0.030, 0.0, 3000, s1, u1, w1, SLOTS);
    int lost = 0;
    for (int k = 0; k < SLOTS; ++k) {
        const double sigma = (k - SLOTS / 2) * 1e-5;
        if (sigma < 0.030 || sigma > 0.0595) {
            continue;
        }
        if (w1[k] != ILC_PATH_ON) {
            lost++;
            continue;
        }
        assert_true(fabs(s1[k] / 65536.0 - sigma / kCell) < 0.1);
    }
    assert_true(lost > 0 && lost < 40); /* a few ticks of re-search (19 × 32 cells) */
    free(s0);
    free(s1);
    free(u0);
    free(u1);
    free(w0);
    free(w1);
    free(st);
}

/* ---- no learning in the ramp, a faulted repetition changes nothing ------------------------- */

static void test_no_learning_ramp_or_fault(void **unused)
{
    (void)unused;
    const ilc_path_config_t c = path_cfg(0.2);
    ilc_path_state_t *st = calloc(1, sizeof *st);
    ilc_path_init(st);
    (void)run_rep(&c, st, NULL, 0.0, 0.0, 8000, 3u, 1.0, NULL);
    /* the ramp's 200 ticks (0.5 mm, cells 0–7) learned nothing */
    for (uint32_t i = 0; i < 7u; ++i) {
        assert_int_equal(st->cell[i].cnt, 0);
    }
    assert_true(st->cell[10].cnt > 0);
    assert_int_equal(st->ticks_learned, 8000u - RAMP);
    assert_int_equal(ilc_path_end_repetition(&c, st, false), ILC_OK);
    assert_int_equal(st->reps_learned, 1u);
    /* the corrections near the start come only from the Q filter's reach and the lead: the cells
     * that no learnable tick reached stay 0 */
    for (uint32_t i = 0; i + c.qf_m + 1u < 7u; ++i) {
        assert_int_equal(st->cell[i].a, 0);
    }
    ilc_path_state_t *before = malloc(sizeof *before);
    memcpy(before, st, sizeof *st);
    /* a repetition that runs farther (lays new cells) and then faults */
    (void)run_rep(&c, st, NULL, 0.0, 0.0, 12000, 4u, -1.0, NULL);
    assert_true(st->n_cells > before->n_cells);
    assert_int_equal(ilc_path_end_begin(&c, st, true), ILC_OK);
    q16_t u = 1;
    q24_t x, y;
    circle(0.01, 0.0, &x, &y);
    assert_int_equal(ilc_path_step(&c, st, x, y, fixconv_q16(20.0), true, &u), ILC_ERR_BUSY);
    assert_int_equal(u, 0);
    while (!ilc_path_commit_step(&c, st, 7u)) {
    }
    assert_int_equal(st->reps_faulted, 1u);
    assert_int_equal(st->n_cells, before->n_cells);
    assert_int_equal(st->n_committed, before->n_committed);
    assert_memory_equal(st->cell, before->cell, sizeof(ilc_path_cell_t) * before->n_cells);
    free(before);
    free(st);
}

/* ---- the Q filter's frequency response ------------------------------------------------------ */

static void test_q_filter_response(void **unused)
{
    (void)unused;
    const uint16_t ms[3] = {1, 4, 9};
    const double fs[5] = {0.01, 0.05, 0.1, 0.2, 0.25}; /* cycles per cell */
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 5; ++b) {
            ilc_path_config_t c = path_cfg(0.0);
            c.qf_m = ms[a];
            ilc_path_state_t *st = calloc(1, sizeof *st);
            ilc_path_init(st);
            const uint32_t n = 2000u;
            const double amp = 5.0;
            for (uint32_t i = 0; i < n; ++i) {
                st->cell[i].x = fixconv_q24(0.3 + i * kCell);
                st->cell[i].y = fixconv_q24(0.1);
                st->cell[i].a = fixconv_q16(amp * sin(2.0 * kPi * fs[b] * i + 0.3));
                st->cell[i].dprev = ILC_PATH_D_NONE;
            }
            st->n_cells = st->n_committed = n;
            assert_int_equal(ilc_path_end_repetition(&c, st, false), ILC_OK); /* no data: Q only */
            /* amplitude and phase by projection on sin/cos over whole periods in the middle */
            const int per = (int)llround(1.0 / fs[b]);
            const int len = per * (int)(1000 / per);
            double sp = 0.0, cp = 0.0;
            for (int i = 500; i < 500 + len; ++i) {
                const double v = fixconv_from_q16(st->cell[i].a);
                sp += v * sin(2.0 * kPi * fs[b] * i + 0.3);
                cp += v * cos(2.0 * kPi * fs[b] * i + 0.3);
            }
            const double g = 2.0 * sp / len / amp;
            const double ph = 2.0 * cp / len / amp;
            const double want = ilcp_ref_q_gain(ms[a], fs[b]);
            if (fabs(g - want) >= 1e-4 || fabs(ph) >= 1e-4) {
                print_message("M %u f %.3f: gain %.6f want %.6f phase %.2e\n", ms[a], fs[b], g,
                              want, ph);
            }
            assert_true(fabs(g - want) < 1e-4);
            assert_true(fabs(ph) < 1e-4); /* zero phase */
            free(st);
        }
    }
    /* the design rule: M from the −6 dB cut-off, and the gain there is 1/2 */
    const q24_t cell = fixconv_q24(kCell);
    assert_int_equal(ilc_path_qf_m_from_cut(fixconv_q16(0.5), cell), 4);
    assert_int_equal(ilc_path_qf_m_from_cut(fixconv_q16(0.1), cell), 18);
    assert_int_equal(ilc_path_qf_m_from_cut(fixconv_q16(100.0), cell), 1);
    assert_int_equal(ilc_path_qf_m_from_cut(fixconv_q16(0.01), cell), ILC_PATH_QF_MAX);
    const double fc = 0.44295 / 18.0; /* cycles per cell at M = 18 */
    assert_true(fabs(ilcp_ref_q_gain(18, fc) - 0.5) < 0.01);
    /* the lead: 20 ms at 10 mm/s = 0.2 mm = 0.8 cells */
    assert_int_equal(ilc_path_lead_q8(20u, fixconv_q24(0.01), cell), 205u);
    assert_int_equal(ilc_path_lead_q8(20u, fixconv_q24(-0.01), cell), 205u);
}

/* ---- fixed point against the double reference, and the learning works ---------------------- */

static void test_fixed_vs_double(void **unused)
{
    (void)unused;
    const ilc_path_config_t c = path_cfg(0.2);
    ilc_path_state_t *st = calloc(1, sizeof *st);
    ilc_path_init(st);
    const ilcp_ref_cfg_t rc = ref_cfg(&c);
    ilcp_ref_t *ref = ilcp_ref_new(&rc);
    double rms[6], rrms[6];
    double worst = 0.0;
    double s2 = 0.0;
    int ns = 0;
    g_v = 0.0097; /* 25.8 ticks a cell: the ticks fall at every phase of the cell boundaries */
    for (int k = 0; k < 6; ++k) {
        const double start = (k % 3 - 1) * 0.002; /* starts ±2 mm around the first */
        rms[k] =
            run_rep(&c, st, ref, start, 10e-6 * (k % 2), 15000, 100u + (unsigned)k, 1.0, &rrms[k]);
        assert_int_equal(ilc_path_end_repetition(&c, st, false), ILC_OK);
        ilcp_ref_end(ref, false);
        assert_int_equal((int)st->n_cells, ilcp_ref_cells(ref));
        for (uint32_t i = 0; i < st->n_cells; ++i) {
            const double d = fabs(fixconv_from_q16(st->cell[i].a) - ilcp_ref_a(ref, (int)i));
            worst = (d > worst) ? d : worst;
            s2 += d * d;
            ns++;
        }
        print_message("rep %d: rms %.4f N (double %.4f N), |a - a_ref| max %.2e N rms %.2e N\n",
                      k + 1, rms[k], rrms[k], worst, sqrt(s2 / ns));
    }
    g_v = kV;
    /* the stated bound (docs/ilc.md §10) on the learned corrections after 6 repetitions: rms
     * 1e-3 N (Q16 rounding, Q12 error sums, positions in Q24 m), max 0.01 N (a tick within a
     * few 1e-8 m of a cell boundary may fall in the neighbouring cell: 1/26 of that cell's
     * mean moves); measured 3.6e-4 N and 1.9e-3 N */
    assert_true(sqrt(s2 / ns) < 1e-3);
    assert_true(worst < 0.01);
    assert_true(fabs(rms[5] - rrms[5]) < 2e-3);
    /* the learning cuts the repeating error (rep 1 ≈ 1.77 N rms) */
    assert_true(rms[5] < 0.30 * rms[0]);
    ilcp_ref_free(ref);
    free(st);
}

/* ---- repeatability ------------------------------------------------------------------------ */

static void test_repeatability_weight(void **unused)
{
    (void)unused;
    /* the disturbance changes sign every repetition: with the weight the corrections stop
     * following it (ρ = 0 where d and d′ have opposite signs), without it (rep_floor = 0) they
     * chase the last repetition. Measured: the rms change of a from repetition 4 to 5. (What the
     * first repetition learned, before any d′ existed, stays, smoothed by Q every repetition.) */
    double chg[2];
    for (int w = 0; w < 2; ++w) {
        const ilc_path_config_t c = path_cfg(w == 0 ? 0.2 : 0.0);
        ilc_path_state_t *st = calloc(1, sizeof *st);
        ilc_path_init(st);
        static q16_t a4[400];
        for (int k = 0; k < 5; ++k) {
            (void)run_rep(&c, st, NULL, 0.0, 0.0, 8000, 7u + (unsigned)k, (k % 2) ? -1.0 : 1.0,
                          NULL);
            assert_int_equal(ilc_path_end_repetition(&c, st, false), ILC_OK);
            if (k == 3) {
                for (uint32_t i = 0; i < 400u; ++i) {
                    a4[i] = st->cell[i].a;
                }
            }
        }
        double s2 = 0.0;
        for (uint32_t i = 20; i < 300u; ++i) {
            const double d = fixconv_from_q16(st->cell[i].a - a4[i]);
            s2 += d * d;
        }
        chg[w] = sqrt(s2 / 280.0);
        free(st);
    }
    print_message("alternating disturbance: rms change of a %.3f N with the weight, %.3f N "
                  "without\n",
                  chg[0], chg[1]);
    assert_true(chg[0] < 0.2 * chg[1]);
}

/* ---- commit spread over ticks ---------------------------------------------------------------- */

static void test_commit_spread_same_bits(void **unused)
{
    (void)unused;
    const ilc_path_config_t c = path_cfg(0.2);
    ilc_path_state_t *a = calloc(1, sizeof *a);
    ilc_path_state_t *b = calloc(1, sizeof *b);
    ilc_path_init(a);
    ilc_path_init(b);
    for (int k = 0; k < 3; ++k) {
        (void)run_rep(&c, a, NULL, 0.0, 0.0, 6000, 11u + (unsigned)k, 1.0, NULL);
        (void)run_rep(&c, b, NULL, 0.0, 0.0, 6000, 11u + (unsigned)k, 1.0, NULL);
        assert_int_equal(ilc_path_end_repetition(&c, a, false), ILC_OK);
        assert_int_equal(ilc_path_end_begin(&c, b, false), ILC_OK);
        uint32_t ticks = 0;
        while (!ilc_path_commit_step(&c, b, 5u)) {
            ticks++;
            assert_true(ticks < 10000u);
        }
        assert_true(ticks >= 3u * a->n_cells / 5u);
        assert_memory_equal(a->cell, b->cell, sizeof(ilc_path_cell_t) * a->n_cells);
        assert_int_equal(a->n_committed, b->n_committed);
    }
    free(a);
    free(b);
}

/* ---- the end of the store --------------------------------------------------------------------- */

static void test_store_end_uncorrected(void **unused)
{
    (void)unused;
    ilc_path_config_t c = path_cfg(0.2);
    c.cell_m = fixconv_q24(2e-3); /* 3072 × 2 mm = 6.1 m: a straight line at 0.2 m/s */
    c.tol_m = fixconv_q24(4e-3);
    ilc_path_state_t *st = calloc(1, sizeof *st);
    ilc_path_init(st);
    ilc_path_run_start(st);
    const int ticks = 33000; /* 6.6 m */
    for (int t = 0; t < ticks; ++t) {
        q16_t u;
        const q24_t x = fixconv_q24(-3.0 + 2e-4 * t);
        assert_int_equal(ilc_path_step(&c, st, x, 0, fixconv_q16(19.0), true, &u), ILC_OK);
    }
    assert_int_equal(st->n_cells, ILC_PATH_CELLS);
    assert_true(st->ticks_beyond > 2000u && st->ticks_beyond < 3000u);
    assert_int_equal(st->ticks_learned + st->ticks_beyond, (uint32_t)ticks);
    free(st);
}

/* ---- configuration ---------------------------------------------------------------------------- */

static void test_config_refused(void **unused)
{
    (void)unused;
    ilc_path_cfg_error_t e;
    ilc_path_config_t c = path_cfg(0.2);
    assert_int_equal(ilc_path_config_check(&c, &e), ILC_OK);
    assert_null(e.field);
    c.cell_m = fixconv_q24(3e-3);
    assert_int_equal(ilc_path_config_check(&c, &e), ILC_ERR_RANGE);
    assert_string_equal(e.field, "cell_m");
    assert_int_equal(e.value, c.cell_m);
    c = path_cfg(0.2);
    c.qf_m = 0;
    assert_int_equal(ilc_path_config_check(&c, &e), ILC_ERR_RANGE);
    assert_string_equal(e.field, "qf_m");
    c = path_cfg(0.2);
    c.tol_m = c.cell_m - 1;
    assert_int_equal(ilc_path_config_check(&c, &e), ILC_ERR_RANGE);
    assert_string_equal(e.field, "tol_m");
    c = path_cfg(0.2);
    c.lead_q8 = ILC_PATH_LEAD_MAX * 256u + 1u;
    assert_int_equal(ilc_path_config_check(&c, &e), ILC_ERR_RANGE);
    assert_string_equal(e.field, "lead_q8");
    assert_int_equal(ilc_path_config_check(NULL, &e), ILC_ERR_NULL);
}

/* ---- persistence --------------------------------------------------------------------------- */

static ilc_path_state_t *learned(const ilc_path_config_t *c)
{
    ilc_path_state_t *st = calloc(1, sizeof *st);
    ilc_path_init(st);
    for (int k = 0; k < 2; ++k) {
        (void)run_rep(c, st, NULL, 0.0, 0.0, 6000, 21u + (unsigned)k, 1.0, NULL);
        assert_int_equal(ilc_path_end_repetition(c, st, false), ILC_OK);
    }
    return st;
}

static void assert_path_empty(const ilc_path_state_t *st)
{
    assert_int_equal(st->n_cells, 0u);
    assert_int_equal(st->n_committed, 0u);
    assert_int_equal(st->reps_learned, 0u);
}

static void test_persist_round_trip_and_index_mismatch(void **unused)
{
    (void)unused;
    const ilc_path_config_t c = path_cfg(0.2);
    ilc_path_state_t *st = learned(&c);
    static uint8_t img[ILC_PATH_PERSIST_MAX];
    size_t len = 0;
    assert_int_equal(ilc_path_persist_save(&c, st, img, sizeof img, &len).code, ILC_PERSIST_OK);
    assert_int_equal(len, ilc_path_persist_size(st));
    assert_int_equal(len, 48u + 14u * st->n_committed + 4u);
    ilc_path_state_t *b = calloc(1, sizeof *b);
    assert_int_equal(ilc_path_persist_load(&c, b, img, len).code, ILC_PERSIST_OK);
    assert_int_equal(b->n_committed, st->n_committed);
    assert_int_equal(b->reps_learned, 2u);
    for (uint32_t i = 0; i < st->n_committed; ++i) {
        assert_int_equal(b->cell[i].x, st->cell[i].x);
        assert_int_equal(b->cell[i].y, st->cell[i].y);
        assert_int_equal(b->cell[i].a, st->cell[i].a);
        assert_int_equal(b->cell[i].dprev, st->cell[i].dprev);
    }
    /* the paper's loader refuses the path table: index mismatch, state left empty */
    const ilc_config_t pc = ilc_paper_config(FIX_Q16_ONE);
    ilc_state_t *ps = calloc(1, sizeof *ps);
    ilc_persist_result_t r = ilc_persist_load(&pc, ps, img, len);
    assert_int_equal(r.code, ILC_PERSIST_INDEX_MISMATCH);
    assert_string_equal(r.field, "index");
    assert_int_equal(r.got, ILC_PERSIST_INDEX_PATH);
    assert_int_equal(r.expected, ILC_PERSIST_INDEX_PAPER);
    assert_int_equal(ps->cells_used, 0u);
    /* and the path loader refuses the paper's table */
    static uint8_t pimg[ILC_PERSIST_MAX];
    size_t plen = 0;
    assert_int_equal(ilc_persist_save(&pc, ps, pimg, sizeof pimg, &plen).code, ILC_PERSIST_OK);
    r = ilc_path_persist_load(&c, b, pimg, plen);
    assert_int_equal(r.code, ILC_PERSIST_INDEX_MISMATCH);
    assert_int_equal(r.got, ILC_PERSIST_INDEX_PAPER);
    assert_int_equal(r.expected, ILC_PERSIST_INDEX_PATH);
    assert_path_empty(b);
    /* another learner, another geometry, a corrupt byte */
    ilc_path_config_t o = c;
    o.cell_m = fixconv_q24(0.2e-3);
    r = ilc_path_persist_load(&o, b, img, len);
    assert_int_equal(r.code, ILC_PERSIST_LEARNER_MISMATCH);
    assert_string_equal(r.field, "cell_m");
    o = c;
    o.qf_m = 5;
    assert_int_equal(ilc_path_persist_load(&o, b, img, len).code, ILC_PERSIST_LEARNER_MISMATCH);
    o = c;
    o.link2_m = fixconv_q24(0.30);
    r = ilc_path_persist_load(&o, b, img, len);
    assert_int_equal(r.code, ILC_PERSIST_GEOMETRY_MISMATCH);
    assert_string_equal(r.field, "link2_m");
    for (size_t n = 0; n < len; n += 97u) {
        img[n] ^= 0x10u;
        assert_int_not_equal(ilc_path_persist_load(&c, b, img, len).code, ILC_PERSIST_OK);
        assert_path_empty(b);
        img[n] ^= 0x10u;
    }
    assert_int_equal(ilc_path_persist_load(&c, b, img, len - 1u).code, ILC_PERSIST_TRUNCATED);
    /* no save while a commit runs */
    (void)run_rep(&c, st, NULL, 0.0, 0.0, 1000, 5u, 1.0, NULL);
    assert_int_equal(ilc_path_end_begin(&c, st, false), ILC_OK);
    assert_int_equal(ilc_path_persist_save(&c, st, img, sizeof img, &len).code, ILC_PERSIST_BUSY);
    free(ps);
    free(b);
    free(st);
}

static void test_file_index_mismatch_message(void **unused)
{
    (void)unused;
    char dir[] = "/tmp/test_ilc_path.XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256];
    snprintf(path, sizeof path, "%s/t.ilc", dir);
    const ilc_path_config_t c = path_cfg(0.2);
    ilc_path_state_t *st = learned(&c);
    char msg[1024];
    assert_int_equal(ilc_path_file_save(path, &c, st, msg, sizeof msg), ILC_FILE_OK);
    ilc_path_state_t *b = calloc(1, sizeof *b);
    assert_int_equal(ilc_path_file_load(path, &c, b, msg, sizeof msg), ILC_FILE_OK);
    assert_int_equal(b->n_committed, st->n_committed);
    /* a firmware configured with the paper's index: refused, says which index, moved aside */
    const ilc_config_t pc = ilc_paper_config(FIX_Q16_ONE);
    ilc_state_t *ps = calloc(1, sizeof *ps);
    assert_int_equal(ilc_file_load(path, &pc, ps, msg, sizeof msg), ILC_FILE_REFUSED);
    print_message("%s\n", msg);
    assert_non_null(strstr(msg, "learned on another ILC index"));
    assert_non_null(strstr(msg, "holds the contour-position (path) table"));
    assert_non_null(strstr(msg, "ilc_index = 0 (paper) is configured"));
    assert_non_null(strstr(msg, ".rejected.1"));
    assert_int_equal(access(path, F_OK), -1);
    /* the other way: a paper table where the path learner expects its own */
    assert_int_equal(ilc_file_save(path, &pc, ps, msg, sizeof msg), ILC_FILE_OK);
    assert_int_equal(ilc_path_file_load(path, &c, b, msg, sizeof msg), ILC_FILE_REFUSED);
    print_message("%s\n", msg);
    assert_non_null(strstr(msg, "ilc_index = 1 (path) is configured"));
    assert_path_empty(b);
    /* and the path learner does not overwrite a paper table it finds there */
    assert_int_equal(ilc_file_save(path, &pc, ps, msg, sizeof msg), ILC_FILE_OK);
    assert_int_equal(ilc_path_file_save(path, &c, st, msg, sizeof msg), ILC_FILE_REFUSED);
    assert_non_null(strstr(msg, "not saved"));
    assert_int_equal(ilc_file_load(path, &pc, ps, msg, sizeof msg), ILC_FILE_OK);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
    free(ps);
    free(b);
    free(st);
}

/* ---- the learners' exact arithmetic (ilc_arith.h) --------------------------------------- */

/* 64 random bits from the POSIX 48-bit generator (seeded in the test: reproducible) */
static uint64_t rng64(void)
{
    return ((uint64_t)(uint32_t)mrand48() << 32) | (uint32_t)mrand48();
}

/* a random int32 of a random magnitude (2^0 … 2^31), so that both the fast and the general
 * branch are taken */
static int32_t rnd_i32(void)
{
    const unsigned bits = (unsigned)(rng64() % 32u);
    const int64_t m = (int64_t)(rng64() & ((((uint64_t)1) << bits) - 1u));
    return (int32_t)((rng64() & 1u) ? -m : m);
}

static void test_search_arith_exact(void **unused)
{
    (void)unused;
    srand48(20261222);
    /* the root: every offset pair around the 32-bit limit and the extremes, then random ones */
    const int32_t edge[] = {0,     1,      -1,    2,       4193,       4194,      46339,    -46339,
                            46340, -46340, 65535, 1 << 30, -(1 << 30), INT32_MAX, INT32_MIN};
    const size_t ne = sizeof edge / sizeof edge[0];
    for (size_t i = 0; i < ne; ++i) {
        for (size_t j = 0; j < ne; ++j) {
            assert_int_equal(ilc_hypot(edge[i], edge[j]), fix_hypot(edge[i], edge[j]));
        }
    }
    for (int32_t a = -300; a <= 300; ++a) {
        for (int32_t b = -300; b <= 300; b += 7) {
            assert_int_equal(ilc_hypot(a, b), fix_hypot(a, b));
        }
    }
    for (int k = 0; k < 200000; ++k) {
        const int32_t a = rnd_i32();
        const int32_t b = rnd_i32();
        assert_int_equal(ilc_hypot(a, b), fix_hypot(a, b));
    }
    /* the 32-bit root itself against fix_isqrt64 with fix_hypot's rounding: below 2^20, around
     * the squares up to 65536² − 1, and random */
    for (uint32_t sq = 0u; sq < (1u << 20); ++sq) {
        uint64_t r = fix_isqrt64(sq);
        r += (sq - r * r > r) ? 1u : 0u;
        assert_int_equal(ilc_root_round32(sq), r);
    }
    for (uint64_t r0 = 1u; r0 < 65536u; r0 += 97u) {
        for (uint64_t sq = r0 * r0 - 1u; sq <= r0 * r0 + r0 + 1u; sq += 1u) {
            uint64_t r = fix_isqrt64(sq);
            r += (sq - r * r > r) ? 1u : 0u;
            assert_int_equal(ilc_root_round32((uint32_t)sq), r);
        }
    }
    for (int k = 0; k < 200000; ++k) {
        const uint32_t sq = (uint32_t)rng64();
        uint64_t r = fix_isqrt64(sq);
        r += (sq - r * r > r) ? 1u : 0u;
        assert_int_equal(ilc_root_round32(sq), r);
    }
    assert_int_equal(ilc_root_round32(UINT32_MAX), 65536u);
    /* the Q16 fraction: ⌊num·2^16/den⌋ for 0 ≤ num < den (< 2^47), den below and above 2^31 */
    for (int k = 0; k < 200000; ++k) {
        const unsigned bits = 1u + (unsigned)(rng64() % 46u);
        const uint64_t den = 1u + (rng64() & ((((uint64_t)1) << bits) - 1u));
        const uint64_t num = (k % 10 == 0) ? den - 1u : rng64() % den;
        assert_int_equal(ilc_frac(num, den, 16u), (uint32_t)((num << 16) / den));
    }
    assert_int_equal(ilc_frac(0u, 1u, 16u), 0u);
    assert_int_equal(ilc_frac(((uint64_t)1 << 46) - 1u, (uint64_t)1 << 46, 16u), 65535u);
    assert_int_equal(ilc_frac(((uint64_t)1 << 30) - 1u, (uint64_t)1 << 30, 16u), 65535u);
    /* Q30 (the paper index's merge weight w·2^30 / total): den to 2^33 */
    for (int k = 0; k < 200000; ++k) {
        const unsigned bits = 1u + (unsigned)(rng64() % 33u);
        const uint64_t den = 1u + (rng64() & ((((uint64_t)1) << bits) - 1u));
        const uint64_t num = (k % 10 == 0) ? den - 1u : rng64() % den;
        assert_int_equal(ilc_frac(num, den, 30u), (uint32_t)((num << 30) / den));
    }
    /* the rounded division: signs, den ≤ 0, operands at and past 32 bits */
    const int64_t nums[] = {0,
                            1,
                            -1,
                            7,
                            -7,
                            (int64_t)UINT32_MAX,
                            -(int64_t)UINT32_MAX,
                            (int64_t)1 << 40,
                            INT64_MIN + 1,
                            INT64_MAX / 2};
    const int64_t dens[] = {-5, 0, 1, 2, 3, 4194, INT32_MAX, (int64_t)INT32_MAX + 1};
    for (size_t i = 0; i < sizeof nums / sizeof nums[0]; ++i) {
        for (size_t j = 0; j < sizeof dens / sizeof dens[0]; ++j) {
            assert_int_equal(ilc_div_round(nums[i], dens[j]), fix_div_round64(nums[i], dens[j]));
        }
    }
    for (int k = 0; k < 200000; ++k) {
        const int64_t num = (int64_t)rnd_i32() * (int64_t)(rng64() % 40000u);
        const int64_t den = (int64_t)(rng64() % 70000u) - 10;
        assert_int_equal(ilc_div_round(num, den), fix_div_round64(num, den));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_resync_early_late),
        cmocka_unit_test(test_no_learning_ramp_or_fault),
        cmocka_unit_test(test_q_filter_response),
        cmocka_unit_test(test_fixed_vs_double),
        cmocka_unit_test(test_repeatability_weight),
        cmocka_unit_test(test_commit_spread_same_bits),
        cmocka_unit_test(test_store_end_uncorrected),
        cmocka_unit_test(test_config_refused),
        cmocka_unit_test(test_persist_round_trip_and_index_mismatch),
        cmocka_unit_test(test_file_index_mismatch_message),
        cmocka_unit_test(test_search_arith_exact),
    };
    return cmocka_run_group_tests_name("ilc_path", tests, NULL, NULL);
}
