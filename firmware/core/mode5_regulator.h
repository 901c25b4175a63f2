/*
 * mode5_regulator.h — the book's Chapter 5 force/position regulators with Jᵀ laws (Siciliano &
 * Villani, Ch.5 §2.1 and §3.1), planar, scalar gains, f_d ∥ n, constant p_d,n:
 *
 * MODE5_S21 — task-space force/position regulator, full state (5.15):
 *   u = k_Pp Δp_de − k_Dp ṗ_e + f_d + k_Fp Δf + k_Ip ∫Δf,   τ = Jᵀ u      (ĝ_p ≡ 0: g ≡ 0)
 *   sufficient conditions (5.30), (5.31), (5.35) (tools/gaincheck.py).
 * MODE5_S25 — output-feedback regulator with linear observer (5.81)–(5.83), (5.99): no q̇,
 *   u = k_Pp ρ − k_Dp θ + f_d + k_Fp Δf − k_χ χ,   ρ = Δp_de + k_Pp⁻¹ k_Ip ∫Δf   (5.39)
 *   θ̇ + α1 θ = α2 ṗ_e   realised without ṗ_e as θ = w_θ + α2 p_e, ẇ_θ = −α1 θ,
 *                       w_θ(0) = −α2 p_e(0)  (so θ(0) = 0, as the book's (5.84) needs)
 *   χ̇ + α1 χ = α2 Δf,   χ(0) = α2/α1 Δf(0);   k_χ = k_Dp k_Ip / k_Pp (5.99)
 *   sufficient conditions (5.97), (5.102), (5.103) (tools/gaincheck.py).
 *   The step never reads in->qd (test_mode5_regulator checks it).
 *
 * Δf = f_d − f (projected on n when along_n; not in the book, as mode_parallel). ∫Δf by forward
 * Euler including the current sample, clamped to ±int_max (anti-windup, not in the book); the
 * filters w_θ and χ by forward Euler (after the output is formed). Gravity: none (g ≡ 0).
 * Units: k_Pp [N/m], k_Dp [N·s/m], k_Fp [-], k_Ip [1/s], α1, α2 [1/s] (α2 = α1 makes θ a
 * unit-gain low-passed ṗ_e).
 *
 * Use (caller owns both structs):
 *   mode5_reg_config_t cfg = {...};  if (mode5_reg_config_check(&cfg) != 0) refuse;
 *   mode5_reg_state_t st;  mode5_reg_init(&cfg, &st);    (while idle)
 *   mode5_reg_reset(&cfg, &st, &in0);                     (S25: on the first sample of a run)
 *   each tick: status = mode5_reg_step(&cfg, &st, &in, tau);   telemetry in st.tm
 */
#ifndef SCARA_MODE5_REGULATOR_H
#define SCARA_MODE5_REGULATOR_H

#include "mode_common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { MODE5_S21 = 21, MODE5_S25 = 25 } mode5_reg_variant_t;

typedef struct {
    mode_arm_t arm;
    int32_t variant; /* mode5_reg_variant_t */
    bool along_n;    /* force action only along in->n (default false: the book's law) */
    int32_t kpp;     /* k_Pp [N/m] Q19.12, > 0 */
    q16_t kdp;       /* k_Dp [N·s/m] Q15.16, > 0 */
    q16_t kfp;       /* k_Fp [-] Q15.16, ≥ 0 */
    q16_t kip;       /* k_Ip [1/s] Q15.16, ≥ 0 */
    q16_t int_max;   /* |∫Δf| limit per axis [N·s] Q15.16, > 0 */
    q16_t alpha1;    /* S25: α1 [1/s] Q15.16, > 0, α1·T < 1 */
    q16_t alpha2;    /* S25: α2 [1/s] Q15.16, > 0 */
} mode5_reg_config_t;

typedef struct {
    q24_t theta[2]; /* S25: θ (velocity estimate, α2/α1·[m/s]) [m/s] Q7.24 */
    q16_t chi[2];   /* S25: χ [N] Q15.16 */
    q24_t rho[2];   /* ρ (5.39) [m] Q7.24 (S25) */
    q16_t kchi;     /* S25: k_χ = k_Dp k_Ip / k_Pp [-] Q15.16 */
} mode5_reg_tm_t;

typedef struct {
    int64_t fint[2]; /* ∫Δf [N·s] Q16.48 */
    int64_t wth[2];  /* S25: w_θ = θ − α2 p_e [m/s] Q16.48 */
    int64_t chi[2];  /* S25: χ [N] Q16.48 */
    mode_tm_t tm;    /* shared telemetry (pe, ve (S21 only), dp, df, fi, ucmd, tau, status) */
    mode5_reg_tm_t t5;
} mode5_reg_state_t;

/* 0 if usable; mode_arm_check codes; −20 bad variant; −21 k_Pp ≤ 0 or k_Dp ≤ 0; −22 k_Fp or
 * k_Ip < 0 or int_max ≤ 0; −23 S25: α1 ≤ 0 or α2 ≤ 0 or α1·T ≥ 1 (forward Euler of the filters
 * must not oscillate). The stability conditions themselves are checked by tools/gaincheck.py. */
int mode5_reg_config_check(const mode5_reg_config_t *cfg);

/* init: all states 0. */
void mode5_reg_init(const mode5_reg_config_t *cfg, mode5_reg_state_t *st);

/*
 * mode5_reg_reset: start a run from the first sample in0 (∫Δf = 0; S25: θ(0) = 0 via
 * w_θ = −α2 p_e(0), χ(0) = α2/α1 Δf(0)). Only q, f, f_d (and n) of in0 are read.
 * Scaling and overflow: α2 p_e Q16×Q24 exact in int64 (Q40 → Q48); α2/α1 Δf by fix_div
 * (Q16, saturating).
 */
void mode5_reg_reset(const mode5_reg_config_t *cfg, mode5_reg_state_t *st, const mode_in_t *in0);

/*
 * mode5_reg_step: τ [N·m] Q15.16; returns MODE_ST_* bits.
 * Scaling and overflow: Δf Q16 saturating; ∫Δf in Q16.48 clamped to ±int_max, read as Q20;
 * k_Ip ∫Δf Q16×Q20 → Q16 [N]; k_Pp Δp Q12×Q24 → Q16 [N]; k_Dp ṗ_e (S21) and k_Dp θ (S25)
 * Q16×Q24 → Q16 [N]; S25: θ = w_θ + α2 p_e formed in int64 Q48 and read as Q24 (±128 m/s,
 * saturating); k_χ = fix_div(k_Dp·k_Ip (Q16), k_Pp (Q12)) in Q16 (saturates at 32768);
 * k_χ χ Q16×Q16 → Q16. u summed in int64 and saturated to ±32768 N; τ = Jᵀu by dyn_jt.
 * Filters: rates −α1 θ [m/s²] and α2 Δf − α1 χ [N/s] in Q16 (saturating), integrated by
 * mode_integ (exact rate·T in Q48).
 */
uint32_t mode5_reg_step(const mode5_reg_config_t *cfg, mode5_reg_state_t *st, const mode_in_t *in,
                        q16_t tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE5_REGULATOR_H */
