/* sup.c — supervisor (see sup.h). */
#include "sup.h"

void sup_reset(sup_state_t *st)
{
    sup_clear_fault(st);
    st->last_tick = 0U;
    st->have_tick = false;
    st->stale[0] = 0U;
    st->stale[1] = 0U;
    st->stale[2] = 0U;
    st->drive_off[0] = 0U;
    st->drive_off[1] = 0U;
    for (unsigned j = 0; j < 2U; j++) {
        st->q_prev[j] = 0U;
        st->have_q[j] = false;
    }
    st->f_prev = 0;
    st->have_f = false;
    st->rate_acc = 0;
    st->rate = 0;
    st->watched = 0U;
    st->lost = 0;
}

void sup_clear_fault(sup_state_t *st)
{
    st->fault = SUP_FAULT_NONE;
    st->joint = 0U;
    st->value = 0;
    st->tick_fault = 0U;
}

bool sup_trip(sup_state_t *st, sup_fault_t code, unsigned joint, int32_t value, uint32_t tick)
{
    if (st->fault != SUP_FAULT_NONE) {
        return false;
    }
    st->fault = code;
    st->joint = (uint8_t)joint;
    st->value = value;
    st->tick_fault = tick;
    return true;
}

static int32_t sat_u32(uint32_t x)
{
    return (x > (uint32_t)INT32_MAX) ? INT32_MAX : (int32_t)x;
}

void sup_check_inputs(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, uint8_t fresh)
{
    if (st->have_tick) {
        const uint32_t inc = tick - st->last_tick; /* modulo 2^32 */
        if (inc == 0U || inc > cfg->wd_ticks) {
            /* report a backwards step as its signed value */
            const int32_t v =
                (inc > (uint32_t)INT32_MAX) ? -sat_u32(st->last_tick - tick) : (int32_t)inc;
            (void)sup_trip(st, SUP_FAULT_WATCHDOG, 0U, v, tick);
        }
    }
    st->last_tick = tick;
    st->have_tick = true;
    for (unsigned k = 0; k < 3U; k++) {
        if ((fresh & (1U << k)) != 0U) {
            st->stale[k] = 0U;
        } else if (st->stale[k] < UINT32_MAX) {
            st->stale[k]++;
        }
    }
    for (unsigned k = 0; k < 2U; k++) {
        if (st->stale[k] > cfg->stale_ticks) {
            (void)sup_trip(st, SUP_FAULT_STALE_ENC, k, sat_u32(st->stale[k]), tick);
        }
    }
    if (st->stale[2] > cfg->stale_ticks) {
        (void)sup_trip(st, SUP_FAULT_STALE_FORCE, 0U, sat_u32(st->stale[2]), tick);
    }
}

void sup_check_limits(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, q16_t fmag,
                      const bang_t q[2], const int32_t qd_q24[2])
{
    const int32_t *qd = qd_q24;
    if (fmag > cfg->f_max) {
        (void)sup_trip(st, SUP_FAULT_FORCE, 0U, fmag, tick);
    }
    for (unsigned j = 0; j < 2U; j++) {
        if (fix_abs_sat(qd[j]) > cfg->qd_max) {
            (void)sup_trip(st, SUP_FAULT_VELOCITY, j, qd[j], tick);
        }
    }
    for (unsigned j = 0; j < 2U; j++) {
        const int32_t qs = fix_bang_diff(q[j], 0U);
        if (qs < cfg->q_min[j] || qs > cfg->q_max[j]) {
            (void)sup_trip(st, SUP_FAULT_WORKSPACE, j, qs, tick);
        }
    }
}

void sup_check_torque(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, const q16_t tau[2])
{
    for (unsigned j = 0; j < 2U; j++) {
        if (fix_abs_sat(tau[j]) > cfg->tau_max[j]) {
            (void)sup_trip(st, SUP_FAULT_TORQUE, j, tau[j], tick);
        }
    }
}

void sup_check_drive_on(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, uint8_t cmd_prev,
                        uint8_t reported, uint8_t fresh)
{
    for (unsigned j = 0; j < 2U; j++) {
        const unsigned bit = 1U << j;
        if ((cmd_prev & bit) == 0U) {
            st->drive_off[j] = 0U;
        } else if ((fresh & bit) == 0U) {
            /* no sample this tick: the count holds */
        } else if ((reported & bit) != 0U) {
            st->drive_off[j] = 0U;
        } else if (st->drive_off[j] < UINT32_MAX) {
            st->drive_off[j]++;
        }
        if (st->drive_off[j] > cfg->drive_off_ticks) {
            (void)sup_trip(st, SUP_FAULT_DRIVE_OFF, j, sat_u32(st->drive_off[j]), tick);
        }
    }
}

void sup_check_force_sensor(const sup_config_t *cfg, sup_state_t *st, uint32_t tick,
                            const int16_t raw[2], bool fresh)
{
    if (!fresh) {
        return;
    }
    for (unsigned a = 0; a < 2U; a++) {
        const int32_t r = (int32_t)raw[a];
        if (r >= cfg->fs_sat || -r >= cfg->fs_sat) {
            (void)sup_trip(st, SUP_FAULT_FORCE_SAT, a, r, tick);
        }
    }
}

void sup_check_enc_jump(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, const bang_t q[2],
                        uint8_t fresh)
{
    for (unsigned j = 0; j < 2U; j++) {
        if ((fresh & (1U << j)) == 0U) {
            continue;
        }
        if (st->have_q[j]) {
            const int32_t d = fix_bang_diff(q[j], st->q_prev[j]);
            const uint32_t m = (d < 0) ? (uint32_t)0 - (uint32_t)d : (uint32_t)d;
            if (m > cfg->enc_jump) {
                (void)sup_trip(st, SUP_FAULT_ENC_JUMP, j, d, tick);
            }
        }
        st->q_prev[j] = q[j];
        st->have_q[j] = true;
    }
}

void sup_check_force_rate(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, q16_t fmag,
                          bool watch)
{
    const q16_t d = st->have_f ? fix_sub_sat(fmag, st->f_prev) : 0;
    st->f_prev = fmag;
    st->have_f = true;
    if (!watch) {
        st->rate_acc = 0;
        st->rate = 0;
        st->watched = 0U;
        return;
    }
    st->rate_acc = fix_add_sat(st->rate_acc, fix_sub_sat(d, st->rate_acc >> cfg->rate_shift));
    st->rate = st->rate_acc >> cfg->rate_shift;
    if (st->watched < UINT32_MAX) {
        st->watched++;
    }
    if (st->watched <= cfg->rate_settle) {
        return;
    }
    if (st->rate > cfg->rate_max) {
        (void)sup_trip(st, SUP_FAULT_COLLISION, 0U, st->rate, tick);
    }
    if (cfg->horizon > 0U && st->rate > 0) {
        const int32_t pred = fix_sat32((int64_t)fmag + (int64_t)st->rate * (int64_t)cfg->horizon);
        if (pred > cfg->f_max) {
            (void)sup_trip(st, SUP_FAULT_FORCE_PRED, 0U, pred, tick);
        }
    }
}

void sup_check_contact(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, bool tracking,
                       bool contact, q24_t step)
{
    if (!tracking || contact) {
        st->lost = 0;
        return;
    }
    st->lost = fix_add_sat(st->lost, step);
    if (st->lost > cfg->lost_dist) {
        (void)sup_trip(st, SUP_FAULT_CONTACT_LOST, 0U, st->lost, tick);
    }
}

void sup_check_return_force(const sup_config_t *cfg, sup_state_t *st, uint32_t tick, bool in_return,
                            q16_t fmag)
{
    if (in_return && fmag > cfg->ret_f_max) {
        (void)sup_trip(st, SUP_FAULT_RETURN_FORCE, 0U, fmag, tick);
    }
}
