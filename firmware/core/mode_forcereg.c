/* mode_forcereg.c — book S14 / S15 as S16 / S17 with a constant p_d = p_c0 (see mode_forcereg.h). */
#include "mode_forcereg.h"

#include <string.h>

static int32_t par_variant(int32_t v)
{
    return (v == MODE_FREG_S14) ? MODE_PAR_S16 : MODE_PAR_S17;
}

int mode_forcereg_config_check(const mode_forcereg_config_t *cfg)
{
    if (cfg->variant != MODE_FREG_S14 && cfg->variant != MODE_FREG_S15) {
        return -20;
    }
    mode_parallel_config_t p = cfg->par;
    p.variant = par_variant(cfg->variant);
    return mode_parallel_config_check(&p);
}

void mode_forcereg_init(const mode_forcereg_config_t *cfg, mode_forcereg_state_t *st)
{
    memset(st, 0, sizeof(*st));
    mode_parallel_init(&cfg->par, &st->par);
}

void mode_forcereg_reset(const mode_forcereg_config_t *cfg, mode_forcereg_state_t *st,
                         const q24_t pc0[2])
{
    mode_forcereg_init(cfg, st);
    st->pc0[0] = pc0[0];
    st->pc0[1] = pc0[1];
}

uint32_t mode_forcereg_step(const mode_forcereg_config_t *cfg, mode_forcereg_state_t *st,
                            const mode_in_t *in, q16_t tau[2])
{
    mode_parallel_config_t pcfg = cfg->par; /* the same gains, variant S16 or S17 */
    pcfg.variant = par_variant(cfg->variant);
    mode_in_t hold = *in;
    for (unsigned i = 0; i < 2U; ++i) {
        hold.pd[i] = st->pc0[i];
        hold.pd_d[i] = 0;
        hold.pd_dd[i] = 0;
    }
    const uint32_t status = mode_parallel_step(&pcfg, &st->par, &hold, tau);
    st->par.tm.pc[0] = st->pc0[0];
    st->par.tm.pc[1] = st->pc0[1];
    return status;
}
