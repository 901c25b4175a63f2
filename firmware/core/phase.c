/* phase.c — the commands and the phase machine of ctl_step (idle → approach: tare, guarded move
 * → track → retract → return → idle; fault from any phase), and the law of the guarded move and
 * the retract: velocity control on both task axes (ctl.h, docs/controller.md). */
#include "ctl.h"

#include "ctl_law.h"

static void enter_approach(ctl_state_t *st, bool re, q24_t x, q24_t y)
{
    ctl_set_phase(st, CTL_PHASE_APPROACH);
    st->p0[0] = x;
    st->p0[1] = y;
    st->contact_count = 0U;
    if (re) {
        st->sub = 1U; /* no tare: the bias was taken out of contact at the first approach */
        st->status_latch |= CTL_ST_REAPPROACH;
    } else {
        st->sub = 0U;
        fsens_tare_start(&st->fs);
    }
}

static void enter_retract(ctl_state_t *st, q24_t x, q24_t y)
{
    ctl_set_phase(st, CTL_PHASE_RETRACT);
    st->p0[0] = x;
    st->p0[1] = y;
}

static void enter_idle(ctl_state_t *st)
{
    ctl_set_phase(st, CTL_PHASE_IDLE);
    pid_reset(&st->pid_t);
    pid_reset(&st->pid_f);
    pid_reset(&st->pid_n);
    st->vt_ref = 0;
    st->u_n_last = 0;
}

/* The retract has ended: back to the start pose (home_enable), or idle. */
static void end_retract(const ctl_config_t *cfg, ctl_state_t *st, const ctl_tick_t *t)
{
    if (cfg->home_enable && st->home_valid) {
        law_return_begin(cfg, st, t->q, &t->kp);
    } else {
        enter_idle(st);
    }
}

/* A command other than the phase's own is refused (and reported), never queued. */
static void refuse_other(const ctl_inputs_t *in, ctl_tick_t *t)
{
    if (in->cmd != CTL_CMD_NONE) {
        t->status |= CTL_ST_REFUSED;
    }
}

static void phase_idle(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in,
                       ctl_tick_t *t)
{
    if (in->cmd != CTL_CMD_START) {
        refuse_other(in, t);
        return;
    }
    if (in->mode > (uint8_t)CTL_MODES_LAST_WIRED) {
        t->status |= CTL_ST_REFUSED; /* a mode this core does not implement */
        return;
    }
    sup_check_limits(&cfg->sup, &st->sup, in->tick, t->fmag, t->q, t->qd);
    if (st->sup.fault != SUP_FAULT_NONE) {
        ctl_set_phase(st, CTL_PHASE_FAULT);
        return;
    }
    /* the start pose of the return: kept if the arm is within home_tol of the last
     * one (so a return that ends within the tolerance does not let it creep) */
    bool keep = st->home_valid;
    for (unsigned j = 0; j < 2U; j++) {
        if (fix_abs_sat(fix_bang_diff(t->q[j], st->home_q[j])) > cfg->home_tol) {
            keep = false;
        }
    }
    if (!keep) {
        st->home_q[0] = t->q[0];
        st->home_q[1] = t->q[1];
        st->home_valid = true;
    }
    ret_path_start(&cfg->ret, &st->ret, st->home_q, t->kp.x, t->kp.y); /* waypoint 0 */
    st->mode = in->mode; /* latched until the next START (only while idle) */
    st->mode_done = false;
    st->status_latch = 0U;
    st->reapproaches = 0U;
    st->path = 0;
    st->vt_ref = 0;
    st->u_n_last = 0;
    pid_reset(&st->pid_t);
    pid_reset(&st->pid_f);
    pid_reset(&st->pid_n);
    tframe_reset(&st->tf, cfg->app_dir);
    enter_approach(st, false, t->kp.x, t->kp.y);
}

/* The approach: the tare (sub 0, at rest), then the guarded move along app_dir (sub 1) until
 * app_contact_ticks above app_f_contact, or app_max_dist without contact. */
static void phase_approach(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in,
                           ctl_tick_t *t)
{
    const kin_pose_t *kp = &t->kp;
    if (in->cmd == CTL_CMD_STOP) {
        if (st->sub == 0U) {
            enter_idle(st); /* during the tare nothing has moved: nothing to retract */
            return;
        }
        ctl_ilc_end_run(cfg, st, false); /* a stop during a re-approach ends the run */
        enter_retract(st, kp->x, kp->y);
        return;
    }
    refuse_other(in, t);
    if (st->sub == 0U) {
        if (t->tare_done) {
            const q16_t b = fix_hypot(st->fs.bias[0], st->fs.bias[1]);
            if (b > cfg->tare_max) {
                (void)sup_trip(&st->sup, SUP_FAULT_TARE, 0U, b, in->tick);
                ctl_set_phase(st, CTL_PHASE_FAULT);
                return;
            }
            st->sub = 1U;
            st->p0[0] = kp->x;
            st->p0[1] = kp->y;
            st->phase_ticks = 0U;
            tframe_reset(&st->tf, cfg->app_dir);
        }
        return;
    }
    if (t->fmag > cfg->app_f_contact) {
        st->contact_count++;
    } else {
        st->contact_count = 0U;
    }
    if (st->contact_count >= cfg->app_contact_ticks) {
        ctl_set_phase(st, CTL_PHASE_TRACK);
        st->lost_count = 0U;
        return;
    }
    if (fix_hypot(fix_sub_sat(kp->x, st->p0[0]), fix_sub_sat(kp->y, st->p0[1])) >
        cfg->app_max_dist) {
        st->status_latch |= CTL_ST_NO_CONTACT;
        ctl_ilc_end_run(cfg, st, false);
        enter_retract(st, kp->x, kp->y);
    }
}

/* Tracking: to the end of the run (STOP, trk_len or the book mode's end), or, out of contact
 * for trk_lost_ticks, a re-approach (at most trk_reapproach_max), else give up. */
static void phase_track(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in,
                        ctl_tick_t *t)
{
    const kin_pose_t *kp = &t->kp;
    if (in->cmd == CTL_CMD_STOP) {
        ctl_ilc_end_run(cfg, st, false);
        enter_retract(st, kp->x, kp->y);
        return;
    }
    refuse_other(in, t);
    /* the hybrid mode ends at trk_len; a book mode when its trajectory says so (ctl_modes.h) */
    if ((st->mode == (uint8_t)CTL_MODE_HYBRID && cfg->trk_len > 0 && st->path >= cfg->trk_len) ||
        st->mode_done) {
        st->status_latch |= CTL_ST_TRACK_DONE;
        ctl_ilc_end_run(cfg, st, false);
        enter_retract(st, kp->x, kp->y);
        return;
    }
    if (st->tf.contact) {
        st->lost_count = 0U;
    } else if (++st->lost_count >= cfg->trk_lost_ticks) {
        if (st->reapproaches < cfg->trk_reapproach_max) {
            st->reapproaches++;
            enter_approach(st, true, kp->x, kp->y);
        } else {
            st->status_latch |= CTL_ST_GIVEN_UP;
            ctl_ilc_end_run(cfg, st, false);
            enter_retract(st, kp->x, kp->y);
        }
    }
}

static void phase_retract(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in,
                          ctl_tick_t *t)
{
    refuse_other(in, t);
    const q24_t d = fix_hypot(fix_sub_sat(t->kp.x, st->p0[0]), fix_sub_sat(t->kp.y, st->p0[1]));
    if (d >= cfg->ret_dist) {
        end_retract(cfg, st, t);
    } else if (st->phase_ticks >= cfg->ret_timeout_ticks) {
        st->status_latch |= CTL_ST_RET_TIMEOUT;
        end_retract(cfg, st, t);
    }
}

static void phase_return(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in,
                         ctl_tick_t *t)
{
    if (in->cmd == CTL_CMD_STOP) {
        enter_idle(st); /* stop where it is */
        return;
    }
    refuse_other(in, t);
    /* the reference has reached the start pose (retrace: ret.h; else the quintic's end) */
    if (cfg->ret_retrace ? st->ret.done : st->phase_ticks >= st->ret_T) {
        bool at = true;
        for (unsigned j = 0; j < 2U; j++) {
            if (fix_abs_sat(fix_bang_diff(st->home_q[j], t->q[j])) > cfg->home_tol ||
                fix_abs_sat(t->qd[j]) > cfg->home_qd_tol) {
                at = false;
            }
        }
        if (at) {
            enter_idle(st);
        } else if ((cfg->ret_retrace ? st->ret.done_ticks : st->phase_ticks - st->ret_T) >=
                   cfg->home_settle_ticks) {
            st->status_latch |= CTL_ST_RETURN_TIMEOUT;
            enter_idle(st);
        }
    }
}

void phase_step(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in, ctl_tick_t *t)
{
    if (st->phase != CTL_PHASE_IDLE && in->mode != st->mode) {
        t->status |= CTL_ST_MODE_REFUSED; /* a mode is changed only by START while idle */
    }
    if (st->sup.fault != SUP_FAULT_NONE && st->phase != CTL_PHASE_FAULT) {
        ctl_ilc_end_run(cfg, st, true);
        ctl_set_phase(st, CTL_PHASE_FAULT);
    }
    switch ((ctl_phase_t)st->phase) {
    case CTL_PHASE_IDLE: phase_idle(cfg, st, in, t); break;
    case CTL_PHASE_APPROACH: phase_approach(cfg, st, in, t); break;
    case CTL_PHASE_TRACK: phase_track(cfg, st, in, t); break;
    case CTL_PHASE_RETRACT: phase_retract(cfg, st, in, t); break;
    case CTL_PHASE_RETURN: phase_return(cfg, st, in, t); break;
    case CTL_PHASE_FAULT:
    default:
        if (in->cmd == CTL_CMD_RESET) {
            sup_clear_fault(&st->sup);
            enter_idle(st);
        } else {
            refuse_other(in, t);
        }
        break;
    }
}

/* The guarded move and the retract: velocity control on both task axes, v̄n = app_speed or
 * −ret_speed, v̄t ramped to 0; then τ as in the hybrid law (law_task_torque). */
void phase_move_law(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t)
{
    t->law = (uint8_t)CTL_LAW_MOVE;
    t->vn_ref = (st->phase == CTL_PHASE_APPROACH) ? cfg->app_speed : -cfg->ret_speed;
    st->vt_ref = ramp_to(st->vt_ref, 0, cfg->vt_step);
    const q16_t ut = pid_step(&cfg->pid_v, &st->pid_t, t->kp_t, t->ki_t, t->kd_t,
                              fix_sub_sat(st->vt_ref, t->vt), t->vt);
    const int32_t kp_n = gain_scale(cfg->kp_v, t->m_n);
    const int32_t ki_n = gain_scale(cfg->ki_v, t->m_n);
    const int32_t kd_n = gain_scale(cfg->kd_v, t->m_n);
    t->ff_t = fix_mul(cfg->kvff, st->vt_ref, 24U);
    t->ff_n = fix_mul(cfg->kvff, t->vn_ref, 24U);
    if (st->phase_ticks == 0U) {
        /* bumpless: the normal loop continues from the last normal command */
        pid_preset(&cfg->pid_v, &st->pid_n, fix_sub_sat(st->u_n_last, t->ff_n),
                   fix_mul(kp_n, fix_sub_sat(t->vn_ref, t->vn), VEL_GAIN_SHIFT), 0);
    }
    t->un_app =
        pid_step(&cfg->pid_v, &st->pid_n, kp_n, ki_n, kd_n, fix_sub_sat(t->vn_ref, t->vn), t->vn);
    t->u_t = fix_add_sat(ut, t->ff_t);
    t->u_n = fix_add_sat(t->un_app, t->ff_n);
    law_task_torque(cfg, st, t);
}
