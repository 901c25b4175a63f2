/*
 * jdamp.h — joint damping about the commanded joint velocity (hybrid mode, TRACK).
 *
 *   τ_d,j = −d_j · lp(q̇_j − q̇_c,j)
 *
 * q̇_j is the filtered measured joint velocity, q̇_c = J⁻¹ v̄ the joint velocity the task-space
 * reference v̄ = v̄t t asks for (fric.h, fric_qd_from_task), lp an optional first-order low-pass
 * (cut-off fc_hz; 0 = none). It damps the joints' deviation from the reference motion, in
 * joint space, so every joint gets the damping it needs whatever the contact direction: the
 * task-space loops (tangential velocity PID, normal k_v,fb) give a joint a damping that depends
 * on where the contour is, and near a joint's velocity reversal on a falling (Stribeck)
 * friction characteristic that can be less than the friction's negative slope: stick-slip
 * (docs/force-loop.md). It does not oppose the reference motion (q̇_c is subtracted), so the
 * tangential velocity is not slowed down. Defaults and measured figures: docs/force-loop.md.
 */
#ifndef SCARA_JDAMP_H
#define SCARA_JDAMP_H

#include <stdint.h>

#include "fix.h"

typedef struct {
    q16_t d[2];    /* damping per joint [N·m·s/rad] Q15.16, ≥ 0 (0 = off) */
    q30_t lp_a;    /* low-pass coefficient a = exp(−2π fc dt) in Q1.30; 0 = no filter */
    q16_t tau_max; /* |τ_d,j| clamp [N·m] Q15.16 */
} jdamp_config_t;

typedef struct {
    int32_t e_lp[2]; /* filtered velocity deviation [rad/s] Q7.24 */
    q16_t tau[2];    /* last output [N·m] Q15.16 (telemetry) */
} jdamp_state_t;

/* cfg from the damping values, the low-pass cut-off [Hz] Q15.16 (0 = none), the tick [us] and
 * the output clamp. Returns 0, or −1 when fc is neither 0 nor in [1 Hz, a fifth of the tick rate). */
int jdamp_config_init(jdamp_config_t *cfg, q16_t d1, q16_t d2, q16_t fc_hz, uint32_t tick_us,
                      q16_t tau_max);

void jdamp_reset(jdamp_state_t *st);

/* τ_d for both joints from the measured and commanded joint velocities [rad/s] Q7.24.
 * Scaling and overflow: e = q̇ − q̇_c saturates in Q7.24 (±128 rad/s); the filter state stays
 * within the range of e (convex combination, 64-bit product); d·e is a 64-bit product shifted
 * by 24 into Q15.16 and clamped to ±tau_max. */
void jdamp_step(const jdamp_config_t *cfg, jdamp_state_t *st, const int32_t qd[2],
                const int32_t qd_c[2], q16_t tau[2]);

#endif
