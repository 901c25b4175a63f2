/* ctl_config.c — ctl_config_t from the parameter table (ctl_config_from_params, ctl.h), one
 * helper per group of parameters, in the order of the table's cross-checks: the first refusal
 * is the one reported, so the order of the groups is part of the interface. */
#include "ctl.h"

#include <string.h>

#include "ctl_law.h"

static int cfg_fail(ctl_cfg_error_t *err, int param, int param2, int32_t value, const char *reason)
{
    if (err != NULL) {
        err->param = param;
        err->param2 = param2;
        err->value = value;
        err->reason = reason;
    }
    return -1;
}

/* Per tick: x [unit/s] Q(f) · tick_us / 1e6, rounded (same Q format). */
static int32_t per_tick(int32_t x, uint32_t tick_us)
{
    return fix_sat32(fix_div_round64((int64_t)x * (int64_t)tick_us, 1000000));
}

/* The cross-checks between parameters that no single range of the table can express. */
static int cfg_check_cross(const params_t *p, ctl_cfg_error_t *err)
{
    /* every mode of firmware/facts/modes.csv is wired: the message's list is the table's */
    _Static_assert(CTL_MODES_LAST_WIRED + 1U == CTL_MODE_COUNT,
                   "a mode of firmware/facts/modes.csv is not wired (CTL_MODES_LAST_WIRED)");
    if (p->mode < 0 || p->mode > (int32_t)CTL_MODES_LAST_WIRED) {
        return cfg_fail(err, PARAM_MODE, -1, p->mode,
                        "expected " CTL_MODE_RANGE_TEXT " (" CTL_MODE_NAMES_TEXT
                        "; firmware/facts/modes.csv, docs/facts.md)");
    }
    if (p->j1_dir == 0) {
        return cfg_fail(err, PARAM_J1_DIR, -1, 0, "must be +1 or -1");
    }
    if (p->j2_dir == 0) {
        return cfg_fail(err, PARAM_J2_DIR, -1, 0, "must be +1 or -1");
    }
    if (p->elbow == 0) {
        return cfg_fail(err, PARAM_ELBOW, -1, 0, "must be +1 or -1");
    }
    if (p->fs_sign == 0) {
        return cfg_fail(err, PARAM_FS_SIGN, -1, 0, "must be +1 or -1");
    }
    if (p->tf_f_off >= p->tf_f_on) {
        return cfg_fail(err, PARAM_TF_F_OFF, PARAM_TF_F_ON, p->tf_f_off,
                        "must be below tf_f_on (hysteresis)");
    }
    if (p->tf_f_on > p->app_f_contact) {
        return cfg_fail(err, PARAM_TF_F_ON, PARAM_APP_F_CONTACT, p->tf_f_on,
                        "must not exceed app_f_contact (the task frame must see the contact)");
    }
    if (p->app_f_contact >= p->sup_f_max) {
        return cfg_fail(err, PARAM_APP_F_CONTACT, PARAM_SUP_F_MAX, p->app_f_contact,
                        "must be below sup_f_max");
    }
    if (p->fn_set >= p->sup_f_max) {
        return cfg_fail(err, PARAM_FN_SET, PARAM_SUP_F_MAX, p->fn_set, "must be below sup_f_max");
    }
    if (p->q1_min >= p->q1_max) {
        return cfg_fail(err, PARAM_Q1_MIN, PARAM_Q1_MAX, p->q1_min, "must be below q1_max");
    }
    if (p->q2_min >= p->q2_max) {
        return cfg_fail(err, PARAM_Q2_MIN, PARAM_Q2_MAX, p->q2_min, "must be below q2_max");
    }
    if (!(p->q2_min > 0 || p->q2_max < 0)) {
        return cfg_fail(err, PARAM_Q2_MIN, PARAM_Q2_MAX, p->q2_min,
                        "q2_min..q2_max must not contain 0 (the arm is singular there)");
    }
    if ((p->elbow > 0) != (p->q2_min > 0)) {
        return cfg_fail(err, PARAM_ELBOW, PARAM_Q2_MIN, p->elbow,
                        "must have the sign of the q2 range (q2_min..q2_max)");
    }
    return 0;
}

/* The sensors: kinematics, encoders (zero angles from the table, or by IK of the start pose),
 * velocity filter, force sensor. */
static int cfg_sensors(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    cfg->tick_us = (uint32_t)p->tick_us;
    /* encoders: zero angles from the table, or by IK of the start pose */
    cfg->kin.l1 = p->l1;
    cfg->kin.l2 = p->l2;
    cfg->kin.sing_s2 = p->kin_sing_s2;
    bang_t zero[2] = {fix_bang_from_s32(p->j1_zero), fix_bang_from_s32(p->j2_zero)};
    if (p->home_at_start != 0) {
        bang_t qs[2];
        const kin_status_t ks = kin_ik(&cfg->kin, p->start_x, p->start_y, p->elbow, &qs[0], &qs[1]);
        if (ks != KIN_OK) {
            return cfg_fail(err, PARAM_START_X, PARAM_START_Y, p->start_x,
                            (ks == KIN_UNREACHABLE)
                                ? "start pose out of reach of l1, l2"
                                : "start pose is near-singular (|sin q2| < kin_sing_s2)");
        }
        const int32_t q1s = fix_bang_diff(qs[0], 0U);
        const int32_t q2s = fix_bang_diff(qs[1], 0U);
        if (q1s < p->q1_min || q1s > p->q1_max || q2s < p->q2_min || q2s > p->q2_max) {
            return cfg_fail(err, PARAM_START_X, PARAM_START_Y, p->start_x,
                            "start pose outside the workspace limits q1_min..q2_max");
        }
        zero[0] = qs[0];
        zero[1] = qs[1];
    }
    const int32_t dirs[2] = {p->j1_dir, p->j2_dir};
    for (unsigned j = 0; j < 2U; j++) {
        cfg->dir[j] = dirs[j];
        if (!enc_config_init(&cfg->enc[j], (uint32_t)p->enc_ppr, (uint32_t)p->enc_quad,
                             (uint32_t)p->gear_ratio, (uint32_t)p->enc_counter_bits, dirs[j],
                             zero[j])) {
            return cfg_fail(err, PARAM_ENC_PPR, PARAM_GEAR_RATIO, p->enc_ppr,
                            "enc_ppr * enc_quad * gear_ratio must be at most 2^29");
        }
    }
    if (!vel_config_init(&cfg->vel, p->vel_lp_fc, p->vel_lp_zeta, cfg->tick_us,
                         cfg->enc[0].counts_per_rev, (uint32_t)p->sup_stale_ticks)) {
        return cfg_fail(err, PARAM_VEL_LP_FC, PARAM_TICK_US, p->vel_lp_fc,
                        "must be at most 0.3 x the sample rate (and the encoder fine enough "
                        "that one count per tick is below 0.5 rad/s)");
    }
    if (!fsens_config_init(&cfg->fs, p->fs_full_scale, p->fs_sign, (uint32_t)p->fs_tare_ticks)) {
        return cfg_fail(err, PARAM_FS_FULL_SCALE, -1, p->fs_full_scale, "invalid force scaling");
    }
    cfg->tare_max = p->fs_tare_max;
    return 0;
}

static void cfg_task_frame(const params_t *p, ctl_config_t *cfg)
{
    /* task frame: rate limit per tick as a signed binary angle */
    cfg->tf.f_on = p->tf_f_on;
    cfg->tf.f_off = p->tf_f_off;
    {
        /* bang per tick = rate [Q16] · tick_us · (2^32/2π) / (2^16 · 1e6), split at 1e6 so that
         * every product stays below 2^50 (a = rate · tick_us < 2^40) */
        const int64_t a = (int64_t)p->tf_rate_max * p->tick_us;
        const int64_t qa = a / 1000000;
        const int64_t ra = a % 1000000;
        const int64_t b = fix_rshift_round64(
            qa * FIX_BANG_PER_RAD + fix_div_round64(ra * FIX_BANG_PER_RAD, 1000000), 16U);
        cfg->tf.rate_max_bang =
            (b >= INT32_MAX || b <= 0) ? ((b <= 0) ? 1 : INT32_MAX) : (int32_t)b;
    }
}

static int cfg_loops(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    /* PID configurations */
    cfg->dt_q32 = (uint32_t)fix_div_round64((int64_t)p->tick_us << 32, 1000000);
    const uint32_t fs_hz = (uint32_t)fix_div_round64(1000000, p->tick_us);
    cfg->pid_v.dt_q32 = cfg->dt_q32;
    cfg->pid_v.fs_hz = fs_hz;
    /* the velocity PID's gains are scheduled into Q17.14 (gain_scale): its shift is
     * 24 (error Q7.24) + 14 − 16; the clamps in pid_step then read: |Δmeas| ≤ 0.25 m/s per
     * tick, |kd| ≤ 4096 N·s²/m (far above the table's 100 · 4) */
    cfg->pid_v.e_frac = VEL_GAIN_SHIFT;
    cfg->pid_v.u_max = p->u_v_max;
    cfg->pid_v.e_max = (int32_t)1 << 30;
    cfg->pid_f.dt_q32 = cfg->dt_q32;
    cfg->pid_f.fs_hz = fs_hz;
    cfg->pid_f.e_frac = 16U;
    cfg->pid_f.u_max = p->u_f_max;
    cfg->pid_f.e_max = (int32_t)1 << 22;
    cfg->kp_v = p->kp_v;
    cfg->ki_v = p->ki_v;
    cfg->kd_v = p->kd_v;
    cfg->kp_f = p->kp_f;
    cfg->ki_f = p->ki_f;
    cfg->kvfb = p->kvfb;
    cfg->kvff = p->kvff;
    cfg->kfff = p->kfff;
    cfg->gs_enable = p->gs_enable != 0;
    fric_config_init(&cfg->fric[0], p->fc1, p->fv1, p->fric_eps);
    fric_config_init(&cfg->fric[1], p->fc2, p->fv2, p->fric_eps);
    fric_config_stribeck(&cfg->fric[0], p->fh1, p->fric_vs);
    fric_config_stribeck(&cfg->fric[1], p->fh2, p->fric_vs);
    fric_config_init(&cfg->fric_coulomb[0], p->fc1, 0, p->fric_eps);
    fric_config_init(&cfg->fric_coulomb[1], p->fc2, 0, p->fric_eps);
    cfg->fric_src = (uint8_t)p->fric_src; /* 0..1 by the table's range */
    if (jdamp_config_init(&cfg->jdamp, p->jd1, p->jd2, p->jd_fc, cfg->tick_us, p->sup_tau1_max) !=
        0) {
        return cfg_fail(err, PARAM_JD_FC, PARAM_TICK_US, p->jd_fc,
                        "must be 0 (no filter) or from 1 Hz to below a fifth of the tick rate");
    }
    return 0;
}

static void cfg_supervisor(const params_t *p, ctl_config_t *cfg)
{
    /* supervisor */
    cfg->sup.f_max = p->sup_f_max;
    cfg->sup.tau_max[0] = p->sup_tau1_max;
    cfg->sup.tau_max[1] = p->sup_tau2_max;
    cfg->sup.qd_max = fix_shift_sat(p->sup_qd_max, 8); /* Q16 → Q24 (≤ 100 rad/s) */
    cfg->sup.q_min[0] = p->q1_min;
    cfg->sup.q_max[0] = p->q1_max;
    cfg->sup.q_min[1] = p->q2_min;
    cfg->sup.q_max[1] = p->q2_max;
    cfg->sup.stale_ticks = (uint32_t)p->sup_stale_ticks;
    cfg->sup.wd_ticks = (uint32_t)p->sup_wd_ticks;
    cfg->sup.drive_off_ticks = (uint32_t)p->sup_drive_off_ticks;
    cfg->sup.fs_sat = (uint16_t)p->sup_fs_sat;
    {
        /* enc_jump = sup_enc_jump · qd_max · tick as a binary angle (2^31 / π per rad) */
        const int64_t bang_per_tick =
            ((int64_t)cfg->sup.qd_max * 683565276LL) >> 24; /* [bang/s]: Q24 rad/s · 2^31/π */
        const int64_t j = bang_per_tick * (int64_t)cfg->tick_us / 1000000 * p->sup_enc_jump;
        cfg->sup.enc_jump = (j > (int64_t)INT32_MAX) ? (uint32_t)INT32_MAX : (uint32_t)j;
    }
    cfg->sup.rate_max = per_tick(p->sup_fn_rate_max, cfg->tick_us);
    cfg->sup.rate_shift = (uint16_t)p->sup_fn_rate_shift;
    cfg->sup.rate_settle = (uint16_t)p->sup_fn_rate_settle;
    cfg->sup.horizon = (uint16_t)p->sup_f_horizon;
    cfg->sup.lost_dist = p->sup_lost_dist;
    cfg->sup.ret_f_max = p->sup_ret_f_max;
}

static void cfg_phases(const params_t *p, ctl_config_t *cfg)
{
    /* set-points and phases */
    cfg->vt_set = p->vt_set;
    cfg->vt_step = per_tick(p->vt_acc, cfg->tick_us);
    cfg->fn_set = p->fn_set;
    cfg->fn_step = per_tick(p->fn_ramp, cfg->tick_us);
    if (cfg->vt_step < 1) {
        cfg->vt_step = 1;
    }
    if (cfg->fn_step < 1) {
        cfg->fn_step = 1;
    }
    cfg->app_dir = fix_bang_from_s32(p->app_dir);
    cfg->app_speed = p->app_speed;
    cfg->app_max_dist = p->app_max_dist;
    cfg->app_f_contact = p->app_f_contact;
    cfg->app_contact_ticks = (uint32_t)p->app_contact_ticks;
    cfg->trk_len = p->trk_len;
    cfg->trk_lost_ticks = (uint32_t)p->trk_lost_ticks;
    cfg->trk_reapproach_max = (uint32_t)p->trk_reapproach_max;
    cfg->ret_speed = p->ret_speed;
    cfg->ret_dist = p->ret_dist;
    {
        /* 3 × the nominal retract time + 1 s */
        const int64_t t_us = fix_div_round64((int64_t)p->ret_dist * 3000000, p->ret_speed);
        const int64_t ticks = t_us / p->tick_us + fix_div_round64(1000000, p->tick_us);
        cfg->ret_timeout_ticks = (ticks > (int64_t)UINT32_MAX) ? UINT32_MAX : (uint32_t)ticks;
    }
}

static int cfg_return(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    /* return to the start pose (docs/controller.md "Return"): the duration per signed binary
     * angle is 1.875 / (qd_max · tick) = 15 · 2π[Q28] · 1e6 / (128 · qd_max[Q16] · tick_us) in
     * Q40 (≤ 1.2e9 at the table's extremes, so |Δ| · K < 2^62) */
    cfg->home_enable = p->home_enable != 0;
    /* the retracing return (ret.h) */
    cfg->ret_retrace = p->ret_retrace != 0;
    if (p->ret_clear > p->ret_dist) {
        return cfg_fail(err, PARAM_RET_CLEAR, PARAM_RET_DIST, p->ret_clear,
                        "must not exceed ret_dist (the retract leaves at least as far as the "
                        "retraced path's offset)");
    }
    if (p->ret_step >= 2 * (int64_t)p->ret_clear) {
        return cfg_fail(err, PARAM_RET_STEP, PARAM_RET_CLEAR, p->ret_step,
                        "must be below 2 x ret_clear (a chord shorter than twice the offset "
                        "cannot cross the part)");
    }
    cfg->ret.clear = p->ret_clear;
    cfg->ret.step = p->ret_step;
    cfg->ret.vmax = p->ret_vmax;
    cfg->ret.acc = p->ret_acc;
    /* m/s² Q16 · tick → m/s per tick Q24 */
    cfg->ret.dv = fix_sat32(fix_div_round64((int64_t)p->ret_acc * 256 * p->tick_us, 1000000));
    if (cfg->ret.dv < 1) {
        cfg->ret.dv = 1;
    }
    cfg->ret.dt_q32 = cfg->dt_q32;
    cfg->ret.elbow = p->elbow;
    cfg->ret.kin = cfg->kin;
    cfg->ret.q_min[0] = p->q1_min;
    cfg->ret.q_max[0] = p->q1_max;
    cfg->ret.q_min[1] = p->q2_min;
    cfg->ret.q_max[1] = p->q2_max;
    cfg->home_ticks_q40 = (uint64_t)fix_div_round64((int64_t)15 * FIX_TWO_PI_Q28 * 1000000,
                                                    (int64_t)128 * p->home_qd_max * p->tick_us);
    cfg->home_kp[0] = p->home_kp1;
    cfg->home_kp[1] = p->home_kp2;
    cfg->home_kd[0] = p->home_kd1;
    cfg->home_kd[1] = p->home_kd2;
    cfg->home_ki[0] = p->home_ki1;
    cfg->home_ki[1] = p->home_ki2;
    cfg->home_i_max = p->home_i_max;
    /* rad Q16 → signed binary angle: · 2^31/π = · 2^44 / 2π[Q28] */
    cfg->home_tol = fix_sat32(fix_div_round64((int64_t)p->home_tol << 44, FIX_TWO_PI_Q28));
    cfg->home_qd_tol = fix_shift_sat(p->home_qd_tol, 8); /* Q16 → Q24 */
    cfg->home_settle_ticks =
        (uint32_t)fix_div_round64((int64_t)p->home_settle * 1000000, (int64_t)65536 * p->tick_us);
    cfg->home_blend_ticks =
        (uint32_t)fix_div_round64((int64_t)p->home_blend * 1000000, (int64_t)65536 * p->tick_us);
    cfg->home_blend_inv_q32 =
        (cfg->home_blend_ticks == 0U)
            ? 0U
            : (uint64_t)fix_div_round64((int64_t)1 << 32, (int64_t)cfg->home_blend_ticks);
    return 0;
}

static int cfg_actuation(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    /* actuation: duty = τ / (gear · kt · i_max), per joint */
    {
        const int32_t kt[2] = {p->mot1_kt, p->mot2_kt};
        const int32_t imax[2] = {p->amp1_i_max, p->amp2_i_max};
        for (unsigned j = 0; j < 2U; j++) {
            const int64_t tau_fs_q32 = (int64_t)p->gear_ratio * kt[j] * imax[j]; /* Q32 */
            if (tau_fs_q32 < ((int64_t)1 << 31) || tau_fs_q32 > ((int64_t)32767 << 32)) {
                return cfg_fail(err, (j == 0U) ? PARAM_MOT1_KT : PARAM_MOT2_KT,
                                (j == 0U) ? PARAM_AMP1_I_MAX : PARAM_AMP2_I_MAX, kt[j],
                                "gear_ratio * kt * i_max (joint torque at full duty) must be in "
                                "0.5 .. 32767 N.m");
            }
            const int32_t dpn = (int32_t)fix_div_round64((int64_t)1 << 62, tau_fs_q32); /* Q30 */
            cfg->duty_per_nm_q30[j] = dpn * cfg->dir[j];
        }
    }
    return 0;
}

static int cfg_ilc(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    /* ILC: the grid spans the q2 workspace; e = f̄n (nominal) − fn */
    cfg->ilc_enable = p->ilc_enable != 0;
    cfg->ilc_commit_slots = (uint32_t)p->ilc_commit_slots;
    cfg->ilc.gain = p->ilc_gain;
    cfg->ilc.lambda = p->ilc_lambda;
    cfg->ilc.q2_min = p->q2_min;
    cfg->ilc.q2_max = p->q2_max;
    cfg->ilc.n1 = (uint16_t)p->ilc_n1;
    cfg->ilc.n2 = (uint16_t)p->ilc_n2;
    cfg->ilc.fn_nominal = p->fn_set;
    cfg->ilc.fn_contact_min = p->ilc_fn_min;
    cfg->ilc.corr_limit = p->ilc_corr_max;
    cfg->ilc.link1_m = p->l1;
    cfg->ilc.link2_m = p->l2;
    cfg->ilc.lead = (uint16_t)p->ilc_lead;
    cfg->ilc.qf_len = (uint16_t)p->ilc_qf_len;
    if (p->ilc_fn_min > p->fn_set) {
        return cfg_fail(err, PARAM_ILC_FN_MIN, PARAM_FN_SET, p->ilc_fn_min,
                        "must not exceed fn_set (the ILC would never learn)");
    }
    if (p->fn_set <= 0) {
        return cfg_fail(err, PARAM_FN_SET, -1, p->fn_set, "must be > 0");
    }
    ilc_cfg_error_t ie;
    if (ilc_config_check(&cfg->ilc, &ie) != ILC_OK) {
        return cfg_fail(err, PARAM_ILC_GAIN, -1, p->ilc_gain,
                        "the ILC configuration is refused by ilc_config_check");
    }
    return 0;
}

static int cfg_ilc_path(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    /* the path learner (ilc_index = 1): cells along the contour, the lead from the loop's delay
     * at the tangential set-point, the Q filter's length from its cut-off */
    cfg->ilc_index = (uint8_t)p->ilc_index;
    cfg->ilc_path_commit = (uint32_t)p->ilc_path_commit;
    cfg->ilc_path.gain = p->ilc_gain;
    cfg->ilc_path.fn_nominal = p->fn_set;
    cfg->ilc_path.fn_contact_min = p->ilc_fn_min;
    cfg->ilc_path.corr_limit = p->ilc_corr_max;
    cfg->ilc_path.cell_m = p->ilc_cell;
    cfg->ilc_path.tol_m = p->ilc_path_tol;
    cfg->ilc_path.lead_q8 = ilc_path_lead_q8((uint32_t)p->ilc_lead_ms, p->vt_set, p->ilc_cell);
    cfg->ilc_path.qf_m = ilc_path_qf_m_from_cut(p->ilc_qcut, p->ilc_cell);
    cfg->ilc_path.rep_floor = p->ilc_rep_floor;
    cfg->ilc_path.link1_m = p->l1;
    cfg->ilc_path.link2_m = p->l2;
    if (p->ilc_path_tol < p->ilc_cell) {
        return cfg_fail(err, PARAM_ILC_PATH_TOL, PARAM_ILC_CELL, p->ilc_path_tol,
                        "must be at least ilc_cell");
    }
    if (p->ilc_lead_ms > 0 && cfg->ilc_path.lead_q8 >= ILC_PATH_LEAD_MAX * 256U) {
        return cfg_fail(err, PARAM_ILC_LEAD_MS, PARAM_VT_SET, p->ilc_lead_ms,
                        "ilc_lead_ms * |vt_set| / ilc_cell exceeds the path ILC's 64-cell lead");
    }
    ilc_path_cfg_error_t pe;
    if (ilc_path_config_check(&cfg->ilc_path, &pe) != ILC_OK) {
        return cfg_fail(err, PARAM_ILC_CELL, -1, (int32_t)pe.value,
                        "the path ILC configuration is refused by ilc_path_config_check");
    }
    return 0;
}

static int cfg_book_modes(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    /* the book's modes: every wired one is configured and checked (any may be started) */
    cfg->mode = (uint8_t)p->mode;
    ctl_modes_err_t me;
    if (ctl_modes_config(p, &cfg->kin, cfg->tick_us, &cfg->modes, &me) != 0) {
        return cfg_fail(err, me.param, -1, me.value, me.reason);
    }
    return 0;
}

static int cfg_excitation(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    /* loop-analysis excitation (excite.h): off unless exc_mode is 1 or 2 */
    switch (exc_config_init(&cfg->exc, (uint8_t)p->exc_mode, p->exc_amp, p->exc_f0, p->exc_f1,
                            p->exc_dur, p->exc_delay, cfg->tick_us)) {
    case EXC_CFG_OK: break;
    case EXC_CFG_TARGET:
        return cfg_fail(err, PARAM_EXC_MODE, -1, p->exc_mode, "expected 0, 1 or 2");
    case EXC_CFG_NYQUIST:
        return cfg_fail(err, PARAM_EXC_F1, PARAM_TICK_US, p->exc_f1,
                        "must be below half the tick rate (1 / (2 tick_us))");
    default:
        return cfg_fail(err, PARAM_EXC_F0, PARAM_EXC_F1, p->exc_f0,
                        "must be below exc_f1, with at least one harmonic of 1/(1024 ticks) "
                        "between them");
    }
    return 0;
}

int ctl_config_from_params(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    unsigned bad = 0U;
    if (params_check(p, &bad) != 0) {
        return cfg_fail(err, (int)bad, -1, params_get(p, bad), "outside the range of the table");
    }
    memset(cfg, 0, sizeof *cfg);
    if (cfg_check_cross(p, err) != 0 || cfg_sensors(p, cfg, err) != 0) {
        return -1;
    }
    cfg_task_frame(p, cfg);
    if (cfg_loops(p, cfg, err) != 0) {
        return -1;
    }
    cfg_supervisor(p, cfg);
    cfg_phases(p, cfg);
    if (cfg_return(p, cfg, err) != 0 || cfg_actuation(p, cfg, err) != 0 ||
        cfg_ilc(p, cfg, err) != 0 || cfg_ilc_path(p, cfg, err) != 0 ||
        cfg_book_modes(p, cfg, err) != 0 || cfg_excitation(p, cfg, err) != 0) {
        return -1;
    }
    if (err != NULL) {
        err->param = -1;
        err->param2 = -1;
        err->value = 0;
        err->reason = NULL;
    }
    return 0;
}
