/*
 * kin.h — SCARA (planar 2R) kinematics: forward kinematics, Jacobian, Jᵀ·F, J·q̇, inverse
 * kinematics with elbow choice.
 *
 *   x = l1 c1 + l2 c12,  y = l1 s1 + l2 s12
 *   J = [ −l1 s1 − l2 s12   −l2 s12 ]
 *       [  l1 c1 + l2 c12    l2 c12 ]      det J = l1 l2 sin q2
 * J is singular at q2 = 0 and q2 = π (arm stretched or folded). Nothing here inverts J, so
 * nothing overflows there; kin_fk flags |sin q2| < sing_s2 with KIN_NEAR_SINGULAR so that the
 * supervisor and the telemetry can say so.
 */
#ifndef SCARA_KIN_H
#define SCARA_KIN_H

#include <stdint.h>

#include "fix.h"

typedef struct {
    q24_t l1, l2;  /* [m] Q7.24, 0 < l ≤ 2 */
    q30_t sing_s2; /* |sin q2| below which KIN_NEAR_SINGULAR is set, Q1.30 */
} kin_config_t;

typedef enum {
    KIN_OK = 0,
    KIN_NEAR_SINGULAR = 1, /* |sin q2| < sing_s2 */
    KIN_UNREACHABLE = 2,   /* IK: target outside the annulus |l1 − l2| ≤ r ≤ l1 + l2 */
} kin_status_t;

typedef struct {
    q30_t s1, c1, s12, c12, s2, c2; /* Q1.30 */
    q24_t x, y;                     /* tip position [m] Q7.24 */
    q24_t j[2][2];                  /* Jacobian [m/rad] Q7.24, j[row][col] */
    kin_status_t status;
} kin_pose_t;

/*
 * kin_fk: sines/cosines, tip position and Jacobian at (q1, q2).
 * Scaling and overflow: Q24 × Q30 products rounded to Q24 (fix_mul), sums of two terms;
 * |x|, |y|, |J| ≤ l1 + l2 ≤ 4 m, far inside Q7.24. Error ≤ 1.5 LSB of Q24 per entry plus the
 * sin/cos error (< 5e-9 relative) — i.e. < 2e-7 m.
 */
void kin_fk(const kin_config_t *cfg, bang_t q1, bang_t q2, kin_pose_t *out);

/*
 * kin_jt: joint torques τ = Jᵀ F for a Cartesian force F [N] Q15.16 → [N·m] Q15.16.
 * Scaling and overflow: Q24 × Q16 products summed exactly in int64 (< 2^63 for |J| < 128,
 * |F| < 32768), one rounding to Q16, saturated. Error ≤ 0.5 LSB.
 */
void kin_jt(const kin_pose_t *k, const q16_t f[2], q16_t tau[2]);

/*
 * kin_jv: tip velocity v = J q̇ for q̇ [rad/s] Q7.24 → [m/s] Q7.24.
 * Scaling and overflow: Q24 × Q24 products summed exactly in int64 (< 2^63 for |J| < 128,
 * |q̇| < 128), one rounding (shift 24) to Q24, saturated at ±128 m/s. Error ≤ 0.5 LSB.
 */
void kin_jv(const kin_pose_t *k, const int32_t qd_q24[2], q24_t v[2]);

/*
 * kin_ik: joint angles for the tip at (x, y); elbow = +1 gives q2 ≥ 0, −1 gives q2 ≤ 0.
 * Returns KIN_UNREACHABLE (and the nearest stretched/folded pose) outside the annulus,
 * KIN_NEAR_SINGULAR when |sin q2| < sing_s2, else KIN_OK.
 * Scaling and overflow: r² − l1² − l2² and 2 l1 l2 from exact 64-bit products of the Q24
 * inputs, rounded once to Q32; c2 = their ratio in Q30 by one 64-bit division (numerator
 * clamped to ±2^33, i.e. |c2| ≤ 64 before the clamp to ±1; |c2| within 2^-20 of 1 counts as the
 * stretched/folded pose, beyond as unreachable); s2 = √(1 − c2²) via fix_isqrt64 in Q60 → Q30;
 * angles by fix_atan2. Error: c2 within ~1e-9; q2 within ~1e-9/|sin q2| rad plus the atan2 error
 * (3e-8 rad); the inputs' own Q24 rounding (3e-8 m) adds ≈ 1e-7/|sin q2| rad.
 * Uses one 64/64 division (configuration time: the start pose).
 */
kin_status_t kin_ik(const kin_config_t *cfg, q24_t x, q24_t y, int32_t elbow, bang_t *q1,
                    bang_t *q2);

#endif /* SCARA_KIN_H */
