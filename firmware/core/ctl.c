/* ctl.c — the controller step, its phase machine and its configuration (see ctl.h). */
#include "ctl.h"

#include <string.h>

/* ---- small helpers ---------------------------------------------------------------------------- */

static int32_t clamp_s32(int32_t x, int32_t lo, int32_t hi)
{
    if (x < lo) {
        return lo;
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

/* Step x towards target by at most step (step ≥ 0). Saturating. */
static int32_t ramp_to(int32_t x, int32_t target, int32_t step)
{
    if (x < target) {
        const int32_t n = fix_add_sat(x, step);
        return (n > target) ? target : n;
    }
    if (x > target) {
        const int32_t n = fix_sub_sat(x, step);
        return (n < target) ? target : n;
    }
    return x;
}

/* Gain-schedule scaling of a velocity-loop gain: Q15.16 gain · Q15.16 factor → Q17.14 gain.
 * Scaling and overflow: the schedule's factors reach 4 (gsched_table.h clamps them to [1/4, 4])
 * and the table's gains 30000 (ki_v), so k · s reaches 120000, beyond Q15.16's 32768: in Q17.14
 * (±131072, resolution 6.1e-5) it fits; fix_mul rounds and saturates. The loops that use it
 * shift by VEL_GAIN_SHIFT (error or velocity Q7.24 · gain Q17.14 → output Q15.16). */
#define VEL_GAIN_SHIFT 22U /* 24 (Q7.24 error) + 14 (Q17.14 gain) − 16 (Q15.16 output) */
static int32_t gain_scale(int32_t k, q16_t s)
{
    return fix_mul(k, s, 18U);
}

/* a · cos + b · sin style projections: (a·c + b·s) with Q30 unit components, result in the
 * format of a and b. Exact 64-bit sum, one rounding. */
static int32_t dot30(int32_t a, q30_t ca, int32_t b, q30_t cb)
{
    return fix_sat32(fix_rshift_round64((int64_t)a * ca + (int64_t)b * cb, 30U));
}

/* ---- configuration ---------------------------------------------------------------------------- */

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

int ctl_config_from_params(const params_t *p, ctl_config_t *cfg, ctl_cfg_error_t *err)
{
    unsigned bad = 0U;
    if (params_check(p, &bad) != 0) {
        return cfg_fail(err, (int)bad, -1, params_get(p, bad), "outside the range of the table");
    }
    memset(cfg, 0, sizeof *cfg);
    if (p->mode < 0 || p->mode > (int32_t)CTL_MODES_LAST_WIRED) {
        return cfg_fail(err, PARAM_MODE, -1, p->mode,
                        "expected 0..10 (hybrid, compliance, impedance, force_regulation, "
                        "parallel, force_tracking, passivity S23, adaptive S24, output_feedback "
                        "S26, regulator S21, output_feedback_linear S25; docs/modes.md "
                        "section 10)");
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
    /* the book's modes: every wired one is configured and checked (any may be started) */
    cfg->mode = (uint8_t)p->mode;
    ctl_modes_err_t me;
    if (ctl_modes_config(p, &cfg->kin, cfg->tick_us, &cfg->modes, &me) != 0) {
        return cfg_fail(err, me.param, -1, me.value, me.reason);
    }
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
    if (err != NULL) {
        err->param = -1;
        err->param2 = -1;
        err->value = 0;
        err->reason = NULL;
    }
    return 0;
}

/* ---- ILC hook --------------------------------------------------------------------------------- */

q16_t ctl_ilc_correction(const ctl_config_t *cfg, ctl_state_t *st, bang_t q2, bang_t theta_r,
                         q16_t fn_meas, bool learn)
{
    if (!cfg->ilc_enable) {
        return 0;
    }
    st->ilc_run_open = true;
    if (st->phase_ticks == 0U) {
        ilc_front_reset(&st->ilc); /* (re)entering tracking: no pairing across the gap */
    }
    q16_t dfn = 0;
    if (ilc_step(&cfg->ilc, &st->ilc, q2, theta_r, fn_meas, learn, &dfn) != ILC_OK) {
        return 0; /* busy merging the previous run: no correction */
    }
    return dfn;
}

q16_t ctl_ilc_path_correction(const ctl_config_t *cfg, ctl_state_t *st, q24_t x, q24_t y,
                              q16_t fn_meas, bool learn)
{
    if (!cfg->ilc_enable) {
        return 0;
    }
    if (!st->ilc_run_open) {
        ilc_path_run_start(&st->ilc_path); /* a new run locates from the path's start */
    }
    st->ilc_run_open = true;
    q16_t dfn = 0;
    if (ilc_path_step(&cfg->ilc_path, &st->ilc_path, x, y, fn_meas, learn, &dfn) != ILC_OK) {
        return 0; /* busy merging the previous run: no correction */
    }
    return dfn;
}

bool ctl_ilc_committing(const ctl_config_t *cfg, const ctl_state_t *st)
{
    return (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) ? ilc_path_committing(&st->ilc_path)
                                                           : ilc_committing(&st->ilc);
}

/* End of a tracking run: start merging it into the tables (spread over the next ticks). */
static void ctl_ilc_end_run(const ctl_config_t *cfg, ctl_state_t *st, bool faulted)
{
    if (!cfg->ilc_enable || !st->ilc_run_open) {
        return;
    }
    st->ilc_run_open = false;
    if (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) {
        (void)ilc_path_end_begin(&cfg->ilc_path, &st->ilc_path, faulted);
        return;
    }
    (void)ilc_end_repetition_begin(&cfg->ilc, &st->ilc, faulted);
}

/* ---- phases ----------------------------------------------------------------------------------- */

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

static void set_phase(ctl_state_t *st, ctl_phase_t ph)
{
    st->phase = (uint8_t)ph;
    st->phase_ticks = 0U;
}

static void enter_approach(const ctl_config_t *cfg, ctl_state_t *st, bool re, q24_t x, q24_t y)
{
    (void)cfg;
    set_phase(st, CTL_PHASE_APPROACH);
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
    set_phase(st, CTL_PHASE_RETRACT);
    st->p0[0] = x;
    st->p0[1] = y;
}

static void enter_idle(ctl_state_t *st)
{
    set_phase(st, CTL_PHASE_IDLE);
    pid_reset(&st->pid_t);
    pid_reset(&st->pid_f);
    pid_reset(&st->pid_n);
    st->vt_ref = 0;
    st->u_n_last = 0;
}

/*
 * enter_return: the unconstrained move from the joint angles q to the start pose st->home_q. Plans the
 * quintic q_d(s) = q0 + Δ (10 s³ − 15 s⁴ + 6 s⁵), s = k / T, whose peak speed 1.875 |Δ| / T is
 * home_qd_max on the joint that moves most.
 * Scaling and overflow: |Δ| ≤ 2^31 (signed binary angle) and home_ticks_q40 ≤ 1.2e9, so
 * |Δ|·K < 2^62; T is clipped to [1, UINT32_MAX]; w = Δ[rad Q24] · fs / T ≤ π · 4000 rad/s in
 * Q24 is saturated. Two 64-bit divisions, once per return (not every tick).
 */
static void enter_return(const ctl_config_t *cfg, ctl_state_t *st, const bang_t q[2])
{
    set_phase(st, CTL_PHASE_RETURN);
    uint32_t amax = 0U;
    for (unsigned j = 0; j < 2U; j++) {
        const int32_t d = fix_bang_diff(st->home_q[j], q[j]);
        const uint32_t a = (d < 0) ? (uint32_t)0 - (uint32_t)d : (uint32_t)d;
        st->ret_q0[j] = q[j];
        st->ret_dq[j] = d;
        st->ret_i[j] = 0;
        if (a > amax) {
            amax = a;
        }
    }
    const uint64_t t = ((uint64_t)amax * cfg->home_ticks_q40 + (((uint64_t)1 << 40) - 1U)) >> 40;
    st->ret_T = (t < 1U) ? 1U : ((t > UINT32_MAX) ? UINT32_MAX : (uint32_t)t);
    st->ret_inv_T_q32 = (uint64_t)fix_div_round64((int64_t)1 << 32, (int64_t)st->ret_T);
    for (unsigned j = 0; j < 2U; j++) {
        st->ret_w[j] = fix_sat32(fix_div_round64(
            (int64_t)fix_s32_to_rad_q24(st->ret_dq[j]) * cfg->pid_v.fs_hz, (int64_t)st->ret_T));
    }
}

/*
 * return_ref: the return trajectory at tick k of the phase: q_ref (binary angles) and q̇_ref
 * [rad/s] Q7.24; at k ≥ T the start pose at rest.
 * Scaling and overflow: s = k / T in Q30 (k < T, k · round(2^32/T) ≤ 2^32 + k/2, clipped);
 * s², s³, (1 − s)² in Q30 ≤ 2^30; s³ · (10 − 15 s + 6 s²) = p · 2^60 ≤ 2^60; ṗ = 30 s² (1−s)²
 * ≤ 1.875 in Q30 < 2^31; Δ · p ≤ 2^61. All exact in 64 bits, one rounding per product.
 */
static void return_ref(const ctl_state_t *st, uint32_t k, bang_t q_ref[2], int32_t qd_ref[2])
{
    int64_t s = (int64_t)1 << 30;
    if (k < st->ret_T) {
        const uint64_t s32 = (uint64_t)k * st->ret_inv_T_q32;
        s = (s32 >= ((uint64_t)1 << 32)) ? ((int64_t)1 << 30) : (int64_t)(s32 >> 2);
    }
    const int64_t one = (int64_t)1 << 30;
    const int64_t s2 = fix_rshift_round64(s * s, 30U);
    const int64_t s3 = fix_rshift_round64(s2 * s, 30U);
    const int64_t poly = 10 * one - 15 * s + 6 * s2;
    const int64_t pos = fix_rshift_round64(s3 * poly, 30U);
    const int64_t om = one - s;
    const int64_t om2 = fix_rshift_round64(om * om, 30U);
    const int32_t vel = (int32_t)(30 * fix_rshift_round64(s2 * om2, 30U));
    for (unsigned j = 0; j < 2U; j++) {
        const int64_t dq = fix_rshift_round64((int64_t)st->ret_dq[j] * pos, 30U);
        q_ref[j] = st->ret_q0[j] + (bang_t)(uint32_t)(int32_t)dq; /* |dq| ≤ |Δ|: wraps exactly */
        qd_ref[j] = fix_mul(st->ret_w[j], vel, 30U);
    }
}

/* The retract has ended: back to the start pose (home_enable), or idle. */
static void end_retract(const ctl_config_t *cfg, ctl_state_t *st, const bang_t q[2],
                        const kin_pose_t *kp)
{
    if (cfg->home_enable && st->home_valid) {
        enter_return(cfg, st, q);
        if (cfg->ret_retrace) {
            ret_begin(&cfg->ret, &st->ret, q, kp->x, kp->y);
        }
    } else {
        enter_idle(st);
    }
}

/* ---- the step --------------------------------------------------------------------------------- */

void ctl_step(const ctl_config_t *cfg, ctl_state_t *st, const ctl_inputs_t *in, ctl_outputs_t *out)
{
    ctl_telemetry_t *tm = &out->tm;
    /* 1. invalidate the outputs */
    memset(out, 0, sizeof *out);
    uint16_t status = 0U;

    /* 2. supervisor: watchdog and stale inputs (every phase) */
    sup_check_inputs(&cfg->sup, &st->sup, in->tick, in->fresh);

    /* 3. estimate */
    bang_t q[2];
    int32_t qd[2];     /* [rad/s] Q7.24 */
    int32_t qd_raw[2]; /* [rad/s] Q7.24 */
    for (unsigned j = 0; j < 2U; j++) {
        const bool fresh = (in->fresh & (1U << j)) != 0U;
        int32_t delta = 0;
        if (fresh) {
            delta = enc_step(&cfg->enc[j], &st->enc[j], in->enc_raw[j], &q[j]);
        } else {
            q[j] = enc_angle(&cfg->enc[j], &st->enc[j]);
        }
        qd[j] = vel_step(&cfg->vel, &st->vel[j], delta, fresh, &qd_raw[j]);
    }
    /* an encoder that jumps (every phase) */
    sup_check_enc_jump(&cfg->sup, &st->sup, in->tick, q, in->fresh);
    const bool f_fresh = (in->fresh & CTL_FRESH_FORCE) != 0U;
    /* a saturated force sensor (every phase) */
    sup_check_force_sensor(&cfg->sup, &st->sup, in->tick, in->force_raw, f_fresh);
    if (f_fresh) {
        st->force_raw_last[0] = in->force_raw[0];
        st->force_raw_last[1] = in->force_raw[1];
    }
    q16_t f[2];
    const bool tare_done = fsens_step(&cfg->fs, &st->fs, st->force_raw_last, f_fresh, f);
    kin_pose_t kp;
    kin_fk(&cfg->kin, q[0], q[1], &kp);
    if (kp.status == KIN_NEAR_SINGULAR) {
        status |= CTL_ST_SINGULAR;
    }
    q24_t v[2];
    kin_jv(&kp, qd, v);
    const bool active_move = (st->phase == CTL_PHASE_TRACK || st->phase == CTL_PHASE_RETRACT ||
                              (st->phase == CTL_PHASE_APPROACH && st->sub == 1U));
    if (active_move) {
        (void)tframe_step(&cfg->tf, &st->tf, f[0], f[1]);
    } else {
        st->tf.fmag = fix_hypot(f[0], f[1]);
    }
    const q16_t fmag = st->tf.fmag;

    /* 4. commands and phase machine */
    if (st->phase != CTL_PHASE_IDLE && in->mode != st->mode) {
        status |= CTL_ST_MODE_REFUSED; /* a mode is changed only by START while idle */
    }
    if (st->sup.fault != SUP_FAULT_NONE && st->phase != CTL_PHASE_FAULT) {
        ctl_ilc_end_run(cfg, st, true);
        set_phase(st, CTL_PHASE_FAULT);
    }
    switch ((ctl_phase_t)st->phase) {
    case CTL_PHASE_IDLE:
        if (in->cmd == CTL_CMD_START) {
            if (in->mode > (uint8_t)CTL_MODES_LAST_WIRED) {
                status |= CTL_ST_REFUSED; /* a mode this core does not implement */
                break;
            }
            sup_check_limits(&cfg->sup, &st->sup, in->tick, fmag, q, qd);
            if (st->sup.fault != SUP_FAULT_NONE) {
                set_phase(st, CTL_PHASE_FAULT);
                break;
            }
            /* the start pose of the return: kept if the arm is within home_tol of the last
             * one (so a return that ends within the tolerance does not let it creep) */
            bool keep = st->home_valid;
            for (unsigned j = 0; j < 2U; j++) {
                if (fix_abs_sat(fix_bang_diff(q[j], st->home_q[j])) > cfg->home_tol) {
                    keep = false;
                }
            }
            if (!keep) {
                st->home_q[0] = q[0];
                st->home_q[1] = q[1];
                st->home_valid = true;
            }
            ret_path_start(&cfg->ret, &st->ret, st->home_q, kp.x, kp.y); /* waypoint 0 */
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
            enter_approach(cfg, st, false, kp.x, kp.y);
        } else if (in->cmd != CTL_CMD_NONE) {
            status |= CTL_ST_REFUSED;
        }
        break;
    case CTL_PHASE_APPROACH:
        if (in->cmd == CTL_CMD_STOP) {
            if (st->sub == 0U) {
                enter_idle(st); /* during the tare nothing has moved: nothing to retract */
                break;
            }
            ctl_ilc_end_run(cfg, st, false); /* a stop during a re-approach ends the run */
            enter_retract(st, kp.x, kp.y);
            break;
        }
        if (in->cmd != CTL_CMD_NONE) {
            status |= CTL_ST_REFUSED;
        }
        if (st->sub == 0U) {
            if (tare_done) {
                const q16_t b = fix_hypot(st->fs.bias[0], st->fs.bias[1]);
                if (b > cfg->tare_max) {
                    (void)sup_trip(&st->sup, SUP_FAULT_TARE, 0U, b, in->tick);
                    set_phase(st, CTL_PHASE_FAULT);
                    break;
                }
                st->sub = 1U;
                st->p0[0] = kp.x;
                st->p0[1] = kp.y;
                st->phase_ticks = 0U;
                tframe_reset(&st->tf, cfg->app_dir);
            }
            break;
        }
        if (fmag > cfg->app_f_contact) {
            st->contact_count++;
        } else {
            st->contact_count = 0U;
        }
        if (st->contact_count >= cfg->app_contact_ticks) {
            set_phase(st, CTL_PHASE_TRACK);
            st->lost_count = 0U;
            break;
        }
        if (fix_hypot(fix_sub_sat(kp.x, st->p0[0]), fix_sub_sat(kp.y, st->p0[1])) >
            cfg->app_max_dist) {
            st->status_latch |= CTL_ST_NO_CONTACT;
            ctl_ilc_end_run(cfg, st, false);
            enter_retract(st, kp.x, kp.y);
        }
        break;
    case CTL_PHASE_TRACK:
        if (in->cmd == CTL_CMD_STOP) {
            ctl_ilc_end_run(cfg, st, false);
            enter_retract(st, kp.x, kp.y);
            break;
        }
        if (in->cmd != CTL_CMD_NONE) {
            status |= CTL_ST_REFUSED;
        }
        /* the hybrid mode ends at trk_len; a book mode when its trajectory says so (ctl_modes.h) */
        if ((st->mode == (uint8_t)CTL_MODE_HYBRID && cfg->trk_len > 0 &&
             st->path >= cfg->trk_len) ||
            st->mode_done) {
            st->status_latch |= CTL_ST_TRACK_DONE;
            ctl_ilc_end_run(cfg, st, false);
            enter_retract(st, kp.x, kp.y);
            break;
        }
        if (st->tf.contact) {
            st->lost_count = 0U;
        } else if (++st->lost_count >= cfg->trk_lost_ticks) {
            if (st->reapproaches < cfg->trk_reapproach_max) {
                st->reapproaches++;
                enter_approach(cfg, st, true, kp.x, kp.y);
            } else {
                st->status_latch |= CTL_ST_GIVEN_UP;
                ctl_ilc_end_run(cfg, st, false);
                enter_retract(st, kp.x, kp.y);
            }
        }
        break;
    case CTL_PHASE_RETRACT: {
        if (in->cmd != CTL_CMD_NONE) {
            status |= CTL_ST_REFUSED;
        }
        const q24_t d = fix_hypot(fix_sub_sat(kp.x, st->p0[0]), fix_sub_sat(kp.y, st->p0[1]));
        if (d >= cfg->ret_dist) {
            end_retract(cfg, st, q, &kp);
        } else if (st->phase_ticks >= cfg->ret_timeout_ticks) {
            st->status_latch |= CTL_ST_RET_TIMEOUT;
            end_retract(cfg, st, q, &kp);
        }
        break;
    }
    case CTL_PHASE_RETURN:
        if (in->cmd == CTL_CMD_STOP) {
            enter_idle(st); /* stop where it is */
            break;
        }
        if (in->cmd != CTL_CMD_NONE) {
            status |= CTL_ST_REFUSED;
        }
        /* the reference has reached the start pose (retrace: ret.h; else the quintic's end) */
        if (cfg->ret_retrace ? st->ret.done : st->phase_ticks >= st->ret_T) {
            bool at = true;
            for (unsigned j = 0; j < 2U; j++) {
                if (fix_abs_sat(fix_bang_diff(st->home_q[j], q[j])) > cfg->home_tol ||
                    fix_abs_sat(qd[j]) > cfg->home_qd_tol) {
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
        break;
    case CTL_PHASE_FAULT:
    default:
        if (in->cmd == CTL_CMD_RESET) {
            sup_clear_fault(&st->sup);
            enter_idle(st);
        } else if (in->cmd != CTL_CMD_NONE) {
            status |= CTL_ST_REFUSED;
        }
        break;
    }

    /* 5. supervisor limits while the drives are enabled */
    const bool enabled = (st->phase == CTL_PHASE_APPROACH || st->phase == CTL_PHASE_TRACK ||
                          st->phase == CTL_PHASE_RETRACT || st->phase == CTL_PHASE_RETURN);
    if (enabled) {
        sup_check_limits(&cfg->sup, &st->sup, in->tick, fmag, q, qd);
        for (unsigned j = 0; j < 2U; j++) {
            if ((in->drive_ready & (1U << j)) == 0U) {
                (void)sup_trip(&st->sup, SUP_FAULT_DRIVE, j, 0, in->tick);
            }
        }
    }
    /* a drive commanded on must say it is on (lost commands switch it off: docs/bus.md);
     * the drive's sample arrives with its encoder's (fresh bit j) */
    sup_check_drive_on(&cfg->sup, &st->sup, in->tick, enabled ? st->drive_cmd_last : 0U,
                       in->drive_on, in->fresh);
    /* collision and the predicted force (tracking, retract, return: not the guarded move,
     * whose contact transient is the contact); contact lost while tracking */
    sup_check_force_rate(&cfg->sup, &st->sup, in->tick, fmag,
                         st->phase == CTL_PHASE_TRACK || st->phase == CTL_PHASE_RETRACT ||
                             st->phase == CTL_PHASE_RETURN);
    sup_check_return_force(&cfg->sup, &st->sup, in->tick, st->phase == CTL_PHASE_RETURN, fmag);
    sup_check_contact(&cfg->sup, &st->sup, in->tick, st->phase == CTL_PHASE_TRACK, st->tf.contact,
                      fix_mul(fix_hypot(v[0], v[1]), (int32_t)(cfg->dt_q32 >> 1), 31U));

    /* 6. control law of the phase */
    q30_t sn;
    q30_t cn;
    fix_sincos(st->tf.theta, &sn, &cn);
    /* n = (cn, sn), t = (sn, −cn) */
    const q16_t fn = dot30(f[0], cn, f[1], sn);
    const q16_t ft = dot30(f[0], sn, f[1], -cn);
    const q24_t vn = dot30(v[0], cn, v[1], sn);
    const q24_t vt = dot30(v[0], sn, v[1], -cn);
    const bang_t theta_r = st->tf.theta - q[0];
    q16_t s_t = FIX_Q16_ONE;
    q16_t s_n = FIX_Q16_ONE;
    q16_t m_n = FIX_Q16_ONE;
    if (cfg->gs_enable) {
        const gsched_val_t gn = gsched_lookup(q[1], theta_r);
        const gsched_val_t gt = gsched_lookup(q[1], theta_r - FIX_BANG_QUARTER);
        s_t = gt.m_ratio;
        s_n = gn.sqrt_ratio;
        m_n = gn.m_ratio;
    }
    const int32_t kp_t = gain_scale(cfg->kp_v, s_t);
    const int32_t ki_t = gain_scale(cfg->ki_v, s_t);
    const int32_t kd_t = gain_scale(cfg->kd_v, s_t);
    q16_t u_t = 0;
    q16_t u_n = 0;
    q24_t vn_ref = 0;
    q16_t fn_ref = 0;
    q16_t fn_ilc = 0;
    q16_t ff_t = 0;
    q16_t ff_n = 0;
    q16_t vfb = 0;
    q16_t un_app = 0;
    q16_t exc = 0;   /* loop-analysis excitation (excite.h), 0 when off */
    q16_t exc_d = 0; /* … of it, the force disturbance along n (exc_mode 2) */
    bool torque_on = false;
    bool mode_law = false;
    q16_t tau_mode[2] = {0, 0};
    bool joint_law = false;
    bang_t q_ref[2] = {0U, 0U};
    const bool move_phase =
        (st->phase == CTL_PHASE_APPROACH && st->sub == 1U) || st->phase == CTL_PHASE_RETRACT;
    if (st->sup.fault == SUP_FAULT_NONE && move_phase) {
        /* velocity control on both task axes (guarded move / retract) */
        vn_ref = (st->phase == CTL_PHASE_APPROACH) ? cfg->app_speed : -cfg->ret_speed;
        st->vt_ref = ramp_to(st->vt_ref, 0, cfg->vt_step);
        const q16_t ut =
            pid_step(&cfg->pid_v, &st->pid_t, kp_t, ki_t, kd_t, fix_sub_sat(st->vt_ref, vt), vt);
        const int32_t kp_n = gain_scale(cfg->kp_v, m_n);
        const int32_t ki_n = gain_scale(cfg->ki_v, m_n);
        const int32_t kd_n = gain_scale(cfg->kd_v, m_n);
        ff_t = fix_mul(cfg->kvff, st->vt_ref, 24U);
        ff_n = fix_mul(cfg->kvff, vn_ref, 24U);
        if (st->phase_ticks == 0U) {
            /* bumpless: the normal loop continues from the last normal command */
            pid_preset(&cfg->pid_v, &st->pid_n, fix_sub_sat(st->u_n_last, ff_n),
                       fix_mul(kp_n, fix_sub_sat(vn_ref, vn), VEL_GAIN_SHIFT), 0);
        }
        un_app = pid_step(&cfg->pid_v, &st->pid_n, kp_n, ki_n, kd_n, fix_sub_sat(vn_ref, vn), vn);
        u_t = fix_add_sat(ut, ff_t);
        u_n = fix_add_sat(un_app, ff_n);
        torque_on = true;
    } else if (st->sup.fault == SUP_FAULT_NONE && st->phase == CTL_PHASE_RETURN) {
        joint_law = true; /* joint-space PID on the return trajectory: below */
        torque_on = true;
    } else if (st->sup.fault == SUP_FAULT_NONE && st->phase == CTL_PHASE_TRACK &&
               st->mode != (uint8_t)CTL_MODE_HYBRID) {
        /* one of the book's laws (ctl_modes.h): p_d(t), f_d(t) and τ of the law */
        if (st->phase_ticks == 0U) {
            ctl_modes_start(&cfg->modes, &st->ms, st->mode, (const q24_t[2]){kp.x, kp.y}, cn, sn,
                            fn);
            st->fn_ramp = clamp_s32(fn, 0, cfg->fn_set);
            st->fn_ramp_d = 0;
        } else {
            const q16_t prev = st->fn_ramp;
            st->fn_ramp = ramp_to(st->fn_ramp, cfg->fn_set, cfg->fn_step);
            st->fn_ramp_d = fix_sat32((int64_t)(st->fn_ramp - prev) * cfg->pid_v.fs_hz);
        }
        fn_ref = st->fn_ramp;
        const ctl_modes_in_t mi = {.q = {q[0], q[1]},
                                   .qd = {qd[0], qd[1]},
                                   .f = {f[0], f[1]},
                                   .cn = cn,
                                   .sn = sn,
                                   .fbar = st->fn_ramp,
                                   .fbar_d = st->fn_ramp_d,
                                   .vt_set = cfg->vt_set,
                                   .vt_step = cfg->vt_step,
                                   .dt_q32 = cfg->dt_q32,
                                   .ticks = st->phase_ticks,
                                   .trk_len = cfg->trk_len,
                                   .contact = st->tf.contact,
                                   .fn = fn,
                                   .pe = {kp.x, kp.y}};
        bool done = false;
        const uint32_t mst = ctl_modes_step(&cfg->modes, &st->ms, &mi, tau_mode, &tm->md, &done);
        if ((mst & MODE_ST_SINGULAR) != 0U) {
            (void)sup_trip(&st->sup, SUP_FAULT_MODE_SINGULAR, 0U, (int32_t)mst, in->tick);
        }
        if ((mst & MODE_ST_ACC_SAT) != 0U) {
            (void)sup_trip(&st->sup, SUP_FAULT_MODE_SAT, 0U, (int32_t)mst, in->tick);
        }
        st->mode_done = done;
        st->vt_ref = st->ms.sd;
        st->path = tm->md.s;
        st->u_n_last = fn; /* a retract continues from the contact force (bumpless) */
        mode_law = true;
        torque_on = true;
    } else if (st->sup.fault == SUP_FAULT_NONE && st->phase == CTL_PHASE_TRACK) {
        /* the hybrid law, paper eq. 2 */
        st->vt_ref = ramp_to(st->vt_ref, cfg->vt_set, cfg->vt_step);
        if (st->phase_ticks == 0U) {
            /* the force ramp starts at the contact force (bumpless), never above fn_set */
            st->fn_ramp = clamp_s32(fn, 0, cfg->fn_set);
        } else {
            st->fn_ramp = ramp_to(st->fn_ramp, cfg->fn_set, cfg->fn_step);
        }
        if (cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) {
            /* the path learner also skips the force ramp (its error is the ramp, not the part) */
            fn_ilc = ctl_ilc_path_correction(cfg, st, kp.x, kp.y, fn,
                                             f_fresh && st->tf.contact && st->vt_ref != 0 &&
                                                 st->fn_ramp == cfg->fn_set);
        } else {
            /* learn only from a force sample of this tick (a held one is no measurement) */
            fn_ilc = ctl_ilc_correction(cfg, st, q[1], theta_r, fn,
                                        f_fresh && st->tf.contact && st->vt_ref != 0);
        }
        fn_ref = fix_add_sat(st->fn_ramp, fn_ilc);
        if (cfg->exc.target != (uint8_t)EXC_OFF) {
            exc = exc_value(&cfg->exc, st->phase_ticks);
            if (cfg->exc.target == (uint8_t)EXC_SETPOINT) {
                fn_ref = fix_add_sat(fn_ref, exc); /* r */
            } else {
                exc_d = exc; /* d: added at the plant input below */
            }
        }
        const q16_t ut =
            pid_step(&cfg->pid_v, &st->pid_t, kp_t, ki_t, kd_t, fix_sub_sat(st->vt_ref, vt), vt);
        const int32_t kvfb = gain_scale(cfg->kvfb, s_n);
        vfb = fix_mul(kvfb, fix_neg_sat(vn), VEL_GAIN_SHIFT); /* k_v,fb (v̄n − vn), v̄n = 0 */
        ff_t = fix_mul(cfg->kvff, st->vt_ref, 24U);
        ff_n = fix_mul(cfg->kfff, fn_ref, 16U);
        const q16_t ef = fix_sub_sat(fn_ref, fn);
        if (st->phase_ticks == 0U) {
            /* bumpless: U_n continues from the approach's last normal command */
            const int32_t target = fix_sub_sat(fix_sub_sat(st->u_n_last, vfb), ff_n);
            pid_preset(&cfg->pid_f, &st->pid_f, target, fix_mul(cfg->kp_f, ef, 16U), 0);
        }
        /* out of contact the force error is meaningless (it is the whole set-point): hold the
         * integrator so that a contact loss does not wind it up (paper-notes §6.4) */
        const int32_t ki_f = st->tf.contact ? cfg->ki_f : 0;
        const q16_t uf = pid_step(&cfg->pid_f, &st->pid_f, cfg->kp_f, ki_f, 0, ef, fn);
        u_t = fix_add_sat(ut, ff_t);
        u_n = fix_add_sat(fix_add_sat(uf, vfb), ff_n);
        /* tangential distance tracked: Σ |vt| dt */
        st->path = fix_add_sat(
            st->path, (q24_t)fix_rshift_round64((int64_t)fix_abs_sat(vt) * cfg->dt_q32, 32U));
        torque_on = true;
    }
    /* the joint velocity f̂ is computed from (fric_src): the measured one, or J⁻¹ of the task
     * velocity reference v̄ = v̄t t + v̄n n (approach, retract, track; the return uses its
     * trajectory's q̇_ref below) */
    int32_t qd_fric[2] = {qd[0], qd[1]};
    if (cfg->fric_src == (uint8_t)FRIC_SRC_COMMANDED && torque_on && !joint_law && !mode_law) {
        const q24_t v_ref[2] = {dot30(st->vt_ref, sn, vn_ref, cn),
                                dot30(st->vt_ref, -cn, vn_ref, sn)};
        fric_qd_from_task(&kp, v_ref, qd_fric);
    }
    q16_t fc[2] = {0, 0};
    q16_t tau_task[2] = {0, 0};
    q16_t tau_fric[2] = {0, 0};
    q16_t tau[2] = {0, 0};
    if (torque_on && joint_law) {
        /* return: τ = kp e + kd ė + ∫ki e + f̂(q̇) + the bumpless offset fading over home_blend.
         * Scaling: e [rad] and ė [rad/s] in Q24 · gains Q16 >> 24 → N·m Q16 (saturating);
         * the integral is clipped to ±home_i_max; the blend factor is Q31 (≤ 2^31) so
         * τ_b0 · factor < 2^62. */
        int32_t qd_ref[2];
        const bool traj_on = cfg->ret_retrace ? !st->ret.done : st->phase_ticks < st->ret_T;
        if (cfg->ret_retrace) {
            ret_ref(&cfg->ret, &st->ret, q_ref, qd_ref);
        } else {
            return_ref(st, st->phase_ticks, q_ref, qd_ref);
        }
        tm->qd_ref[0] = qd_ref[0];
        tm->qd_ref[1] = qd_ref[1];
        const uint32_t k = st->phase_ticks;
        int64_t blend = 0;
        if (k < cfg->home_blend_ticks) {
            const uint64_t used = (uint64_t)k * cfg->home_blend_inv_q32;
            blend =
                (used >= ((uint64_t)1 << 32)) ? 0 : (int64_t)((((uint64_t)1 << 32) - used) >> 1);
        }
        for (unsigned j = 0; j < 2U; j++) {
            const q24_t e = fix_s32_to_rad_q24(fix_bang_diff(q_ref[j], q[j]));
            const int32_t ev = fix_sub_sat(qd_ref[j], qd[j]);
            /* the integral is kept in Q32 (as in pid.c): in Q16 an increment ki·e·dt below half
             * an LSB (|e| < 1.5e-5 rad at ki = 500) rounded to 0 every tick, a dead band.
             * ki·e < 2^31 · 2^26 exactly in int64; · dt (Q32) with the 96-bit pid_mul_q32 */
            const int64_t inc = pid_mul_q32((int64_t)cfg->home_ki[j] * e, cfg->dt_q32, 40U);
            if (traj_on) { /* frozen at the trajectory's end: no stick-slip windup */
                const int64_t lim = (int64_t)cfg->home_i_max * 65536;
                const int64_t i_new = st->ret_i[j] + inc;
                st->ret_i[j] = (i_new > lim) ? lim : ((i_new < -lim) ? -lim : i_new);
            }
            const q16_t pid = fix_add_sat(
                fix_add_sat(fix_mul(cfg->home_kp[j], e, 24U), fix_mul(cfg->home_kd[j], ev, 24U)),
                (q16_t)fix_rshift_round64(st->ret_i[j], 16U));
            tau_fric[j] = fric_torque(
                &cfg->fric[j], (cfg->fric_src == (uint8_t)FRIC_SRC_COMMANDED) ? qd_ref[j] : qd[j]);
            if (k == 0U) {
                st->ret_tau_b0[j] = fix_sub_sat(st->tau_last[j], fix_add_sat(pid, tau_fric[j]));
            }
            const q16_t tb = fix_sat32(fix_rshift_round64((int64_t)st->ret_tau_b0[j] * blend, 31U));
            tau_task[j] = fix_add_sat(pid, tb);
            tau[j] = fix_add_sat(tau_task[j], tau_fric[j]);
        }
        /* 7. supervisor: torque limits */
        sup_check_torque(&cfg->sup, &st->sup, in->tick, tau);
    } else if (torque_on && mode_law) {
        /* a book law: its τ plus ctl's Coulomb compensation only (the laws' gains were designed
         * with the plant's viscous friction, and the inverse-dynamics laws model it as F q̇:
         * ctl's viscous term would count it twice, docs/modes.md §2), of the measured q̇ or, with
         * fric_src = 1, of the joint velocity the law's reference ṗ_d asks for (J⁻¹ ṗ_d) */
        if (cfg->fric_src == (uint8_t)FRIC_SRC_COMMANDED) {
            fric_qd_from_task(&kp, tm->md.pd_d, qd_fric);
        }
        for (unsigned j = 0; j < 2U; j++) {
            tau_task[j] = tau_mode[j];
            tau_fric[j] = fric_torque(&cfg->fric_coulomb[j], qd_fric[j]);
            tau[j] = fix_add_sat(tau_task[j], tau_fric[j]);
        }
        /* 7. supervisor: torque limits */
        sup_check_torque(&cfg->sup, &st->sup, in->tick, tau);
    } else if (torque_on) {
        /* F(0) = M0T(θ) (U + K_R R) = u_t t + u_n n */
        /* + the excitation d along n (0 unless exc_mode 2: then u_n itself stays d-free) */
        const q16_t u_n_d = fix_add_sat(u_n, exc_d);
        fc[0] = dot30(u_t, sn, u_n_d, cn);
        fc[1] = dot30(u_t, -cn, u_n_d, sn);
        kin_jt(&kp, fc, tau_task);
        if (st->phase == CTL_PHASE_TRACK) {
            /* joint damping about the commanded joint velocity (jdamp.h) */
            const q24_t v_ref[2] = {dot30(st->vt_ref, sn, 0, cn), dot30(st->vt_ref, -cn, 0, sn)};
            int32_t qd_c[2];
            q16_t tau_d[2];
            fric_qd_from_task(&kp, v_ref, qd_c);
            if (st->phase_ticks == 0U) {
                jdamp_reset(&st->jdamp); /* the filter starts at rest with each tracking run */
            }
            jdamp_step(&cfg->jdamp, &st->jdamp, qd, qd_c, tau_d);
            tau_task[0] = fix_add_sat(tau_task[0], tau_d[0]);
            tau_task[1] = fix_add_sat(tau_task[1], tau_d[1]);
        }
        for (unsigned j = 0; j < 2U; j++) {
            tau_fric[j] = fric_torque(&cfg->fric[j], qd_fric[j]);
            tau[j] = fix_add_sat(tau_task[j], tau_fric[j]);
        }
        st->u_n_last = u_n;
        /* 7. supervisor: torque limits */
        sup_check_torque(&cfg->sup, &st->sup, in->tick, tau);
    }

    /* the retracing return's path: the guarded move (past ret_clear from its start, whose
     * offset would lie behind it) and tracking, offset outward along −n (ret.h) */
    if (cfg->ret_retrace && st->sup.fault == SUP_FAULT_NONE &&
        (st->phase == CTL_PHASE_TRACK ||
         (st->phase == CTL_PHASE_APPROACH && st->sub == 1U &&
          fix_hypot(fix_sub_sat(kp.x, st->p0[0]), fix_sub_sat(kp.y, st->p0[1])) >=
              cfg->ret.clear))) {
        (void)ret_record(&cfg->ret, &st->ret, kp.x, kp.y, cn, sn);
    }
    if (torque_on) {
        st->tau_last[0] = tau[0]; /* the next phase starts from it (bumpless return) */
        st->tau_last[1] = tau[1];
    }

    /* 8. actuate */
    if (st->sup.fault != SUP_FAULT_NONE) {
        if (st->phase != CTL_PHASE_FAULT) {
            ctl_ilc_end_run(cfg, st, true);
            set_phase(st, CTL_PHASE_FAULT);
        }
        out->drive_enable = 0U;
        out->duty[0] = 0;
        out->duty[1] = 0;
    } else if (enabled) {
        out->drive_enable = CTL_DRIVE1 | CTL_DRIVE2;
        for (unsigned j = 0; j < 2U; j++) {
            const int32_t d = fix_mul(tau[j], cfg->duty_per_nm_q30[j], 31U); /* Q16·Q30 → Q15 */
            if (d > INT16_MAX || d < INT16_MIN) {
                status |= CTL_ST_DUTY_SAT;
            }
            out->duty[j] = fix_sat16(d);
        }
    }
    st->drive_cmd_last = out->drive_enable;
    if (st->phase_ticks < UINT32_MAX) {
        st->phase_ticks++;
    }
    /* the end of the last ILC run is merged a few slots per tick, in any phase */
    if (cfg->ilc_enable && cfg->ilc_index == (uint8_t)CTL_ILC_INDEX_PATH) {
        if (ilc_path_committing(&st->ilc_path)) {
            (void)ilc_path_commit_step(&cfg->ilc_path, &st->ilc_path, cfg->ilc_path_commit);
        }
    } else if (cfg->ilc_enable && ilc_committing(&st->ilc)) {
        (void)ilc_commit_step(&cfg->ilc, &st->ilc, cfg->ilc_commit_slots);
    }

    /* telemetry and status */
    if (st->tf.contact) {
        status |= CTL_ST_CONTACT;
    }
    if (st->tf.rate_limited) {
        status |= CTL_ST_THETA_LIMITED;
    }
    if (st->pid_t.sat && torque_on && !joint_law) {
        status |= CTL_ST_VPID_SAT;
    }
    if (st->pid_f.sat && st->phase == CTL_PHASE_TRACK) {
        status |= CTL_ST_FPI_SAT;
    }
    if (st->phase == CTL_PHASE_APPROACH && st->sub == 0U) {
        status |= CTL_ST_TARING;
    }
    out->status = (uint16_t)(status | st->status_latch);
    out->phase = st->phase;
    out->fault = (uint8_t)st->sup.fault;
    tm->q[0] = q[0];
    tm->q[1] = q[1];
    tm->qd[0] = qd[0];
    tm->qd[1] = qd[1];
    tm->qd_raw[0] = qd_raw[0];
    tm->qd_raw[1] = qd_raw[1];
    tm->x = kp.x;
    tm->y = kp.y;
    tm->vx = v[0];
    tm->vy = v[1];
    tm->fx = f[0];
    tm->fy = f[1];
    tm->fmag = fmag;
    tm->theta = st->tf.theta;
    tm->theta_r = theta_r;
    tm->ft = ft;
    tm->fn = fn;
    tm->vt = vt;
    tm->vn = vn;
    tm->vt_ref = st->vt_ref;
    tm->vn_ref = vn_ref;
    tm->fn_ref = fn_ref;
    tm->fn_ilc = fn_ilc;
    tm->uv_p = st->pid_t.p;
    tm->uv_i = st->pid_t.i;
    tm->uv_d = st->pid_t.d;
    tm->uv = st->pid_t.u;
    tm->uf_p = st->pid_f.p;
    tm->uf_i = st->pid_f.i;
    tm->uf = st->pid_f.u;
    tm->un_vfb = vfb;
    tm->un_app = un_app;
    tm->ff_t = ff_t;
    tm->ff_n = ff_n;
    tm->u_t = u_t;
    tm->u_n = u_n;
    for (unsigned j = 0; j < 2U; j++) {
        tm->f_cmd[j] = fc[j];
        tm->tau_task[j] = tau_task[j];
        tm->tau_fric[j] = tau_fric[j];
        tm->tau[j] = tau[j];
    }
    tm->gs_t = s_t;
    tm->gs_n = s_n;
    tm->path = st->path;
    tm->reapproaches = st->reapproaches;
    tm->sub = st->sub;
    tm->fault_joint = st->sup.joint;
    tm->fault_value = st->sup.value;
    tm->fault_tick = st->sup.tick_fault;
    tm->mode = st->mode;
    tm->q_ref[0] = q_ref[0];
    tm->q_ref[1] = q_ref[1];
    tm->exc = exc;
}
