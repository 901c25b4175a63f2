/*
 * ctl.c — the controller's tick (ctl_step, see ctl.h) as its plan, in the order of
 * ../shared/STYLE.md: sample → checks → estimate → law → supervisor → actuate → learn →
 * telemetry. Each step is a named function; the laws live in their own files:
 *   phase.c       the commands, the phase machine, the guarded move and the retract
 *   law_hybrid.c  the paper's hybrid force/velocity law (eq. 2) in tracking
 *   law_book.c    the book's laws in tracking (ctl_modes.c dispatches the modes)
 *   law_return.c  the return to the start pose (ret.c: the retraced path)
 *   tframe.c      the task-frame estimate; sup.c the supervisor's checks
 *   ctl_ilc.c     the learners' hooks; ctl_telem.c the telemetry; ctl_config.c the configuration
 */
#include "ctl.h"

#include <stddef.h>
#include <string.h>

#include "ctl_law.h"

void ctl_init(const ctl_config_t *cfg, ctl_state_t *st)
{
    memset(st, 0, sizeof *st);
    st->phase = CTL_PHASE_IDLE;
    for (unsigned j = 0; j < 2U; j++) {
        enc_reset(&st->enc[j]);
        vel_reset(&st->vel[j]);
    }
    fsens_reset(&st->fs);
    tframe_reset(&st->tf, cfg->app_dir);
    pid_reset(&st->pid_t);
    pid_reset(&st->pid_f);
    pid_reset(&st->pid_n);
    sup_reset(&st->sup);
    if (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) {
        ilc_path_init(&st->ilc_path);
    } else {
        (void)ilc_init(&cfg->ilc, &st->ilc);
    }
}

/* The estimate: joint angles and velocities, the tared force, the tip and its velocity, the
 * task frame (updated only while the arm moves against the part), with the sensor checks of
 * every phase (an encoder that jumps, a saturated force sensor). */
static void estimate(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in,
                     ctl_tick_t *t)
{
    for (unsigned j = 0; j < 2U; j++) {
        const bool fresh = (in->fresh & (1U << j)) != 0U;
        int32_t delta = 0;
        if (fresh) {
            delta = enc_step(&cfg->enc[j], &st->enc[j], in->enc_raw[j], &t->q[j]);
        } else {
            t->q[j] = enc_angle(&cfg->enc[j], &st->enc[j]);
        }
        t->qd[j] = vel_step(&cfg->vel, &st->vel[j], delta, fresh, &t->qd_raw[j]);
    }
    /* an encoder that jumps (every phase) */
    sup_check_enc_jump(&cfg->sup, &st->sup, in->tick, t->q, in->fresh);
    t->f_fresh = (in->fresh & CTL_FRESH_FORCE) != 0U;
    /* a saturated force sensor (every phase) */
    sup_check_force_sensor(&cfg->sup, &st->sup, in->tick, in->force_raw, t->f_fresh);
    if (t->f_fresh) {
        st->force_raw_last[0] = in->force_raw[0];
        st->force_raw_last[1] = in->force_raw[1];
    }
    t->tare_done = fsens_step(&cfg->fs, &st->fs, st->force_raw_last, t->f_fresh, t->f);
    kin_fk(&cfg->kin, t->q[0], t->q[1], &t->kp);
    if (t->kp.status == KIN_NEAR_SINGULAR) {
        t->status |= CTL_ST_SINGULAR;
    }
    kin_jv(&t->kp, t->qd, t->v);
    const bool active_move = (st->phase == CTL_PHASE_TRACK || st->phase == CTL_PHASE_RETRACT ||
                              (st->phase == CTL_PHASE_APPROACH && st->sub == 1U));
    if (active_move) {
        (void)tframe_step(&cfg->tf, &st->tf, t->f[0], t->f[1]);
    } else {
        st->tf.fmag = fix_hypot(t->f[0], t->f[1]);
    }
    t->fmag = st->tf.fmag;
}

/* The supervisor's checks of the phase (after the phase machine: a START's own check is in
 * phase.c); the torque limits follow the law, in ctl_step. */
static void supervise(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in,
                      ctl_tick_t *t)
{
    /* limits while the drives are enabled */
    t->enabled = (st->phase == CTL_PHASE_APPROACH || st->phase == CTL_PHASE_TRACK ||
                  st->phase == CTL_PHASE_RETRACT || st->phase == CTL_PHASE_RETURN);
    if (t->enabled) {
        sup_check_limits(&cfg->sup, &st->sup, in->tick, t->fmag, t->q, t->qd);
        for (unsigned j = 0; j < 2U; j++) {
            if ((in->drive_ready & (1U << j)) == 0U) {
                (void)sup_trip(&st->sup, SUP_FAULT_DRIVE, j, 0, in->tick);
            }
        }
    }
    /* a drive commanded on must say it is on (lost commands switch it off: docs/bus.md);
     * the drive's sample arrives with its encoder's (fresh bit j) */
    sup_check_drive_on(&cfg->sup, &st->sup, in->tick, t->enabled ? st->drive_cmd_last : 0U,
                       in->drive_on, in->fresh);
    /* collision and the predicted force (tracking, retract, return: not the guarded move,
     * whose contact transient is the contact); contact lost while tracking */
    sup_check_force_rate(&cfg->sup, &st->sup, in->tick, t->fmag,
                         st->phase == CTL_PHASE_TRACK || st->phase == CTL_PHASE_RETRACT ||
                             st->phase == CTL_PHASE_RETURN);
    sup_check_return_force(&cfg->sup, &st->sup, in->tick, st->phase == CTL_PHASE_RETURN, t->fmag);
    sup_check_contact(&cfg->sup, &st->sup, in->tick, st->phase == CTL_PHASE_TRACK, st->tf.contact,
                      fix_mul(fix_hypot(t->v[0], t->v[1]), (int32_t)(cfg->dt_q32 >> 1), 31U));
}

/* The task frame's projections (of the θ the phase machine may just have reset) and the gain
 * schedule (gsched.h) of the velocity loops. */
static void task_frame(const ctl_config_t *cfg, const ctl_state_t *st, ctl_tick_t *t)
{
    fix_sincos(st->tf.theta, &t->sn, &t->cn);
    /* n = (cn, sn), t = (sn, −cn) */
    t->fn = dot30(t->f[0], t->cn, t->f[1], t->sn);
    t->ft = dot30(t->f[0], t->sn, t->f[1], -t->cn);
    t->vn = dot30(t->v[0], t->cn, t->v[1], t->sn);
    t->vt = dot30(t->v[0], t->sn, t->v[1], -t->cn);
    t->theta_r = st->tf.theta - t->q[0];
    t->s_t = FIX_Q16_ONE;
    t->s_n = FIX_Q16_ONE;
    t->m_n = FIX_Q16_ONE;
    if (cfg->gs_enable) {
        const gsched_val_t gn = gsched_lookup(t->q[1], t->theta_r);
        const gsched_val_t gt = gsched_lookup(t->q[1], t->theta_r - FIX_BANG_QUARTER);
        t->s_t = gt.m_ratio;
        t->s_n = gn.sqrt_ratio;
        t->m_n = gn.m_ratio;
    }
    t->kp_t = gain_scale(cfg->kp_v, t->s_t);
    t->ki_t = gain_scale(cfg->ki_v, t->s_t);
    t->kd_t = gain_scale(cfg->kd_v, t->s_t);
}

/* The law of the phase (none in idle, during the tare and in a fault). */
static void law(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in, ctl_tick_t *t,
                ctl_outputs_t *out)
{
    if (st->sup.fault != SUP_FAULT_NONE) {
        return;
    }
    if ((st->phase == CTL_PHASE_APPROACH && st->sub == 1U) || st->phase == CTL_PHASE_RETRACT) {
        phase_move_law(cfg, st, t);
    } else if (st->phase == CTL_PHASE_RETURN) {
        law_return_step(cfg, st, t);
    } else if (st->phase == CTL_PHASE_TRACK && st->mode != (uint8_t)CTL_MODE_HYBRID) {
        law_book_step(cfg, st, in, t, &out->tm.md);
    } else if (st->phase == CTL_PHASE_TRACK) {
        law_hybrid_step(cfg, st, t);
    }
}

/* The duty of the torque (drives on in the moving phases), or, after any fault of this tick,
 * the fault phase with the drives off. */
static void actuate(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t, ctl_outputs_t *out)
{
    if (st->sup.fault != SUP_FAULT_NONE) {
        if (st->phase != CTL_PHASE_FAULT) {
            ctl_ilc_end_run(cfg, st, true);
            ctl_set_phase(st, CTL_PHASE_FAULT);
        }
        out->drive_enable = 0U;
        out->duty[0] = 0;
        out->duty[1] = 0;
    } else if (t->enabled) {
        out->drive_enable = CTL_DRIVE1 | CTL_DRIVE2;
        for (unsigned j = 0; j < 2U; j++) {
            const int32_t d = fix_mul(t->tau[j], cfg->duty_per_nm_q30[j], 31U); /* Q16·Q30 → Q15 */
            if (d > INT16_MAX || d < INT16_MIN) {
                t->status |= CTL_ST_DUTY_SAT;
            }
            out->duty[j] = fix_sat16(d);
        }
    }
    st->drive_cmd_last = out->drive_enable;
}

void ctl_step(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in, ctl_outputs_t *out)
{
    ctl_tick_t t; /* the estimate and the task frame write all of theirs (ctl_law.h) */
    t.status = 0U;
    memset(&t.law, 0, sizeof t - offsetof(ctl_tick_t, law));
    /* sample: invalidate the last tick's outputs; the watchdog and stale inputs (every phase) */
    memset(out, 0, sizeof *out);
    sup_check_inputs(&cfg->sup, &st->sup, in->tick, in->fresh);
    /* estimate, with the sensors' checks */
    estimate(cfg, st, in, &t);
    /* commands and the phase machine, then the supervisor's checks of the phase */
    phase_step(cfg, st, in, &t);
    supervise(cfg, st, in, &t);
    /* law of the phase */
    task_frame(cfg, st, &t);
    law(cfg, st, in, &t, out);
    /* supervisor: the torque limits, one check for every law */
    if (t.law != (uint8_t)CTL_LAW_NONE) {
        sup_check_torque(&cfg->sup, &st->sup, in->tick, t.tau);
    }
    law_return_record(cfg, st, &t);
    if (t.law != (uint8_t)CTL_LAW_NONE) {
        st->tau_last[0] = t.tau[0]; /* the next phase starts from it (bumpless return) */
        st->tau_last[1] = t.tau[1];
    }
    /* actuate */
    actuate(cfg, st, &t, out);
    if (st->phase_ticks < UINT32_MAX) {
        st->phase_ticks++;
    }
    /* learn: the end of the last ILC run is merged a few slots per tick, in any phase */
    ctl_ilc_commit(cfg, st);
    /* telemetry and status */
    ctl_telem_fill(st, &t, out);
}
