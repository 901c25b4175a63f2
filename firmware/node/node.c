/*
 * node.c — the controller's bus protocol (see node.h, docs/node.md, docs/bus.md).
 */
#include "node.h"

#include <string.h>

void node_init(const node_config_t *cfg, node_state_t *st)
{
    memset(st, 0, sizeof *st);
    st->cfg = *cfg;
    for (uint32_t i = 0U; i < CANMSG_COUNT; ++i) {
        can_e2e_init(&st->e2e[i]);
    }
}

static uint8_t slot_of(int idx)
{
    return idx == (int)CANMSG_IDX_DRIVE1_FEEDBACK   ? NODE_S_D1
           : idx == (int)CANMSG_IDX_DRIVE2_FEEDBACK ? NODE_S_D2
           : idx == (int)CANMSG_IDX_FT_DATA         ? NODE_S_FT
                                                    : 0U;
}

unsigned node_heartbeat_node(uint32_t id)
{
    return id == CANMSG_HEARTBEAT_DRIVE1_ID      ? 2U
           : id == CANMSG_HEARTBEAT_DRIVE2_ID    ? 3U
           : id == CANMSG_HEARTBEAT_FT_SENSOR_ID ? 4U
                                                 : 0U;
}

static void count_e2e(node_state_t *st, can_e2e_status_t es, canmsg_status_t cs)
{
    if (cs == CANMSG_ERR_LENGTH || cs == CANMSG_ERR_RANGE) {
        st->c.malformed++;
    } else if (es == CAN_E2E_BAD_CRC) {
        st->c.crc_errors++;
    } else if (es == CAN_E2E_REPEATED || es == CAN_E2E_WRONG_SEQUENCE) {
        st->c.alive_errors++;
    }
}

/* Frames lost, counted at each fresh sample (accepted, of this tick): how far its counter moved
 * since the last fresh sample (one per accepted frame plus the gaps inside accepted jumps) less
 * the frames that arrived meanwhile, good or rejected.  A rejected frame (bad CRC, repeated
 * counter) and a good one of another tick (after a repeated counter the next frames are one
 * behind) each stand for a frame that was not lost. */
static void account(node_state_t *st, int idx, can_e2e_status_t es, int answers_this_tick)
{
    st->rx_since_fresh[idx]++;
    if (can_e2e_accepted(es)) {
        st->acc_since_fresh[idx]++;
        if (answers_this_tick) {
            const uint32_t moved =
                st->acc_since_fresh[idx] + (st->e2e[idx].lost - st->lost_at_fresh[idx]);
            const uint32_t rx = st->rx_since_fresh[idx];
            st->c.lost += moved > rx ? (int64_t)(moved - rx) : 0;
            st->rx_since_fresh[idx] = 0U;
            st->acc_since_fresh[idx] = 0U;
            st->lost_at_fresh[idx] = st->e2e[idx].lost;
        }
    }
    st->answered |= slot_of(idx); /* the plant answered, whatever the frame's worth */
}

static node_rx_result_t result(node_rx_status_t s, can_e2e_status_t es)
{
    const node_rx_result_t r = {s, es};
    return r;
}

/* the common end of a sensor frame's decode: E2E and counter bookkeeping; NODE_RX_OK when the
 * sample is this tick's */
static node_rx_result_t sensor_check(node_state_t *st, int idx, canmsg_status_t cs,
                                     can_e2e_status_t es, uint8_t alive)
{
    if (cs != CANMSG_OK) {
        account(st, idx, es, 1);
        count_e2e(st, es, cs);
        return result(cs == CANMSG_ERR_E2E ? NODE_RX_E2E : NODE_RX_MALFORMED, es);
    }
    const uint8_t want = (uint8_t)(st->tick & 15U);
    /* a good frame of another tick (late) does not answer this tick's SYNC */
    account(st, idx, es, alive == want);
    if (alive != want) {
        st->c.alive_errors++;
        return result(NODE_RX_OTHER_TICK, es);
    }
    return result(NODE_RX_OK, es);
}

static node_rx_result_t rx_drive(node_state_t *st, int idx, const uint8_t *data, uint8_t len)
{
    can_e2e_status_t es = CAN_E2E_OK;
    canmsg_status_t cs;
    /* identical layouts: decode through drive 1's struct type after the E2E check with the
     * right frame's data id */
    canmsg_drive1_feedback_t m;
    if (idx == (int)CANMSG_IDX_DRIVE1_FEEDBACK) {
        cs = canmsg_drive1_feedback_decode(&m, data, len, &st->e2e[idx], &es);
    } else {
        canmsg_drive2_feedback_t m2;
        cs = canmsg_drive2_feedback_decode(&m2, data, len, &st->e2e[idx], &es);
        m = (canmsg_drive1_feedback_t){m2.crc,           m2.alive,         m2.enabled,
                                       m2.fault,         m2.current_limit, m2.encoder_error,
                                       m2.encoder_count, m2.current};
    }
    const node_rx_result_t r = sensor_check(st, idx, cs, es, cs == CANMSG_OK ? m.alive : 0U);
    if (r.status == NODE_RX_OK) {
        const unsigned j = idx == (int)CANMSG_IDX_DRIVE1_FEEDBACK ? 0U : 1U;
        st->enc[j] = m.encoder_count;
        st->drive_fault[j] = (uint8_t)(m.fault | m.encoder_error);
        st->drive_on[j] = (uint8_t)m.enabled;
        st->got |= j == 0U ? NODE_S_D1 : NODE_S_D2;
    }
    return r;
}

static node_rx_result_t rx_ft(node_state_t *st, int idx, const uint8_t *data, uint8_t len)
{
    can_e2e_status_t es = CAN_E2E_OK;
    canmsg_ft_data_t m;
    const canmsg_status_t cs = canmsg_ft_data_decode(&m, data, len, &st->e2e[idx], &es);
    node_rx_result_t r = sensor_check(st, idx, cs, es, cs == CANMSG_OK ? m.alive : 0U);
    if (r.status == NODE_RX_OK) {
        if (!m.valid || m.fault) {
            r.status = NODE_RX_INVALID; /* the sensor says its output is not valid: not fresh */
        } else {
            st->force[0] = m.fx;
            st->force[1] = m.fy;
            st->got |= NODE_S_FT;
        }
    }
    return r;
}

/* CANopen heartbeats (no E2E): one byte, the node's NMT state; the three layouts are identical */
static node_rx_result_t rx_heartbeat(node_state_t *st, int idx, uint32_t id, const uint8_t *data,
                                     uint8_t len)
{
    can_e2e_status_t es = CAN_E2E_OK;
    canmsg_status_t cs;
    uint8_t state = 0U;
    if (idx == (int)CANMSG_IDX_HEARTBEAT_DRIVE1) {
        canmsg_heartbeat_drive1_t h;
        cs = canmsg_heartbeat_drive1_decode(&h, data, len, &st->e2e[idx], &es);
        state = h.state;
    } else if (idx == (int)CANMSG_IDX_HEARTBEAT_DRIVE2) {
        canmsg_heartbeat_drive2_t h;
        cs = canmsg_heartbeat_drive2_decode(&h, data, len, &st->e2e[idx], &es);
        state = h.state;
    } else {
        canmsg_heartbeat_ft_sensor_t h;
        cs = canmsg_heartbeat_ft_sensor_decode(&h, data, len, &st->e2e[idx], &es);
        state = h.state;
    }
    if (cs != CANMSG_OK) {
        count_e2e(st, es, cs);
        return result(NODE_RX_MALFORMED, es);
    }
    const unsigned node = node_heartbeat_node(id);
    st->node_state[node] = state;
    st->have_hb[node] = 1U;
    return result(NODE_RX_OK, es);
}

static node_rx_result_t rx_dispatch(node_state_t *st, uint32_t id, const uint8_t *data, uint8_t len)
{
    const int idx = canmsg_find(id);
    if (idx < 0) {
        st->c.malformed++;
        return result(NODE_RX_UNKNOWN_ID, CAN_E2E_OK);
    }
    switch (idx) {
    case CANMSG_IDX_DRIVE1_FEEDBACK:
    case CANMSG_IDX_DRIVE2_FEEDBACK: return rx_drive(st, idx, data, len);
    case CANMSG_IDX_FT_DATA: return rx_ft(st, idx, data, len);
    case CANMSG_IDX_HEARTBEAT_DRIVE1:
    case CANMSG_IDX_HEARTBEAT_DRIVE2:
    case CANMSG_IDX_HEARTBEAT_FT_SENSOR: return rx_heartbeat(st, idx, id, data, len);
    default:
        /* controller frames (NMT, SYNC, Drive_Command, our heartbeat) from another controller */
        st->c.malformed++;
        return result(NODE_RX_OWN_FRAME, CAN_E2E_OK);
    }
}

node_rx_result_t node_rx(node_state_t *st, uint32_t id, const uint8_t *data, uint8_t len)
{
    st->c.rx++;
    const node_rx_result_t r = rx_dispatch(st, id, data, len);
    if (st->su_phase != NODE_SUP_OFF) {
        /* start-up: a node that is not operational yet is started at once (node_startup) */
        for (unsigned node = NODE_FIRST_ID; node <= NODE_LAST_ID; node++) {
            if (st->have_hb[node] && st->node_state[node] != NODE_NMT_OPERATIONAL) {
                st->su_not_operational = 1U;
            }
        }
    }
    return r;
}

int node_rx_rejected(node_rx_result_t r)
{
    return r.status != NODE_RX_OK && r.status != NODE_RX_INVALID;
}

const char *node_rx_reason(node_rx_result_t r)
{
    switch (r.status) {
    case NODE_RX_UNKNOWN_ID: return "unknown id";
    case NODE_RX_MALFORMED: return "malformed";
    case NODE_RX_E2E: return can_e2e_status_name(r.e2e);
    case NODE_RX_OTHER_TICK: return "sample of another tick";
    case NODE_RX_OWN_FRAME: return "frame this node sends itself: a second controller on the bus?";
    default: return "";
    }
}

void node_tick_begin(node_state_t *st, uint32_t tick)
{
    st->tick = tick;
    st->got = 0U;
    st->answered = 0U;
}

int node_tick_complete(const node_state_t *st)
{
    return st->got == NODE_S_ALL;
}

void node_tick(node_state_t *st, ctl_inputs_t *in)
{
    for (unsigned s = 0U; s < 3U; s++) {
        if ((st->got & (1U << s)) == 0U) {
            st->c.stale++;
        }
    }
    memset(in, 0, sizeof *in);
    in->tick = st->tick;
    in->enc_raw[0] = st->enc[0];
    in->enc_raw[1] = st->enc[1];
    in->force_raw[0] = st->force[0];
    in->force_raw[1] = st->force[1];
    in->fresh = (uint8_t)(((st->got & NODE_S_D1) ? CTL_FRESH_ENC1 : 0U) |
                          ((st->got & NODE_S_D2) ? CTL_FRESH_ENC2 : 0U) |
                          ((st->got & NODE_S_FT) ? CTL_FRESH_FORCE : 0U));
    in->drive_ready =
        (uint8_t)((st->drive_fault[0] ? 0U : CTL_DRIVE1) | (st->drive_fault[1] ? 0U : CTL_DRIVE2));
    in->drive_on =
        (uint8_t)((st->drive_on[0] ? CTL_DRIVE1 : 0U) | (st->drive_on[1] ? CTL_DRIVE2 : 0U));
    in->cmd = CTL_CMD_NONE;
    in->mode = st->cfg.mode;
}

void node_count_transport(node_state_t *st, int64_t dropped, int64_t malformed)
{
    st->c.lost += dropped;
    st->c.malformed += malformed;
}

static void frame(node_frame_t *f, uint32_t id, uint8_t len)
{
    f->id = id;
    f->len = len;
}

int node_tx_sync(uint32_t tick, node_frame_t *f)
{
    /* CANopen SYNC counter 1..240: (k mod 240) + 1; 16 divides 240, so the sensors' alive
     * counter k mod 16 = (counter - 1) mod 16 */
    memset(f, 0, sizeof *f);
    const canmsg_sync_t m = {.counter = (uint8_t)(tick % NODE_SYNC_COUNTER_MAX + 1U)};
    frame(f, CANMSG_SYNC_ID, CANMSG_SYNC_LEN);
    return canmsg_sync_encode(f->data, sizeof f->data, &m) == CANMSG_OK ? 0 : -1;
}

int node_tx_nmt(uint8_t command, node_frame_t *f)
{
    /* CANopen NMT node control, to all nodes (node id 0) */
    memset(f, 0, sizeof *f);
    const canmsg_nmt_t m = {.command = command, .node = 0U};
    frame(f, CANMSG_NMT_ID, CANMSG_NMT_LEN);
    return canmsg_nmt_encode(f->data, sizeof f->data, &m) == CANMSG_OK ? 0 : -1;
}

int node_tx_heartbeat(uint8_t state, node_frame_t *f)
{
    memset(f, 0, sizeof *f);
    const canmsg_heartbeat_controller_t m = {.state = state};
    frame(f, CANMSG_HEARTBEAT_CONTROLLER_ID, CANMSG_HEARTBEAT_CONTROLLER_LEN);
    return canmsg_heartbeat_controller_encode(f->data, sizeof f->data, &m) == CANMSG_OK ? 0 : -1;
}

static int tx_command(uint32_t tick, const ctl_inputs_t *in, const ctl_outputs_t *out,
                      node_frame_t *f)
{
    memset(f, 0, sizeof *f);
    canmsg_drive_command_t m = {.alive = (uint8_t)(tick & 15U)};
    if (out != NULL) {
        m.enable1 = (uint8_t)((out->drive_enable & CTL_DRIVE1) ? 1U : 0U);
        m.enable2 = (uint8_t)((out->drive_enable & CTL_DRIVE2) ? 1U : 0U);
        m.fault_reset = (uint8_t)(in != NULL && in->cmd == (uint8_t)CTL_CMD_RESET);
        m.duty1 = out->duty[0];
        m.duty2 = out->duty[1];
    }
    frame(f, CANMSG_DRIVE_COMMAND_ID, CANMSG_DRIVE_COMMAND_LEN);
    return canmsg_drive_command_encode(f->data, sizeof f->data, &m) == CANMSG_OK ? 0 : -1;
}

int node_tx_torque_off(uint32_t tick, node_frame_t *f)
{
    return tx_command(tick, NULL, NULL, f);
}

uint32_t node_tx(const node_state_t *st, const ctl_inputs_t *in, const ctl_outputs_t *out,
                 node_frame_t *tx, uint32_t max)
{
    uint32_t n = 0U;
    if (n < max && tx_command(st->tick, in, out, &tx[n]) == 0) {
        n++;
    }
    if (st->tick % NODE_HEARTBEAT_TICKS == 0U && n < max &&
        node_tx_heartbeat(NODE_NMT_OPERATIONAL, &tx[n]) == 0) {
        n++;
    }
    return n;
}

int node_all_in_state(const node_state_t *st, uint8_t state)
{
    for (unsigned node = NODE_FIRST_ID; node <= NODE_LAST_ID; node++) {
        if (st->node_state[node] != state) {
            return 0;
        }
    }
    return 1;
}

void node_startup_begin(node_state_t *st, int64_t now_us)
{
    st->su_t0 = now_us;
    st->su_last_nmt = now_us - NODE_NMT_RETRY_US; /* the first NMT start as soon as allowed */
    st->su_phase = NODE_SUP_LISTEN;
    st->su_not_operational = 0U;
}

node_su_t node_startup(node_state_t *st, int64_t now_us, node_frame_t *tx, uint32_t max,
                       uint32_t *n_tx)
{
    *n_tx = 0U;
    if (node_all_in_state(st, NODE_NMT_OPERATIONAL)) {
        st->su_phase = NODE_SUP_OFF;
        st->su_not_operational = 0U;
        return NODE_SU_DONE;
    }
    if (st->su_phase == NODE_SUP_LISTEN && (node_all_in_state(st, NODE_NMT_PREOP) ||
                                            now_us - st->su_t0 >= (int64_t)NODE_LISTEN_MAX_US)) {
        st->su_phase = NODE_SUP_START;
    }
    if (now_us - st->su_t0 > (int64_t)NODE_STARTUP_TIMEOUT_US) {
        st->su_phase = NODE_SUP_OFF;
        st->su_not_operational = 0U;
        return NODE_SU_TIMEOUT;
    }
    const int64_t since = now_us - st->su_last_nmt;
    if (st->su_phase == NODE_SUP_START && max >= 2U &&
        (since >= (int64_t)NODE_NMT_RETRY_US ||
         (st->su_not_operational && since >= (int64_t)NODE_NMT_MIN_GAP_US))) {
        if (node_tx_nmt((uint8_t)CANMSG_NMT_COMMAND_START, &tx[0]) == 0 &&
            node_tx_heartbeat(NODE_NMT_PREOP, &tx[1]) == 0) {
            *n_tx = 2U;
        }
        st->su_last_nmt = now_us;
        st->su_not_operational = 0U;
    }
    return NODE_SU_BUSY;
}

int64_t node_startup_wait_us(const node_state_t *st, int64_t now_us)
{
    const int64_t gap_left = st->su_last_nmt + (int64_t)NODE_NMT_MIN_GAP_US - now_us;
    return st->su_not_operational && gap_left > 0 ? gap_left : (int64_t)NODE_STARTUP_POLL_US;
}
