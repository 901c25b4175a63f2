/* jdamp.c — joint damping about the commanded joint velocity (see jdamp.h). */
#include "jdamp.h"

int jdamp_config_init(jdamp_config_t *cfg, q16_t d1, q16_t d2, q16_t fc_hz, uint32_t tick_us,
                      q16_t tau_max)
{
    cfg->d[0] = d1;
    cfg->d[1] = d2;
    cfg->tau_max = tau_max;
    cfg->lp_a = 0;
    if (fc_hz <= 0) {
        return 0;
    }
    /* refused at fc·dt ≥ 1/5 (exactly: fc [Hz] Q16 · tick_us · 5 ≥ 2^16 · 10^6) */
    const int64_t fc_tick = (int64_t)fc_hz * (int64_t)tick_us; /* < 2^31 · 2^32 */
    if (fc_hz < 65536 || fc_tick >= (int64_t)65536 * 200000) {
        return -1;
    }
    /* fc·dt in Q16 (rounded down) */
    const int64_t fcdt_q16 = fc_tick / 1000000;
    /* a = exp(−2π fc dt): y = 2π fc dt in Q16 → fix_exp_neg wants its argument's format */
    const int64_t y_q16 = (fcdt_q16 * 411775) >> 16; /* 2π in Q16 = 411775 */
    cfg->lp_a = fix_exp_neg((q16_t)y_q16);
    return 0;
}

void jdamp_reset(jdamp_state_t *st)
{
    st->e_lp[0] = 0;
    st->e_lp[1] = 0;
    st->tau[0] = 0;
    st->tau[1] = 0;
}

void jdamp_step(const jdamp_config_t *cfg, jdamp_state_t *st, const int32_t qd[2],
                const int32_t qd_c[2], q16_t tau[2])
{
    for (unsigned j = 0; j < 2U; j++) {
        const int32_t e = fix_sub_sat(qd[j], qd_c[j]);
        int32_t ef = e;
        if (cfg->lp_a > 0) {
            /* y += (1 − a)(e − y): a convex combination of y and e, no overflow */
            const int64_t diff = (int64_t)e - (int64_t)st->e_lp[j];
            const int64_t one_minus_a = ((int64_t)1 << 30) - (int64_t)cfg->lp_a;
            ef = (int32_t)((int64_t)st->e_lp[j] + fix_rshift_round64(diff * one_minus_a, 30U));
        }
        st->e_lp[j] = ef;
        int32_t t = fix_sat32(-fix_rshift_round64((int64_t)cfg->d[j] * ef, 24U));
        if (t > cfg->tau_max) {
            t = cfg->tau_max;
        } else if (t < -cfg->tau_max) {
            t = -cfg->tau_max;
        }
        st->tau[j] = t;
        tau[j] = t;
    }
}
