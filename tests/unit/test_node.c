/*
 * test_node.c — the controller's bus protocol (firmware/node, docs/node.md) as a state machine,
 * without transport or clock: stale inputs, E2E CRC errors, alive-counter jumps and lost
 * frames, the heartbeat's timing, the NMT start-up sequence, the frames it encodes.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "canmsg.h"
#include "ctl.h"
#include "node.h"

static node_state_t N;

static int setup(void **state)
{
    (void)state;
    const node_config_t cfg = {.mode = 3U};
    node_init(&cfg, &N);
    return 0;
}

static node_rx_result_t rx_drive(unsigned j, uint8_t alive, uint32_t enc, uint8_t fault,
                                 int bad_crc)
{
    uint8_t b[8];
    if (j == 0U) {
        const canmsg_drive1_feedback_t m = {
            .alive = alive, .enabled = 1, .fault = fault, .encoder_count = enc};
        assert_int_equal(canmsg_drive1_feedback_encode(b, sizeof b, &m), CANMSG_OK);
    } else {
        const canmsg_drive2_feedback_t m = {
            .alive = alive, .enabled = 0, .fault = fault, .encoder_count = enc};
        assert_int_equal(canmsg_drive2_feedback_encode(b, sizeof b, &m), CANMSG_OK);
    }
    if (bad_crc) {
        b[0] ^= 0x5A;
    }
    return node_rx(&N, j == 0U ? CANMSG_DRIVE1_FEEDBACK_ID : CANMSG_DRIVE2_FEEDBACK_ID, b, 8);
}

static node_rx_result_t rx_ft(uint8_t alive, int16_t fx, int16_t fy, uint8_t valid)
{
    uint8_t b[8];
    const canmsg_ft_data_t m = {.alive = alive, .valid = valid, .fx = fx, .fy = fy};
    assert_int_equal(canmsg_ft_data_encode(b, sizeof b, &m), CANMSG_OK);
    return node_rx(&N, CANMSG_FT_DATA_ID, b, 8);
}

static void rx_heartbeats(uint8_t state)
{
    const uint8_t b[1] = {state};
    assert_int_equal(node_rx(&N, CANMSG_HEARTBEAT_DRIVE1_ID, b, 1).status, NODE_RX_OK);
    assert_int_equal(node_rx(&N, CANMSG_HEARTBEAT_DRIVE2_ID, b, 1).status, NODE_RX_OK);
    assert_int_equal(node_rx(&N, CANMSG_HEARTBEAT_FT_SENSOR_ID, b, 1).status, NODE_RX_OK);
}

/* one tick with all three answers of tick k */
static void full_tick(uint32_t k, ctl_inputs_t *in)
{
    node_tick_begin(&N, k);
    assert_int_equal(rx_drive(0, (uint8_t)(k & 15U), 1000U + k, 0, 0).status, NODE_RX_OK);
    assert_int_equal(rx_drive(1, (uint8_t)(k & 15U), 2000U + k, 0, 0).status, NODE_RX_OK);
    assert_int_equal(rx_ft((uint8_t)(k & 15U), 100, -50, 1).status, NODE_RX_OK);
    assert_true(node_tick_complete(&N));
    node_tick(&N, in);
}

static void test_inputs_of_a_tick(void **state)
{
    (void)state;
    ctl_inputs_t in;
    full_tick(0, &in);
    assert_int_equal(in.tick, 0);
    assert_int_equal(in.fresh, CTL_FRESH_ALL);
    assert_int_equal(in.enc_raw[0], 1000);
    assert_int_equal(in.enc_raw[1], 2000);
    assert_int_equal(in.force_raw[0], 100);
    assert_int_equal(in.force_raw[1], -50);
    assert_int_equal(in.drive_ready, CTL_DRIVE1 | CTL_DRIVE2);
    assert_int_equal(in.drive_on, CTL_DRIVE1); /* drive 2 reports Enabled = 0 */
    assert_int_equal(in.mode, 3);
    assert_int_equal(in.cmd, CTL_CMD_NONE);
    assert_int_equal(N.c.rx, 3);
    assert_int_equal(N.c.stale + N.c.crc_errors + N.c.alive_errors + N.c.lost + N.c.malformed, 0);
}

/* a sample that does not come is stale: the input keeps the last value, without its fresh bit */
static void test_stale_input(void **state)
{
    (void)state;
    ctl_inputs_t in;
    full_tick(0, &in);
    node_tick_begin(&N, 1);
    assert_int_equal(rx_drive(0, 1, 1111, 0, 0).status, NODE_RX_OK);
    assert_int_equal(rx_ft(1, 7, 8, 1).status, NODE_RX_OK);
    assert_false(node_tick_complete(&N));
    assert_int_equal(N.answered, NODE_S_D1 | NODE_S_FT);
    node_tick(&N, &in);
    assert_int_equal(N.c.stale, 1);
    assert_int_equal(in.fresh, CTL_FRESH_ENC1 | CTL_FRESH_FORCE);
    assert_int_equal(in.enc_raw[1], 2000); /* tick 0's */
    assert_int_equal(in.enc_raw[0], 1111);
    /* an invalid F/T sample is accepted by E2E but not fresh */
    node_tick_begin(&N, 2);
    assert_int_equal(rx_ft(2, 9, 9, 0).status, NODE_RX_INVALID);
    node_tick(&N, &in);
    assert_int_equal(N.c.stale, 4);
    assert_int_equal(in.fresh, 0);
    assert_int_equal(in.force_raw[0], 7);
    /* a drive that reports a fault is not ready */
    node_tick_begin(&N, 2);
    assert_int_equal(rx_drive(1, 2, 5, 1, 0).status, NODE_RX_OK);
    node_tick(&N, &in);
    assert_int_equal(in.drive_ready, CTL_DRIVE1);
}

/* a bad CRC: rejected, counted, named; the sample stays stale though the plant answered */
static void test_e2e_crc_error(void **state)
{
    (void)state;
    ctl_inputs_t in;
    node_tick_begin(&N, 0);
    const node_rx_result_t r = rx_drive(0, 0, 42, 0, 1);
    assert_int_equal(r.status, NODE_RX_E2E);
    assert_int_equal(r.e2e, CAN_E2E_BAD_CRC);
    assert_true(node_rx_rejected(r));
    assert_string_equal(node_rx_reason(r), "bad-crc");
    assert_int_equal(N.c.crc_errors, 1);
    assert_int_equal(N.got, 0);
    assert_int_equal(N.answered, NODE_S_D1);
    node_tick(&N, &in);
    assert_int_equal(in.fresh & CTL_FRESH_ENC1, 0);
    assert_int_equal(in.enc_raw[0], 0);
    assert_int_equal(N.c.stale, 3);
    /* a wrong length is malformed, not a CRC error */
    const uint8_t b[3] = {0, 0, 0};
    const node_rx_result_t m = node_rx(&N, CANMSG_FT_DATA_ID, b, 3);
    assert_int_equal(m.status, NODE_RX_MALFORMED);
    assert_int_equal(N.c.malformed, 1);
    assert_int_equal(N.c.crc_errors, 1);
}

/* the alive counter: a step of 2 is accepted with one frame lost; a jump beyond the DBC's
 * max_delta (2) is rejected; a good frame of another tick is no sample of this one */
static void test_alive_counter_jump(void **state)
{
    (void)state;
    ctl_inputs_t in;
    full_tick(0, &in);
    full_tick(1, &in);
    /* tick 2's answers lost on the bus, tick 3 comes */
    node_tick_begin(&N, 3);
    const node_rx_result_t r3 = rx_drive(0, 3, 3, 0, 0);
    assert_int_equal(r3.status, NODE_RX_OK);
    assert_int_equal(r3.e2e, CAN_E2E_OK_SOME_LOST);
    assert_int_equal(N.c.lost, 1);
    assert_int_equal(N.c.alive_errors, 0);
    /* drive 2 jumps from 1 to 6: wrong sequence */
    node_tick_begin(&N, 6);
    const node_rx_result_t r6 = rx_drive(1, 6, 6, 0, 0);
    assert_int_equal(r6.status, NODE_RX_E2E);
    assert_int_equal(r6.e2e, CAN_E2E_WRONG_SEQUENCE);
    assert_string_equal(node_rx_reason(r6), "wrong-sequence");
    assert_int_equal(N.c.alive_errors, 1);
    assert_int_equal(N.got & NODE_S_D2, 0);
    /* the F/T answers tick 2 during tick 6: E2E accepts it, but it is late */
    const node_rx_result_t late = rx_ft(2, 1, 1, 1);
    assert_int_equal(late.status, NODE_RX_OTHER_TICK);
    assert_string_equal(node_rx_reason(late), "sample of another tick");
    assert_int_equal(N.c.alive_errors, 2);
    assert_int_equal(N.got & NODE_S_FT, 0);
    assert_int_equal(N.answered & NODE_S_FT, NODE_S_FT);
    /* the same frame again: a repeated counter */
    const node_rx_result_t rep = rx_ft(2, 1, 1, 1);
    assert_int_equal(rep.e2e, CAN_E2E_REPEATED);
    assert_int_equal(N.c.alive_errors, 3);
}

/* Drive_Command every tick, the operational heartbeat every NODE_HEARTBEAT_TICKS ticks */
static void test_heartbeat_timing(void **state)
{
    (void)state;
    ctl_inputs_t in;
    ctl_outputs_t out;
    memset(&out, 0, sizeof out);
    node_frame_t tx[4];
    uint32_t beats = 0U, first = 0U, second = 0U;
    for (uint32_t k = 0; k < 250U; ++k) {
        node_tick_begin(&N, k);
        node_tick(&N, &in);
        const uint32_t n = node_tx(&N, &in, &out, tx, 4);
        assert_true(n == 1U || n == 2U);
        assert_int_equal(tx[0].id, CANMSG_DRIVE_COMMAND_ID);
        if (n == 2U) {
            assert_int_equal(tx[1].id, CANMSG_HEARTBEAT_CONTROLLER_ID);
            assert_int_equal(tx[1].len, 1);
            assert_int_equal(tx[1].data[0], NODE_NMT_OPERATIONAL);
            second = first;
            first = k;
            beats++;
        }
    }
    assert_int_equal(beats, 3); /* ticks 0, 100, 200 */
    assert_int_equal(first, 200);
    assert_int_equal(second, 100);
    /* with room for one frame only the command */
    node_tick_begin(&N, 300);
    assert_int_equal(node_tx(&N, &in, &out, tx, 1), 1);
}

/* the command carries the outputs, the tick's alive counter and the fault reset of RESET */
static void test_command_and_sync_frames(void **state)
{
    (void)state;
    ctl_inputs_t in;
    ctl_outputs_t out;
    memset(&out, 0, sizeof out);
    out.drive_enable = CTL_DRIVE2;
    out.duty[0] = -1234;
    out.duty[1] = 4321;
    node_tick_begin(&N, 21);
    node_tick(&N, &in);
    in.cmd = CTL_CMD_RESET;
    node_frame_t tx[2];
    assert_int_equal(node_tx(&N, &in, &out, tx, 2), 1);
    canmsg_drive_command_t c;
    can_e2e_state_t e2e;
    can_e2e_init(&e2e);
    can_e2e_status_t es;
    assert_int_equal(canmsg_drive_command_decode(&c, tx[0].data, tx[0].len, &e2e, &es), CANMSG_OK);
    assert_int_equal(c.alive, 21 & 15);
    assert_int_equal(c.enable1, 0);
    assert_int_equal(c.enable2, 1);
    assert_int_equal(c.fault_reset, 1);
    assert_int_equal(c.duty1, -1234);
    assert_int_equal(c.duty2, 4321);
    node_frame_t f;
    assert_int_equal(node_tx_torque_off(22, &f), 0);
    assert_int_equal(canmsg_drive_command_decode(&c, f.data, f.len, &e2e, &es), CANMSG_OK);
    assert_int_equal(c.enable1 | c.enable2 | c.fault_reset, 0);
    assert_int_equal(c.duty1 | c.duty2, 0);
    /* CiA 301's SYNC counter 1..240 */
    assert_int_equal(node_tx_sync(0, &f), 0);
    assert_int_equal(f.id, CANMSG_SYNC_ID);
    assert_int_equal(f.data[0], 1);
    assert_int_equal(node_tx_sync(239, &f), 0);
    assert_int_equal(f.data[0], 240);
    assert_int_equal(node_tx_sync(240, &f), 0);
    assert_int_equal(f.data[0], 1);
}

/* frames this node never takes: unknown ids, and the controller's own frames */
static void test_foreign_frames(void **state)
{
    (void)state;
    const uint8_t b[8] = {0};
    node_rx_result_t r = node_rx(&N, 0x555, b, 8);
    assert_int_equal(r.status, NODE_RX_UNKNOWN_ID);
    assert_string_equal(node_rx_reason(r), "unknown id");
    r = node_rx(&N, CANMSG_SYNC_ID, b, 1);
    assert_int_equal(r.status, NODE_RX_OWN_FRAME);
    assert_int_equal(N.c.malformed, 2);
    assert_int_equal(N.c.rx, 2);
    node_count_transport(&N, 3, 4);
    assert_int_equal(N.c.lost, 3);
    assert_int_equal(N.c.malformed, 6);
}

static uint32_t startup_at(int64_t t, node_su_t want)
{
    node_frame_t tx[2];
    uint32_t n = 99U;
    assert_int_equal(node_startup(&N, t, tx, 2, &n), want);
    if (n == 2U) {
        assert_int_equal(tx[0].id, CANMSG_NMT_ID);
        assert_int_equal(tx[0].data[0], CANMSG_NMT_COMMAND_START);
        assert_int_equal(tx[0].data[1], 0); /* all nodes */
        assert_int_equal(tx[1].id, CANMSG_HEARTBEAT_CONTROLLER_ID);
        assert_int_equal(tx[1].data[0], NODE_NMT_PREOP);
    }
    return n;
}

/* NMT start-up: listen for the pre-operational heartbeats, NMT start then every 100 ms, at once
 * (10 ms apart at most) for a node that says it is not operational, done when all three are */
static void test_nmt_startup_sequence(void **state)
{
    (void)state;
    const int64_t t0 = 5000000;
    node_startup_begin(&N, t0);
    assert_int_equal(startup_at(t0, NODE_SU_BUSY), 0); /* listening */
    assert_int_equal(startup_at(t0 + 300000, NODE_SU_BUSY), 0);
    rx_heartbeats(NODE_NMT_PREOP);
    assert_int_equal(startup_at(t0 + 310000, NODE_SU_BUSY), 2); /* all pre-operational */
    assert_int_equal(startup_at(t0 + 311000, NODE_SU_BUSY), 0);
    assert_int_equal(startup_at(t0 + 409000, NODE_SU_BUSY), 0);
    assert_int_equal(startup_at(t0 + 410000, NODE_SU_BUSY), 2); /* 100 ms retry */
    assert_int_equal(node_startup_wait_us(&N, t0 + 410000), NODE_STARTUP_POLL_US);
    /* drive 2 boots again: its boot-up heartbeat asks for a start 10 ms after the last */
    const uint8_t boot[1] = {NODE_NMT_BOOT_UP};
    const uint8_t op[1] = {NODE_NMT_OPERATIONAL};
    assert_int_equal(node_rx(&N, CANMSG_HEARTBEAT_DRIVE1_ID, op, 1).status, NODE_RX_OK);
    assert_int_equal(node_rx(&N, CANMSG_HEARTBEAT_DRIVE2_ID, boot, 1).status, NODE_RX_OK);
    assert_int_equal(node_startup_wait_us(&N, t0 + 414000), 6000);
    assert_int_equal(startup_at(t0 + 414000, NODE_SU_BUSY), 0);
    assert_int_equal(startup_at(t0 + 420000, NODE_SU_BUSY), 2);
    assert_int_equal(N.node_state[2], NODE_NMT_OPERATIONAL);
    assert_int_equal(N.node_state[3], NODE_NMT_BOOT_UP);
    rx_heartbeats(NODE_NMT_OPERATIONAL);
    assert_int_equal(startup_at(t0 + 421000, NODE_SU_DONE), 0);
    assert_true(node_all_in_state(&N, NODE_NMT_OPERATIONAL));
    /* after the start-up a non-operational heartbeat asks for nothing */
    assert_int_equal(node_rx(&N, CANMSG_HEARTBEAT_DRIVE2_ID, boot, 1).status, NODE_RX_OK);
    assert_int_equal(N.su_not_operational, 0);
}

/* nodes that never answer: NMT start after the 8 s of listening, then the 10 s time-out */
static void test_nmt_startup_timeout(void **state)
{
    (void)state;
    node_startup_begin(&N, 0);
    assert_int_equal(startup_at(NODE_LISTEN_MAX_US - 1, NODE_SU_BUSY), 0);
    assert_int_equal(startup_at(NODE_LISTEN_MAX_US, NODE_SU_BUSY), 2);
    assert_int_equal(startup_at(NODE_STARTUP_TIMEOUT_US, NODE_SU_BUSY), 2);
    assert_int_equal(startup_at(NODE_STARTUP_TIMEOUT_US + 1, NODE_SU_TIMEOUT), 0);
    assert_int_equal(N.have_hb[2] + N.have_hb[3] + N.have_hb[4], 0);
    /* a malformed heartbeat is no state */
    const uint8_t two[2] = {5, 5};
    assert_int_equal(node_rx(&N, CANMSG_HEARTBEAT_FT_SENSOR_ID, two, 2).status, NODE_RX_MALFORMED);
    assert_int_equal(N.have_hb[4], 0);
    assert_int_equal(node_heartbeat_node(CANMSG_HEARTBEAT_FT_SENSOR_ID), 4);
    assert_int_equal(node_heartbeat_node(CANMSG_FT_DATA_ID), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_inputs_of_a_tick, setup),
        cmocka_unit_test_setup(test_stale_input, setup),
        cmocka_unit_test_setup(test_e2e_crc_error, setup),
        cmocka_unit_test_setup(test_alive_counter_jump, setup),
        cmocka_unit_test_setup(test_heartbeat_timing, setup),
        cmocka_unit_test_setup(test_command_and_sync_frames, setup),
        cmocka_unit_test_setup(test_foreign_frames, setup),
        cmocka_unit_test_setup(test_nmt_startup_sequence, setup),
        cmocka_unit_test_setup(test_nmt_startup_timeout, setup),
    };
    return cmocka_run_group_tests_name("node", tests, NULL, NULL);
}
