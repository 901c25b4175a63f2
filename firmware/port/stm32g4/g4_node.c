/*
 * g4_node.c — the bus node of the STM32G474 image: firmware/node on FDCAN1 (see g4_node.h).
 */
#include "g4_node.h"

#include <string.h>

void g4_node_init(g4_node_t *n, fdcan_regs_t *can, uint32_t *mram, uint32_t tick_us)
{
    memset(n, 0, sizeof *n);
    n->can = can;
    n->mram = mram;
    n->tick_us = tick_us;
    const node_config_t cfg = {.mode = (uint8_t)CTL_MODE_HYBRID};
    node_init(&cfg, &n->node);
    node_startup_begin(&n->node, 0);
}

static void send(g4_node_t *n, const node_frame_t *f)
{
    if (fdcan_send(n->can, n->mram, f->id, f->data, f->len) != FDCAN_OK) {
        n->tx_errors++;
    }
}

static void send_encoded(g4_node_t *n, int encoded, const node_frame_t *f)
{
    if (encoded == 0) {
        send(n, f);
    } else {
        n->tx_errors++;
    }
}

/* The start-up of firmware/node (docs/bus.md "Start-up") on the tick's clock: listen for the
 * pre-operational heartbeats, NMT start with the heartbeat every 100 ms and at once for a node
 * that is not operational yet; after a time-out it starts again (a board keeps trying). 1 once
 * all three nodes are operational. */
static int startup(g4_node_t *n)
{
    node_frame_t tx[2];
    uint32_t k = 0U;
    const node_su_t su = node_startup(&n->node, n->su_now_us, tx, 2U, &k);
    for (uint32_t i = 0U; i < k; ++i) {
        send(n, &tx[i]);
    }
    if (su == NODE_SU_TIMEOUT) {
        n->startup_timeouts++;
        node_startup_begin(&n->node, n->su_now_us);
    }
    n->operational = su == NODE_SU_DONE;
    return n->operational;
}

void g4_node_tick_start(g4_node_t *n)
{
    /* what is still in RX FIFO 0 came after the last step's deadline: too late for its tick
     * (counted, not used), and it would otherwise take this tick's room (3 elements) */
    fdcan_frame_t f;
    for (unsigned i = 0; i < FDCAN_FIFO_ELEMS && fdcan_recv(n->can, n->mram, 0U, &f) == 1; ++i) {
        n->late++;
    }
    node_frame_t tx;
    if (!n->operational && !startup(n)) {
        return; /* no SYNC before the nodes are operational */
    }
    send_encoded(n, node_tx_sync(n->tick, &tx), &tx);
    node_tick_begin(&n->node, n->tick);
}

int g4_node_all_operational(const g4_node_t *n)
{
    const uint8_t *hb = n->node.have_hb;
    return node_all_in_state(&n->node, NODE_NMT_OPERATIONAL) && hb[2] && hb[3] && hb[4];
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
    node_frame_t f;
    if (node_tx_torque_off(alive, &f) != 0) {
        return FDCAN_ERR_LENGTH;
    }
    return fdcan_send(can, mram, f.id, f.data, f.len);
}

/* the session on the board: START once everything has been fresh and ready for
 * G4_NODE_START_TICKS ticks (not while hold_start), the end of a repetition */
static void session_start(g4_node_t *n, ctl_inputs_t *in)
{
    const int ready = in->fresh == CTL_FRESH_ALL && in->drive_ready == (CTL_DRIVE1 | CTL_DRIVE2) &&
                      g4_node_all_operational(n);
    n->fresh_run = ready ? n->fresh_run + 1U : 0U;
    if (!n->running && !n->hold_start && n->fresh_run >= G4_NODE_START_TICKS) {
        in->cmd = CTL_CMD_START;
        n->starts++;
        n->running = 1U;
        n->seen_active = 0U;
    }
}

static void session_end(g4_node_t *n, const ctl_outputs_t *out)
{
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
}

void g4_node_tick_step(g4_node_t *n, const ctl_config_t *cfg, ctl_state_t *ctl, ctl_outputs_t *out)
{
    fdcan_poll_health(n->can, &n->health);
    fdcan_frame_t f;
    /* bounded: at most each FIFO's 3 elements are there */
    for (unsigned fifo = 0U; fifo < 2U; ++fifo) {
        for (unsigned i = 0; i < FDCAN_FIFO_ELEMS && fdcan_recv(n->can, n->mram, fifo, &f) == 1;
             ++i) {
            (void)node_rx(&n->node, f.id, f.data, (uint8_t)f.len);
        }
    }
    if (!n->operational) {
        /* the start-up: the heartbeats only, no ctl_step, drives off */
        n->su_now_us += (int64_t)n->tick_us;
        memset(out, 0, sizeof *out);
        return;
    }
    ctl_inputs_t in;
    node_tick(&n->node, &in);
    session_start(n, &in);
    ctl_step(cfg, ctl, &in, out);
    session_end(n, out);
    node_frame_t tx[2];
    const uint32_t k = node_tx(&n->node, &in, out, tx, 2U);
    for (uint32_t i = 0U; i < k; ++i) {
        send(n, &tx[i]);
    }
    if (k == 0U) {
        n->tx_errors++;
    }
    n->last_alive = (uint8_t)(n->tick & 15U);
    n->tick++;
}
