/*
 * mode_compliance.h — active compliance (stiffness control), book scheme S8 (Ch.3 §1.1,
 * (3.1)–(3.12)): PD control with gravity compensation (2.92), (2.96) applied in contact.
 *
 *   τ = Jᵀ(q) K_P (p_d − p_e(q)) − K_D q̇                    (g ≡ 0: vertical joint axes)
 *
 * Property (3.12): on a frictionless wall of stiffness k with K_P = k_P I, at rest
 *   f_∞ = k k_P / (k + k_P) · max(0, nᵀ(p_d − p_o)) · n,   tᵀ p_e,∞ = tᵀ p_d.
 * The force sensor is not used by the law (only measured). Gains: docs/modes.md §5.
 */
#ifndef SCARA_MODE_COMPLIANCE_H
#define SCARA_MODE_COMPLIANCE_H

#include "mode_common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    mode_arm_t arm;
    int32_t kp[2][2]; /* K_P active stiffness [N/m] Q19.12, symmetric positive definite */
    q16_t kd[2];      /* K_D joint damping [N·m·s/rad] Q15.16, diagonal, ≥ 0 */
} mode_compliance_config_t;

typedef struct {
    mode_tm_t tm;
} mode_compliance_state_t;

/* 0 if usable; mode_arm_check codes; −20 K_P not symmetric positive definite; −21 K_D < 0. */
int mode_compliance_config_check(const mode_compliance_config_t *cfg);
void mode_compliance_init(const mode_compliance_config_t *cfg, mode_compliance_state_t *st);

/*
 * mode_compliance_step: τ [N·m] Q15.16 for this tick; returns MODE_ST_* bits.
 * Scaling and overflow: Δp = p_d − p_e in Q24 (saturating at ±128 m); γ = K_P Δp as
 * Q12×Q24 summed exactly in int64 and rounded to Q16 [N] (saturating at ±32768 N, i.e.
 * k_P·|Δp| bounded); Jᵀγ by dyn_jt; K_D q̇ Q16×Q16 → Q16; sums saturate. Error ≤ 2 LSB
 * (3e-5 N·m) plus the FK error (kin.h).
 */
uint32_t mode_compliance_step(const mode_compliance_config_t *cfg, mode_compliance_state_t *st,
                              const mode_in_t *in, q16_t tau[2]);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_MODE_COMPLIANCE_H */
