/*
 * fix.h — the fixed-point library of the scara-fc firmware core.
 *
 * Every physical quantity the firmware carries has one representation, fixed here.
 * Full rationale and error tables: docs/fixed-point.md.
 *
 * | quantity                              | type      | format         | range        | resolution |
 * |---------------------------------------|-----------|----------------|--------------|------------|
 * | joint angle q1,q2; direction θ, θr    | bang_t    | 2^32 = 1 turn  | 1 turn, wraps| 1.46e-9 rad|
 * | signed angle difference               | int32_t   | 2^31 = π       | [-π, π)      | 1.46e-9 rad|
 * | sin, cos, unit vector components      | q30_t     | Q1.30          | [-2, 2)      | 9.3e-10    |
 * | position, length [m]; Jacobian [m/rad]| q24_t     | Q7.24          | [-128, 128)  | 6.0e-8     |
 * | linear velocity [m/s]                 | q24_t     | Q7.24          | [-128, 128)  | 6.0e-8     |
 * | angular velocity [rad/s]              | q16_t     | Q15.16         | [-32768, ..) | 1.5e-5     |
 * | force [N], torque [N·m]               | q16_t     | Q15.16         | [-32768, ..) | 1.5e-5     |
 * | gains                                 | int32_t   | per parameter (parameter table)             |
 * | PWM duty                              | q15_t     | Q0.15          | [-1, 1)      | 3.05e-5    |
 * | time                                  | uint32_t  | 1 kHz ticks; periods in µs                  |
 *
 * Why these formats (short; see docs/fixed-point.md):
 * - Binary angles: a full turn is 2^32, so θr = θ − q1 and every other angle difference wraps
 *   exactly in unsigned arithmetic (well defined in C). The resolution (1.46e-9 rad) is far below
 *   one joint encoder count (2π / (8000·100) = 7.9e-6 rad).
 * - Q1.30 for sin/cos: ±1.0 must be representable exactly (Q0.31 cannot hold +1.0), and a sum of
 *   two unit components still fits.
 * - Q7.24 for lengths and linear velocities: the workspace radius is 0.66 m and speeds are below
 *   1 m/s, so ±128 is ample headroom for intermediate sums; 60 nm is far below the 5 µm a joint
 *   encoder count moves the tip.
 * - Q15.16 for angular velocity, force and torque: motor-side speeds reach a few hundred rad/s,
 *   forces stay below a few hundred N (sensor ±130 N class); 1.5e-5 is far below a velocity
 *   quantum (one count per tick = 7.9e-3 rad/s) and the F/T sensor's 16-bit step.
 * - Q0.15 for PWM duty: the amplifier's resolution is at most 15 bits plus sign.
 *
 * Conventions for every function below:
 * - All functions are pure, use no globals and no floating point, and give the same bits on
 *   every C11 target: they never shift a negative value right (implementation-defined), never
 *   convert an out-of-range value to a signed type (implementation-defined), and never overflow a
 *   signed type (undefined). Right shifts that round are done on magnitudes.
 * - "Rounding" means round to nearest, ties away from zero, so that f(−a) = −f(a) holds exactly.
 * - "Saturating" means the exact result is clamped to [INT32_MIN, INT32_MAX].
 */
#ifndef SCARA_FIX_H
#define SCARA_FIX_H

#include <stdint.h>

/* ---- types -------------------------------------------------------------------------------- */
typedef uint32_t bang_t; /* binary angle: 2^32 = one turn, wraps; 1 LSB = 1.46e-9 rad */
typedef int32_t q30_t;   /* Q1.30: sin, cos, unit vectors; [-2, 2), 1 LSB = 9.3e-10 */
typedef int32_t q24_t;   /* Q7.24: [m], [m/s], [m/rad]; [-128, 128), 1 LSB = 6.0e-8 */
typedef int32_t q16_t;   /* Q15.16: [rad/s], [N], [N·m]; [-32768, 32768), 1 LSB = 1.5e-5 */
typedef int16_t q15_t;   /* Q0.15: PWM duty; [-1, 1), 1 LSB = 3.05e-5 */

/* ---- format constants (compile-time constants; macros only for these) --------------------- */
#define FIX_Q30_ONE ((q30_t)1 << 30)
#define FIX_Q24_ONE ((q24_t)1 << 24)
#define FIX_Q16_ONE ((q16_t)1 << 16)
#define FIX_Q15_MAX ((q15_t)INT16_MAX) /* 1 − 2^-15 */
#define FIX_Q15_MIN ((q15_t)INT16_MIN) /* −1 */

#define FIX_BANG_QUARTER ((bang_t)1 << 30) /* π/2 */
#define FIX_BANG_HALF ((bang_t)1 << 31)    /* π */

/*
 * FIX_Q_RATIO(q, num, den): the compile-time constant num/den in Q<q> (q ≤ 31), rounded to
 * nearest, ties away from zero. num and den are integers, den > 0, |num/den| < 2^(31−q).
 * Example: link length 0.33 m = FIX_Q_RATIO(24, 33, 100). Integer arithmetic only, so it works
 * in firmware/core, in `static const` initialisers and in `case` labels.
 */
#define FIX_Q_RATIO(q, num, den)                                                                   \
    ((int32_t)((((int64_t)(num) * ((int64_t)1 << (q))) +                                           \
                (((int64_t)(num) < 0) ? -((int64_t)(den) / 2) : ((int64_t)(den) / 2))) /           \
               (int64_t)(den)))
#define FIX_Q30_RATIO(num, den) FIX_Q_RATIO(30, num, den)
#define FIX_Q24_RATIO(num, den) FIX_Q_RATIO(24, num, den)
#define FIX_Q16_RATIO(num, den) FIX_Q_RATIO(16, num, den)

/* FIX_BANG_RATIO(num, den): the angle num/den of a full turn as bang_t (wraps; den > 0).
 * Example: 90° = FIX_BANG_RATIO(90, 360), −30° = FIX_BANG_RATIO(-30, 360). */
#define FIX_BANG_RATIO(num, den) ((bang_t)(uint64_t)FIX_TURN_RATIO_(num, den))
#define FIX_TURN_RATIO_(num, den)                                                                  \
    ((((int64_t)(num) * ((int64_t)1 << 32)) +                                                      \
      (((int64_t)(num) < 0) ? -((int64_t)(den) / 2) : ((int64_t)(den) / 2))) /                     \
     (int64_t)(den))

/* 2π in Q28 and 2^32/(2π) (bang per radian) in Q0, rounded. */
#define FIX_TWO_PI_Q28 ((int32_t)1686629713)
#define FIX_BANG_PER_RAD ((int32_t)683565276)

/* ---- saturation and basic arithmetic ------------------------------------------------------ */

/*
 * fix_sat32: clamp a 64-bit value to int32_t.
 * Scaling and overflow: format unchanged; exact inside [INT32_MIN, INT32_MAX], saturates at
 * both ends. Max error 0 inside the range.
 */
static inline int32_t fix_sat32(int64_t x)
{
    if (x > INT32_MAX) {
        return INT32_MAX;
    }
    if (x < INT32_MIN) {
        return INT32_MIN;
    }
    return (int32_t)x;
}

/* fix_sat16: clamp to int16_t (e.g. Q15 PWM duty from a Q15 value held in 32 bits).
 * Scaling and overflow: format unchanged, saturates at INT16_MIN/INT16_MAX. */
static inline int16_t fix_sat16(int32_t x)
{
    if (x > INT16_MAX) {
        return INT16_MAX;
    }
    if (x < INT16_MIN) {
        return INT16_MIN;
    }
    return (int16_t)x;
}

/* fix_add_sat: a + b. Scaling and overflow: a, b, result in the same format; 33-bit exact sum,
 * saturates at both ends; max error 0 when the sum is in range. */
static inline int32_t fix_add_sat(int32_t a, int32_t b)
{
    return fix_sat32((int64_t)a + (int64_t)b);
}

/* fix_sub_sat: a − b. Scaling and overflow: as fix_add_sat. */
static inline int32_t fix_sub_sat(int32_t a, int32_t b)
{
    return fix_sat32((int64_t)a - (int64_t)b);
}

/* fix_neg_sat: −a. Scaling and overflow: format unchanged; −INT32_MIN saturates to INT32_MAX
 * (the only inexact input, error 1 LSB). */
static inline int32_t fix_neg_sat(int32_t a)
{
    return (a == INT32_MIN) ? INT32_MAX : -a;
}

/* fix_abs_sat: |a|. Scaling and overflow: format unchanged; |INT32_MIN| saturates to INT32_MAX
 * (error 1 LSB, only for that input). */
static inline int32_t fix_abs_sat(int32_t a)
{
    if (a >= 0) {
        return a;
    }
    return fix_neg_sat(a);
}

/*
 * fix_rshift_round64: x / 2^shift rounded to nearest, ties away from zero.
 * Scaling and overflow: result has `shift` fewer fractional bits than x. Never overflows
 * (the magnitude only shrinks). shift > 62 is treated as 62; shift = 0 returns x. Works on the
 * magnitude, so no negative value is ever shifted. Max error 0.5 LSB of the result.
 */
static inline int64_t fix_rshift_round64(int64_t x, unsigned shift)
{
    if (shift == 0U) {
        return x;
    }
    if (shift > 62U) {
        shift = 62U;
    }
    const uint64_t half = (uint64_t)1 << (shift - 1U);
    if (x >= 0) {
        return (int64_t)(((uint64_t)x + half) >> shift);
    }
    const uint64_t mag = (uint64_t)0 - (uint64_t)x; /* |x|, exact even for INT64_MIN */
    return -(int64_t)((mag + half) >> shift);
}

/*
 * fix_div_round64: num / den rounded to nearest, ties away from zero (f(−a) = −f(a)), for
 * den > 0; returns 0 for den ≤ 0 (a caller's guard, never a value). Works on |num| as uint64,
 * so INT64_MIN is exact. The core's one rounding division (a 64-bit division: a library call
on Cortex-M4, so mostly configuration time and per-segment set-up; vel.c, fric.c, fsens.c and
ilc_front.c call it in the tick).
 */
static inline int64_t fix_div_round64(int64_t num, int64_t den)
{
    if (den <= 0) {
        return 0;
    }
    const uint64_t n = (num < 0) ? (uint64_t)0 - (uint64_t)num : (uint64_t)num;
    const uint64_t q = (n + (uint64_t)den / 2U) / (uint64_t)den;
    return (num < 0) ? -(int64_t)q : (int64_t)q;
}

/*
 * fix_mul: (a · b) / 2^shift, rounded, saturating. The result format is
 * Q(fa + fb − shift) for inputs with fa and fb fractional bits; e.g. q24 × q30 with shift 30
 * gives q24, q16 × q16 with shift 16 gives q16.
 * Scaling and overflow: exact 64-bit product (|a·b| ≤ 2^62, never overflows), one rounding,
 * then saturation to int32. shift ≤ 62 (larger is treated as 62). Max error 0.5 LSB of the
 * result when it is in range.
 */
static inline int32_t fix_mul(int32_t a, int32_t b, unsigned shift)
{
    return fix_sat32(fix_rshift_round64((int64_t)a * (int64_t)b, shift));
}

/*
 * fix_shift_sat: convert x between Q formats: x · 2^shift for shift ≥ 0 (saturating), x / 2^−shift
 * rounded (ties away from zero) for shift < 0. E.g. q24 → q16: fix_shift_sat(x, -8).
 * Scaling and overflow: |shift| ≤ 62 (clamped); left shifts saturate at both ends; right shifts
 * have max error 0.5 LSB.
 */
static inline int32_t fix_shift_sat(int32_t x, int shift)
{
    if (shift >= 0) {
        const unsigned s = (shift > 31) ? 31U : (unsigned)shift;
        /* multiply instead of shifting so negative values are handled without UB */
        const int64_t limit = (int64_t)1 << (31U - s); /* |x| beyond this overflows */
        if (x >= limit) {
            return INT32_MAX;
        }
        if (x < -limit) {
            return INT32_MIN;
        }
        return (int32_t)((int64_t)x * ((int64_t)1 << s));
    }
    const unsigned r = (shift < -62) ? 62U : (unsigned)(-shift);
    return (int32_t)fix_rshift_round64(x, r);
}

/* ---- binary angles ------------------------------------------------------------------------ */

/*
 * fix_bang_diff: the signed angle a − b in [−π, π), as int32_t with 2^31 = π.
 * Wraps exactly: fix_bang_diff(1, UINT32_MAX) = 2.
 * Scaling and overflow: binary angle in, signed binary angle out; exact (no rounding). The
 * difference of exactly π maps to INT32_MIN (−π). Portable: no implementation-defined
 * unsigned → signed conversion.
 */
static inline int32_t fix_bang_diff(bang_t a, bang_t b)
{
    const uint32_t d = a - b; /* modulo 2^32, well defined */
    if (d <= (uint32_t)INT32_MAX) {
        return (int32_t)d;
    }
    return -(int32_t)(UINT32_MAX - d) - 1;
}

/* fix_bang_from_s32: a signed binary angle (2^31 = π) as bang_t. Exact, wraps (well defined). */
static inline bang_t fix_bang_from_s32(int32_t a)
{
    return (bang_t)a;
}

/*
 * fix_s32_to_rad_q24: signed binary angle (2^31 = π) → radians in Q7.24.
 * Scaling and overflow: result = a · 2π / 2^32 · 2^24 = a · (2π in Q28) / 2^36, rounded;
 * |result| ≤ π, never saturates. Max error 0.5 LSB + 2π·2^-29 relative (constant rounding),
 * i.e. < 1 LSB of Q24 over the whole range.
 */
static inline q24_t fix_s32_to_rad_q24(int32_t a)
{
    return (q24_t)fix_rshift_round64((int64_t)a * FIX_TWO_PI_Q28, 36U);
}

/*
 * fix_rad_q24_to_bang: radians in Q7.24 → binary angle (wraps modulo one turn).
 * Scaling and overflow: result = r · 2^32/(2π) / 2^24 = r · FIX_BANG_PER_RAD / 2^24, rounded;
 * any input is valid (|r| < 128 rad is ~20 turns; the result wraps). Max error 0.5 LSB plus
 * 0.42·|r [rad]| LSB from the rounded constant: < 2 LSB (3e-9 rad) for |r| ≤ π, < 55 LSB
 * (8e-8 rad) at |r| = 128.
 */
static inline bang_t fix_rad_q24_to_bang(q24_t r)
{
    const int64_t v = fix_rshift_round64((int64_t)r * FIX_BANG_PER_RAD, 24U);
    return (bang_t)(uint64_t)v; /* modulo 2^32, well defined */
}

/* ---- functions in fix.c ------------------------------------------------------------------- */

/*
 * fix_div: (num · 2^shift) / den, rounded, saturating. Result format Q(fn + shift − fd).
 * E.g. q24 / q24 with shift 24 gives q24; q16 / q24 with shift 24 gives q16.
 * Scaling and overflow: exact 64-bit dividend (|num|·2^shift ≤ 2^63), one rounding, saturation
 * to [INT32_MIN, INT32_MAX]. shift ≤ 32 (larger is treated as 32). den = 0 gives INT32_MAX for
 * num ≥ 0 and −INT32_MAX for num < 0. Max error 0.5 LSB of the result when in range.
 * Cost: one 64/64 unsigned division (a library call on Cortex-M4).
 */
int32_t fix_div(int32_t num, int32_t den, unsigned shift);

/*
 * fix_isqrt64: floor(√x).
 * Scaling and overflow: for x in Q(2f) the result is in Q(f) (e.g. the sum of two squared q24
 * values, which is Q48, gives q24). Result ≤ 2^32 − 1, never overflows. Exact (error 0 after
 * flooring, i.e. < 1 LSB). Below 2^32 a 32-bit digit-by-digit root (≤ 16 steps); above, the
 * root of the top 32 bits and one 32-bit division, corrected exactly (fix.c).
 */
uint32_t fix_isqrt64(uint64_t x);

/*
 * fix_hypot: √(a² + b²), rounded to nearest, in the format of a and b.
 * Scaling and overflow: exact 64-bit sum of squares (≤ 2^63); the result saturates at INT32_MAX
 * (only when √(a² + b²) > INT32_MAX, i.e. beyond full scale). Max error 0.5 LSB.
 */
int32_t fix_hypot(int32_t a, int32_t b);

/*
 * fix_sin, fix_cos: sine and cosine of a binary angle, in Q1.30.
 * Scaling and overflow: the result is in [−2^30, 2^30], never saturates; sin(0) = 0 and
 * cos(0) = 2^30 exactly, as are the values at every multiple of π/2.
 * Method: reduction to [0, π/4] by octant symmetry (exact), then the Taylor polynomial of
 * degree 11 (sin) or 10 (cos) in Q30 with 64-bit products (truncation error ≤ 1.2e-10).
 * fix_cos(a) is fix_sin(a + π/2) exactly.
 * Max error: 4 LSB of Q30 (3.7e-9), asserted by tests/unit/test_fix.c (measured 3.2 LSB);
 * the contract is 1e-6. Details: docs/fixed-point.md.
 */
q30_t fix_sin(bang_t a);
q30_t fix_cos(bang_t a);

/* fix_sincos: both at once (same results, bit for bit, as fix_sin and fix_cos). */
void fix_sincos(bang_t a, q30_t *sin_out, q30_t *cos_out);

/*
 * fix_atan2: the direction of the vector (x, y) as a binary angle, any common format of x, y.
 * Scaling and overflow: any int32 inputs including INT32_MIN (magnitudes are taken unsigned);
 * result in [0, 2^32) wrapping, i.e. atan2(y, x) mod 2π. atan2(0, 0) = 0 by definition. Exact on
 * the axes (0, π/2, π, 3π/2).
 * Method: octant reduction, one rounded 64-bit division for t = min/max in Q30, a degree-17 odd
 * polynomial (Abramowitz & Stegun 4.4.49, |ε| ≤ 2e-8 rad), octant reconstruction.
 * Max error: 5e-8 rad for every input (measured 1.5e-8 rad); the contract is 1e-5 rad for
 * |v| ≥ 16 LSB. Details: docs/fixed-point.md.
 */
bang_t fix_atan2(int32_t y, int32_t x);

/*
 * fix_exp_neg: exp(−y) for y [-] Q15.16 → Q30 (y ≤ 0 gives 1.0; y ≥ 24 gives 0).
 * exp(−y) = 2^−k · e^(−t), k = ⌊y·log2 e⌋, t = (y·log2 e − k)·ln 2 ∈ [0, ln 2): the Taylor
 * series of e^(−t) to the 7th power (remainder ≤ t⁸/8! < 1.3e-6), Horner in Q30 (7 steps, each
 * rounded; the 1/n are Q30 constants, no division). Max error: 2e-6 absolute (tests/unit/test_fix.c compares with exp over 0..30; measured 1.22e-6). Used by
 * the friction compensation's Stribeck hump (fric.h).
 */
q30_t fix_exp_neg(q16_t y);

#endif /* SCARA_FIX_H */
