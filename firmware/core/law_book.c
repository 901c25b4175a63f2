/* law_book.c — ctl_step's side of the book's laws (modes 1–10, ctl_modes.h) in the tracking
 * phase: the force set-point's ramp, the mode's step (p_d(t), f_d(t) and its τ), its faults,
 * and ctl's Coulomb compensation on top of the law's τ. */
#include "ctl.h"

#include "ctl_law.h"

void law_book_step(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in, ctl_tick_t *t,
                   ctl_modes_tm_t *md)
{
    t->law = (uint8_t)CTL_LAW_BOOK;
    if (st->phase_ticks == 0U) {
        ctl_modes_start(&cfg->modes, &st->ms, st->mode, (const q24_t[2]){t->kp.x, t->kp.y}, t->cn,
                        t->sn, t->fn);
        st->fn_ramp = clamp_s32(t->fn, 0, cfg->fn_set);
        st->fn_ramp_d = 0;
    } else {
        const q16_t prev = st->fn_ramp;
        st->fn_ramp = ramp_to(st->fn_ramp, cfg->fn_set, cfg->fn_step);
        st->fn_ramp_d = fix_sat32((int64_t)(st->fn_ramp - prev) * cfg->pid_v.fs_hz);
    }
    t->fn_ref = st->fn_ramp;
    const ctl_modes_in_t mi = {.q = {t->q[0], t->q[1]},
                               .qd = {t->qd[0], t->qd[1]},
                               .f = {t->f[0], t->f[1]},
                               .cn = t->cn,
                               .sn = t->sn,
                               .fbar = st->fn_ramp,
                               .fbar_d = st->fn_ramp_d,
                               .vt_set = cfg->vt_set,
                               .vt_step = cfg->vt_step,
                               .dt_q32 = cfg->dt_q32,
                               .ticks = st->phase_ticks,
                               .trk_len = cfg->trk_len,
                               .contact = st->tf.contact,
                               .fn = t->fn,
                               .pe = {t->kp.x, t->kp.y}};
    bool done = false;
    q16_t tau_mode[2] = {0, 0};
    const uint32_t mst = ctl_modes_step(&cfg->modes, &st->ms, &mi, tau_mode, md, &done);
    if ((mst & MODE_ST_SINGULAR) != 0U) {
        (void)sup_trip(&st->sup, SUP_FAULT_MODE_SINGULAR, 0U, (int32_t)mst, in->tick);
    }
    if ((mst & MODE_ST_ACC_SAT) != 0U) {
        (void)sup_trip(&st->sup, SUP_FAULT_MODE_SAT, 0U, (int32_t)mst, in->tick);
    }
    st->mode_done = done;
    st->vt_ref = st->ms.sd;
    st->path = md->s;
    st->u_n_last = t->fn; /* a retract continues from the contact force (bumpless) */
    /* the law's τ plus ctl's Coulomb compensation only (the laws' gains were designed with the
     * plant's viscous friction, and the inverse-dynamics laws model it as F q̇: ctl's viscous
     * term would count it twice, docs/modes.md §2), of the measured q̇ or, with fric_src = 1, of
     * the joint velocity the law's reference ṗ_d asks for (J⁻¹ ṗ_d) */
    int32_t qd_fric[2] = {t->qd[0], t->qd[1]};
    if (cfg->fric_src == (uint8_t)FRIC_SRC_COMMANDED) {
        fric_qd_from_task(&t->kp, md->pd_d, qd_fric);
    }
    for (unsigned j = 0; j < 2U; j++) {
        t->tau_task[j] = tau_mode[j];
        t->tau_fric[j] = fric_torque(&cfg->fric_coulomb[j], qd_fric[j]);
        t->tau[j] = fix_add_sat(t->tau_task[j], t->tau_fric[j]);
    }
}
