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

#endif /* SCARA_MODE_VS_REF_H */
