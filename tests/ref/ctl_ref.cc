// ctl_ref.cc — double-precision reference of the controller (see ctl_ref.h).
// Written from the laws in docs/controller.md, not translated from the fixed-point code: every
// quantity is a double in SI units; only the encoder count bookkeeping is integer (it is exact
// in both).
#include "ctl_ref.h"

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "gsched_table.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

double wrap_pi(double a)
{
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a < 0) a += 2.0 * kPi;
    return a - kPi;
}

double clampd(double x, double lim) { return x > lim ? lim : (x < -lim ? -lim : x); }

double ramp_to(double x, double target, double step)
{
    if (x < target) return std::min(x + step, target);
    if (x > target) return std::max(x - step, target);
    return x;
}

struct Pid {
    double i = 0, meas_prev = 0, p = 0, d = 0, u = 0;
    bool init = false, sat = false;
    double dt = 1e-3, umax = 0, emax = 0;
    void reset()
    {
        i = meas_prev = p = d = u = 0;
        init = sat = false;
    }
    double step(double kp, double ki, double kd, double err, double meas)
    {
        const double e = clampd(err, emax);
        p = kp * e;
        d = 0;
        if (init && kd != 0) d = -kd * clampd(meas - meas_prev, emax) / dt;
        meas_prev = meas;
        init = true;
        const double inc = ki * e * dt;
        double inew = i + inc;
        if (inc > 0 && inew > umax - p - d) inew = std::max(i, umax - p - d);
        if (inc < 0 && inew < -umax - p - d) inew = std::min(i, -umax - p - d);
        i = clampd(inew, umax);
        const double uu = p + i + d;
        sat = uu > umax || uu < -umax;
        u = clampd(uu, umax);
        return u;
    }
    void preset(double target, double pp, double dd) { i = clampd(target - pp - dd, umax); }
};

struct Lpf2 {
    double c[5] = {0, 0, 0, 0, 0};
    double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
    double step(double x)
    {
        x = clampd(x, 64.0);
        const double y = c[0] * x + c[1] * x1 + c[2] * x2 - c[3] * y1 - c[4] * y2;
        x2 = x1;
        x1 = x;
        y2 = y1;
        y1 = y;
        return y;
    }
};

double pv(const params_t *p, unsigned id)
{
    const param_meta_t *m = params_meta(id);
    const double v = params_get(p, id);
    switch (m->kind) {
    case PARAM_KIND_Q: return std::ldexp(v, -int(m->frac_bits));
    case PARAM_KIND_ANGLE: return v / 2147483648.0 * kPi;
    default: return v;
    }
}

}  // namespace

extern "C" void ctl_ref_lpf2_design(double fc, double zeta, double fs, double c[5])
{
    const double k = std::tan(kPi * fc / fs);
    const double d = 1 + 2 * zeta * k + k * k;
    c[0] = k * k / d;
    c[1] = 2 * k * k / d;
    c[2] = c[0];
    c[3] = 2 * (k * k - 1) / d;
    c[4] = (1 - 2 * zeta * k + k * k) / d;
}

extern "C" void ctl_ref_fk(double l1, double l2, double q1, double q2, double *x, double *y,
                           double j[2][2])
{
    *x = l1 * std::cos(q1) + l2 * std::cos(q1 + q2);
    *y = l1 * std::sin(q1) + l2 * std::sin(q1 + q2);
    j[0][0] = -*y;
    j[0][1] = -l2 * std::sin(q1 + q2);
    j[1][0] = *x;
    j[1][1] = l2 * std::cos(q1 + q2);
}

extern "C" int ctl_ref_ik(double l1, double l2, double x, double y, int elbow, double *q1,
                          double *q2)
{
    double c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2);
    int st = 0;
    if (c2 > 1) {
        c2 = 1;
        st = 2;
    } else if (c2 < -1) {
        c2 = -1;
        st = 2;
    }
    const double s2 = (elbow < 0 ? -1 : 1) * std::sqrt(1 - c2 * c2);
    *q2 = std::atan2(s2, c2);
    *q1 = std::atan2(y, x) - std::atan2(l2 * s2, l1 + l2 * c2);
    return st;
}

extern "C" void ctl_ref_gsched(double q2, double phi, double *m_ratio, double *sqrt_ratio)
{
    q2 = wrap_pi(q2);
    if (q2 < 0) {
        q2 = -q2;
        phi = -phi;
    }
    phi = std::fmod(phi, 2 * kPi);
    if (phi < 0) phi += 2 * kPi;
    double u = q2 / kPi * GS_N_Q2;
    int i = int(std::floor(u));
    double a = u - i;
    if (i >= GS_N_Q2) {
        i = GS_N_Q2 - 1;
        a = 1.0;
    }
    const double w = phi / (2 * kPi) * GS_N_PHI;
    int j = int(std::floor(w));
    double b = w - j;
    if (j >= GS_N_PHI) {
        j = 0;
        b = 0;
    }
    const int j1 = (j + 1) % GS_N_PHI;
    double out[2];
    for (int k = 0; k < 2; k++) {
        const double v00 = gs_table[i][j][k] / 65536.0, v10 = gs_table[i + 1][j][k] / 65536.0;
        const double v01 = gs_table[i][j1][k] / 65536.0, v11 = gs_table[i + 1][j1][k] / 65536.0;
        out[k] = (1 - a) * (1 - b) * v00 + a * (1 - b) * v10 + (1 - a) * b * v01 + a * b * v11;
    }
    *m_ratio = out[0];
    *sqrt_ratio = out[1];
}

struct ctl_ref {
    // configuration (SI)
    double dt;
    uint32_t cpr, mask, half;
    int dir[2];
    double zero[2];
    Lpf2 lp_cfg;
    double fs_gain;  // N per count incl. sign
    unsigned tare_n;
    double tare_max;
    double l1, l2;
    double f_on, f_off, rate_tick;
    double kp_v, ki_v, kd_v, kp_f, ki_f, kvfb, kvff, kfff;
    bool gs;
    double fc[2], fv[2], eps, fh[2] = {0, 0}, vs = 1;
    // Coulomb + Stribeck hump level at the joint velocity v (fric.h)
    double fric_level(int j, double v) const { return fc[j] + std::max(fh[j], 0.0) * std::exp(-(v / vs) * (v / vs)); }
    int fric_src = 0;  // 0: f̂(measured q̇); 1: f̂(J⁻¹ v̄), in the return f̂(q̇_ref)
    // joint damping about q̇_c = J⁻¹ v̄t t in tracking (jdamp.h): gains, low-pass coefficient, state
    double jd[2] = {0, 0}, jd_a = 0, jd_e[2] = {0, 0};
    double f_max, tau_max[2], qd_max, qmin[2], qmax[2];
    unsigned stale_max, wd_max, drive_off_max;
    // the physical-fault checks (sup.h): saturation, encoder jump, collision, prediction, contact
    int fs_sat = 32768;
    double enc_jump = 1e9, rate_max = 1e9, lost_max = 1e9, ret_f_max = 1e9;  // [rad], [N/tick], [m], [N]
    unsigned rate_shift = 0, rate_settle = 0, horizon = 0;
    double vt_set, vt_step, fn_set, fn_step;
    double app_dir, app_speed, app_max_dist, app_f_contact;
    unsigned app_contact_ticks, trk_lost_ticks, trk_reapproach_max;
    double trk_len, ret_speed, ret_dist;
    uint32_t ret_timeout;
    // return to the start pose
    bool home_enable = false;
    double home_vmax = 1, home_kp[2] = {0, 0}, home_kd[2] = {0, 0}, home_ki[2] = {0, 0};
    double home_imax = 0, home_tol = 0, home_qdtol = 0;
    double home_settle = 0, home_blend = 0;  // [ticks]
    double tau_fs[2];
    // state
    int phase = CTL_PHASE_IDLE, sub = 0;
    bool enc_init[2] = {false, false};
    uint32_t raw_prev[2] = {0, 0};
    int64_t pos[2] = {0, 0};
    Lpf2 lp[2];
    double vraw[2] = {0, 0};
    uint32_t gap[2] = {1, 1};
    int16_t fraw[2] = {0, 0};
    double bias[2] = {0, 0};
    long long tsum[2] = {0, 0};
    unsigned tcount = 0;
    bool taring = false;
    double theta = 0;
    bool contact = false;
    Pid pid_t, pid_f, pid_n;
    double vt_ref = 0, fn_ramp = 0, u_n_last = 0, p0[2] = {0, 0}, path = 0;
    unsigned contact_count = 0, lost_count = 0, reapproaches = 0;
    uint32_t phase_ticks = 0;
    double ilc_dfn = 0;
    bool retrace = false, ret_done = false;
    uint32_t ret_done_ticks = 0;
    double ret_q[2] = {0, 0}, ret_qd[2] = {0, 0};
    bool home_valid = false;
    double home[2] = {0, 0}, rq0[2] = {0, 0}, rdq[2] = {0, 0}, rT = 1, ri[2] = {0, 0};
    double tb0[2] = {0, 0}, tau_last[2] = {0, 0};
    // supervisor
    int fault = 0;
    bool have_tick = false;
    uint32_t last_tick = 0;
    uint32_t stale[3] = {0, 0, 0};
    uint32_t drive_off[2] = {0, 0};
    unsigned drive_cmd_last = 0;
    double q_prev[2] = {0, 0};
    bool have_q[2] = {false, false}, have_f = false;
    double f_prev = 0, rate_acc = 0, lost = 0;
    uint32_t watched = 0;

    void trip(int code)
    {
        if (fault == 0) fault = code;
    }
    void set_phase(int ph)
    {
        phase = ph;
        phase_ticks = 0;
    }
    void enter_idle()
    {
        set_phase(CTL_PHASE_IDLE);
        pid_t.reset();
        pid_f.reset();
        pid_n.reset();
        vt_ref = 0;
        u_n_last = 0;
    }
    void enter_approach(bool re, double x, double y)
    {
        set_phase(CTL_PHASE_APPROACH);
        p0[0] = x;
        p0[1] = y;
        contact_count = 0;
        if (re) {
            sub = 1;
        } else {
            sub = 0;
            tsum[0] = tsum[1] = 0;
            tcount = 0;
            taring = true;
        }
    }
    void enter_return(const double q[2])
    {
        set_phase(CTL_PHASE_RETURN);
        double amax = 0;
        for (int j = 0; j < 2; j++) {
            rq0[j] = q[j];
            rdq[j] = wrap_pi(home[j] - q[j]);
            ri[j] = 0;
            amax = std::max(amax, std::fabs(rdq[j]));
        }
        // quintic: peak speed 1.875 |Δ| / T = home_qd_max on the joint that moves most
        rT = std::max(1.0, std::ceil(1.875 * amax / (home_vmax * dt)));
    }
    void end_retract(const double q[2])
    {
        if (home_enable && home_valid)
            enter_return(q);
        else
            enter_idle();
    }
    void enter_retract(double x, double y)
    {
        set_phase(CTL_PHASE_RETRACT);
        p0[0] = x;
        p0[1] = y;
    }
    void limits(double fmag, const double q[2], const double qd[2])
    {
        if (fmag > f_max) trip(SUP_FAULT_FORCE);
        for (int j = 0; j < 2; j++)
            if (std::fabs(qd[j]) > qd_max) trip(SUP_FAULT_VELOCITY);
        for (int j = 0; j < 2; j++)
            if (q[j] < qmin[j] || q[j] > qmax[j]) trip(SUP_FAULT_WORKSPACE);
    }
};

extern "C" ctl_ref_t *ctl_ref_new(const params_t *p)
{
    ctl_config_t chk;
    if (ctl_config_from_params(p, &chk, nullptr) != 0) return nullptr;
    ctl_ref_t *r = new ctl_ref_t();
    r->dt = p->tick_us * 1e-6;
    r->cpr = uint32_t(p->enc_ppr) * uint32_t(p->enc_quad) * uint32_t(p->gear_ratio);
    r->mask = p->enc_counter_bits == 32 ? 0xFFFFFFFFu : ((1u << p->enc_counter_bits) - 1u);
    r->half = 1u << (p->enc_counter_bits - 1);
    r->dir[0] = p->j1_dir;
    r->dir[1] = p->j2_dir;
    r->l1 = pv(p, PARAM_L1);
    r->l2 = pv(p, PARAM_L2);
    r->zero[0] = pv(p, PARAM_J1_ZERO);
    r->zero[1] = pv(p, PARAM_J2_ZERO);
    if (p->home_at_start) {
        double q1, q2;
        ctl_ref_ik(r->l1, r->l2, pv(p, PARAM_START_X), pv(p, PARAM_START_Y), p->elbow, &q1, &q2);
        r->zero[0] = q1;
        r->zero[1] = q2;
    }
    ctl_ref_lpf2_design(pv(p, PARAM_VEL_LP_FC), pv(p, PARAM_VEL_LP_ZETA), 1.0 / r->dt, r->lp_cfg.c);
    for (auto &l : r->lp) std::memcpy(l.c, r->lp_cfg.c, sizeof l.c);
    r->fs_gain = p->fs_sign * pv(p, PARAM_FS_FULL_SCALE) / 32768.0;
    r->tare_n = unsigned(p->fs_tare_ticks);
    r->tare_max = pv(p, PARAM_FS_TARE_MAX);
    r->f_on = pv(p, PARAM_TF_F_ON);
    r->f_off = pv(p, PARAM_TF_F_OFF);
    r->rate_tick = pv(p, PARAM_TF_RATE_MAX) * r->dt;
    r->kp_v = pv(p, PARAM_KP_V);
    r->ki_v = pv(p, PARAM_KI_V);
    r->kd_v = pv(p, PARAM_KD_V);
    r->kp_f = pv(p, PARAM_KP_F);
    r->ki_f = pv(p, PARAM_KI_F);
    r->kvfb = pv(p, PARAM_KVFB);
    r->kvff = pv(p, PARAM_KVFF);
    r->kfff = pv(p, PARAM_KFFF);
    r->gs = p->gs_enable != 0;
    r->fc[0] = pv(p, PARAM_FC1);
    r->fc[1] = pv(p, PARAM_FC2);
    r->fv[0] = pv(p, PARAM_FV1);
    r->fv[1] = pv(p, PARAM_FV2);
    r->eps = pv(p, PARAM_FRIC_EPS);
    r->fh[0] = pv(p, PARAM_FH1);
    r->fh[1] = pv(p, PARAM_FH2);
    r->vs = pv(p, PARAM_FRIC_VS);
    r->fric_src = int(p->fric_src);
    r->jd[0] = pv(p, PARAM_JD1);
    r->jd[1] = pv(p, PARAM_JD2);
    {
        const double fc = pv(p, PARAM_JD_FC);
        r->jd_a = fc > 0 ? std::exp(-2 * kPi * fc * r->dt) : 0.0;
    }
    r->f_max = pv(p, PARAM_SUP_F_MAX);
    r->tau_max[0] = pv(p, PARAM_SUP_TAU1_MAX);
    r->tau_max[1] = pv(p, PARAM_SUP_TAU2_MAX);
    r->qd_max = pv(p, PARAM_SUP_QD_MAX);
    r->qmin[0] = pv(p, PARAM_Q1_MIN);
    r->qmax[0] = pv(p, PARAM_Q1_MAX);
    r->qmin[1] = pv(p, PARAM_Q2_MIN);
    r->qmax[1] = pv(p, PARAM_Q2_MAX);
    r->stale_max = unsigned(p->sup_stale_ticks);
    r->wd_max = unsigned(p->sup_wd_ticks);
    r->drive_off_max = unsigned(p->sup_drive_off_ticks);
    r->fs_sat = int(p->sup_fs_sat);
    r->enc_jump = double(p->sup_enc_jump) * r->qd_max * r->dt;
    r->rate_max = pv(p, PARAM_SUP_FN_RATE_MAX) * r->dt;
    r->rate_shift = unsigned(p->sup_fn_rate_shift);
    r->rate_settle = unsigned(p->sup_fn_rate_settle);
    r->horizon = unsigned(p->sup_f_horizon);
    r->lost_max = pv(p, PARAM_SUP_LOST_DIST);
    r->ret_f_max = pv(p, PARAM_SUP_RET_F_MAX);
    r->retrace = p->ret_retrace != 0;
    r->vt_set = pv(p, PARAM_VT_SET);
    // the set-point ramps advance by the configuration's per-tick steps (rounded to Q7.24 and
    // Q15.16 once, like the integer tick counts): vt_acc · dt = 1e-4 m/s is 1677.72 LSB, stored
    // as 1678, a ramp 1.7e-4 faster; with ki_v · gs ≈ 60000 N/m that rate difference, integrated
    // over a 0.2 s ramp, alone moved τ by 6e-3 N·m (docs/controller.md, equivalence)
    r->vt_step = chk.vt_step / 16777216.0;
    r->fn_set = pv(p, PARAM_FN_SET);
    r->fn_step = chk.fn_step / 65536.0;
    r->app_dir = pv(p, PARAM_APP_DIR);
    r->app_speed = pv(p, PARAM_APP_SPEED);
    r->app_max_dist = pv(p, PARAM_APP_MAX_DIST);
    r->app_f_contact = pv(p, PARAM_APP_F_CONTACT);
    r->app_contact_ticks = unsigned(p->app_contact_ticks);
    r->trk_len = pv(p, PARAM_TRK_LEN);
    r->trk_lost_ticks = unsigned(p->trk_lost_ticks);
    r->trk_reapproach_max = unsigned(p->trk_reapproach_max);
    r->ret_speed = pv(p, PARAM_RET_SPEED);
    r->ret_dist = pv(p, PARAM_RET_DIST);
    r->ret_timeout = chk.ret_timeout_ticks;  // an integer count: the same definition
    r->home_enable = p->home_enable != 0;
    r->home_vmax = pv(p, PARAM_HOME_QD_MAX);
    r->home_kp[0] = pv(p, PARAM_HOME_KP1);
    r->home_kp[1] = pv(p, PARAM_HOME_KP2);
    r->home_kd[0] = pv(p, PARAM_HOME_KD1);
    r->home_kd[1] = pv(p, PARAM_HOME_KD2);
    r->home_ki[0] = pv(p, PARAM_HOME_KI1);
    r->home_ki[1] = pv(p, PARAM_HOME_KI2);
    r->home_imax = pv(p, PARAM_HOME_I_MAX);
    r->home_tol = pv(p, PARAM_HOME_TOL);
    r->home_qdtol = pv(p, PARAM_HOME_QD_TOL);
    r->home_settle = std::round(pv(p, PARAM_HOME_SETTLE) / r->dt);
    r->home_blend = std::round(pv(p, PARAM_HOME_BLEND) / r->dt);
    r->tau_fs[0] = p->gear_ratio * pv(p, PARAM_MOT1_KT) * pv(p, PARAM_AMP1_I_MAX);
    r->tau_fs[1] = p->gear_ratio * pv(p, PARAM_MOT2_KT) * pv(p, PARAM_AMP2_I_MAX);
    for (Pid *pid : {&r->pid_t, &r->pid_n}) {
        pid->dt = r->dt;
        pid->umax = pv(p, PARAM_U_V_MAX);
        pid->emax = 64.0;
    }
    r->pid_f.dt = r->dt;
    r->pid_f.umax = pv(p, PARAM_U_F_MAX);
    r->pid_f.emax = 64.0;
    r->theta = r->app_dir;
    return r;
}

extern "C" void ctl_ref_free(ctl_ref_t *r) { delete r; }

extern "C" void ctl_ref_set_ilc(ctl_ref_t *r, double dfn) { r->ilc_dfn = dfn; }

extern "C" void ctl_ref_set_ret(ctl_ref_t *r, int done_before, uint32_t done_ticks_before,
                                const double q_ref[2], const double qd_ref[2])
{
    r->ret_done = done_before != 0;
    r->ret_done_ticks = done_ticks_before;
    for (int j = 0; j < 2; j++) {
        r->ret_q[j] = q_ref[j];
        r->ret_qd[j] = qd_ref[j];
    }
}

extern "C" void ctl_ref_step(ctl_ref_t *r, const ctl_inputs_t *in, ctl_ref_out_t *out)
{
    std::memset(out, 0, sizeof *out);
    // supervisor: watchdog, stale
    if (r->have_tick) {
        const uint32_t inc = in->tick - r->last_tick;
        if (inc == 0 || inc > r->wd_max) r->trip(SUP_FAULT_WATCHDOG);
    }
    r->last_tick = in->tick;
    r->have_tick = true;
    for (int k = 0; k < 3; k++) {
        if (in->fresh & (1u << k))
            r->stale[k] = 0;
        else
            r->stale[k]++;
    }
    if (r->stale[0] > r->stale_max || r->stale[1] > r->stale_max) r->trip(SUP_FAULT_STALE_ENC);
    if (r->stale[2] > r->stale_max) r->trip(SUP_FAULT_STALE_FORCE);

    // estimate
    double q[2], qd[2];
    for (int j = 0; j < 2; j++) {
        const bool fresh = in->fresh & (1u << j);
        int64_t delta = 0;
        if (fresh) {
            const uint32_t raw = in->enc_raw[j] & r->mask;
            if (!r->enc_init[j]) {
                const int64_t s = raw >= r->half ? int64_t(raw) - int64_t(r->mask) - 1 : int64_t(raw);
                r->pos[j] = ((r->dir[j] * s) % int64_t(r->cpr) + r->cpr) % r->cpr;
                r->enc_init[j] = true;
            } else {
                const uint32_t d = (raw - r->raw_prev[j]) & r->mask;
                const int64_t sd = d >= r->half ? int64_t(d) - int64_t(r->mask) - 1 : int64_t(d);
                delta = r->dir[j] * sd;
                r->pos[j] = ((r->pos[j] + delta) % int64_t(r->cpr) + r->cpr) % r->cpr;
            }
            r->raw_prev[j] = raw;
            double v = double(delta) * 2 * kPi / r->cpr / r->dt;
            if (r->gap[j] > 1) v /= std::min<uint32_t>(r->gap[j], r->stale_max + 1);
            r->vraw[j] = v;
            r->gap[j] = 1;
        } else {
            r->gap[j]++;
        }
        q[j] = wrap_pi(r->zero[j] + 2 * kPi * double(r->pos[j]) / r->cpr);
        qd[j] = r->lp[j].step(r->vraw[j]);
    }
    // an encoder that jumps: more than enc_jump between two fresh samples
    for (int j = 0; j < 2; j++) {
        if (!(in->fresh & (1u << j))) continue;
        if (r->have_q[j] && std::fabs(wrap_pi(q[j] - r->q_prev[j])) > r->enc_jump) r->trip(SUP_FAULT_ENC_JUMP);
        r->q_prev[j] = q[j];
        r->have_q[j] = true;
    }
    const bool ffresh = in->fresh & CTL_FRESH_FORCE;
    // a saturated sensor
    if (ffresh)
        for (int a = 0; a < 2; a++)
            if (std::abs(int(in->force_raw[a])) >= r->fs_sat) r->trip(SUP_FAULT_FORCE_SAT);
    if (ffresh) {
        r->fraw[0] = in->force_raw[0];
        r->fraw[1] = in->force_raw[1];
    }
    bool tare_done = false;
    if (ffresh && r->taring) {
        r->tsum[0] += r->fraw[0];
        r->tsum[1] += r->fraw[1];
        if (++r->tcount >= r->tare_n) {
            r->bias[0] = r->fs_gain * double(r->tsum[0]) / r->tcount;
            r->bias[1] = r->fs_gain * double(r->tsum[1]) / r->tcount;
            r->taring = false;
            tare_done = true;
        }
    }
    const Eigen::Vector2d F(r->fs_gain * r->fraw[0] - r->bias[0], r->fs_gain * r->fraw[1] - r->bias[1]);
    double x, y, jj[2][2];
    ctl_ref_fk(r->l1, r->l2, q[0], q[1], &x, &y, jj);
    Eigen::Matrix2d J;
    J << jj[0][0], jj[0][1], jj[1][0], jj[1][1];
    const Eigen::Vector2d V = J * Eigen::Vector2d(qd[0], qd[1]);
    const double fmag = F.norm();
    const bool active_move = r->phase == CTL_PHASE_TRACK || r->phase == CTL_PHASE_RETRACT ||
                             (r->phase == CTL_PHASE_APPROACH && r->sub == 1);
    if (active_move) {
        if (r->contact) {
            if (fmag < r->f_off) r->contact = false;
        } else if (fmag > r->f_on) {
            r->contact = true;
        }
        if (r->contact) {
            const double d = wrap_pi(std::atan2(F.y(), F.x()) - r->theta);
            r->theta = wrap_pi(r->theta + clampd(d, r->rate_tick));
        }
    }

    // phase machine
    if (r->fault && r->phase != CTL_PHASE_FAULT) r->set_phase(CTL_PHASE_FAULT);
    const auto dist = [&](double px, double py) { return std::hypot(px - r->p0[0], py - r->p0[1]); };
    switch (r->phase) {
    case CTL_PHASE_IDLE:
        if (in->cmd == CTL_CMD_START && in->mode == CTL_MODE_HYBRID) {
            r->limits(fmag, q, qd);
            if (r->fault) {
                r->set_phase(CTL_PHASE_FAULT);
                break;
            }
            {
                bool keep = r->home_valid;
                for (int j = 0; j < 2; j++)
                    if (std::fabs(wrap_pi(q[j] - r->home[j])) > r->home_tol) keep = false;
                if (!keep) {
                    r->home[0] = q[0];
                    r->home[1] = q[1];
                    r->home_valid = true;
                }
            }
            r->reapproaches = 0;
            r->path = 0;
            r->vt_ref = 0;
            r->u_n_last = 0;
            r->pid_t.reset();
            r->pid_f.reset();
            r->pid_n.reset();
            r->theta = r->app_dir;
            r->contact = false;
            r->enter_approach(false, x, y);
        }
        break;
    case CTL_PHASE_APPROACH:
        if (in->cmd == CTL_CMD_STOP) {
            if (r->sub == 0) {
                r->enter_idle();
            } else {
                r->enter_retract(x, y);
            }
            break;
        }
        if (r->sub == 0) {
            if (tare_done) {
                if (std::hypot(r->bias[0], r->bias[1]) > r->tare_max) {
                    r->trip(SUP_FAULT_TARE);
                    r->set_phase(CTL_PHASE_FAULT);
                    break;
                }
                r->sub = 1;
                r->p0[0] = x;
                r->p0[1] = y;
                r->phase_ticks = 0;
                r->theta = r->app_dir;
                r->contact = false;
            }
            break;
        }
        r->contact_count = fmag > r->app_f_contact ? r->contact_count + 1 : 0;
        if (r->contact_count >= r->app_contact_ticks) {
            r->set_phase(CTL_PHASE_TRACK);
            r->lost_count = 0;
            break;
        }
        if (dist(x, y) > r->app_max_dist) r->enter_retract(x, y);
        break;
    case CTL_PHASE_TRACK:
        if (in->cmd == CTL_CMD_STOP) {
            r->enter_retract(x, y);
            break;
        }
        if (r->trk_len > 0 && r->path >= r->trk_len) {
            r->enter_retract(x, y);
            break;
        }
        if (r->contact) {
            r->lost_count = 0;
        } else if (++r->lost_count >= r->trk_lost_ticks) {
            if (r->reapproaches < r->trk_reapproach_max) {
                r->reapproaches++;
                r->enter_approach(true, x, y);
            } else {
                r->enter_retract(x, y);
            }
        }
        break;
    case CTL_PHASE_RETRACT:
        if (dist(x, y) >= r->ret_dist || r->phase_ticks >= r->ret_timeout) r->end_retract(q);
        break;
    case CTL_PHASE_RETURN:
        if (in->cmd == CTL_CMD_STOP) {
            r->enter_idle();
            break;
        }
        if (r->retrace ? r->ret_done : double(r->phase_ticks) >= r->rT) {
            bool at = true;
            for (int j = 0; j < 2; j++)
                if (std::fabs(wrap_pi(r->home[j] - q[j])) > r->home_tol || std::fabs(qd[j]) > r->home_qdtol)
                    at = false;
            const double after = r->retrace ? double(r->ret_done_ticks) : double(r->phase_ticks) - r->rT;
            if (at || after >= r->home_settle) r->enter_idle();
        }
        break;
    default:
        if (in->cmd == CTL_CMD_RESET) {
            r->fault = 0;
            r->enter_idle();
        }
        break;
    }
    const bool enabled = r->phase == CTL_PHASE_APPROACH || r->phase == CTL_PHASE_TRACK ||
                         r->phase == CTL_PHASE_RETRACT || r->phase == CTL_PHASE_RETURN;
    if (enabled) {
        r->limits(fmag, q, qd);
        for (int j = 0; j < 2; j++)
            if (!(in->drive_ready & (1u << j))) r->trip(SUP_FAULT_DRIVE);
    }
    // a drive commanded on in the last tick reports Enabled (its fresh samples; grace ticks)
    for (int j = 0; j < 2; j++) {
        const unsigned b = 1u << j;
        if (!enabled || !(r->drive_cmd_last & b))
            r->drive_off[j] = 0;
        else if ((in->fresh & b) && (in->drive_on & b))
            r->drive_off[j] = 0;
        else if (in->fresh & b)
            r->drive_off[j]++;
        if (r->drive_off[j] > r->drive_off_max) r->trip(SUP_FAULT_DRIVE_OFF);
    }
    // collision (filtered d|F|/dt) and the predicted force; contact lost while tracking
    {
        const double d = r->have_f ? fmag - r->f_prev : 0.0;
        r->f_prev = fmag;
        r->have_f = true;
        if (r->phase == CTL_PHASE_TRACK || r->phase == CTL_PHASE_RETRACT || r->phase == CTL_PHASE_RETURN) {
            const double k = double(1u << r->rate_shift);
            r->rate_acc += d - r->rate_acc / k;
            const double rate = r->rate_acc / k;
            r->watched++;
            if (r->watched > r->rate_settle) {
                if (rate > r->rate_max) r->trip(SUP_FAULT_COLLISION);
                if (r->horizon > 0 && rate > 0 && fmag + rate * r->horizon > r->f_max) r->trip(SUP_FAULT_FORCE_PRED);
            }
        } else {
            r->rate_acc = 0;
            r->watched = 0;
        }
        if (r->phase == CTL_PHASE_RETURN && fmag > r->ret_f_max) r->trip(SUP_FAULT_RETURN_FORCE);
        if (r->phase != CTL_PHASE_TRACK || r->contact) {
            r->lost = 0;
        } else {
            r->lost += V.norm() * r->dt;
            if (r->lost > r->lost_max) r->trip(SUP_FAULT_CONTACT_LOST);
        }
    }

    // control law
    const Eigen::Vector2d n(std::cos(r->theta), std::sin(r->theta));
    const Eigen::Vector2d t(n.y(), -n.x());
    const double fn = F.dot(n), ft = F.dot(t), vn = V.dot(n), vt = V.dot(t);
    double s_t = 1, s_n = 1, m_n = 1;
    if (r->gs) {
        double a, b;
        ctl_ref_gsched(q[1], r->theta - q[0] - kPi / 2, &a, &b);
        s_t = a;
        ctl_ref_gsched(q[1], r->theta - q[0], &m_n, &s_n);
    }
    double u_t = 0, u_n = 0, vn_cmd = 0;
    bool torque_on = false;
    const bool move = (r->phase == CTL_PHASE_APPROACH && r->sub == 1) || r->phase == CTL_PHASE_RETRACT;
    if (!r->fault && move) {
        const double vn_ref = r->phase == CTL_PHASE_APPROACH ? r->app_speed : -r->ret_speed;
        vn_cmd = vn_ref;
        r->vt_ref = ramp_to(r->vt_ref, 0, r->vt_step);
        const double ut = r->pid_t.step(r->kp_v * s_t, r->ki_v * s_t, r->kd_v * s_t, r->vt_ref - vt, vt);
        const double ff_t = r->kvff * r->vt_ref, ff_n = r->kvff * vn_ref;
        if (r->phase_ticks == 0) r->pid_n.preset(r->u_n_last - ff_n, r->kp_v * m_n * (vn_ref - vn), 0);
        const double un = r->pid_n.step(r->kp_v * m_n, r->ki_v * m_n, r->kd_v * m_n, vn_ref - vn, vn);
        u_t = ut + ff_t;
        u_n = un + ff_n;
        torque_on = true;
    } else if (!r->fault && r->phase == CTL_PHASE_TRACK) {
        r->vt_ref = ramp_to(r->vt_ref, r->vt_set, r->vt_step);
        if (r->phase_ticks == 0)
            r->fn_ramp = std::min(std::max(fn, 0.0), r->fn_set);
        else
            r->fn_ramp = ramp_to(r->fn_ramp, r->fn_set, r->fn_step);
        const double fn_ref = r->fn_ramp + r->ilc_dfn;
        const double ut = r->pid_t.step(r->kp_v * s_t, r->ki_v * s_t, r->kd_v * s_t, r->vt_ref - vt, vt);
        const double vfb = -r->kvfb * s_n * vn;
        const double ff_t = r->kvff * r->vt_ref, ff_n = r->kfff * fn_ref;
        const double ef = fn_ref - fn;
        if (r->phase_ticks == 0) r->pid_f.preset(r->u_n_last - vfb - ff_n, r->kp_f * ef, 0);
        const double uf = r->pid_f.step(r->kp_f, r->contact ? r->ki_f : 0.0, 0, ef, fn);
        u_t = ut + ff_t;
        u_n = uf + vfb + ff_n;
        r->path += std::fabs(vt) * r->dt;
        torque_on = true;
    }
    Eigen::Vector2d tau(0, 0);
    if (!r->fault && r->phase == CTL_PHASE_RETURN) {
        // joint-space PID on the quintic q_d = q0 + Δ (10 s³ − 15 s⁴ + 6 s⁵), s = k/T
        const double k = r->phase_ticks;
        const double s = std::min(k / r->rT, 1.0);
        const double pos = s * s * s * (10 - 15 * s + 6 * s * s);
        const double vel = 30 * s * s * (1 - s) * (1 - s) / (r->rT * r->dt);
        const double blend = k < r->home_blend ? 1 - k / r->home_blend : 0.0;
        for (int j = 0; j < 2; j++) {
            // the retrace's reference is an input (ctl_ref_set_ret); else the quintic
            const double qr = r->retrace ? r->ret_q[j] : r->rq0[j] + r->rdq[j] * pos;
            const double qdr = r->retrace ? r->ret_qd[j] : r->rdq[j] * vel;
            const double e = wrap_pi(qr - q[j]);
            const double ev = qdr - qd[j];
            if (r->retrace ? !r->ret_done : k < r->rT)  // frozen at the trajectory's end
                r->ri[j] = std::max(-r->home_imax, std::min(r->home_imax, r->ri[j] + r->home_ki[j] * e * r->dt));
            const double qf = r->fric_src == 1 ? qdr : qd[j];
            const double ramp = std::max(-1.0, std::min(1.0, qf / r->eps));
            const double base = r->home_kp[j] * e + r->home_kd[j] * ev + r->ri[j] + r->fric_level(j, qf) * ramp + r->fv[j] * qf;
            if (r->phase_ticks == 0) r->tb0[j] = r->tau_last[j] - base;
            tau[j] = base + r->tb0[j] * blend;
        }
        for (int j = 0; j < 2; j++)
            if (std::fabs(tau[j]) > r->tau_max[j]) r->trip(SUP_FAULT_TORQUE);
        r->tau_last[0] = tau[0];
        r->tau_last[1] = tau[1];
    } else if (torque_on) {
        const Eigen::Vector2d fc = u_t * t + u_n * n;  // M0T(θ) (U + K_R R)
        tau = J.transpose() * fc;
        if (r->phase == CTL_PHASE_TRACK) {
            // joint damping about the commanded joint velocity (jdamp.h)
            const Eigen::Vector2d qc = J.partialPivLu().solve(r->vt_ref * t);
            if (r->phase_ticks == 0) r->jd_e[0] = r->jd_e[1] = 0;
            for (int j = 0; j < 2; j++) {
                const double e = qd[j] - qc[j];
                r->jd_e[j] = r->jd_a > 0 ? r->jd_e[j] + (1 - r->jd_a) * (e - r->jd_e[j]) : e;
                tau[j] += std::max(-r->tau_max[0], std::min(r->tau_max[0], -r->jd[j] * r->jd_e[j]));
            }
        }
        // f̂ from the measured q̇, or from the commanded q̇_c = J⁻¹ (v̄t t + v̄n n)
        Eigen::Vector2d qf(qd[0], qd[1]);
        if (r->fric_src == 1) qf = J.partialPivLu().solve(r->vt_ref * t + vn_cmd * n);
        for (int j = 0; j < 2; j++) {
            const double ramp = std::max(-1.0, std::min(1.0, qf[j] / r->eps));
            tau[j] += r->fric_level(j, qf[j]) * ramp + r->fv[j] * qf[j];
        }
        r->u_n_last = u_n;
        r->tau_last[0] = tau[0];
        r->tau_last[1] = tau[1];
        for (int j = 0; j < 2; j++)
            if (std::fabs(tau[j]) > r->tau_max[j]) r->trip(SUP_FAULT_TORQUE);
    }
    if (r->fault) {
        if (r->phase != CTL_PHASE_FAULT) r->set_phase(CTL_PHASE_FAULT);
    } else if (enabled) {
        out->drive_enable = CTL_DRIVE1 | CTL_DRIVE2;
        for (int j = 0; j < 2; j++) {
            const double d = r->dir[j] * tau[j] / r->tau_fs[j];
            out->duty[j] = std::max(-1.0, std::min(32767.0 / 32768.0, d));
        }
    }
    r->drive_cmd_last = out->drive_enable;
    r->phase_ticks++;
    out->tau[0] = tau[0];
    out->tau[1] = tau[1];
    out->phase = r->phase;
    out->fault = r->fault;
    for (int j = 0; j < 2; j++) {
        out->q[j] = q[j];
        out->qd[j] = qd[j];
    }
    out->x = x;
    out->y = y;
    out->fx = F.x();
    out->fy = F.y();
    out->theta = r->theta;
    out->fn = fn;
    out->ft = ft;
    out->vt = vt;
    out->vn = vn;
    out->uv = r->pid_t.u;
    out->uf = r->pid_f.u;
    out->u_t = u_t;
    out->u_n = u_n;
    out->gs_t = s_t;
    out->gs_n = s_n;
}
