/*
 * mode_any.h — one book scheme (S1, S8, S10, S11, S14–S18, S20) behind one configure / step
 * pair, for the closed-loop programs that run any of them on the same task
 * (bench_modes.c: instructions per step; compare_modes.c: the model-level comparison).
 * The configs come from the reference configuration (modes_ref_conv.h), each is checked with
 * its module's config_check, and the state is reset as at the first tick of the law.
 */
#ifndef SCARA_MODE_ANY_H
#define SCARA_MODE_ANY_H

#include <stdbool.h>

#include "loop_common.h"

typedef struct {
    int scheme;
    mode_compliance_config_t c8;
    mode_impedance_config_t ci;
    mode_forcereg_config_t cf;
    mode_parallel_config_t cp;
    mode_stiffadapt_config_t cs;
    mode_compliance_state_t s8;
    mode_impedance_state_t si;
    mode_forcereg_state_t sf;
    mode_parallel_state_t sp;
    mode_stiffadapt_state_t ss;
} mode_any_t;

/* the schemes mode_any runs */
static const int MODE_ANY_SCHEMES[] = {1, 8, 10, 11, 14, 15, 16, 17, 18, 20};

static inline bool mode_any_known(int scheme)
{
    for (size_t i = 0; i < sizeof MODE_ANY_SCHEMES / sizeof MODE_ANY_SCHEMES[0]; ++i) {
        if (MODE_ANY_SCHEMES[i] == scheme) {
            return true;
        }
    }
    return false;
}

/* Configure scheme from c (scheme must be mode_any_known) and reset its state; p0 = the start
 * position (S14/S15 hold it). Returns the config check's result (0 = accepted). */
static inline int mode_any_init(mode_any_t *m, int scheme, const moderef_cfg_t *c, const q24_t p0[2])
{
    const q24_t z[2] = {0, 0};
    m->scheme = scheme;
    switch (scheme) {
    case 8:
        mrc_compliance(c, &m->c8);
        mode_compliance_init(&m->c8, &m->s8);
        return mode_compliance_config_check(&m->c8);
    case 1:
    case 10:
    case 11:
        mrc_impedance(c, &m->ci);
        mode_impedance_reset(&m->ci, &m->si, z, z);
        return mode_impedance_config_check(&m->ci);
    case 14:
    case 15:
        mrc_forcereg(c, &m->cf);
        mode_forcereg_reset(&m->cf, &m->sf, p0);
        return mode_forcereg_config_check(&m->cf);
    case 20:
        mrc_stiffadapt(c, &m->cs);
        mode_stiffadapt_init(&m->cs, &m->ss);
        return mode_stiffadapt_config_check(&m->cs);
    default:
        mrc_parallel(c, &m->cp);
        mode_parallel_init(&m->cp, &m->sp);
        return mode_parallel_config_check(&m->cp);
    }
}

static inline void mode_any_step(mode_any_t *m, const mode_in_t *in, q16_t tau[2])
{
    switch (m->scheme) {
    case 8: mode_compliance_step(&m->c8, &m->s8, in, tau); break;
    case 1:
    case 10:
    case 11: mode_impedance_step(&m->ci, &m->si, in, tau); break;
    case 14:
    case 15: mode_forcereg_step(&m->cf, &m->sf, in, tau); break;
    case 20: mode_stiffadapt_step(&m->cs, &m->ss, in, tau); break;
    default: mode_parallel_step(&m->cp, &m->sp, in, tau); break;
    }
}

/* one closed-loop tick: the inputs from the arm, the law, the torque into the arm */
static inline void mode_any_tick(mode_any_t *m, armsim_t *sim, mode_in_t *in)
{
    armsim_inputs(sim, in);
    q16_t tau[2];
    mode_any_step(m, in, tau);
    const double td[2] = {fixconv_from_q16(tau[0]), fixconv_from_q16(tau[1])};
    armsim_tick(sim, td);
}

#endif /* SCARA_MODE_ANY_H */
