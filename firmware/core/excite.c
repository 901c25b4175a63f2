/* excite.c — the multisine excitation of the loop analysis (see excite.h). */
#include "excite.h"

#include <string.h>

/* ticks = s [Q16] · 10^6 / (2^16 · tick_us), rounded, clamped to uint32 (configuration only) */
static uint32_t ticks_of(q16_t s, uint32_t tick_us)
{
    const uint64_t den = (uint64_t)65536U * tick_us;
    const uint64_t t = ((uint64_t)(uint32_t)s * 1000000U + den / 2U) / den;
    return (t > (uint64_t)UINT32_MAX) ? UINT32_MAX : (uint32_t)t;
}

exc_cfg_status_t exc_config_init(exc_config_t *cfg, uint8_t target, q16_t amp_rms, q16_t f0_hz,
                                 q16_t f1_hz, q16_t dur_s, q16_t delay_s, uint32_t tick_us)
{
    memset(cfg, 0, sizeof *cfg);
    if (target == (uint8_t)EXC_OFF) {
        return EXC_CFG_OK;
    }
    if (target != (uint8_t)EXC_SETPOINT && target != (uint8_t)EXC_DISTURB) {
        return EXC_CFG_TARGET;
    }
    if (f0_hz < 0 || f1_hz <= f0_hz || amp_rms < 0 || dur_s < 0 || delay_s < 0 || tick_us == 0U) {
        return EXC_CFG_BAND;
    }
    /* f1 below the Nyquist frequency: f1 · tick < 1/2, i.e. 2 · f1[Q16] · tick_us < 2^16 · 10^6 */
    if ((uint64_t)2U * (uint32_t)f1_hz * tick_us >= (uint64_t)65536U * 1000000U) {
        return EXC_CFG_NYQUIST;
    }
    /* harmonic numbers: k = f · P · tick, k_lo = ceil(f0 …), k_hi = floor(f1 …), k ≥ 1 */
    const uint64_t den = (uint64_t)65536U * 1000000U;
    const uint64_t s0 = (uint64_t)(uint32_t)f0_hz * EXC_PERIOD * tick_us;
    const uint64_t s1 = (uint64_t)(uint32_t)f1_hz * EXC_PERIOD * tick_us;
    uint64_t k_lo = (s0 + den - 1U) / den;
    const uint64_t k_hi = s1 / den;
    if (k_lo < 1U) {
        k_lo = 1U;
    }
    if (k_hi < k_lo || k_hi >= EXC_PERIOD / 2U) {
        return EXC_CFG_BAND;
    }
    const uint64_t count = k_hi - k_lo + 1U;
    const uint64_t stride = (count + EXC_MAX_LINES - 1U) / EXC_MAX_LINES;
    const uint64_t lines = (k_hi - k_lo) / stride + 1U;
    cfg->target = target;
    cfg->n_lines = (uint16_t)lines;
    cfg->k_lo = (uint16_t)k_lo;
    cfg->stride = (uint16_t)stride;
    /* a = √(2 amp² / L): amp² in Q32 → a in Q16 */
    const uint64_t amp = (uint32_t)amp_rms;
    cfg->a_line = (q16_t)fix_isqrt64((amp * amp * 2U) / lines);
    cfg->delay_ticks = ticks_of(delay_s, tick_us);
    uint64_t periods = ((uint64_t)ticks_of(dur_s, tick_us) + EXC_PERIOD / 2U) / EXC_PERIOD;
    if (periods < 1U) {
        periods = 1U;
    }
    const uint64_t dur = periods * EXC_PERIOD;
    cfg->dur_ticks =
        (dur > (uint64_t)UINT32_MAX) ? (UINT32_MAX & ~(EXC_PERIOD - 1U)) : (uint32_t)dur;
    for (uint64_t i = 0; i < lines; i++) {
        /* Schroeder: φ_i = −π i (i + 1) / L, as a binary angle (2^31 = π), wrapping */
        const uint64_t num = (i * (i + 1U)) % (2U * lines); /* φ is 2π-periodic in i(i+1)/L */
        const uint32_t ph = (uint32_t)((num << 31) / lines);
        cfg->phase[i] = (bang_t)(0U - ph);
    }
    return EXC_CFG_OK;
}

q16_t exc_value(const exc_config_t *cfg, uint32_t n)
{
    if (cfg->target == (uint8_t)EXC_OFF || n < cfg->delay_ticks ||
        n - cfg->delay_ticks >= cfg->dur_ticks) {
        return 0;
    }
    const uint32_t m = (n - cfg->delay_ticks) & (EXC_PERIOD - 1U);
    int64_t sum = 0;
    for (unsigned i = 0; i < EXC_MAX_LINES && i < (unsigned)cfg->n_lines; i++) {
        const uint32_t k = (uint32_t)cfg->k_lo + (uint32_t)i * cfg->stride;
        const bang_t ang = (bang_t)((k * m) << (32U - EXC_PERIOD_LOG2)) + cfg->phase[i];
        sum += (int64_t)cfg->a_line * fix_sin(ang);
    }
    return fix_sat32(fix_rshift_round64(sum, 30U));
}
