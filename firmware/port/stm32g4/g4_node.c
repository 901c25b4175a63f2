/*
 * g4_node.c — the minimal bus node of the STM32G474 image (see g4_node.h).
 */
#include "g4_node.h"

#include <string.h>

void g4_node_init(g4_node_t *n, fdcan_regs_t *can, uint32_t *mram)
{
    memset(n, 0, sizeof *n);
    n->can = can;
    n->mram = mram;
    for (unsigned i = 0; i < 3U; ++i) {
        can_e2e_init(&n->e2e[i]);
        can_e2e_init(&n->e2e_hb[i]);
    }
}

static void send(g4_node_t *n, uint32_t id, const uint8_t *b, uint32_t len)
{
    if (fdcan_send(n->can, n->mram, id, b, len) != FDCAN_OK) {
        n->tx_errors++;
    }
}

/* The controller's own frames in CANopen's layouts (docs/bus.md): NMT and the heartbeat without
 * E2E, SYNC with CiA 301's counter 1..240 = (k mod 240) + 1; 16 divides 240, so the sensors'
 * alive counter k mod 16 follows from it. */
static void send_nmt_start(g4_node_t *n)
{
    uint8_t b[CANMSG_MAX_LEN];
    const canmsg_nmt_t m = {.command = (uint8_t)CANMSG_NMT_COMMAND_START, .node = 0U};
    if (canmsg_nmt_encode(b, sizeof b, &m) == CANMSG_OK) {
        send(n, CANMSG_NMT_ID, b, CANMSG_NMT_LEN);
    }
}

static void send_heartbeat(g4_node_t *n)
{
    uint8_t b[CANMSG_MAX_LEN];
    const canmsg_heartbeat_controller_t h = {
        .state = (uint8_t)CANMSG_HEARTBEAT_CONTROLLER_STATE_OPERATIONAL};
    if (canmsg_heartbeat_controller_encode(b, sizeof b, &h) == CANMSG_OK) {
        send(n, CANMSG_HEARTBEAT_CONTROLLER_ID, b, CANMSG_HEARTBEAT_CONTROLLER_LEN);
    }
}

static void send_sync(g4_node_t *n)
{
    uint8_t b[CANMSG_MAX_LEN];
    const canmsg_sync_t s = {.counter = (uint8_t)(n->tick % 240U + 1U)};
    if (canmsg_sync_encode(b, sizeof b, &s) == CANMSG_OK) {
        send(n, CANMSG_SYNC_ID, b, CANMSG_SYNC_LEN);
    }
}

void g4_node_tick_start(g4_node_t *n)
{
    /* what is still in RX FIFO 0 came after the last step's deadline: too late for its tick
     * (counted, not used), and it would otherwise take this tick's room (3 elements) */
    fdcan_frame_t f;
    for (unsigned i = 0; i < FDCAN_FIFO_ELEMS && fdcan_recv(n->can, n->mram, 0U, &f) == 1; ++i) {
        n->late++;
    }
    if (n->tick % G4_NODE_HEARTBEAT_TICKS == 0U) {
        if (!n->seen_all) {
            send_nmt_start(n);
        }
        send_heartbeat(n);
    }
    send_sync(n);
    n->got = 0U;
}

static void count_bad(g4_node_t *n, canmsg_status_t cs, can_e2e_status_t es)
{
    if (cs == CANMSG_ERR_E2E && es == CAN_E2E_BAD_CRC) {
        n->crc_errors++;
    } else if (cs == CANMSG_ERR_E2E && es != CAN_E2E_BAD_LENGTH) {
        n->alive_errors++;
    } else {
        n->malformed++;
    }
}

static void handle(g4_node_t *n, const fdcan_frame_t *f, uint8_t want)
{
    n->rx++;
    can_e2e_status_t es = CAN_E2E_OK;
    canmsg_status_t cs;
    if (f->id == CANMSG_DRIVE1_FEEDBACK_ID || f->id == CANMSG_DRIVE2_FEEDBACK_ID) {
        const unsigned j = (f->id == CANMSG_DRIVE1_FEEDBACK_ID) ? 0U : 1U;
        canmsg_drive1_feedback_t m;
        if (j == 0U) {
            cs = canmsg_drive1_feedback_decode(&m, f->data, f->len, &n->e2e[0], &es);
        } else {
            canmsg_drive2_feedback_t m2;
            cs = canmsg_drive2_feedback_decode(&m2, f->data, f->len, &n->e2e[1], &es);
            m = (canmsg_drive1_feedback_t){m2.crc,           m2.alive,         m2.enabled,
                                           m2.fault,         m2.current_limit, m2.encoder_error,
                                           m2.encoder_count, m2.current};
        }
        if (cs != CANMSG_OK) {
            count_bad(n, cs, es);
            return;
        }
        if (m.alive != want) { /* a sample of another tick */
            n->alive_errors++;
            return;
        }
        n->enc[j] = m.encoder_count;
        n->drive_fault[j] = (uint8_t)(m.fault | m.encoder_error);
        n->drive_on[j] = m.enabled;
        n->got |= (uint8_t)((j == 0U) ? CTL_FRESH_ENC1 : CTL_FRESH_ENC2);
    } else if (f->id == CANMSG_FT_DATA_ID) {
        canmsg_ft_data_t m;
        cs = canmsg_ft_data_decode(&m, f->data, f->len, &n->e2e[2], &es);
        if (cs != CANMSG_OK) {
            count_bad(n, cs, es);
            return;
        }
        if (m.alive != want) {
            n->alive_errors++;
            return;
        }
        if (!m.valid || m.fault) {
            return; /* not fresh */
        }
        n->force[0] = m.fx;
        n->force[1] = m.fy;
        n->got |= (uint8_t)CTL_FRESH_FORCE;
    } else {
        n->malformed++;
    }
}

/* A CANopen heartbeat (RX FIFO 1): the node's NMT state (the three layouts are identical). */
static void handle_heartbeat(g4_node_t *n, const fdcan_frame_t *f)
{
    n->rx++;
    can_e2e_status_t es = CAN_E2E_OK;
    canmsg_status_t cs;
    unsigned j;
    uint8_t state = 0U;
    if (f->id == CANMSG_HEARTBEAT_DRIVE1_ID) {
        canmsg_heartbeat_drive1_t m;
        j = 0U;
        cs = canmsg_heartbeat_drive1_decode(&m, f->data, f->len, &n->e2e_hb[0], &es);
        state = m.state;
    } else if (f->id == CANMSG_HEARTBEAT_DRIVE2_ID) {
        canmsg_heartbeat_drive2_t m;
        j = 1U;
        cs = canmsg_heartbeat_drive2_decode(&m, f->data, f->len, &n->e2e_hb[1], &es);
        state = m.state;
    } else if (f->id == CANMSG_HEARTBEAT_FT_SENSOR_ID) {
        canmsg_heartbeat_ft_sensor_t m;
        j = 2U;
        cs = canmsg_heartbeat_ft_sensor_decode(&m, f->data, f->len, &n->e2e_hb[2], &es);
        state = m.state;
    } else {
        n->malformed++;
        return;
    }
    if (cs != CANMSG_OK) {
        count_bad(n, cs, es);
        return;
    }
    n->node_state[j] = state;
    n->have_hb |= (uint8_t)(1U << j);
}

int g4_node_all_operational(const g4_node_t *n)
{
    for (unsigned j = 0; j < 3U; ++j) {
        if (n->node_state[j] != (uint8_t)CANMSG_HEARTBEAT_DRIVE1_STATE_OPERATIONAL) {
            return 0;
        }
    }
    return n->have_hb == 7U;
}

uint32_t g4_node_accept_ids(uint16_t *ids, uint32_t max, int every_tick)
{
    uint32_t n = 0U;
    for (uint32_t i = 0U; i < CANMSG_COUNT; ++i) {
        const canmsg_info_t *m = canmsg_info(i);
        if (m != NULL && strcmp(m->sender, "Controller") != 0 &&
            ((m->cyclic && m->cycle_ms == 1U) == (every_tick != 0)) && n < max) {
            ids[n++] = (uint16_t)m->id;
        }
    }
    return n;
}

fdcan_status_t g4_node_send_torque_off(fdcan_regs_t *can, uint32_t *mram, uint8_t alive)
{
    uint8_t b[CANMSG_MAX_LEN];
    const canmsg_drive_command_t c = {.alive = (uint8_t)(alive & 15U)};
    if (canmsg_drive_command_encode(b, sizeof b, &c) != CANMSG_OK) {
        return FDCAN_ERR_LENGTH;
    }
    return fdcan_send(can, mram, CANMSG_DRIVE_COMMAND_ID, b, CANMSG_DRIVE_COMMAND_LEN);
}

void g4_node_tick_step(g4_node_t *n, const ctl_config_t *cfg, ctl_state_t *ctl, ctl_outputs_t *out)
{
    fdcan_poll_health(n->can, &n->health);
    const uint8_t want = (uint8_t)(n->tick & 15U);
    fdcan_frame_t f;
    /* bounded: at most each FIFO's 3 elements are there */
    for (unsigned i = 0; i < FDCAN_FIFO_ELEMS && fdcan_recv(n->can, n->mram, 0U, &f) == 1; ++i) {
        handle(n, &f, want);
    }
    for (unsigned i = 0; i < FDCAN_FIFO_ELEMS && fdcan_recv(n->can, n->mram, 1U, &f) == 1; ++i) {
        handle_heartbeat(n, &f);
    }
    for (unsigned s = 0; s < 3U; ++s) {
        if ((n->got & (1U << s)) == 0U) {
            n->stale++;
        }
    }
    if ((n->got & CTL_FRESH_ALL) == CTL_FRESH_ALL) {
        n->seen_all = 1U;
    }
    ctl_inputs_t in = {.tick = n->tick,
                       .enc_raw = {n->enc[0], n->enc[1]},
                       .force_raw = {n->force[0], n->force[1]},
                       .fresh = n->got,
                       .drive_ready = (uint8_t)((n->drive_fault[0] ? 0U : CTL_DRIVE1) |
                                                (n->drive_fault[1] ? 0U : CTL_DRIVE2)),
                       .drive_on = (uint8_t)((n->drive_on[0] ? CTL_DRIVE1 : 0U) |
                                             (n->drive_on[1] ? CTL_DRIVE2 : 0U)),
                       .cmd = CTL_CMD_NONE,
                       .mode = (uint8_t)CTL_MODE_HYBRID};
    const int ready = n->got == CTL_FRESH_ALL && in.drive_ready == (CTL_DRIVE1 | CTL_DRIVE2) &&
                      g4_node_all_operational(n);
    n->fresh_run = ready ? n->fresh_run + 1U : 0U;
    if (!n->running && !n->hold_start && n->fresh_run >= G4_NODE_START_TICKS) {
        in.cmd = CTL_CMD_START;
        n->starts++;
        n->running = 1U;
        n->seen_active = 0U;
    }
    ctl_step(cfg, ctl, &in, out);
    n->rep_ended = 0U;
    if (n->running) {
        if (out->phase != CTL_PHASE_IDLE) {
            n->seen_active = 1U;
        }
        if ((n->seen_active && out->phase == CTL_PHASE_IDLE) || out->phase == CTL_PHASE_FAULT) {
            n->running = 0U;
            n->reps_done++;
            n->rep_ended = 1U;
            n->hold_start = 1U;
            n->fresh_run = 0U;
        }
    }
    uint8_t b[CANMSG_MAX_LEN];
    const canmsg_drive_command_t c = {.alive = want,
                                      .enable1 = (uint8_t)((out->drive_enable & CTL_DRIVE1) != 0U),
                                      .enable2 = (uint8_t)((out->drive_enable & CTL_DRIVE2) != 0U),
                                      .fault_reset = 0U,
                                      .duty1 = out->duty[0],
                                      .duty2 = out->duty[1]};
    if (canmsg_drive_command_encode(b, sizeof b, &c) == CANMSG_OK) {
        send(n, CANMSG_DRIVE_COMMAND_ID, b, CANMSG_DRIVE_COMMAND_LEN);
    } else {
        n->tx_errors++;
    }
    n->last_alive = want;
    n->tick++;
}
