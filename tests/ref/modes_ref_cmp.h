/*
 * modes_ref_cmp.h — test-only driver that runs a fixed-point mode and its double-precision
 * reference side by side over a seeded random input sequence (modes_ref_rand.h) and records
 * the largest torque difference, absolute and normalised by a stated bound. C only.
 */
#ifndef SCARA_MODES_REF_CMP_H
#define SCARA_MODES_REF_CMP_H

#include <math.h>
#include <stdio.h>

#include "modes_ref_conv.h"
#include "modes_ref_rand.h"

typedef uint32_t (*mrc_step_fn)(void *ctx, const mode_in_t *in, q16_t tau[2]);
/* start both controllers from the first (quantized) input sample */
typedef void (*mrc_reset_fn)(void *ctx, const moderef_cfg_t *c, moderef_state_t *rs,
                             const moderef_in_t *in0);

typedef struct {
    double max_abs;  /* max |τ_fix − τ_ref| [N·m] */
    double max_norm; /* max |τ_fix − τ_ref| / (abs_tol + rel_tol·|τ_ref|): ≤ 1 passes */
    double max_tau;  /* max |τ_ref| seen [N·m] (the test exercises something) */
    long steps;
} mrc_stats_t;

static inline void mrc_run(const moderef_cfg_t *cq, mrc_step_fn step, mrc_reset_fn reset, void *ctx,
                           uint64_t seed, int steps, double abs_tol, double rel_tol,
                           mrc_stats_t *out)
{
    mrr_seq_t seq;
    mrr_seq_init(&seq, seed, &cq->m);
    mrr_seq_next(&seq, cq->dt);
    moderef_state_t rs;
    mode_in_t fin;
    moderef_in_t din;
    mrc_in(&seq.in, &fin, &din);
    reset(ctx, cq, &rs, &din);
    for (int k = 0; k < steps; ++k) {
        if (k > 0) {
            mrr_seq_next(&seq, cq->dt);
            mrc_in(&seq.in, &fin, &din);
        }
        q16_t tf[2];
        double tr[2];
        (void)step(ctx, &fin, tf);
        moderef_step(cq, &rs, &din, tr);
        for (int i = 0; i < 2; ++i) {
            const double e = fabs(fixconv_from_q16(tf[i]) - tr[i]);
            const double nrm = e / (abs_tol + rel_tol * fabs(tr[i]));
            out->max_abs = fmax(out->max_abs, e);
            out->max_norm = fmax(out->max_norm, nrm);
            out->max_tau = fmax(out->max_tau, fabs(tr[i]));
        }
        out->steps++;
    }
}

static inline void mrc_print(const char *what, const mrc_stats_t *s, double abs_tol, double rel_tol)
{
    printf("  %s: %ld steps, max |Δτ| = %.3e N·m (|τ| up to %.1f N·m), bound %.0e + %.0e·|τ|: "
           "worst ratio %.3f\n",
           what, s->steps, s->max_abs, s->max_tau, abs_tol, rel_tol, s->max_norm);
}

#endif /* SCARA_MODES_REF_CMP_H */
