/*
 * vel.h — joint velocity estimate: numerical differentiation of the encoder counts followed by a
 * 2nd-order low-pass (paper §II: 100 Hz at 1 kHz).
 *
 * Filter choice (docs/controller.md §2): the default is ζ = 1.0 (critically damped), the number
 * the paper states; a Butterworth (ζ = 0.7071) is one parameter away (vel_lp_zeta). The discrete
 * filter is the bilinear transform with pre-warping at the natural frequency:
 *   K = tan(π fc / fs), D = 1 + 2ζK + K²,
 *   b0 = b2 = K²/D, b1 = 2K²/D, a1 = 2(K² − 1)/D, a2 = (1 − 2ζK + K²)/D,
 *   y[n] = b0 x[n] + b1 x[n−1] + b2 x[n−2] − a1 y[n−1] − a2 y[n−2].
 * Unity gain at DC; gain 1/(2ζ) at fc (−6.0 dB for ζ = 1, −3.0 dB for the Butterworth).
 */
#ifndef SCARA_VEL_H
#define SCARA_VEL_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"

/* Biquad coefficients in Q2.30 (|a1| > 1 for these filters, so Q1.30 cannot be used alone). */
typedef struct {
    int32_t b0, b1, b2, a1, a2; /* Q2.30 (stored in int32 as Q30, |value| < 2) */
} lpf2_config_t;

typedef struct {
    int32_t x1, x2; /* previous inputs, Q7.24 */
    int32_t y1, y2; /* previous outputs, Q7.24 */
} lpf2_state_t;

/*
 * lpf2_design: coefficients for natural frequency fc (Hz, Q15.16), damping zeta (Q15.16) at
 * sample period tick_us. Returns false unless 0 < fc ≤ 0.3 fs and 0.1 ≤ ζ ≤ 2.
 * Scaling and overflow: K = tan(π fc/fs) = sin/cos (fix_sincos) in Q30 (≤ 1.38 for fc ≤ 0.3 fs),
 * K², 2ζK and the numerators in Q30 in int64 (each < 2^32, so the · 2^30 before each division
 * stays < 2^62); every coefficient within 1e-8 of the exact design (tests/unit/test_vel.c).
 * Called at configuration time only (uses 64-bit divisions).
 */
bool lpf2_design(lpf2_config_t *cfg, int32_t fc_hz_q16, int32_t zeta_q16, uint32_t tick_us);

void lpf2_reset(lpf2_state_t *st, int32_t value_q24);

/*
 * lpf2_step: one sample, input and output in Q7.24 (any unit).
 * Scaling and overflow: input clamped to ±64 (2^30); 64-bit accumulator in Q54; with the
 * coefficients lpf2_design makes (Σ|coef| < 3) |acc| < 3 · 2^30 · 2^31 < 2^63, no overflow;
 * one rounding to Q24, saturated to int32. Output error ≤ 0.5 LSB per step; the recursion
 * amplifies the rounding by Σ|h[n]| (≈ 1 for ζ = 1), so the steady-state error is < 2 LSB.
 */
int32_t lpf2_step(const lpf2_config_t *cfg, lpf2_state_t *st, int32_t x_q24);

/* Joint velocity estimator: counts per sample → rad/s, then the low-pass. */
typedef struct {
    lpf2_config_t lp;
    int32_t rad_s_per_count_q32; /* rad/s for one count per tick, Q32: 2π fs / cpr · 2^32 */
    uint32_t max_gap;            /* samples missing for longer than this do not average */
} vel_config_t;

typedef struct {
    lpf2_state_t lp;
    int32_t raw_q24; /* last raw (differentiated) velocity, rad/s Q7.24 */
    uint32_t gap;    /* ticks since the last fresh sample (1 = the previous tick) */
} vel_state_t;

bool vel_config_init(vel_config_t *cfg, int32_t fc_hz_q16, int32_t zeta_q16, uint32_t tick_us,
                     uint32_t counts_per_rev, uint32_t max_gap);
void vel_reset(vel_state_t *st);

/*
 * vel_step: one tick. delta = counts since the last fresh sample, fresh = a new sample arrived
 * this tick. A missing sample holds the previous raw velocity; when samples return after a gap
 * of g ticks the delta is divided by g. Returns the filtered velocity in rad/s Q7.24; writes
 * the raw one to *raw_q24 (may be NULL). Q7.24 rather than Q15.16 because the friction ramp
 * and the velocity loops multiply it by large gains (docs/controller.md §7).
 * Scaling and overflow: raw = delta · rad_s_per_count_q32 / 2^8 in Q24 with a 64-bit product,
 * saturated to int32 and clamped to ±64 rad/s by lpf2_step.
 */
int32_t vel_step(const vel_config_t *cfg, vel_state_t *st, int32_t delta, bool fresh,
                 int32_t *raw_q24);

#endif /* SCARA_VEL_H */
