/*
 * fix.c — fixed-point functions of the firmware core (see fix.h for the contract of each one
 * and docs/fixed-point.md for the derivation of the constants and the measured errors).
 */
#include "fix.h"

/* Q30 multiply used by the polynomials: round(a·b / 2^30). The operands here are bounded by
 * ~1.3 in magnitude, so the result never saturates. */
static inline int32_t mul30(int32_t a, int32_t b)
{
    return (int32_t)fix_rshift_round64((int64_t)a * (int64_t)b, 30U);
}

/* |v| as unsigned, exact even for INT32_MIN */
static inline uint32_t mag32(int32_t v)
{
    return (v < 0) ? 0U - (uint32_t)v : (uint32_t)v;
}

int32_t fix_div(int32_t num, int32_t den, unsigned shift)
{
    const uint64_t d = mag32(den);
    if (d == 0U) {
        return (num >= 0) ? INT32_MAX : -INT32_MAX;
    }
    if (shift > 32U) {
        shift = 32U;
    }
    const uint64_t dividend = (uint64_t)mag32(num) << shift; /* ≤ 2^31 · 2^32 = 2^63 */
    uint64_t q = dividend / d;
    const uint64_t r = dividend % d;
    if (r >= d - r) { /* r ≥ d/2 without overflow: ties away from zero */
        q += 1U;
    }
    if ((num < 0) != (den < 0)) {
        return (q >= (uint64_t)1 << 31) ? INT32_MIN : -(int32_t)q;
    }
    return (q > (uint64_t)INT32_MAX) ? INT32_MAX : (int32_t)q;
}

/* leading zeros of a nonzero 32-bit value: a binary search, 5 steps */
static unsigned clz32(uint32_t v)
{
    unsigned n = 0U;
    for (unsigned w = 16U; w != 0U; w >>= 1) {
        if ((v >> (32U - w)) == 0U) {
            n += w;
            v <<= w;
        }
    }
    return n;
}

/* floor(√x), digit by digit in 32 bits from the highest power of four ≤ x (≤ 16 steps) */
static uint32_t root32(uint32_t x)
{
    if (x == 0U) {
        return 0U;
    }
    uint32_t rem = x;
    uint32_t root = 0U;
    uint32_t bit = 1U << ((31U - clz32(x)) & ~1U);
    while (bit != 0U) {
        const uint32_t t = root + bit;
        root >>= 1;
        if (rem >= t) {
            rem -= t;
            root += bit;
        }
        bit >>= 2;
    }
    return root;
}

/*
 * x ≥ 2^32: normalised by an even shift 2z to y = x·4^z ∈ [2^62, 2^64), y = hi·2^32 + lo; the
 * root of hi, s ∈ [2^15, 2^16), with r = hi − s² ≤ 2s, and one 32-bit division (Zimmermann's
 * square root, one step: q = ⌊(r·2^16 + lo/2^16) / 2s⌋ = ⌊(r·2^15 + lo/2^17) / s⌋, < 2^32)
 * give S = s·2^16 + q ≥ ⌊√y⌋ within 1; S is made ⌊√y⌋ by the exact 64-bit test S² ≤ y < (S+1)²
 * (bounded steps, both ways), and ⌊√x⌋ = ⌊⌊√y⌋ / 2^z⌋. The unit test compares it with the
 * digit-by-digit root on edge cases and 2·10^6 random inputs.
 */
uint32_t fix_isqrt64(uint64_t x)
{
    const uint32_t xh = (uint32_t)(x >> 32);
    if (xh == 0U) {
        return root32((uint32_t)x);
    }
    const unsigned sh = clz32(xh) & ~1U; /* 2z ≤ 30 */
    const uint64_t y = x << sh;
    const uint32_t hi = (uint32_t)(y >> 32);
    const uint32_t s = root32(hi);
    const uint32_t r = hi - s * s;
    /* s ≥ 2^15 (hi ≥ 2^30 after the normalisation): never a division by zero */
    /* NOLINTNEXTLINE(clang-analyzer-core.DivideZero) */
    const uint32_t q = ((r << 15) | ((uint32_t)y >> 17)) / s;
    uint64_t root = ((uint64_t)s << 16) + q;
    if (root > UINT32_MAX) {
        root = UINT32_MAX;
    }
    for (unsigned k = 0U; k < 4U && root * root > y; k++) {
        root--;
    }
    for (unsigned k = 0U; k < 4U && root < UINT32_MAX && (root + 1U) * (root + 1U) <= y; k++) {
        root++;
    }
    return (uint32_t)(root >> (sh / 2U));
}

int32_t fix_hypot(int32_t a, int32_t b)
{
    const uint64_t sq = (uint64_t)((int64_t)a * a) + (uint64_t)((int64_t)b * b); /* ≤ 2^63 */
    uint64_t r = fix_isqrt64(sq);
    /* round to nearest: (r + 1/2)^2 = r^2 + r + 1/4, so round up iff sq − r^2 > r */
    if (sq - r * r > r) {
        r += 1U;
    }
    return (r > (uint64_t)INT32_MAX) ? INT32_MAX : (int32_t)r;
}

/*
 * Polynomials on the first octant. u = x / (π/4) in Q30, 0 ≤ u ≤ 1, so x = u·π/4 ∈ [0, π/4].
 * Coefficients: Taylor series of sin(u·π/4) and cos(u·π/4), c_n = ±(π/4)^n / n! in Q30
 * (docs/fixed-point.md). Truncation error: the first omitted terms are (π/4)^13/13! = 7e-12
 * (sin) and (π/4)^12/12! = 1.2e-10 (cos; it rounds to 0 in Q30). Each Horner step rounds once
 * (≤ 0.5 LSB).
 */
static const int32_t sin_coef[6] = {843314857, -86699834, 2674041, -39273, 336, -2};
static const int32_t cos_coef[6] = {1073741824, -331168970, 17023473, -350031, 3856, -26};

static int32_t poly_sin(int32_t u, int32_t w)
{
    int32_t acc = sin_coef[5];
    for (int i = 4; i >= 0; --i) {
        acc = sin_coef[i] + mul30(w, acc);
    }
    return mul30(u, acc);
}

static int32_t poly_cos(int32_t w)
{
    int32_t acc = cos_coef[5];
    for (int i = 4; i >= 0; --i) {
        acc = cos_coef[i] + mul30(w, acc);
    }
    return acc;
}

/* Octant reduction shared by sin, cos and sincos: the angle a is quadrant·π/2 + r with
 * r ∈ [0, π/2); r is folded to t ∈ [0, π/4] (swap = r was in the upper octant, where
 * sin r = cos(π/2 − r)). */
typedef struct {
    uint32_t quadrant;
    int swap;
    int32_t u; /* t / (π/4) in Q30 */
    int32_t w; /* u^2 in Q30 */
} octant_t;

static octant_t octant_reduce(bang_t a)
{
    octant_t o;
    o.quadrant = a >> 30;
    uint32_t r = a & 0x3FFFFFFFU;
    o.swap = r > (1U << 29);
    if (o.swap) {
        r = (1U << 30) - r;
    }
    o.u = (int32_t)(r << 1); /* r ≤ 2^29, exact */
    o.w = mul30(o.u, o.u);
    return o;
}

void fix_sincos(bang_t a, q30_t *sin_out, q30_t *cos_out)
{
    const octant_t o = octant_reduce(a);
    int32_t s = poly_sin(o.u, o.w);
    int32_t c = poly_cos(o.w);
    if (o.swap) {
        const int32_t t = s;
        s = c;
        c = t;
    }
    switch (o.quadrant) {
    case 0U:
        *sin_out = s;
        *cos_out = c;
        break;
    case 1U:
        *sin_out = c;
        *cos_out = -s;
        break;
    case 2U:
        *sin_out = -s;
        *cos_out = -c;
        break;
    default:
        *sin_out = -c;
        *cos_out = s;
        break;
    }
}

/* sin(a) from one polynomial only: in quadrant q, sin a = ±sin r (q even) or ±cos r (q odd),
 * and the octant fold swaps sin r and cos r. Bit for bit the value fix_sincos gives. */
q30_t fix_sin(bang_t a)
{
    const octant_t o = octant_reduce(a);
    const int use_cos_poly = ((o.quadrant & 1U) != 0U) != (o.swap != 0);
    const int32_t v = use_cos_poly ? poly_cos(o.w) : poly_sin(o.u, o.w);
    return (o.quadrant >= 2U) ? -v : v;
}

/* cos a = sin(a + π/2), exactly (the quadrant shifts by one, the octant fold is the same) */
q30_t fix_cos(bang_t a)
{
    return fix_sin(a + FIX_BANG_QUARTER);
}

/*
 * atan(t)·4/π for t ∈ [0, 1] in Q30, as t·P(t²) with the coefficients of Abramowitz & Stegun
 * 4.4.49 (|ε| ≤ 2e-8 rad on [0, 1]) multiplied by 4/π and rounded to Q30. Result in [0, 2^30]
 * (1.0 = π/4).
 */
static const int32_t atan_coef[9] = {1367130551, -455707613, 273337942, -194254205, 145685040,
                                     -102930767, 58663044,   -22100673, 3918505};

bang_t fix_atan2(int32_t y, int32_t x)
{
    const uint32_t ax = mag32(x);
    const uint32_t ay = mag32(y);
    if (ax == 0U && ay == 0U) {
        return 0U;
    }
    const int swap = ay > ax;
    const uint64_t lo = swap ? ax : ay;
    const uint64_t hi = swap ? ay : ax;
    /* t = lo/hi in Q30, rounded; lo ≤ hi so t ≤ 2^30 */
    const int32_t t = (int32_t)(((lo << 31) + hi) / (hi << 1));
    const int32_t w = mul30(t, t);
    int32_t acc = atan_coef[8];
    for (int i = 7; i >= 0; --i) {
        acc = atan_coef[i] + mul30(w, acc);
    }
    const int32_t f = mul30(t, acc); /* angle / (π/4) in Q30, ∈ [0, 2^30] */
    /* to bang (π/4 = 2^29): halve with rounding; clamp the polynomial's last-LSB overshoot */
    uint32_t ang = ((uint32_t)(f < 0 ? 0 : f) + 1U) >> 1;
    if (ang > (1U << 29)) {
        ang = 1U << 29;
    }
    if (swap) {
        ang = FIX_BANG_QUARTER - ang;
    }
    if (x < 0) {
        ang = FIX_BANG_HALF - ang;
    }
    if (y < 0) {
        ang = 0U - ang;
    }
    return ang;
}

#define FIX_LOG2E_Q30 1549082005LL /* log2(e) · 2^30 */
#define FIX_LN2_Q30 744261118LL    /* ln(2) · 2^30 */
#define FIX_EXP_Y_MAX (24 * FIX_Q16_ONE)
#define FIX_Q30_INV(n) ((((int64_t)1 << 30) + (n) / 2) / (n)) /* 1/n in Q30, a constant */

/* one Horner step of the series: 1 − t·p/n, all Q30 (t, p ∈ [0, 1], so t·p < 2^60) */
static int64_t exp_horner_step(int64_t t, int64_t p, int64_t inv_n)
{
    return FIX_Q30_ONE - fix_rshift_round64(fix_rshift_round64(t * p, 30U) * inv_n, 30U);
}

q30_t fix_exp_neg(q16_t y)
{
    if (y <= 0) {
        return FIX_Q30_ONE;
    }
    if (y >= FIX_EXP_Y_MAX) {
        return 0;
    }
    const int64_t z = ((int64_t)y * FIX_LOG2E_Q30) >> 16; /* y · log2 e, Q30, < 35 · 2^30 */
    const int64_t k = z >> 30;                            /* 0 … 34 */
    const int64_t t = fix_rshift_round64((z & (FIX_Q30_ONE - 1)) * FIX_LN2_Q30, 30U); /* Q30 */
    /* e^(−t) = 1 − t(1 − t/2(1 − t/3(… (1 − t/7)))), the 1/n as Q30 constants (no division) */
    int64_t p = FIX_Q30_ONE;
    p = exp_horner_step(t, p, FIX_Q30_INV(7));
    p = exp_horner_step(t, p, FIX_Q30_INV(6));
    p = exp_horner_step(t, p, FIX_Q30_INV(5));
    p = exp_horner_step(t, p, FIX_Q30_INV(4));
    p = exp_horner_step(t, p, FIX_Q30_INV(3));
    p = exp_horner_step(t, p, FIX_Q30_INV(2));
    p = exp_horner_step(t, p, FIX_Q30_ONE);
    return (q30_t)fix_rshift_round64(p, (unsigned)k);
}
