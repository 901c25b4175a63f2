/*
 * mode_vs_ref.h — the shared set-up of the unit tests that compare a book mode in fixed point
 * with its double-precision reference over seeded random input sequences
 * (tests/unit/test_mode_*.c, test_mode5_*.c): the seed loop with its per-seed configuration,
 * the conversion and config check, the side-by-side run, the printed figures and the two
 * assertions every such test makes (the sequence exercises the law; the bound holds).
 * Include after <cmocka.h>.
 */
#ifndef SCARA_MODE_VS_REF_H
#define SCARA_MODE_VS_REF_H

#include <stdint.h>
#include <stdio.h>

#include "modes5_ref_conv.h"
#include "modes_ref_cmp.h"

/* ---- Chapters 3–4 (modes_ref): S8 … S20 -------------------------------------------------------- */

#define MVR_SEEDS 8
#define MVR_STEPS 2000

/* Per-seed change of the reference configuration before it is quantized (NULL: none). */
typedef void (*mvr_tweak_fn)(moderef_cfg_t *c, uint64_t seed);
/* Convert the quantized configuration into the context's firmware config; return its check. */
typedef int (*mvr_config_fn)(void *ctx, const moderef_cfg_t *c);

/* Seeds 1..8 (the force action restricted to n from seed 5 on), each MVR_STEPS steps with the
 * sequence seed seed·seed_mul + scheme; asserts max |τ_ref| > 1 N·m and the bound
 * abs_tol + rel_tol·|τ_ref|. */
static inline void mvr_run_variant(int scheme, uint64_t seed_mul, mvr_tweak_fn tweak,
                                   mvr_config_fn config, mrc_step_fn step, mrc_reset_fn reset,
                                   void *ctx, double abs_tol, double rel_tol)
{
    mrc_stats_t s = {0};
    for (uint64_t seed = 1; seed <= MVR_SEEDS; ++seed) {
        moderef_cfg_t c;
        mrr_default_cfg(&c, scheme);
        c.along_n = seed > MVR_SEEDS / 2;
        if (tweak != NULL) {
            tweak(&c, seed);
        }
        mrc_quantize(&c);
        assert_int_equal(config(ctx, &c), 0);
        mrc_run(&c, step, reset, ctx, seed * seed_mul + (uint64_t)scheme, MVR_STEPS, abs_tol,
                rel_tol, &s);
    }
    char name[16];
    snprintf(name, sizeof name, "S%d", scheme);
    mrc_print(name, &s, abs_tol, rel_tol);
    assert_true(s.max_tau > 1.0);
    assert_true(s.max_norm <= 1.0);
}

/* ---- Chapter 5 (modes5_ref): S21, S23, S24, S25, S26 ------------------------------------------ */

typedef struct {
    double max_abs;  /* max |τ_fix − τ_ref| [N·m] */
    double max_norm; /* max |τ_fix − τ_ref| / (abs_tol + rel_tol·|τ_ref|): ≤ 1 passes */
    double max_tau;  /* max |τ_ref| [N·m] */
    double extra[3]; /* law-specific figures, recorded by m5v_law_t.after */
} m5v_stats_t;

/* One Chapter 5 law under test: ctx holds its firmware config and state. */
typedef struct {
    int (*config)(void *ctx, const modes5ref_cfg_t *c); /* convert; return the config check */
    void (*reset)(void *ctx, const mode_in_t *in);
    void (*step)(void *ctx, const mode_in_t *in, q16_t tau[2]);
    /* optional (NULL): change the configuration before it is quantized; record more figures
     * after each step (the reference state rs answers the same inputs) */
    void (*tweak)(modes5ref_cfg_t *c, int scheme);
    void (*after)(void *ctx, const modes5ref_cfg_t *c, const modes5ref_state_t *rs,
                  m5v_stats_t *s);
} m5v_law_t;

/* The fixed-point law and the reference side by side over `steps` steps of the seeded random
 * sequence (the force action restricted to n for odd seeds). */
static inline void m5v_run(int scheme, uint64_t seed, int steps, const m5v_law_t *law, void *ctx,
                           double abs_tol, double rel_tol, m5v_stats_t *out)
{
    modes5ref_cfg_t c;
    m5c_default_cfg(&c, scheme);
    c.along_n = (seed % 2U) == 1U;
    if (law->tweak != NULL) {
        law->tweak(&c, scheme);
    }
    m5c_quantize(&c);
    assert_int_equal(law->config(ctx, &c), 0);
    mrr_seq_t seq;
    mrr_seq_init(&seq, seed, &c.m);
    mrr_seq_next(&seq, c.dt);
    mode_in_t fin;
    moderef_in_t din;
    mrc_in(&seq.in, &fin, &din);
    modes5ref_state_t rs;
    law->reset(ctx, &fin);
    modes5ref_reset(&c, &rs, &din);
    for (int k = 0; k < steps; ++k) {
        if (k > 0) {
            mrr_seq_next(&seq, c.dt);
            mrc_in(&seq.in, &fin, &din);
        }
        q16_t tf[2];
        double tr[2];
        law->step(ctx, &fin, tf);
        modes5ref_step(&c, &rs, &din, tr);
        for (int i = 0; i < 2; ++i) {
            const double e = fabs(fixconv_from_q16(tf[i]) - tr[i]);
            out->max_abs = fmax(out->max_abs, e);
            out->max_norm = fmax(out->max_norm, e / (abs_tol + rel_tol * fabs(tr[i])));
            out->max_tau = fmax(out->max_tau, fabs(tr[i]));
        }
        if (law->after != NULL) {
            law->after(ctx, &c, &rs, out);
        }
    }
}

/* seeds 1..seeds; prints the figures (no newline: the caller may add its own) and asserts that
 * the sequence exercised the law (max |τ_ref| > 1 N·m) and that the bound holds */
static inline void m5v_check(int scheme, int seeds, int steps, const m5v_law_t *law, void *ctx,
                             double abs_tol, double rel_tol, m5v_stats_t *s)
{
    for (uint64_t seed = 1; seed <= (uint64_t)seeds; ++seed) {
        m5v_run(scheme, seed, steps, law, ctx, abs_tol, rel_tol, s);
    }
    printf("  S%d: %d seeds × %d steps, max |Δτ| = %.3e N·m (|τ| up to %.1f N·m), bound %.0e + "
           "%.0e·|τ|: worst ratio %.3f",
           scheme, seeds, steps, s->max_abs, s->max_tau, abs_tol, rel_tol, s->max_norm);
    assert_true(s->max_tau > 1.0);
    assert_true(s->max_norm <= 1.0);
}

/* Output feedback: with garbage in q̇ the blind law (contexts a, b: the same configuration)
 * gives bit-identical torques at every step, while the law that reads q̇ (contexts x, y) gives
 * different ones in most steps — so the check can tell. */
static inline void m5v_check_ignores_qd(const modes5ref_cfg_t *c, uint64_t seed,
                                        const m5v_law_t *blind, void *a, void *b,
                                        const m5v_law_t *seeing, void *x, void *y)
{
    mrr_seq_t seq;
    mrr_seq_init(&seq, seed, &c->m);
    mode_in_t in, bad;
    moderef_in_t d;
    mrr_seq_next(&seq, c->dt);
    mrc_in(&seq.in, &in, &d);
    blind->reset(a, &in);
    blind->reset(b, &in);
    seeing->reset(x, &in);
    seeing->reset(y, &in);
    int differ = 0;
    for (int k = 0; k < 2000; ++k) {
        mrr_seq_next(&seq, c->dt);
        mrc_in(&seq.in, &in, &d);
        bad = in;
        bad.qd[0] = (q16_t)(12345 * k);
        bad.qd[1] = (q16_t)(-54321 * k);
        q16_t ta[2], tb[2];
        blind->step(a, &in, ta);
        blind->step(b, &bad, tb);
        assert_int_equal(ta[0], tb[0]);
        assert_int_equal(ta[1], tb[1]);
        seeing->step(x, &in, ta);
        seeing->step(y, &bad, tb);
        differ += (ta[0] != tb[0] || ta[1] != tb[1]);
    }
    assert_true(differ > 1000);
}

#endif /* SCARA_MODE_VS_REF_H */
