/* mode_common.c — helpers shared by the book's interaction-control modes (see mode_common.h). */
#include "mode_common.h"

uint32_t mode_dt_q32_from_us(uint32_t period_us)
{
    const uint64_t num = ((uint64_t)period_us << 32) + 500000U;
    const uint64_t q = num / 1000000U;
    return (q > UINT32_MAX) ? UINT32_MAX : (uint32_t)q;
}

int mode_arm_check(const mode_arm_t *arm)
{
    if (arm->kin.l1 <= 0 || arm->kin.l2 <= 0) {
        return -1;
    }
    if (arm->dyn.l1 != arm->kin.l1) {
        return -2;
    }
    if (arm->dt_q32 == 0U) {
        return -3;
    }
    const int d = dyn_config_check(&arm->dyn);
    return (d != 0) ? (-10 + d) : 0;
}

uint32_t mode_sense(const mode_arm_t *arm, const mode_in_t *in, bool use_qd, mode_sense_t *s,
                    mode_tm_t *tm)
{
    kin_fk(&arm->kin, in->q[0], in->q[1], &s->pose);
    s->pe[0] = s->pose.x;
    s->pe[1] = s->pose.y;
    if (use_qd) {
        const kin_pose_t *pose = &s->pose; /* const view: J as const q24_t[2][2] */
        dyn_jv(pose->j, in->qd, s->ve);
    } else {
        s->ve[0] = 0; /* the output-feedback laws: in->qd is never read */
        s->ve[1] = 0;
    }
    if (tm != NULL) {
        for (unsigned i = 0; i < 2U; ++i) {
            tm->pe[i] = s->pe[i];
            tm->ve[i] = s->ve[i];
        }
    }
    return (s->pose.status == KIN_NEAR_SINGULAR) ? MODE_ST_SINGULAR : MODE_ST_OK;
}

void mode_force_error(const mode_in_t *in, bool along_n, q16_t df[2])
{
    df[0] = fix_sub_sat(in->fd[0], in->f[0]);
    df[1] = fix_sub_sat(in->fd[1], in->f[1]);
    if (along_n) {
        const int64_t s64 = (int64_t)in->n[0] * df[0] + (int64_t)in->n[1] * df[1];
        const q16_t s = fix_sat32(fix_rshift_round64(s64, 30U)); /* nᵀΔf */
        df[0] = fix_mul(in->n[0], s, 30U);
        df[1] = fix_mul(in->n[1], s, 30U);
    }
}

bool mode_integ(int64_t *acc, int32_t rate, unsigned rate_q, uint32_t dt_q32, int64_t lim)
{
    const unsigned sh = (rate_q > 16U) ? rate_q - 16U : 0U;
    const int64_t inc = fix_rshift_round64((int64_t)rate * (int64_t)dt_q32, sh);
    /* |acc| ≤ lim ≤ 2^62 and |inc| < 2^63 >> sh; compare before adding to stay in range */
    int64_t v;
    bool clamped = false;
    if (inc > 0 && *acc > lim - inc) {
        v = lim;
        clamped = true;
    } else if (inc < 0 && *acc < -lim - inc) {
        v = -lim;
        clamped = true;
    } else {
        v = *acc + inc;
    }
    *acc = v;
    return clamped;
}

int32_t mode_acc_to(int64_t acc, unsigned q)
{
    const unsigned sh = (q < 48U) ? 48U - q : 0U;
    return fix_sat32(fix_rshift_round64(acc, sh));
}

/* saturating int64 a·b + c·d */
static int64_t dot2_64(int32_t a, int32_t b, int32_t c, int32_t d)
{
    const int64_t p0 = (int64_t)a * b;
    const int64_t p1 = (int64_t)c * d;
    if (p0 > 0 && p1 > INT64_MAX - p0) {
        return INT64_MAX;
    }
    if (p0 < 0 && p1 < INT64_MIN + 1 - p0) {
        return INT64_MIN + 1;
    }
    return p0 + p1;
}

void mode_kx(const int32_t k[2][2], unsigned kq, const int32_t x[2], unsigned xq, unsigned outq,
             int32_t out[2])
{
    const unsigned sh = (kq + xq > outq) ? kq + xq - outq : 0U;
    out[0] = fix_sat32(fix_rshift_round64(dot2_64(k[0][0], x[0], k[0][1], x[1]), sh));
    out[1] = fix_sat32(fix_rshift_round64(dot2_64(k[1][0], x[0], k[1][1], x[1]), sh));
}

void mode_kx_diag(const int32_t k[2], unsigned kq, const int32_t x[2], unsigned xq, unsigned outq,
                  int32_t out[2])
{
    const unsigned sh = (kq + xq > outq) ? kq + xq - outq : 0U;
    out[0] = fix_mul(k[0], x[0], sh);
    out[1] = fix_mul(k[1], x[1], sh);
}

void mode_inner_accel(const q16_t kpp[2], const q16_t kdp[2], const q24_t pr[2], const q24_t prd[2],
                      const q16_t prdd[2], const mode_sense_t *s, q24_t dp[2], q16_t ap[2])
{
    for (unsigned i = 0; i < 2U; ++i) {
        dp[i] = fix_sub_sat(pr[i], s->pe[i]);
        const q24_t dv = fix_sub_sat(prd[i], s->ve[i]);
        const int64_t acc =
            (int64_t)fix_mul(kpp[i], dp[i], 24U) + fix_mul(kdp[i], dv, 24U) + prdd[i];
        ap[i] = fix_sat32(acc);
    }
}

uint32_t mode_idyn(const mode_arm_t *arm, const mode_sense_t *s, const mode_in_t *in,
                   const q16_t a[2], bool with_f, mode_tm_t *tm, q16_t tau[2])
{
    const uint32_t st = dyn_invdyn(&arm->dyn, s->pose.s2, s->pose.c2, s->pose.j, in->qd, a,
                                   with_f ? in->f : (const q16_t *)0, &tm->id, tau);
    tm->tau[0] = tau[0];
    tm->tau[1] = tau[1];
    return ((st & DYN_NEAR_SINGULAR) ? MODE_ST_SINGULAR : MODE_ST_OK) |
           ((st & DYN_SATURATED) ? MODE_ST_ACC_SAT : MODE_ST_OK);
}
