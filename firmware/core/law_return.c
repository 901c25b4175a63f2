/*
 * law_return.c — the return to the start pose after the retract (home_enable; docs/controller.md
 * "Return"): its plan when it starts, and its law per tick, a joint-space PID on the reference
 * (the recorded path retraced with an outward offset, ret.h, when ret_retrace = 1; else the
 * quintic in joint space planned here) plus f̂ and a bumpless offset that fades over home_blend.
 * law_return_record records, while tracking and in the guarded move, the path the retracing
 * return follows.
 */
#include "ctl.h"

#include "ctl_law.h"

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
    ctl_set_phase(st, CTL_PHASE_RETURN);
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

void law_return_begin(const ctl_config_t *cfg, ctl_state_t *st, const bang_t q[2],
                      const kin_pose_t *kp)
{
    enter_return(cfg, st, q);
    if (cfg->ret_retrace) {
        ret_begin(&cfg->ret, &st->ret, q, kp->x, kp->y);
    }
}

/*
 * law_return_step: τ = kp e + kd ė + ∫ki e + f̂(q̇) + the bumpless offset fading over home_blend.
 * Scaling: e [rad] and ė [rad/s] in Q24 · gains Q16 >> 24 → N·m Q16 (saturating); the integral
 * is clipped to ±home_i_max; the blend factor is Q31 (≤ 2^31) so τ_b0 · factor < 2^62.
 */
void law_return_step(const ctl_config_t *cfg, ctl_state_t *st, ctl_tick_t *t)
{
    t->law = (uint8_t)CTL_LAW_RETURN;
    const bool traj_on = cfg->ret_retrace ? !st->ret.done : st->phase_ticks < st->ret_T;
    if (cfg->ret_retrace) {
        ret_ref(&cfg->ret, &st->ret, t->q_ref, t->qd_ref);
    } else {
        return_ref(st, st->phase_ticks, t->q_ref, t->qd_ref);
    }
    const uint32_t k = st->phase_ticks;
    int64_t blend = 0;
    if (k < cfg->home_blend_ticks) {
        const uint64_t used = (uint64_t)k * cfg->home_blend_inv_q32;
        blend = (used >= ((uint64_t)1 << 32)) ? 0 : (int64_t)((((uint64_t)1 << 32) - used) >> 1);
    }
    for (unsigned j = 0; j < 2U; j++) {
        const q24_t e = fix_s32_to_rad_q24(fix_bang_diff(t->q_ref[j], t->q[j]));
        const int32_t ev = fix_sub_sat(t->qd_ref[j], t->qd[j]);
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
        t->tau_fric[j] =
            fric_torque(&cfg->fric[j],
                        (cfg->fric_src == (uint8_t)FRIC_SRC_COMMANDED) ? t->qd_ref[j] : t->qd[j]);
        if (k == 0U) {
            st->ret_tau_b0[j] = fix_sub_sat(st->tau_last[j], fix_add_sat(pid, t->tau_fric[j]));
        }
        const q16_t tb = fix_sat32(fix_rshift_round64((int64_t)st->ret_tau_b0[j] * blend, 31U));
        t->tau_task[j] = fix_add_sat(pid, tb);
        t->tau[j] = fix_add_sat(t->tau_task[j], t->tau_fric[j]);
    }
}

/* The retracing return's path: the guarded move (past ret_clear from its start, whose offset
 * would lie behind it) and tracking, offset outward along −n (ret.h). */
void law_return_record(const ctl_config_t *cfg, ctl_state_t *st, const ctl_tick_t *t)
{
    if (cfg->ret_retrace && st->sup.fault == SUP_FAULT_NONE &&
        (st->phase == CTL_PHASE_TRACK ||
         (st->phase == CTL_PHASE_APPROACH && st->sub == 1U &&
          fix_hypot(fix_sub_sat(t->kp.x, st->p0[0]), fix_sub_sat(t->kp.y, st->p0[1])) >=
              cfg->ret.clear))) {
        (void)ret_record(&cfg->ret, &st->ret, t->kp.x, t->kp.y, t->cn, t->sn);
    }
}
