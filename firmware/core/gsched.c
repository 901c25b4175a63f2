/* gsched.c — gain-schedule table lookup (see gsched.h). */
#include "gsched.h"

#include "gsched_table.h" /* generated: GS_N_Q2, GS_N_PHI, GS_Q2_SHIFT, GS_PHI_SHIFT, gs_table */

static int32_t interp(const int32_t v[4], uint32_t a, uint32_t b)
{
    /* a, b: weights of the upper neighbours in Q16 (0 .. 65535) */
    const int64_t wa = (int64_t)a;
    const int64_t wb = (int64_t)b;
    const int64_t one = 65536;
    const int64_t acc = (one - wa) * (one - wb) * v[0] + wa * (one - wb) * v[1] +
                        (one - wa) * wb * v[2] + wa * wb * v[3]; /* < 2^32 · 2^21 */
    return (int32_t)fix_rshift_round64(acc, 32U);
}

gsched_val_t gsched_lookup(bang_t q2, bang_t phi)
{
    int32_t q2s = fix_bang_diff(q2, 0U);
    if (q2s < 0) {
        /* mirror: m(−q2, φ) = m(q2, −φ) */
        q2s = (q2s == INT32_MIN) ? INT32_MAX : -q2s;
        phi = (bang_t)0 - phi;
    }
    const uint32_t uq = (uint32_t)q2s; /* [0, 2^31) */
    uint32_t i = uq >> GS_Q2_SHIFT;
    uint32_t a = (uint32_t)(((uint64_t)(uq & ((1U << GS_Q2_SHIFT) - 1U)) << 16) >> GS_Q2_SHIFT);
    if (i >= (uint32_t)GS_N_Q2) {
        i = (uint32_t)GS_N_Q2 - 1U;
        a = 65535U;
    }
    const uint32_t j = phi >> GS_PHI_SHIFT;
    const uint32_t b =
        (uint32_t)(((uint64_t)(phi & ((1U << GS_PHI_SHIFT) - 1U)) << 16) >> GS_PHI_SHIFT);
    const uint32_t j1 = (j + 1U) % (uint32_t)GS_N_PHI;
    gsched_val_t out = {0, 0};
    for (unsigned k = 0; k < 2U; k++) {
        const int32_t v[4] = {gs_table[i][j][k], gs_table[i + 1U][j][k], gs_table[i][j1][k],
                              gs_table[i + 1U][j1][k]};
        const int32_t r = interp(v, a, b);
        if (k == 0U) {
            out.m_ratio = r;
        } else {
            out.sqrt_ratio = r;
        }
    }
    return out;
}

uint32_t gsched_table_id(void)
{
    return GS_TABLE_ID;
}
