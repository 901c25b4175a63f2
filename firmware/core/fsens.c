/* fsens.c — force sensor scaling, sign and tare (see fsens.h). */
#include "fsens.h"

bool fsens_config_init(fsens_config_t *cfg, q16_t full_scale, int32_t sign, uint32_t tare_samples)
{
    if (full_scale <= 0 || (sign != 1 && sign != -1) || tare_samples == 0U ||
        tare_samples > 4096U) {
        return false;
    }
    /* full_scale [Q16] / 32768 in Q30 = full_scale · 2^-1: exact (one count = full_scale/2^15,
     * as the plant's sensor model and the DBC scale it) */
    const int64_t g = (int64_t)full_scale / 2 + ((int64_t)full_scale & 1);
    cfg->n_per_count_q30 = (int32_t)(sign * g);
    cfg->tare_samples = tare_samples;
    return true;
}

void fsens_reset(fsens_state_t *st)
{
    st->bias[0] = 0;
    st->bias[1] = 0;
    st->sum[0] = 0;
    st->sum[1] = 0;
    st->count = 0U;
    st->taring = false;
}

void fsens_tare_start(fsens_state_t *st)
{
    st->sum[0] = 0;
    st->sum[1] = 0;
    st->count = 0U;
    st->taring = true;
}

q16_t fsens_scale(const fsens_config_t *cfg, int16_t raw)
{
    return (q16_t)fix_rshift_round64((int64_t)raw * cfg->n_per_count_q30, 14U);
}

bool fsens_step(const fsens_config_t *cfg, fsens_state_t *st, const int16_t raw[2], bool fresh,
                q16_t f[2])
{
    bool done = false;
    if (fresh && st->taring) {
        st->sum[0] += raw[0];
        st->sum[1] += raw[1];
        st->count++;
        if (st->count >= cfg->tare_samples) {
            for (unsigned i = 0; i < 2U; i++) {
                const int64_t num = (int64_t)st->sum[i] * cfg->n_per_count_q30; /* Q30 · count */
                const int64_t den = (int64_t)st->count << 14;
                st->bias[i] = (q16_t)fix_div_round64(num, den); /* den > 0 */
            }
            st->taring = false;
            done = true;
        }
    }
    /* the caller keeps the last raw sample when not fresh, so scaling it again holds it */
    f[0] = fix_sub_sat(fsens_scale(cfg, raw[0]), st->bias[0]);
    f[1] = fix_sub_sat(fsens_scale(cfg, raw[1]), st->bias[1]);
    return done;
}
