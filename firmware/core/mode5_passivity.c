/* mode5_passivity.c — book S23 / S24 / S26 (see mode5_passivity.h). No gravity term (g ≡ 0). */
#include "mode5_passivity.h"

#include <string.h>

int mode5_pb_config_check(const mode5_pb_config_t *cfg)
{
    const int a = mode_arm_check(&cfg->arm);
    if (a != 0) {
        return a;
    }
    const int32_t v = cfg->variant;
    if (v != MODE5_S23 && v != MODE5_S24 && v != MODE5_S26) {
        return -20;
    }
    if (cfg->kpp <= 0 || cfg->kip < 0 || cfg->int_max <= 0) {
        return -21;
    }
    if (cfg->lambda1 <= 0 || cfg->lambda2 < 0) {
        return -22;
    }
    if (v == MODE5_S26) {
        if (cfg->ko <= 0) {
            return -23;
        }
        /* (k_Pp + k_O)·T < 1: Q16 · Q32 < 2^48 */
        const uint64_t wt = ((uint64_t)(uint32_t)cfg->kpp + (uint64_t)(uint32_t)cfg->ko) *
                            (uint64_t)cfg->arm.dt_q32;
        if (wt >= ((uint64_t)1 << 48)) {
            return -23;
        }
    }
    if (v == MODE5_S24) {
        for (unsigned j = 0; j < MODE5_NPI; ++j) {
            if (cfg->gamma[j] < 0) {
                return -24;
            }
        }
    }
    if (cfg->inv_kr2 < 0 || cfg->inv_kr2 > FIX_Q30_ONE) {
        return -25;
    }
    const q24_t ek = fix_mul(cfg->arm.dyn.pi_e, cfg->inv_kr2, 30U);
    if (fix_abs_sat(fix_sub_sat(ek, cfg->arm.dyn.pi_ek)) > 4) {
        return -25;
    }
    return 0;
}

void mode5_pb_pi_from_dyn(const dyn_config_t *d, q24_t pi[MODE5_NPI])
{
    pi[0] = d->pi_a;
    pi[1] = d->pi_b;
    pi[2] = d->pi_c;
    pi[3] = d->pi_d;
    pi[4] = d->pi_e;
    pi[5] = d->pi_f1;
    pi[6] = d->pi_f2;
}

void mode5_pb_reset(const mode5_pb_config_t *cfg, mode5_pb_state_t *st, const mode_in_t *in0)
{
    memset(st, 0, sizeof(*st));
    q24_t pi[MODE5_NPI];
    mode5_pb_pi_from_dyn(&cfg->arm.dyn, pi);
    for (unsigned j = 0; j < MODE5_NPI; ++j) {
        st->pihat[j] = (int64_t)pi[j] * ((int64_t)1 << 24); /* Q24 → Q48 */
    }
    if (cfg->variant == MODE5_S26) {
        kin_pose_t pose;
        kin_fk(&cfg->arm.kin, in0->q[0], in0->q[1], &pose);
        st->phat[0] = (int64_t)pose.x * ((int64_t)1 << 24);
        st->phat[1] = (int64_t)pose.y * ((int64_t)1 << 24);
    }
    /* S24 adapt_match: F starts at rest at the measured velocity (ϱ ≈ q̇ at the start) */
    for (unsigned i = 0; i < 2U; ++i) {
        const q24_t v = fix_shift_sat(in0->qd[i], 8); /* Q16 → Q24 */
        lpf2_reset(&st->elp[i], v);
        st->vrho_prev[i] = v;
        st->vrho_f[i] = in0->qd[i];
    }
}

/* (a·b + c·d) / 2^sh for Q30 sin/cos a, c and Q16 values b, d: exact in int64 (|·| < 2^62) */
static int32_t sc_comb(q30_t a, int32_t b, q30_t c, int32_t d)
{
    const int64_t s = (int64_t)a * b + (int64_t)c * d; /* each |·| ≤ 2^61, sum < 2^62 */
    return fix_sat32(fix_rshift_round64(s, 30U));
}

/* saturating Q16·Q16 + Q16·Q16 → Q16 */
static int32_t dot2_q16(int32_t a, int32_t b, int32_t c, int32_t d)
{
    /* each |product| ≤ 2^62, so the halves sum without overflow; the halving drops ≤ 1 LSB of Q32 */
    const int64_t s = ((int64_t)a * b) / 2 + ((int64_t)c * d) / 2;
    return fix_sat32(fix_rshift_round64(s, 15U));
}

void mode5_regressor(q24_t l1, q30_t s2, q30_t c2, q30_t inv_kr2, const q16_t v[2],
                     const q16_t vr[2], const q16_t vrd[2], q16_t y[2][MODE5_NPI])
{
    /* a = v2 ϱ1 + (v1 + v2) ϱ2,  b = v1 ϱ1 [rad²/s²] Q16 */
    const q16_t v12 = fix_add_sat(v[0], v[1]);
    const q16_t va = dot2_q16(v[1], vr[0], v12, vr[1]);
    const q16_t vb = fix_mul(v[0], vr[0], 16U);
    const q16_t acc_a = fix_add_sat(fix_add_sat(vrd[0], vrd[0]), vrd[1]); /* 2ϱ̇1 + ϱ̇2 */
    y[0][0] = vrd[0];
    y[0][1] = fix_add_sat(vrd[0], vrd[1]);
    y[0][2] = fix_mul(l1, sc_comb(c2, acc_a, fix_neg_sat(s2), va), 24U);
    y[0][3] = fix_neg_sat(fix_mul(l1, sc_comb(s2, acc_a, c2, va), 24U));
    y[0][4] = fix_mul(vrd[1], inv_kr2, 30U);
    y[0][5] = vr[0];
    y[0][6] = 0;
    y[1][0] = 0;
    y[1][1] = y[0][1];
    y[1][2] = fix_mul(l1, sc_comb(c2, vrd[0], s2, vb), 24U);
    y[1][3] = fix_mul(l1, sc_comb(fix_neg_sat(s2), vrd[0], c2, vb), 24U);
    y[1][4] = fix_add_sat(fix_mul(vrd[0], inv_kr2, 30U), vrd[1]);
    y[1][5] = 0;
    y[1][6] = vr[1];
}

void mode5_regressor_mul(const q16_t y[2][MODE5_NPI], const q24_t pi[MODE5_NPI], q16_t tau[2])
{
    for (unsigned i = 0; i < 2U; ++i) {
        int64_t s = 0;
        for (unsigned j = 0; j < MODE5_NPI; ++j) {
            s += fix_rshift_round64((int64_t)y[i][j] * pi[j], 24U); /* each |·| < 2^38 */
        }
        tau[i] = fix_sat32(s);
    }
}

/* x (Q24 or Q16, as b) = J⁻¹ b; sets MODE_ST_SINGULAR in *status if J⁻¹ was damped */
static void jsolve(const kin_pose_t *pose, q24_t det_min, const int32_t b[2], int32_t x[2],
                   uint32_t *status)
{
    const q24_t(*j)[2] = (const q24_t(*)[2])pose->j;
    if (dyn_jsolve(j, det_min, b, x) & DYN_NEAR_SINGULAR) {
        *status |= MODE_ST_SINGULAR;
    }
}

/* S24: dπ̂/dt = Γ Yᵀ (ϱ − q̇), with ϱ (vr24, Q24) optionally delayed like q̇ (adapt_match);
 * returns MODE_ST_INT_SAT if an integrator clamped. */
static uint32_t pb_adapt(const mode5_pb_config_t *cfg, mode5_pb_state_t *st, const mode_in_t *in,
                         const q16_t y[2][MODE5_NPI], const q24_t vr24[2])
{
    uint32_t status = 0U;
    const mode5_pb_tm_t *t5 = &st->t5;
    q16_t ref[2] = {t5->vrho[0], t5->vrho[1]};
    if (cfg->adapt_match) {
        for (unsigned i = 0; i < 2U; ++i) {
            /* ½(ϱ(k) + ϱ(k−1)): the backward difference's half-tick delay, Q24 */
            const int64_t sum = (int64_t)vr24[i] + st->vrho_prev[i];
            const q24_t half = fix_sat32(fix_rshift_round64(sum, 1U));
            st->vrho_prev[i] = vr24[i];
            const q24_t f = lpf2_step(&cfg->adapt_lp, &st->elp[i], half);
            ref[i] = fix_shift_sat(f, -8); /* Q24 → Q16 */
            st->vrho_f[i] = ref[i];
        }
    }
    const q16_t e[2] = {fix_sub_sat(ref[0], in->qd[0]), fix_sub_sat(ref[1], in->qd[1])};
    for (unsigned j = 0; j < MODE5_NPI; ++j) {
        const q16_t yte = dot2_q16(y[0][j], e[0], y[1][j], e[1]);
        const q16_t rate = fix_mul(cfg->gamma[j], yte, 16U);
        if (mode_integ(&st->pihat[j], rate, 16U, cfg->arm.dt_q32, MODE_ACC_LIM)) {
            status |= MODE_ST_INT_SAT;
        }
    }
    return status;
}

/* S26: observer update, κ̇ = ṙ_ν + λ2 B_p⁻¹ (ρ − p̃) − k_Pp k_O p̃; returns MODE_ST_INT_SAT if an
 * integrator clamped. */
static uint32_t pb_observer(const mode5_pb_config_t *cfg, mode5_pb_state_t *st,
                            const kin_pose_t *pose)
{
    uint32_t status = 0U;
    mode5_pb_tm_t *t5 = &st->t5;
    const q24_t(*jm)[2] = (const q24_t(*)[2])pose->j;
    q24_t b[2][2];
    q24_t binv[2][2];
    q24_t bpi[2][2];
    dyn_mass(&cfg->arm.dyn, pose->s2, pose->c2, b);
    (void)dyn_minv((const q24_t(*)[2])b, binv);
    dyn_bp_inv(jm, (const q24_t(*)[2])binv, bpi);
    int32_t l2f[2];
    for (unsigned i = 0; i < 2U; ++i) {
        l2f[i] = fix_mul(cfg->lambda2, fix_sub_sat(t5->rho[i], t5->ptil[i]), 24U); /* [N] */
    }
    int32_t bl[2];
    mode_kx((const int32_t(*)[2])bpi, 24U, l2f, 16U, 16U, bl); /* [m/s²] */
    const q16_t kk = fix_mul(cfg->kpp, cfg->ko, 16U);          /* k_Pp k_O [1/s²] */
    for (unsigned i = 0; i < 2U; ++i) {
        const int64_t kd = (int64_t)t5->rd[i] + bl[i] - fix_mul(kk, t5->ptil[i], 24U);
        t5->kappa_d[i] = fix_sat32(kd);
        bool sat = mode_integ(&st->phat[i], t5->phat_d[i], 24U, cfg->arm.dt_q32, MODE_ACC_LIM);
        sat = mode_integ(&st->kappa[i], t5->kappa_d[i], 16U, cfg->arm.dt_q32, MODE_ACC_LIM) || sat;
        if (sat) {
            status |= MODE_ST_INT_SAT;
        }
    }
    return status;
}

uint32_t mode5_pb_step(const mode5_pb_config_t *cfg, mode5_pb_state_t *st, const mode_in_t *in,
                       q16_t tau[2])
{
    mode_sense_t s;
    mode_tm_t *tm = &st->tm;
    mode5_pb_tm_t *t5 = &st->t5;
    const bool s26 = (cfg->variant == MODE5_S26);
    /* S26: no velocity measurement, so ṗ_e is never formed from in->qd */
    uint32_t status = mode_sense(&cfg->arm, in, !s26, &s, tm);
    const kin_pose_t *pose = &s.pose;
    const q24_t(*jm)[2] = (const q24_t(*)[2])pose->j;
    const q24_t det_min = cfg->arm.dyn.det_min;
    mode_force_error(in, cfg->along_n, tm->df);
    const int64_t lim = (int64_t)cfg->int_max * ((int64_t)1 << 32); /* Q16 → Q48 */

    for (unsigned i = 0; i < 2U; ++i) {
        if (mode_integ(&st->fint[i], tm->df[i], 16U, cfg->arm.dt_q32, lim)) {
            status |= MODE_ST_INT_SAT;
        }
        /* k_Ip ∫Δf [m/s]: Q24 × Q20 → Q24 */
        const q24_t fi = fix_mul(cfg->kip, mode_acc_to(st->fint[i], 20U), 20U);
        tm->fi[i] = fix_shift_sat(fi, -8); /* telemetry [m/s] as Q16 */
        tm->dp[i] = fix_sub_sat(in->pd[i], s.pe[i]);
        t5->rho[i] = fix_add_sat(tm->dp[i], fix_div(fi, cfg->kpp, 16U)); /* (5.39) */
    }

    /* task-space references: r (or r_ν), ṙ (or ṙ_ν), σ, and the velocity used in C and J̇ */
    q24_t vel[2]; /* ṗ_e (S23/S24) or ν (S26) [m/s] */
    if (s26) {
        for (unsigned i = 0; i < 2U; ++i) {
            const q24_t ph = mode_acc_to(st->phat[i], 24U);
            const q24_t ka = mode_acc_to(st->kappa[i], 24U);
            t5->ptil[i] = fix_sub_sat(ph, s.pe[i]);
            t5->nu[i] = fix_sub_sat(ka, fix_mul(cfg->ko, t5->ptil[i], 16U));
            t5->phat_d[i] = fix_sub_sat(t5->nu[i], fix_mul(cfg->kpp, t5->ptil[i], 16U));
            const q24_t rp = fix_sub_sat(t5->rho[i], t5->ptil[i]);
            t5->r[i] = fix_add_sat(in->pd_d[i], fix_mul(cfg->kpp, rp, 16U)); /* (5.107) */
            const int64_t rd = (int64_t)in->pd_dd[i] +
                               fix_mul(cfg->kpp, fix_sub_sat(in->pd_d[i], t5->phat_d[i]), 24U) +
                               fix_mul(cfg->kip, tm->df[i], 24U); /* (5.110) corrected */
            t5->rd[i] = fix_sat32(rd);
            t5->sigma[i] = fix_sub_sat(t5->r[i], t5->nu[i]);
            vel[i] = t5->nu[i];
        }
    } else {
        for (unsigned i = 0; i < 2U; ++i) {
            t5->r[i] = fix_add_sat(in->pd_d[i], fix_mul(cfg->kpp, t5->rho[i], 16U)); /* (5.57) */
            const int64_t rd = (int64_t)in->pd_dd[i] +
                               fix_mul(cfg->kpp, fix_sub_sat(in->pd_d[i], s.ve[i]), 24U) +
                               fix_mul(cfg->kip, tm->df[i], 24U);
            t5->rd[i] = fix_sat32(rd);
            t5->sigma[i] = fix_sub_sat(t5->r[i], s.ve[i]);
            vel[i] = s.ve[i];
        }
    }

    /* joint space: ϱ = J⁻¹ r, v = q̇ (S23/S24) or q_ν = J⁻¹ ν (S26), ϱ̇ = J⁻¹(ṙ − J̇(q, v) ϱ) */
    int32_t x24[2];
    jsolve(pose, det_min, t5->r, x24, &status);
    const q24_t vr24[2] = {x24[0], x24[1]}; /* ϱ in Q24 (S24 adapt_match) */
    t5->vrho[0] = fix_shift_sat(x24[0], -8);
    t5->vrho[1] = fix_shift_sat(x24[1], -8);
    q16_t v[2];
    if (s26) {
        jsolve(pose, det_min, vel, x24, &status);
        t5->qnu[0] = fix_shift_sat(x24[0], -8);
        t5->qnu[1] = fix_shift_sat(x24[1], -8);
        v[0] = t5->qnu[0];
        v[1] = t5->qnu[1];
    } else {
        t5->qnu[0] = 0;
        t5->qnu[1] = 0;
        v[0] = in->qd[0];
        v[1] = in->qd[1];
    }
    q16_t jdr[2];
    dyn_jdot_mul(jm, v, t5->vrho, jdr);
    const int32_t acc[2] = {fix_sub_sat(t5->rd[0], jdr[0]), fix_sub_sat(t5->rd[1], jdr[1])};
    jsolve(pose, det_min, acc, t5->vrho_d, &status);

    /* model term Y π (π̂ for S24) */
    q16_t y[2][MODE5_NPI];
    mode5_regressor(cfg->arm.dyn.l1, pose->s2, pose->c2, cfg->inv_kr2, v, t5->vrho, t5->vrho_d, y);
    if (cfg->variant == MODE5_S24) {
        for (unsigned j = 0; j < MODE5_NPI; ++j) {
            t5->pi[j] = mode_acc_to(st->pihat[j], 24U);
        }
    } else {
        mode5_pb_pi_from_dyn(&cfg->arm.dyn, t5->pi);
    }
    mode5_regressor_mul((const q16_t(*)[MODE5_NPI])y, t5->pi, t5->t_model);

    /* task force: f + λ1 σ + λ2 ρ [N] */
    for (unsigned i = 0; i < 2U; ++i) {
        const int64_t w = (int64_t)in->f[i] + fix_mul(cfg->lambda1, t5->sigma[i], 24U) +
                          fix_mul(cfg->lambda2, t5->rho[i], 24U);
        tm->ucmd[i] = fix_sat32(w);
    }
    q16_t tj[2];
    dyn_jt(jm, tm->ucmd, tj);
    for (unsigned i = 0; i < 2U; ++i) {
        tau[i] = fix_add_sat(t5->t_model[i], tj[i]);
        tm->tau[i] = tau[i];
    }

    if (cfg->variant == MODE5_S24) {
        status |= pb_adapt(cfg, st, in, (const q16_t(*)[MODE5_NPI])y, vr24);
    }
    if (s26) {
        status |= pb_observer(cfg, st, pose);
    }
    tm->status = status;
    return status;
}
