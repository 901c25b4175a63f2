/*
 * pid.h — PID / PI with output limit and anti-windup, gains given per call (so a gain schedule
 * can scale them each tick).
 *
 *   u = P + I + D,  P = kp·e,  I += ki·e·dt,  D = −kd·d(meas)/dt  (derivative on the measurement,
 *   so a set-point step gives no derivative kick),  u clamped to ±u_max.
 * Anti-windup (clamping): I may grow only up to the headroom the other terms leave,
 * u_max − P − D (and down to −u_max − P − D), and stays within ±u_max; the clamp never pulls I
 * back, it only stops it growing. The rule is continuous in its inputs (no on/off decision with a
 * one-increment jump), so the fixed-point and the double reference stay together at the limit.
 * When the error reverses, the output leaves the limit at once: the integrator has not wound up.
 * Bumpless transfer: pid_preset sets I so that the next output equals a given value.
 *
 * Formats: the error and the measurement are in Q(e_frac) (24 for [m/s] Q7.24, 16 for [N]
 * Q15.16), gains in Q15.16 of [output unit / error unit] (kd: [output unit · s / error unit]),
 * output [N] Q15.16; the integrator is kept in Q32 (int64) so its rounding does not random-walk.
 */
#ifndef SCARA_PID_H
#define SCARA_PID_H

#include <stdbool.h>
#include <stdint.h>

#include "fix.h"

typedef struct {
    uint32_t dt_q32; /* period [s] in Q0.32 (1 ms = 4294967) */
    uint32_t fs_hz;  /* sample rate [Hz] (1e6 / tick_us, rounded) for the derivative */
    unsigned e_frac; /* fractional bits of error and measurement (16 or 24) */
    q16_t u_max;     /* output limit [N] Q15.16, ≥ 0 */
    int32_t e_max;   /* |error| is clamped to this (Q(e_frac)), keeps the products in range */
} pid_config_t;

typedef struct {
    int64_t i_q32;     /* integrator, output unit in Q32 */
    int32_t meas_prev; /* previous measurement, Q(e_frac) */
    bool init;         /* meas_prev valid */
    /* the terms of the last step, for telemetry, output unit Q15.16 */
    q16_t p, i, d, u;
    bool sat;    /* the output is at (or was clamped to) ±u_max */
    bool frozen; /* integration was suspended (anti-windup) */
} pid_state_t;

void pid_reset(pid_state_t *st);

/*
 * pid_step: one tick. Returns u in Q15.16.
 * Scaling and overflow: e clamped to ±e_max (config: 2^(e_frac+6), i.e. ±64 units);
 * P = kp·e rounded to Q16, saturated; ki·e is an exact 64-bit product (< 2^31 · 2^30 = 2^61)
 * multiplied by dt_q32 in 96-bit precision (two 32×32 products) and rounded to Q32; I clamped to
 * ±u_max; D = −kd·Δmeas·fs as one exact product (Δmeas clamped to ±1 unit per tick, |kd| to
 * 1024, fs ≤ 4096: < 2^62), rounded once, saturated; the sum P + I + D is saturating and clamped to ±u_max.
 */
q16_t pid_step(const pid_config_t *cfg, pid_state_t *st, int32_t kp, int32_t ki, int32_t kd,
               int32_t err, int32_t meas);

/* pid_preset: set I (clamped to ±u_max) so that P + I + D = u_target for the given terms; call
 * after a mode change with the P and D the next step will produce (or 0). */
void pid_preset(const pid_config_t *cfg, pid_state_t *st, q16_t u_target, q16_t p, q16_t d);

/* pid_mul_q32: a · b / 2^s with a 96-bit intermediate, rounded, for the integrator increment.
 * Scaling and overflow: exact for |a| < 2^63, b < 2^32, 32 ≤ s ≤ 95 (s outside is clamped);
 * rounding ignores the product's low 32 bits (exact ties only); result saturated to int64. */
int64_t pid_mul_q32(int64_t a, uint32_t b, unsigned s);

#endif /* SCARA_PID_H */
