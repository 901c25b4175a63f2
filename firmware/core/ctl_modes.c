/* ctl_modes.c — the book's modes inside ctl_step: the start at the contact, the trajectory and
 * the dispatch of each mode's law (ctl_modes.h; the configuration: ctl_modes_config.c). */
#include "ctl_modes.h"

#include <string.h>

/* the contour's inward offset at most the straight press's range (bk_press ≤ 0.05 m, Q7.24) */
#define CTL_MODES_CT_DEPTH_MAX ((q24_t)838861)

void ctl_modes_start(const ctl_modes_config_t *mc, ctl_modes_state_t *ms, uint8_t mode,
                     const q24_t pe[2], q30_t cn, q30_t sn, q16_t fn)
{
    memset(ms, 0, sizeof *ms);
    ms->mode = mode;
    ms->p0[0] = pe[0];
    ms->p0[1] = pe[1];
    ms->n0[0] = cn;
    ms->n0[1] = sn;
    ms->t0[0] = sn;
    ms->t0[1] = fix_neg_sat(cn);
    const q24_t zero[2] = {0, 0};
    q24_t e0[2] = {0, 0};
    /* position-based laws: p_d starts fn/k ahead along n0 (k = K_P for S8, K_p for S10/S11), so
     * that the law's force at the first tick equals the contact force (p_d = p_e would command
     * 0 N and the wall would push the probe off); one 64-bit division per contact */
    int32_t kstat = 0; /* [N/m] Q19.12 */
    if (mode == CTL_MODES_COMPLIANCE) {
        kstat = mc->s8.kp[0][0];
    } else if (mode == CTL_MODES_IMPEDANCE && mc->imp.variant != (int32_t)MODE_IMP_S1) {
        kstat = mc->imp.kp[0][0];
    }
    if (mc->contour) {
        /* the depth of the contact force and of fn_set, both at 1/k + 1/K (mode_contour.h) */
        ms->d = mode_contour_depth(&mc->ct, fn, kstat, CTL_MODES_CT_DEPTH_MAX);
        ms->dmax = mode_contour_depth(&mc->ct, mc->fn_set, kstat, CTL_MODES_CT_DEPTH_MAX);
        mode_contour_reset(&mc->ct, &ms->ct, pe, fn, cn, sn);
    } else if (kstat > 0 && fn > 0) {
        const int64_t d0 = (((int64_t)fn << 20) + kstat / 2) / kstat; /* Q16·2^20 / Q12 → Q24 */
        ms->d = (d0 > (int64_t)mc->press) ? mc->press : (q24_t)d0;
    }
    switch (mode) {
    case CTL_MODES_COMPLIANCE: mode_compliance_init(&mc->s8, &ms->law.s8); break;
    case CTL_MODES_IMPEDANCE:
        mode_impedance_init(&mc->imp, &ms->law.imp);
        /* S11: Δp_dc(0) = p_d − p_c = d n0, i.e. p_c = p_e and K_p Δp_dc = the contact force */
        e0[0] = fix_mul(ms->d, cn, 30U);
        e0[1] = fix_mul(ms->d, sn, 30U);
        mode_impedance_reset(&mc->imp, &ms->law.imp, e0, zero);
        break;
    case CTL_MODES_FORCEREG:
        mode_forcereg_init(&mc->freg, &ms->law.freg);
        mode_forcereg_reset(&mc->freg, &ms->law.freg, pe);
        break;
    case CTL_MODES_PARALLEL: mode_parallel_init(&mc->par, &ms->law.par); break;
    case CTL_MODES_TRACKING: mode_stiffadapt_init(&mc->s20, &ms->law.s20); break;
    default: break; /* Ch.5: mode5_pb_reset needs the first tick's inputs (ctl_modes_step) */
    }
}

/* a·u for a length/speed a (Q24) along a unit vector component u (Q30) → Q24. */
static q24_t along(q24_t a, q30_t u)
{
    return fix_mul(a, u, 30U);
}

/* The trajectory's terms of one tick: p_d of this tick is taken from the state before it
 * advances (d, s, sd), so the first tracking tick has p_d = p_e (bumpless). */
typedef struct {
    bool position_law; /* S8, S1/S10/S11: the press along n0 */
    bool no_slide;     /* S14/S15 hold p_c0 (book Ch.4 §1) */
    bool contour;      /* the contour reference (mode_ref = 1), not for S14/S15 */
    q24_t d, s, sd;    /* depth along n0, slide s, ṡ [m], [m/s] before this tick's advance */
    q24_t dd;          /* ḋ [m/s] */
    q16_t sdd;         /* s̈ [m/s²] */
    q24_t ds;          /* contour: the advance asked this tick */
} cm_traj_t;

/* The press: along n0 to bk_press at app_speed (position laws), or, on the contour, from the
 * contact force's depth to fn_set's, either way. */
static void cm_press_step(const ctl_modes_config_t *mc, ctl_modes_state_t *ms,
                          const ctl_modes_in_t *in, cm_traj_t *tr, bool *done)
{
    if (tr->contour && ms->d != ms->dmax) {
        /* from the contact force's depth to fn_set's, at app_speed, either way */
        const bool up = ms->d < ms->dmax;
        const q24_t n =
            up ? fix_add_sat(ms->d, mc->press_step) : fix_sub_sat(ms->d, mc->press_step);
        ms->d = (up ? n > ms->dmax : n < ms->dmax) ? ms->dmax : n;
        tr->dd = up ? mc->press_speed : fix_neg_sat(mc->press_speed);
    } else if (!tr->contour && tr->position_law && ms->d < mc->press) {
        const q24_t n = fix_add_sat(ms->d, mc->press_step);
        ms->d = (n > mc->press) ? mc->press : n;
        tr->dd = mc->press_speed;
    }
    if (tr->no_slide && in->ticks >= mc->press_ticks) {
        *done = true;
    }
}

/* The slide: trapezoidal speed, accelerate to vt_set, decelerate at vt_acc so as to stop at
 * trk_len (odd legs: back at s = 0), then the next leg or, after the last one, hold the end
 * point for bk_press_s (the tracking phase ends after it). */
static void cm_slide_step(const ctl_modes_config_t *mc, ctl_modes_state_t *ms,
                          const ctl_modes_in_t *in, cm_traj_t *tr, bool *done)
{
    if (mc->contour) { /* = contour: no_slide is false here */
        ms->d = ms->dmax;
    } else if (tr->position_law) {
        ms->d = mc->press;
    }
    const bool back = (ms->leg & 1U) != 0U;
    const q24_t u = (in->vt_set < 0) ? fix_neg_sat(tr->s) : tr->s; /* along the slide direction */
    const q24_t sabs = back ? fix_sub_sat(in->trk_len, u) : u;
    const q24_t sdabs = fix_abs_sat(ms->sd);
    q24_t target = back ? fix_neg_sat(in->vt_set) : in->vt_set;
    if (in->trk_len > 0) {
        const q24_t rem = fix_sub_sat(in->trk_len, sabs);
        if (rem <= 0 && ms->leg + 1U < mc->legs) {
            ms->leg++; /* at rest at this end: the next leg starts with the next tick */
            target = 0;
            ms->sd = 0;
        } else if (rem <= 0) {
            target = 0;
            ms->sd = 0;
            if (ms->end_ticks < UINT32_MAX) {
                ms->end_ticks++;
            }
            if (ms->end_ticks >= mc->press_ticks) {
                *done = true;
            }
        } else if (((int64_t)rem * mc->acc_t * 2) * 256 <= (int64_t)sdabs * sdabs) {
            target = 0; /* 2 a rem ≤ ṡ² (Q40·2^8 vs Q48): brake */
        }
    }
    if (ms->sd < target) {
        const q24_t n = fix_add_sat(ms->sd, in->vt_step);
        ms->sd = (n > target) ? target : n;
        tr->sdd = mc->acc_t;
    } else if (ms->sd > target) {
        const q24_t n = fix_sub_sat(ms->sd, in->vt_step);
        ms->sd = (n < target) ? target : n;
        tr->sdd = fix_neg_sat(mc->acc_t);
    }
    if (tr->contour) {
        const q24_t s_old = mode_acc_to(ms->sref, 24U);
        (void)mode_integ(&ms->sref, ms->sd, 24U, in->dt_q32, MODE_ACC_LIM);
        tr->ds = fix_sub_sat(mode_acc_to(ms->sref, 24U), s_old);
    } else {
        (void)mode_integ(&ms->s, ms->sd, 24U, in->dt_q32, MODE_ACC_LIM);
    }
}

/* The contour reference: p_d on the surface under the probe (mode_contour.h), the stall that
 * ends the tracking phase, and the slide's telemetry s (*s_tm) and speed (*sd_ct: 0 while c is
 * held). */
static void cm_contour_step(const ctl_modes_config_t *mc, ctl_modes_state_t *ms,
                            const ctl_modes_in_t *in, cm_traj_t *tr, q24_t pd_ct[2], q24_t *s_tm,
                            q24_t *sd_ct, bool *done)
{
    const mode_contour_in_t ci = {.pe = {in->pe[0], in->pe[1]},
                                  .fn = in->fn,
                                  .cn = in->cn,
                                  .sn = in->sn,
                                  .contact = in->contact,
                                  .ds = tr->ds,
                                  .depth = tr->d};
    (void)mode_contour_step(&mc->ct, &ms->ct, &ci, pd_ct);
    ms->s = ms->ct.path;
    /* a stall: over each window of ct_stall_s of sliding, the reference went less than a
     * tenth of what the slide asked (the lead cut it: the law does not move the probe) */
    if (tr->ds != 0 && mc->stall_ticks > 0U) {
        if (ms->stall == 0U) {
            ms->win_path = ms->ct.path;
            ms->win_sref = ms->sref;
        }
        if (++ms->stall >= mc->stall_ticks) {
            const int64_t went = ms->ct.path - ms->win_path;
            const int64_t asked = ms->sref - ms->win_sref;
            const int64_t w = (went < 0) ? -went : went;
            const int64_t a = (asked < 0) ? -asked : asked;
            if (w * 10 < a) { /* |went|, |asked| < 2^62 / 10: Q48 lengths below 400 m */
                ms->stalled = true;
                *done = true;
            }
            ms->stall = 0U;
        }
    }
    *s_tm = mode_acc_to(ms->s, 24U);
    if ((ms->ct.st & MODE_CT_LOST) != 0U) {
        *sd_ct = 0; /* c is held */
        tr->sdd = 0;
    }
}

/* The law's inputs: the measurements, p_d, ṗ_d, p̈_d (straight: p0 + d n0 + s t0; contour:
 * the reference with the current n, t) and f_d = f̄ n. */
static void cm_law_inputs(const ctl_modes_state_t *ms, const ctl_modes_in_t *in,
                          const cm_traj_t *tr, const q24_t pd_ct[2], q24_t sd_ct, mode_in_t *mi)
{
    const q30_t n_now[2] = {in->cn, in->sn};
    const q30_t t_now[2] = {in->sn, fix_neg_sat(in->cn)};
    for (unsigned i = 0; i < 2U; i++) {
        mi->q[i] = in->q[i];
        mi->qd[i] = fix_shift_sat(in->qd[i], -8); /* Q24 → Q16 */
        mi->f[i] = in->f[i];
        if (tr->contour) {
            mi->pd[i] = pd_ct[i];
            mi->pd_d[i] = fix_add_sat(along(tr->dd, n_now[i]), along(sd_ct, t_now[i]));
            mi->pd_dd[i] = fix_mul(tr->sdd, t_now[i], 30U);
        } else {
            mi->pd[i] = fix_add_sat(fix_add_sat(ms->p0[i], along(tr->d, ms->n0[i])),
                                    along(tr->s, ms->t0[i]));
            mi->pd_d[i] = fix_add_sat(along(tr->dd, ms->n0[i]), along(tr->sd, ms->t0[i]));
            mi->pd_dd[i] = fix_mul(tr->sdd, ms->t0[i], 30U);
        }
    }
    mi->n[0] = in->cn;
    mi->n[1] = in->sn;
    mi->fd[0] = fix_mul(in->fbar, in->cn, 30U);
    mi->fd[1] = fix_mul(in->fbar, in->sn, 30U);
    mi->fd_d[0] = fix_mul(in->fbar_d, in->cn, 30U);
    mi->fd_d[1] = fix_mul(in->fbar_d, in->sn, 30U);
}

/* What a law's step leaves for the telemetry (NULL: none). */
typedef struct {
    const mode_tm_t *ltm;
    const q24_t *vhat; /* S25 θ, S26 ν */
    const q24_t *pi;   /* S23/S24/S26 π (S24 π̂) */
} cm_law_tm_t;

/* One step of the mode's law: τ, its status (MODE_ST_*) and its telemetry. */
static uint32_t cm_law_step(const ctl_modes_config_t *mc, ctl_modes_state_t *ms, uint32_t ticks,
                            const mode_in_t *mi, q16_t tau[2], cm_law_tm_t *lt)
{
    uint32_t st = MODE_ST_OK;
    switch (ms->mode) {
    case CTL_MODES_COMPLIANCE:
        st = mode_compliance_step(&mc->s8, &ms->law.s8, mi, tau);
        lt->ltm = &ms->law.s8.tm;
        break;
    case CTL_MODES_IMPEDANCE:
        st = mode_impedance_step(&mc->imp, &ms->law.imp, mi, tau);
        lt->ltm = &ms->law.imp.tm;
        break;
    case CTL_MODES_FORCEREG:
        st = mode_forcereg_step(&mc->freg, &ms->law.freg, mi, tau);
        lt->ltm = &ms->law.freg.par.tm;
        break;
    case CTL_MODES_PARALLEL:
        st = mode_parallel_step(&mc->par, &ms->law.par, mi, tau);
        lt->ltm = &ms->law.par.tm;
        break;
    case CTL_MODES_TRACKING:
        st = mode_stiffadapt_step(&mc->s20, &ms->law.s20, mi, tau);
        lt->ltm = &ms->law.s20.tm;
        break;
    case CTL_MODES_PASSIVITY:
    case CTL_MODES_ADAPTIVE:
    case CTL_MODES_OUTPUT_FB: {
        const mode5_pb_config_t *pc = &mc->pb[ms->mode - CTL_MODES_PASSIVITY];
        if (ticks == 0U) {
            mode5_pb_reset(pc, &ms->law.pb, mi); /* S26: the observer starts at p_e(0) */
        }
        st = mode5_pb_step(pc, &ms->law.pb, mi, tau);
        lt->ltm = &ms->law.pb.tm;
        if (ms->mode == CTL_MODES_OUTPUT_FB) {
            lt->vhat = ms->law.pb.t5.nu;
        }
        lt->pi = ms->law.pb.t5.pi;
        break;
    }
    case CTL_MODES_REGULATOR:
    case CTL_MODES_OUTPUT_FB_LIN: {
        const mode5_reg_config_t *rc = &mc->reg[ms->mode - CTL_MODES_REGULATOR];
        if (ticks == 0U) {
            mode5_reg_reset(rc, &ms->law.reg, mi); /* S25: θ(0) = 0, χ(0) from Δf(0) */
        }
        st = mode5_reg_step(rc, &ms->law.reg, mi, tau);
        lt->ltm = &ms->law.reg.tm;
        if (ms->mode == CTL_MODES_OUTPUT_FB_LIN) {
            lt->vhat = ms->law.reg.t5.theta;
        }
        break;
    }
    default:
        tau[0] = 0;
        tau[1] = 0;
        break;
    }
    return st;
}

uint32_t ctl_modes_step(const ctl_modes_config_t *mc, ctl_modes_state_t *ms,
                        const ctl_modes_in_t *in, q16_t tau[2], ctl_modes_tm_t *tm, bool *done)
{
    cm_traj_t tr;
    memset(&tr, 0, sizeof tr);
    tr.position_law = ms->mode == CTL_MODES_COMPLIANCE || ms->mode == CTL_MODES_IMPEDANCE;
    tr.no_slide = ms->mode == CTL_MODES_FORCEREG;
    tr.contour = mc->contour && !tr.no_slide; /* S14/S15 hold p_c0 (book Ch.4 §1) */
    *done = false;
    tr.d = ms->d;
    tr.s = mode_acc_to(ms->s, 24U);
    tr.sd = ms->sd;
    /* trajectory: press along n0, then a trapezoidal slide along t0 */
    if (in->ticks < mc->press_ticks || tr.no_slide) {
        cm_press_step(mc, ms, in, &tr, done);
    } else {
        cm_slide_step(mc, ms, in, &tr, done);
    }
    q24_t pd_ct[2] = {0, 0};
    q24_t s_tm = tr.s;
    q24_t sd_ct = tr.sd;
    if (tr.contour) {
        cm_contour_step(mc, ms, in, &tr, pd_ct, &s_tm, &sd_ct, done);
    }
    mode_in_t mi;
    memset(&mi, 0, sizeof mi);
    cm_law_inputs(ms, in, &tr, pd_ct, sd_ct, &mi);
    cm_law_tm_t lt = {NULL, NULL, NULL};
    const uint32_t st = cm_law_step(mc, ms, in->ticks, &mi, tau, &lt);
    for (unsigned i = 0; i < 2U; i++) {
        tm->pd[i] = mi.pd[i];
        tm->pd_d[i] = mi.pd_d[i];
        tm->fd[i] = mi.fd[i];
        tm->vhat[i] = (lt.vhat != NULL) ? lt.vhat[i] : 0;
    }
    for (unsigned j = 0; j < MODE5_NPI; j++) {
        tm->pi[j] = (lt.pi != NULL) ? lt.pi[j] : 0;
    }
    tm->s = s_tm;
    tm->mstat = st;
    if (lt.ltm != NULL) {
        tm->law = *lt.ltm;
    } else {
        memset(&tm->law, 0, sizeof tm->law);
    }
    return st;
}
