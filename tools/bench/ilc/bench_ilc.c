/*
 * bench_ilc — figures for docs/ilc.md (prints them; never part of `make test`).
 *
 *   bench_ilc lambda     RMS vs repetition for λ ∈ {0, .25, .5, .75, .9, 1}: a repeatable
 *                        (q2, θr) disturbance + noise, then the disturbance changes (tool wear,
 *                        another part) at repetition 21 — which λ to recommend
 *   bench_ilc capacity   cells used per workpiece over repetitions, the store's limit in
 *                        contour length
 *   bench_ilc ticks N [LEAD QF_LEN]  N learning ticks on a learned table (for callgrind: cost
 *                        per tick), optionally with the learner's lead and Q-filter
 *   bench_ilc endrep N   N repetition ends on a full-size table (for callgrind)
 *   bench_ilc save F [P] learn 3 repetitions of piece P (A–F, default C) and write the table
 *                        image to F (input for tools/bench/ilc/ilc_table.py)
 *
 * The plant is the ideal one of the paper's argument (tests/unit/test_ilc_paths.c):
 * fn = f̄n + Δf̄n − d(q2, θr) + noise.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixconv.h"
#include "ilc.h"
#include "ilc_dense.h"
#include "ilc_persist.h"

static ilc_config_t cfg_for(double lambda)
{
    return ilc_paper_config((int32_t)llround(lambda * 65536.0));
}

static double dist(int phase, double q2, double tr)
{
    if (phase == 0) {
        return 2.0 + 1.5 * sin(3.0 * q2) * cos(tr) + 0.8 * sin(2.0 * tr + 0.3);
    }
    /* changed: another offset and shape (worn tool, another batch of parts) */
    return 3.0 + 1.2 * sin(3.0 * q2 + 0.5) * cos(tr + 0.4) + 0.8 * sin(2.0 * tr + 1.0);
}

/* one repetition; returns the RMS of the measured error e = f̄n − fn, and in *resid the RMS of
 * its learnable part d − Δf̄n (e without the noise) */
static double rep3(const ilc_config_t *c, ilc_state_t *st, ilc_shape_t s, uint32_t seed, int phase,
                   double noise, uint64_t *rng, double *resid, int end)
{
    ilc_path_t p = ilc_path_make(s, seed, 0.0003, 0.005, 1.0);
    double se = 0, sr = 0;
    for (size_t k = 0; k < p.n; ++k) {
        const bang_t q2 = fixconv_bang(p.q2[k]), tr = fixconv_bang(p.thetar[k]);
        q16_t dfn;
        ilc_step(c, st, q2, tr, 0, false, &dfn);
        const double sys = dist(phase, p.q2[k], p.thetar[k]) - fixconv_from_q16(dfn);
        sr += sys * sys;
        const double fn = 20.0 - sys + noise * ilc_ref_gauss(rng);
        const q16_t fq = fixconv_q16(fn);
        ilc_step(c, st, q2, tr, fq, true, &dfn);
        const double e = 20.0 - fixconv_from_q16(fq);
        se += e * e;
    }
    const double rms = sqrt(se / (double)p.n);
    if (resid != NULL) {
        *resid = sqrt(sr / (double)p.n);
    }
    ilc_path_free(&p);
    if (end) {
        ilc_end_repetition(c, st, false);
    }
    return rms;
}

static double rep2(const ilc_config_t *c, ilc_state_t *st, ilc_shape_t s, uint32_t seed, int phase,
                   double noise, uint64_t *rng, double *resid)
{
    return rep3(c, st, s, seed, phase, noise, rng, resid, 1);
}

/* the calls whose cost callgrind measures (--toggle-collect) */
__attribute__((noinline)) void bench_tick(const ilc_config_t *c, ilc_state_t *st, bang_t q2,
                                          bang_t tr, q16_t fn, q16_t *dfn)
{
    ilc_step(c, st, q2, tr, fn, true, dfn);
}
__attribute__((noinline)) void bench_end(const ilc_config_t *c, ilc_state_t *st)
{
    ilc_end_repetition(c, st, false);
}

static double rep(const ilc_config_t *c, ilc_state_t *st, ilc_shape_t s, uint32_t seed, int phase,
                  double noise, uint64_t *rng)
{
    return rep2(c, st, s, seed, phase, noise, rng, NULL);
}

static int bench_lambda(void)
{
    const double lam[] = {0.0, 0.25, 0.5, 0.75, 0.9, 1.0};
    const struct {
        ilc_shape_t shape;
        double noise;
    } cases[] = {{ILC_SHAPE_C_DISK90, 0.2}, {ILC_SHAPE_C_DISK90, 1.0}, {ILC_SHAPE_F_RECT, 0.2}};
    printf("ILC memory factor lambda: g = 0.5, jitter 0.3 mm + 0.3 deg between repetitions,\n"
           "white force noise sigma; the disturbance d(q2, thetar) changes at k = 21.\n"
           "Figures: RMS of the learnable error d - dfn [N] (the measured error's RMS is this\n"
           "and sigma in quadrature; the last column gives it for 31-40)\n");
    for (size_t ci = 0; ci < sizeof cases / sizeof cases[0]; ++ci) {
        printf("\n%s, sigma %.1f N\n", ilc_shape_name(cases[ci].shape), cases[ci].noise);
        printf("lambda |  k=1    k=2    k=3    k=5    k=10   k=20 | mean 11-20 | k=21   k=22"
               "   k=23   k=25   k=30 | mean 31-40 | measured 31-40\n");
        for (size_t L = 0; L < sizeof lam / sizeof lam[0]; ++L) {
            const ilc_config_t c = cfg_for(lam[L]);
            ilc_state_t *st = malloc(sizeof *st);
            ilc_init(&c, st);
            uint64_t rng = 99 + ci;
            double r[41], meas = 0;
            for (int k = 1; k <= 40; ++k) {
                const double m = rep2(&c, st, cases[ci].shape, (uint32_t)k, k >= 21,
                                      cases[ci].noise, &rng, &r[k]);
                if (k > 30) {
                    meas += m / 10;
                }
            }
            double m1 = 0, m2 = 0;
            for (int k = 11; k <= 20; ++k) {
                m1 += r[k] / 10;
            }
            for (int k = 31; k <= 40; ++k) {
                m2 += r[k] / 10;
            }
            printf(" %4.2f  | %5.3f  %5.3f  %5.3f  %5.3f  %5.3f  %5.3f |   %5.3f    | %5.3f  "
                   "%5.3f  %5.3f  %5.3f  %5.3f |   %5.3f    |   %5.3f\n",
                   lam[L], r[1], r[2], r[3], r[5], r[10], r[20], m1, r[21], r[22], r[23], r[25],
                   r[30], m2, meas);
            free(st);
        }
    }
    return 0;
}

static int bench_capacity(void)
{
    printf("ILC store: %u slots of %zu bytes, at most %u cells; state %zu bytes\n",
           (unsigned)ILC_SLOTS, sizeof(ilc_slot_t), (unsigned)ILC_CELLS_MAX, sizeof(ilc_state_t));
    printf("cells in the store after k repetitions (paper speeds, jitter 0.3 mm + 0.3 deg)\n");
    printf("piece           length | l=1: k=1   k=10  k=30 | l=0.5: k=10 k=30 | cells/mm "
           "(l=1,k=30) | contour that fits\n");
    for (int s = 0; s < ILC_SHAPE_COUNT; ++s) {
        size_t used[2][31];
        double len = 0;
        for (int L = 0; L < 2; ++L) {
            const ilc_config_t c = cfg_for(L == 0 ? 1.0 : 0.5);
            ilc_state_t *st = malloc(sizeof *st);
            ilc_init(&c, st);
            uint64_t rng = 5;
            for (int k = 1; k <= 30; ++k) {
                rep(&c, st, (ilc_shape_t)s, (uint32_t)k, 0, 0.2, &rng);
                used[L][k] = st->cells_peak;
            }
            if (st->dropped_total != 0) {
                printf("  (%s, lambda %s: store full, %u samples dropped)\n",
                       ilc_shape_name((ilc_shape_t)s), L == 0 ? "1" : "0.5", st->dropped_total);
            }
            free(st);
        }
        ilc_path_t p = ilc_path_make((ilc_shape_t)s, 1, 0.0003, 0.005, 1.0);
        len = p.length_m * 1000;
        ilc_path_free(&p);
        const double per_mm = (double)used[0][30] / len;
        printf("%-14s %5.0f mm | %5zu %5zu %5zu | %5zu %5zu |    %5.2f          | %5.0f mm\n",
               ilc_shape_name((ilc_shape_t)s), len, used[0][1], used[0][10], used[0][30],
               used[1][10], used[1][30], per_mm, ILC_CELLS_MAX / per_mm);
    }
    /* the largest disk whose 30 jittered repetitions fit (λ = 1) */
    printf("\nlargest closed contour that fits, lambda = 1, 30 repetitions:\n");
    const ilc_shape_t closed[] = {ILC_SHAPE_C_DISK90, ILC_SHAPE_D_COMPLEX, ILC_SHAPE_F_RECT};
    for (size_t ci = 0; ci < 3; ++ci) {
        double best = 0, best_len = 0;
        for (double sc = 0.5; sc <= 3.01; sc += 0.25) {
            const ilc_config_t c = cfg_for(1.0);
            ilc_state_t *st = malloc(sizeof *st);
            ilc_init(&c, st);
            uint64_t rng = 5;
            double l = 0;
            for (int k = 1; k <= 30; ++k) {
                ilc_path_t p = ilc_path_make(closed[ci], (uint32_t)k, 0.0003, 0.005, sc);
                l = p.length_m;
                for (size_t n = 0; n < p.n; n += 1) {
                    q16_t dfn;
                    ilc_step(&c, st, fixconv_bang(p.q2[n]), fixconv_bang(p.thetar[n]),
                             fixconv_q16(18.0 + 0.2 * ilc_ref_gauss(&rng)), true, &dfn);
                }
                ilc_path_free(&p);
                ilc_end_repetition(&c, st, false);
            }
            const int ok = st->dropped_total == 0;
            free(st);
            if (!ok) {
                break;
            }
            best = sc;
            best_len = l;
        }
        printf("  %-14s scale %.2f: %4.0f mm\n", ilc_shape_name(closed[ci]), best, best_len * 1000);
    }
    return 0;
}

/* learning ticks on a table learned over 3 repetitions of the disk (steady state); lead and
 * qf_len > 1: the learner's front end (ilc_step once per tick, as in the control core) */
static int bench_ticks(long n, uint16_t lead, uint16_t qf)
{
    ilc_config_t c = cfg_for(0.5);
    c.lead = lead;
    c.qf_len = qf;
    if (ilc_config_check(&c, NULL) != ILC_OK) {
        fprintf(stderr, "bench_ilc: lead %u / qf_len %u out of range\n", lead, qf);
        return 2;
    }
    ilc_state_t *st = malloc(sizeof *st);
    ilc_init(&c, st);
    uint64_t rng = 1;
    for (int k = 1; k <= 3; ++k) {
        if (!ilc_front_active(&c)) {
            rep(&c, st, ILC_SHAPE_C_DISK90, (uint32_t)k, 0, 0.2, &rng);
            continue;
        }
        ilc_path_t w = ilc_path_make(ILC_SHAPE_C_DISK90, (uint32_t)k, 0.0003, 0.005, 1.0);
        for (size_t i = 0; i < w.n; ++i) {
            q16_t d;
            ilc_step(&c, st, fixconv_bang(w.q2[i]), fixconv_bang(w.thetar[i]),
                     fixconv_q16(18.0 + 0.2 * ilc_ref_gauss(&rng)), true, &d);
        }
        ilc_path_free(&w);
        ilc_end_repetition(&c, st, false);
    }
    ilc_path_t p = ilc_path_make(ILC_SHAPE_C_DISK90, 4, 0.0003, 0.005, 1.0);
    int64_t sum = 0;
    for (long k = 0; k < n; ++k) {
        const size_t i = (size_t)k % p.n;
        q16_t dfn;
        bench_tick(&c, st, fixconv_bang(p.q2[i]), fixconv_bang(p.thetar[i]),
                   fixconv_q16(18.0 + 0.2 * ilc_ref_gauss(&rng)), &dfn);
        sum += dfn;
    }
    printf("ticks %ld cells %u checksum %lld\n", n, st->cells_used, (long long)sum);
    ilc_path_free(&p);
    free(st);
    return 0;
}

/* repetition ends on the F rectangle's table (~1700 cells) */
static int bench_endrep(long n)
{
    const ilc_config_t c = cfg_for(0.5);
    ilc_state_t *st = malloc(sizeof *st);
    ilc_init(&c, st);
    uint64_t rng = 1;
    for (long k = 1; k <= n; ++k) {
        rep3(&c, st, ILC_SHAPE_F_RECT, (uint32_t)k, 0, 0.2, &rng, NULL, 0);
        bench_end(&c, st);
    }
    printf("endrep %ld cells %u\n", n, st->cells_used);
    free(st);
    return 0;
}

/* learn 3 repetitions of a piece and write the table image (for tools/bench/ilc/ilc_table.py) */
static int bench_save(const char *path, const char *piece)
{
    ilc_shape_t shape = ILC_SHAPE_C_DISK90;
    for (int s = 0; s < ILC_SHAPE_COUNT; ++s) {
        if (piece != NULL && piece[0] == "ABCDEF"[s]) {
            shape = (ilc_shape_t)s;
        }
    }
    const ilc_config_t c = cfg_for(0.25);
    ilc_state_t *st = malloc(sizeof *st);
    ilc_init(&c, st);
    uint64_t rng = 3;
    for (int k = 1; k <= 3; ++k) {
        rep(&c, st, shape, (uint32_t)k, 0, 0.2, &rng);
    }
    static uint8_t buf[ILC_PERSIST_MAX];
    size_t len = 0;
    const ilc_persist_result_t r = ilc_persist_save(&c, st, buf, sizeof buf, &len);
    free(st);
    if (r.code != ILC_PERSIST_OK) {
        fprintf(stderr, "bench_ilc: %s\n", ilc_persist_code_str(r.code));
        return 1;
    }
    FILE *f = fopen(path, "wb");
    if (f == NULL || fwrite(buf, 1, len, f) != len || fclose(f) != 0) {
        perror(path);
        return 1;
    }
    printf("%s: %s, 3 repetitions, %zu bytes\n", path, ilc_shape_name(shape), len);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 3 && strcmp(argv[1], "save") == 0) {
        return bench_save(argv[2], argc >= 4 ? argv[3] : NULL);
    }
    if (argc >= 2 && strcmp(argv[1], "lambda") == 0) {
        return bench_lambda();
    }
    if (argc >= 2 && strcmp(argv[1], "capacity") == 0) {
        return bench_capacity();
    }
    if (argc >= 3 && strcmp(argv[1], "ticks") == 0) {
        const long lead = argc >= 5 ? atol(argv[3]) : 0;
        const long qf = argc >= 5 ? atol(argv[4]) : 1;
        if (lead < 0 || lead > 65535 || qf < 0 || qf > 65535) {
            fprintf(stderr, "bench_ilc: ticks N [LEAD QF_LEN]: LEAD %ld, QF_LEN %ld\n", lead, qf);
            return 2;
        }
        return bench_ticks(atol(argv[2]), (uint16_t)lead, (uint16_t)qf);
    }
    if (argc >= 3 && strcmp(argv[1], "endrep") == 0) {
        return bench_endrep(atol(argv[2]));
    }
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        printf("usage: bench_ilc lambda | capacity | ticks N [LEAD QF_LEN] | endrep N | save FILE [A-F]\n");
        return 0;
    }
    fprintf(stderr, "usage: bench_ilc lambda | capacity | ticks N [LEAD QF_LEN] | endrep N | save FILE [A-F]\n");
    return 2;
}
