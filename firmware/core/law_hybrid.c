/*
 * law_hybrid.c — the seed paper's explicit hybrid force/velocity law (eq. 2,
 * ../shared/reference/paper-notes.md) in the tracking phase:
 *
 *   τ = Jᵀ(Q) M0T(θ) (U(T) + K_R R) + f̂(Q̇)
 *
 * with U = (u_t, u_n) the task-frame loops (tangential velocity PID on v̄t, normal force PI on
 * f̄n plus the velocity feedback k_v,fb (v̄n − vn), v̄n = 0), K_R R the feed-forward of the
 * set-points (k_v,ff v̄t, k_f,ff f̄n), M0T(θ) the task frame (n = (cos θ, sin θ),
 * t = (sin θ, −cos θ)) and f̂ the friction compensation. The ILC adds its Δf̄n to the force
 * set-point (ctl_ilc.c). law_task_torque is the τ of any task-frame command U, shared with the
 * guarded move (phase.c).
 */
#include "ctl.h"

#include "ctl_law.h"

/* The force set-point f̄n: the ramp to fn_set (from the contact force, bumpless), the ILC's
 * correction, and the loop-analysis excitation r (exc_mode 1) or d (exc_mode 2). */
static void force_setpoint(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t)
{
    if (st->phase_ticks == 0U) {
        /* the force ramp starts at the contact force (bumpless), never above fn_set */
        st->fn_ramp = clamp_s32(t->fn, 0, cfg->fn_set);
    } else {
        st->fn_ramp = ramp_to(st->fn_ramp, cfg->fn_set, cfg->fn_step);
    }
    if (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) {
        /* the path learner also skips the force ramp (its error is the ramp, not the part) */
        t->fn_ilc = ctl_ilc_path_correction(cfg, st, t->kp.x, t->kp.y, t->fn,
                                            t->f_fresh && st->tf.contact && st->vt_ref != 0 &&
                                                st->fn_ramp == cfg->fn_set);
    } else {
        /* learn only from a force sample of this tick (a held one is no measurement) */
        t->fn_ilc = ctl_ilc_correction(cfg, st, t->q[1], t->theta_r, t->fn,
                                       t->f_fresh && st->tf.contact && st->vt_ref != 0);
    }
    t->fn_ref = fix_add_sat(st->fn_ramp, t->fn_ilc);
    if (cfg->exc.target != (uint8_t)EXC_OFF) {
        t->exc = exc_value(&cfg->exc, st->phase_ticks);
        if (cfg->exc.target == (uint8_t)EXC_SETPOINT) {
            t->fn_ref = fix_add_sat(t->fn_ref, t->exc); /* r */
        } else {
            t->exc_d = t->exc; /* d: added at the plant input (law_task_torque) */
        }
    }
}

void law_hybrid_step(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t)
{
    t->law = (uint8_t)CTL_LAW_HYBRID;
    st->vt_ref = ramp_to(st->vt_ref, cfg->vt_set, cfg->vt_step);
    force_setpoint(cfg, st, t);
    const q16_t ut = pid_step(&cfg->pid_v, &st->pid_t, t->kp_t, t->ki_t, t->kd_t,
                              fix_sub_sat(st->vt_ref, t->vt), t->vt);
    const int32_t kvfb = gain_scale(cfg->kvfb, t->s_n);
    t->vfb = fix_mul(kvfb, fix_neg_sat(t->vn), VEL_GAIN_SHIFT); /* k_v,fb (v̄n − vn), v̄n = 0 */
    t->ff_t = fix_mul(cfg->kvff, st->vt_ref, 24U);
    t->ff_n = fix_mul(cfg->kfff, t->fn_ref, 16U);
    const q16_t ef = fix_sub_sat(t->fn_ref, t->fn);
    if (st->phase_ticks == 0U) {
        /* bumpless: U_n continues from the approach's last normal command */
        const int32_t target = fix_sub_sat(fix_sub_sat(st->u_n_last, t->vfb), t->ff_n);
        pid_preset(&cfg->pid_f, &st->pid_f, target, fix_mul(cfg->kp_f, ef, 16U), 0);
    }
    /* out of contact the force error is meaningless (it is the whole set-point): hold the
     * integrator so that a contact loss does not wind it up (paper-notes §6.4) */
    const int32_t ki_f = st->tf.contact ? cfg->ki_f : 0;
    const q16_t uf = pid_step(&cfg->pid_f, &st->pid_f, cfg->kp_f, ki_f, 0, ef, t->fn);
    t->u_t = fix_add_sat(ut, t->ff_t);
    t->u_n = fix_add_sat(fix_add_sat(uf, t->vfb), t->ff_n);
    /* tangential distance tracked: Σ |vt| dt */
    st->path = fix_add_sat(
        st->path, (q24_t)fix_rshift_round64((int64_t)fix_abs_sat(t->vt) * cfg->dt_q32, 32U));
    law_task_torque(cfg, st, t);
}

void law_task_torque(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t)
{
    const kin_pose_t *kp = &t->kp;
    const q30_t sn = t->sn;
    const q30_t cn = t->cn;
    /* the joint velocity f̂ is computed from (fric_src): the measured one, or J⁻¹ of the task
     * velocity reference v̄ = v̄t t + v̄n n */
    int32_t qd_fric[2] = {t->qd[0], t->qd[1]};
    if (cfg->fric_src == (uint8_t)FRIC_SRC_COMMANDED) {
        const q24_t v_ref[2] = {dot30(st->vt_ref, sn, t->vn_ref, cn),
                                dot30(st->vt_ref, -cn, t->vn_ref, sn)};
        fric_qd_from_task(kp, v_ref, qd_fric);
    }
    /* F(0) = M0T(θ) (U + K_R R) = u_t t + u_n n */
    /* + the excitation d along n (0 unless exc_mode 2: then u_n itself stays d-free) */
    const q16_t u_n_d = fix_add_sat(t->u_n, t->exc_d);
    t->fc[0] = dot30(t->u_t, sn, u_n_d, cn);
    t->fc[1] = dot30(t->u_t, -cn, u_n_d, sn);
    kin_jt(kp, t->fc, t->tau_task);
    if (st->phase == CTL_PHASE_TRACK) {
        /* joint damping about the commanded joint velocity (jdamp.h) */
        const q24_t v_ref[2] = {dot30(st->vt_ref, sn, 0, cn), dot30(st->vt_ref, -cn, 0, sn)};
        int32_t qd_c[2];
        q16_t tau_d[2];
        fric_qd_from_task(kp, v_ref, qd_c);
        if (st->phase_ticks == 0U) {
            jdamp_reset(&st->jdamp); /* the filter starts at rest with each tracking run */
        }
        jdamp_step(&cfg->jdamp, &st->jdamp, t->qd, qd_c, tau_d);
        t->tau_task[0] = fix_add_sat(t->tau_task[0], tau_d[0]);
        t->tau_task[1] = fix_add_sat(t->tau_task[1], tau_d[1]);
    }
    for (unsigned j = 0; j < 2U; j++) {
        t->tau_fric[j] = fric_torque(&cfg->fric[j], qd_fric[j]);
        t->tau[j] = fix_add_sat(t->tau_task[j], t->tau_fric[j]);
    }
    st->u_n_last = t->u_n;
}
