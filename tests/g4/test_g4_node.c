/*
 * test_g4_node.c — the bus node (firmware/node on FDCAN1) and the fault path on the FDCAN
 * register model: a tick sends SYNC, decodes the sensors' frames of that tick (E2E-checked),
 * runs ctl_step and sends Drive_Command (and every 100 ticks the heartbeat); the fault path
 * drives the enable pin low first, cancels pending frames and queues a torque-off command.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "canmsg.h"
#include "ctl.h"
#include "g4_fault.h"
#include "g4_model.h"
#include "g4_model_fdcan.h"
#include "g4_node.h"

#define FOFF(f) ((uint32_t)offsetof(fdcan_regs_t, f))

static mfd_t M;
static gpio_regs_t G;
static g4_periph_t GP;
static g4_node_t N;
static ctl_state_t S;
static ctl_config_t CFG;
static params_t P;
static const uint16_t k_ids0[] = {0x182, 0x183, 0x184};
static const uint16_t k_ids1[] = {0x702, 0x703, 0x704};

static int setup(void **state)
{
    (void)state;
    g4_model_reset();
    mfd_init(&M);
    memset(&G, 0, sizeof G);
    GP = (g4_periph_t){"GPIOB", &G, sizeof G, NULL, NULL, NULL};
    g4_model_add(&GP);
    const fdcan_config_t c = {
        170000000U, CANMSG_BITRATE, CANMSG_DATA_BITRATE, 800, 750, k_ids0, 3, k_ids1, 3};
    assert_int_equal(fdcan_init(&M.regs, M.mram, &c, NULL, NULL), FDCAN_OK);
    g4_node_init(&N, &M.regs, M.mram, 1000U);
    params_defaults(&P);
    ctl_cfg_error_t err;
    assert_int_equal(ctl_config_from_params(&P, &CFG, &err), 0);
    ctl_init(&CFG, &S);
    return 0;
}

static void push_sensors(uint8_t alive, uint32_t enc1, int bad_crc)
{
    uint8_t b[8];
    canmsg_drive1_feedback_t d1 = {.alive = alive, .enabled = 0, .encoder_count = enc1};
    assert_int_equal(canmsg_drive1_feedback_encode(b, sizeof b, &d1), CANMSG_OK);
    if (bad_crc) {
        b[0] ^= 0x5A;
    }
    mfd_push_rx(&M, 0, CANMSG_DRIVE1_FEEDBACK_ID, b, 8);
    canmsg_drive2_feedback_t d2 = {.alive = alive, .encoder_count = 7};
    assert_int_equal(canmsg_drive2_feedback_encode(b, sizeof b, &d2), CANMSG_OK);
    mfd_push_rx(&M, 0, CANMSG_DRIVE2_FEEDBACK_ID, b, 8);
    canmsg_ft_data_t ft = {.alive = alive, .valid = 1, .fx = 100, .fy = -50};
    assert_int_equal(canmsg_ft_data_encode(b, sizeof b, &ft), CANMSG_OK);
    mfd_push_rx(&M, 0, CANMSG_FT_DATA_ID, b, 8);
}

/* the three nodes' CANopen heartbeats (one byte: the NMT state) */
static void push_heartbeats(uint8_t state)
{
    const uint8_t b[1] = {state};
    mfd_push_rx(&M, 1, CANMSG_HEARTBEAT_DRIVE1_ID, b, 1);
    mfd_push_rx(&M, 1, CANMSG_HEARTBEAT_DRIVE2_ID, b, 1);
    mfd_push_rx(&M, 1, CANMSG_HEARTBEAT_FT_SENSOR_ID, b, 1);
}

static const mfd_tx_t *last_sent(uint32_t id)
{
    for (int i = M.n_sent - 1; i >= 0; --i) {
        if (((M.sent[i].e[0] >> 18) & 0x7FF) == id) {
            return &M.sent[i];
        }
    }
    return NULL;
}

static int count_sent(uint32_t id)
{
    int k = 0;
    for (int i = 0; i < M.n_sent; ++i) {
        k += ((M.sent[i].e[0] >> 18) & 0x7FF) == id;
    }
    return k;
}

/* the start-up (node_startup on the tick clock): listening while the nodes are pre-operational
 * is short, then NMT start with the pre-operational heartbeat; no SYNC, no ctl_step until all
 * three are operational */
static void bring_up(void)
{
    ctl_outputs_t out;
    g4_node_tick_start(&N); /* listening: nothing sent */
    assert_int_equal(M.n_sent, 0);
    push_heartbeats(127);
    g4_node_tick_step(&N, &CFG, &S, &out);
    assert_int_equal(out.drive_enable, 0);
    g4_node_tick_start(&N); /* all pre-operational: NMT start (node 0) + our heartbeat */
    const mfd_tx_t *nmt = last_sent(CANMSG_NMT_ID);
    assert_non_null(nmt);
    assert_int_equal(nmt->e[2] & 0xFFFFU, CANMSG_NMT_COMMAND_START);
    assert_non_null(last_sent(CANMSG_HEARTBEAT_CONTROLLER_ID));
    assert_null(last_sent(CANMSG_SYNC_ID));
    push_heartbeats(5);
    g4_node_tick_step(&N, &CFG, &S, &out);
    assert_int_equal(N.operational, 0);
    assert_int_equal(N.tick, 0);
    M.n_sent = 0;
}

static void test_one_tick(void **state)
{
    (void)state;
    ctl_outputs_t out;
    bring_up();
    g4_node_tick_start(&N); /* operational: tick 0's SYNC, no NMT start any more */
    assert_int_equal(N.operational, 1);
    assert_non_null(last_sent(CANMSG_SYNC_ID));
    assert_null(last_sent(CANMSG_NMT_ID));
    push_sensors(0, 12345, 0);
    g4_node_tick_step(&N, &CFG, &S, &out);
    assert_int_equal(N.node.got, CTL_FRESH_ALL);
    assert_int_equal(N.node.c.stale, 0);
    assert_int_equal(N.node.enc[0], 12345);
    assert_int_equal(N.node.force[0], 100);
    assert_int_equal(N.node.force[1], -50);
    assert_int_equal(N.node.c.crc_errors + N.node.c.alive_errors + N.node.c.malformed, 0);
    /* the command of tick 0: decodes with the E2E check, drives off while idle */
    const mfd_tx_t *c = last_sent(CANMSG_DRIVE_COMMAND_ID);
    assert_non_null(c);
    uint8_t b[8];
    memcpy(b, &c->e[2], 8);
    canmsg_drive_command_t cmd;
    can_e2e_state_t e2e;
    can_e2e_init(&e2e);
    can_e2e_status_t es;
    assert_int_equal(canmsg_drive_command_decode(&cmd, b, CANMSG_DRIVE_COMMAND_LEN, &e2e, &es),
                     CANMSG_OK);
    assert_int_equal(cmd.alive, 0);
    assert_int_equal(cmd.enable1 | cmd.enable2, 0);
    /* tick 0 is a heartbeat tick: the controller's operational heartbeat follows the command */
    const mfd_tx_t *h = last_sent(CANMSG_HEARTBEAT_CONTROLLER_ID);
    assert_non_null(h);
    assert_true(h > c);
    assert_int_equal(h->e[2] & 0xFFU, 5);
    assert_int_equal(N.tick, 1);
}

static void test_bad_and_late_frames(void **state)
{
    (void)state;
    ctl_outputs_t out;
    bring_up();
    g4_node_tick_start(&N);
    push_sensors(5, 1, 1); /* another tick's samples, drive 1 with a bad CRC */
    g4_node_tick_step(&N, &CFG, &S, &out);
    assert_int_equal(N.node.got, 0);
    assert_int_equal(N.node.c.crc_errors, 1);
    assert_int_equal(N.node.c.alive_errors, 2);
    assert_int_equal(N.node.c.stale, 3);
}

static int run_ticks(int n)
{
    ctl_outputs_t out;
    for (int k = 0; k < n; ++k) {
        g4_node_tick_start(&N);
        push_sensors((uint8_t)(N.tick & 15U), 1000U + N.tick, 0);
        if (N.tick % 100U == 0U) {
            push_heartbeats(5); /* Operational */
        }
        g4_node_tick_step(&N, &CFG, &S, &out);
        if (N.node.got != CTL_FRESH_ALL) {
            return -1;
        }
    }
    return 0;
}

/* START after G4_NODE_START_TICKS ticks with everything fresh, not while hold_start is set
 * (the port is saving the ILC table of the last repetition) */
static void test_start_and_hold(void **state)
{
    (void)state;
    bring_up();
    assert_int_equal(run_ticks(G4_NODE_START_TICKS - 1), 0);
    assert_int_equal(N.starts, 0);
    assert_int_equal(g4_node_all_operational(&N), 1);
    assert_int_equal(N.node.node_state[4], 5); /* FTSensor, node id 4 */
    N.hold_start = 1;
    assert_int_equal(run_ticks(5), 0);
    assert_int_equal(N.starts, 0);
    N.hold_start = 0;
    assert_int_equal(run_ticks(1), 0);
    assert_int_equal(N.starts, 1);
    /* these made-up encoder counts put joint 2 outside its workspace limits (SUP_FAULT_WORKSPACE
     * at once): the repetition ends, and the node holds the next START again */
    if (!N.running) {
        assert_int_equal(N.reps_done, 1);
        assert_int_equal(N.hold_start, 1);
    }
    assert_int_equal(count_sent(CANMSG_NMT_ID), 0); /* none after the start-up */
    assert_int_equal(N.node.c.stale + N.node.c.crc_errors + N.node.c.alive_errors + N.node.c.malformed + N.tx_errors, 0);
}

/* the filters come from the DBC's table: exactly the frames the other nodes send */
static void test_accept_ids_from_dbc(void **state)
{
    (void)state;
    uint16_t ids[CANMSG_COUNT];
    uint32_t n = g4_node_accept_ids(ids, CANMSG_COUNT, 1); /* every tick: RX FIFO 0 */
    assert_int_equal(n, 3);
    for (uint32_t i = 0; i < n; ++i) {
        assert_int_equal(ids[i], k_ids0[i]);
    }
    n = g4_node_accept_ids(ids, CANMSG_COUNT, 0); /* the heartbeats: RX FIFO 1 */
    assert_int_equal(n, 3);
    for (uint32_t i = 0; i < n; ++i) {
        assert_int_equal(ids[i], k_ids1[i]);
    }
    assert_int_equal(g4_node_accept_ids(ids, 2, 1), 2); /* bounded by max */
}

/* a heartbeat tick brings 6 frames: with one 3-element FIFO half of them would be lost (the
 * sensor frames among them); in two FIFOs none is, and no START without Operational */
static void test_heartbeat_tick_and_late_frames(void **state)
{
    (void)state;
    ctl_outputs_t out;
    bring_up();
    g4_node_tick_start(&N);
    push_sensors(0, 5, 0);
    push_heartbeats(127); /* pre-operational */
    g4_node_tick_step(&N, &CFG, &S, &out);
    assert_int_equal(N.node.got, CTL_FRESH_ALL);
    assert_int_equal(N.node.have_hb[2] + N.node.have_hb[3] + N.node.have_hb[4], 3);
    assert_int_equal(N.node.node_state[2], 127); /* Drive1, node id 2 */
    assert_int_equal(g4_node_all_operational(&N), 0);
    assert_int_equal(N.health.rx_lost, 0);
    /* a sensor frame after the deadline: dropped at the next tick's start, counted late */
    uint8_t b[8];
    canmsg_ft_data_t ft = {.alive = 0, .valid = 1};
    assert_int_equal(canmsg_ft_data_encode(b, sizeof b, &ft), CANMSG_OK);
    mfd_push_rx(&M, 0, CANMSG_FT_DATA_ID, b, 8);
    g4_node_tick_start(&N);
    assert_int_equal(N.late, 1);
    assert_int_equal(FDCAN_RXF0S_F0FL(M.regs.RXF0S), 0);
    /* never Operational: no START however long everything is fresh */
    for (int k = 0; k < 150; ++k) {
        if (k > 0) {
            g4_node_tick_start(&N);
        }
        push_sensors((uint8_t)(N.tick & 15U), 5, 0);
        g4_node_tick_step(&N, &CFG, &S, &out);
    }
    assert_int_equal(N.starts, 0);
}

/* nodes that never answer: the start-up listens 8 s, sends NMT start every 100 ms, times out
 * at 10 s and begins again; no SYNC, no ctl_step, drives off all along */
static void test_startup_timeout_restarts(void **state)
{
    (void)state;
    ctl_outputs_t out;
    memset(&out, 0xFF, sizeof out);
    for (uint32_t k = 0; k < 10002U; ++k) {
        g4_node_tick_start(&N);
        g4_node_tick_step(&N, &CFG, &S, &out);
    }
    assert_int_equal(out.drive_enable, 0);
    assert_int_equal(N.operational, 0);
    assert_int_equal(N.startup_timeouts, 1);
    assert_int_equal(N.tick, 0);
    assert_int_equal(count_sent(CANMSG_SYNC_ID), 0);
    assert_int_equal(count_sent(CANMSG_DRIVE_COMMAND_ID), 0);
    /* NMT from 8.0 s to 10.0 s every 100 ms: 21 */
    assert_int_equal(count_sent(CANMSG_NMT_ID), 21);
}

static void test_fault_torque_off(void **state)
{
    (void)state;
    G.ODR = 1U << G4_DRV_EN_PIN;
    M.stall_tx = 1;
    const uint8_t d[1] = {0};
    assert_int_equal(fdcan_send(&M.regs, M.mram, CANMSG_DRIVE_COMMAND_ID, d, 1), FDCAN_OK);
    const g4_fault_ctx_t fc = {&G, G4_DRV_EN_PIN, &M.regs, M.mram, 3};
    const int from = g4_log_n;
    M.n_sent = 0;
    M.stall_tx = 0;
    assert_int_equal(g4_fault_torque_off(&fc), FDCAN_OK);
    /* first the pin (BSRR reset half), then the pending frame cancelled, then the command */
    assert_string_equal(g4_log[from].periph, "GPIOB");
    assert_int_equal(g4_log[from].val, 1U << (G4_DRV_EN_PIN + 16));
    const int i_cancel = g4_log_find("FDCAN", FOFF(TXBCR), 1, 1, from);
    const int i_bar = g4_log_find("FDCAN", FOFF(TXBAR), 0, 0, from);
    assert_true(i_cancel > from && i_bar > i_cancel);
    const mfd_tx_t *c = last_sent(CANMSG_DRIVE_COMMAND_ID);
    assert_non_null(c);
    uint8_t b[8];
    memcpy(b, &c->e[2], 8);
    canmsg_drive_command_t cmd;
    assert_int_equal(canmsg_drive_command_unpack(&cmd, b, CANMSG_DRIVE_COMMAND_LEN), CANMSG_OK);
    assert_int_equal(cmd.alive, 4); /* the next counter: the drives accept it */
    assert_int_equal(cmd.enable1 | cmd.enable2, 0);
    assert_int_equal(cmd.duty1 | cmd.duty2, 0);
    /* without a running FDCAN only the pin */
    const g4_fault_ctx_t pin_only = {&G, G4_DRV_EN_PIN, NULL, NULL, 0};
    assert_int_equal(g4_fault_torque_off(&pin_only), FDCAN_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_one_tick, setup),
        cmocka_unit_test_setup(test_bad_and_late_frames, setup),
        cmocka_unit_test_setup(test_start_and_hold, setup),
        cmocka_unit_test_setup(test_accept_ids_from_dbc, setup),
        cmocka_unit_test_setup(test_heartbeat_tick_and_late_frames, setup),
        cmocka_unit_test_setup(test_startup_timeout_restarts, setup),
        cmocka_unit_test_setup(test_fault_torque_off, setup),
    };
    return cmocka_run_group_tests_name("g4_node", tests, NULL, NULL);
}
