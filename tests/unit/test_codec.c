/*
 * test_codec.c — the codec generated from hil/bus/scara.dbc ($(BUILD)/gen/bus/canmsg.[ch]).
 *
 * Oracle: byte vectors encoded by cantools 45.1 from the same DBC (raw values), with the CRC
 * byte computed by crccheck's Crc8SaeJ1850 over data id + payload.  The random cross-check
 * against cantools over every message is tests/hil/test_codec_cantools.py.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "canmsg.h"

/* The CANopen frames (CiA 301, no E2E): SYNC = its counter byte, NMT = command specifier +
 * node id, heartbeat = the NMT state byte; decode = unpack, the E2E state untouched. */
static void test_canopen_vectors(void **state)
{
    (void)state;
    uint8_t buf[8];
    memset(buf, 0xEE, sizeof buf);
    canmsg_sync_t m = {.counter = 240};
    assert_int_equal(canmsg_sync_encode(buf, sizeof buf, &m), CANMSG_OK);
    assert_int_equal(buf[0], 0xF0);
    assert_int_equal(buf[1], 0xEE); /* nothing written past the frame */
    canmsg_sync_t r;
    can_e2e_state_t e2e;
    can_e2e_init(&e2e);
    const can_e2e_state_t e2e0 = e2e;
    can_e2e_status_t es = CAN_E2E_BAD_CRC;
    assert_int_equal(canmsg_sync_decode(&r, buf, 1, &e2e, &es), CANMSG_OK);
    assert_int_equal(es, CAN_E2E_OK);
    assert_int_equal(r.counter, 240);
    assert_memory_equal(&e2e, &e2e0, sizeof e2e); /* no E2E on SYNC */
    /* the counter runs 1..240 (CiA 301 overflow value 240): 0 and 241 are refused */
    const uint8_t c0 = 0, c241 = 241;
    assert_int_equal(canmsg_sync_decode(&r, &c0, 1, &e2e, &es), CANMSG_ERR_RANGE);
    assert_int_equal(canmsg_sync_decode(&r, &c241, 1, &e2e, &es), CANMSG_ERR_RANGE);
    assert_int_equal(canmsg_sync_decode(&r, buf, 2, &e2e, &es), CANMSG_ERR_LENGTH);
    canmsg_nmt_t n = {.command = CANMSG_NMT_COMMAND_STOP, .node = 0};
    assert_int_equal(canmsg_nmt_encode(buf, sizeof buf, &n), CANMSG_OK);
    assert_int_equal(buf[0], 0x02);
    assert_int_equal(buf[1], 0x00);
    n = (canmsg_nmt_t){.command = CANMSG_NMT_COMMAND_START, .node = 3};
    assert_int_equal(canmsg_nmt_encode(buf, sizeof buf, &n), CANMSG_OK);
    assert_int_equal(buf[0], 0x01);
    assert_int_equal(buf[1], 0x03);
    canmsg_heartbeat_ft_sensor_t h = {.state = CANMSG_HEARTBEAT_FT_SENSOR_STATE_PRE_OPERATIONAL};
    assert_int_equal(canmsg_heartbeat_ft_sensor_encode(buf, sizeof buf, &h), CANMSG_OK);
    assert_int_equal(buf[0], 0x7F);
    assert_int_equal(CANMSG_SYNC_LEN, 1);
    assert_int_equal(CANMSG_NMT_LEN, 2);
    assert_int_equal(CANMSG_HEARTBEAT_DRIVE1_LEN, 1);
    assert_int_equal(CANMSG_SYNC_E2E, 0);
    assert_int_equal(CANMSG_FT_DATA_E2E, 1);
}

static void test_ft_signed_vector(void **state)
{
    (void)state;
    const uint8_t want[8] = {0xE1, 0x5F, 0xFF, 0xFF, 0x00, 0x80, 0xEF, 0xBE};
    canmsg_ft_data_t m = {.alive = 15, .valid = 1, .saturated = 0, .fault = 1, .fx = -1,
                          .fy = INT16_MIN, .sample_index = 0xBEEF};
    uint8_t buf[8];
    assert_int_equal(canmsg_ft_data_encode(buf, sizeof buf, &m), CANMSG_OK);
    assert_memory_equal(buf, want, 8);
    canmsg_ft_data_t r;
    assert_int_equal(canmsg_ft_data_unpack(&r, want, 8), CANMSG_OK);
    assert_int_equal(r.fx, -1);
    assert_int_equal(r.fy, INT16_MIN);
    assert_int_equal(r.sample_index, 0xBEEF);
    assert_int_equal(r.valid, 1);
    assert_int_equal(r.fault, 1);
    assert_int_equal(r.saturated, 0);
}

static void test_drive_vectors(void **state)
{
    (void)state;
    const uint8_t d1[8] = {0x9C, 0x55, 0xEF, 0xBE, 0xAD, 0xDE, 0xFE, 0xFF};
    const uint8_t cmd[6] = {0x60, 0x33, 0x00, 0x80, 0xFF, 0x7F};
    canmsg_drive1_feedback_t fb = {.alive = 5, .enabled = 1, .current_limit = 1,
                                   .encoder_count = 0xDEADBEEFu, .current = -2};
    uint8_t buf[8];
    assert_int_equal(canmsg_drive1_feedback_encode(buf, 8, &fb), CANMSG_OK);
    assert_memory_equal(buf, d1, 8);
    canmsg_drive_command_t c = {.alive = 3, .enable1 = 1, .enable2 = 1, .fault_reset = 0,
                                .duty1 = INT16_MIN, .duty2 = INT16_MAX};
    assert_int_equal(canmsg_drive_command_encode(buf, 8, &c), CANMSG_OK);
    assert_memory_equal(buf, cmd, 6);
    /* drive 1's frame is not a valid drive 2 frame (different data id) */
    canmsg_drive2_feedback_t f2;
    memset(&f2, 0x5A, sizeof f2);
    const canmsg_drive2_feedback_t before = f2;
    can_e2e_state_t e2e;
    can_e2e_init(&e2e);
    can_e2e_status_t es;
    assert_int_equal(canmsg_drive2_feedback_decode(&f2, d1, 8, &e2e, &es), CANMSG_ERR_E2E);
    assert_int_equal(es, CAN_E2E_BAD_CRC);
    assert_memory_equal(&f2, &before, sizeof f2); /* untouched */
}

static void test_range_checks(void **state)
{
    (void)state;
    uint8_t buf[8];
    memset(buf, 0xAA, sizeof buf);
    /* NMT command outside its value table: refused, buffer untouched */
    canmsg_nmt_t n = {.command = 3, .node = 0};
    assert_int_equal(canmsg_nmt_check(&n), 0);
    assert_int_equal(canmsg_nmt_encode(buf, sizeof buf, &n), CANMSG_ERR_RANGE);
    for (int i = 0; i < 8; i++) {
        assert_int_equal(buf[i], 0xAA);
    }
    n.command = CANMSG_NMT_COMMAND_START;
    n.node = 128; /* > 127 */
    assert_int_equal(canmsg_nmt_check(&n), 1);
    n.node = 2;
    assert_int_equal(canmsg_nmt_check(&n), -1);
    assert_int_equal(canmsg_nmt_encode(buf, sizeof buf, &n), CANMSG_OK);
    /* 4-bit and 1-bit fields */
    canmsg_ft_data_t s = {.alive = 16};
    assert_int_equal(canmsg_ft_data_pack(buf, sizeof buf, &s), CANMSG_ERR_RANGE);
    canmsg_drive_command_t c = {.alive = 1, .enable1 = 2};
    assert_int_equal(canmsg_drive_command_check(&c), 2);
    /* a received frame with a value outside its table is refused by unpack */
    uint8_t hb[1] = {0x05};
    canmsg_heartbeat_drive1_t h;
    assert_int_equal(canmsg_heartbeat_drive1_unpack(&h, hb, 1), CANMSG_OK);
    assert_int_equal(h.state, CANMSG_HEARTBEAT_DRIVE1_STATE_OPERATIONAL);
    hb[0] = 6;
    memset(&h, 0, sizeof h);
    assert_int_equal(canmsg_heartbeat_drive1_unpack(&h, hb, 1), CANMSG_ERR_RANGE);
    assert_int_equal(h.state, 0); /* untouched */
}

static void test_lengths(void **state)
{
    (void)state;
    uint8_t buf[8] = {0};
    canmsg_drive_command_t s = {.alive = 1};
    assert_int_equal(canmsg_drive_command_pack(buf, 5, &s), CANMSG_ERR_LENGTH);
    assert_int_equal(canmsg_drive_command_unpack(&s, buf, 7), CANMSG_ERR_LENGTH);
    can_e2e_state_t e2e;
    can_e2e_init(&e2e);
    can_e2e_status_t es;
    assert_int_equal(canmsg_drive_command_decode(&s, buf, 5, &e2e, &es), CANMSG_ERR_LENGTH);
    assert_int_equal(es, CAN_E2E_BAD_LENGTH);
}

static void test_e2e_stale_through_decode(void **state)
{
    (void)state;
    can_e2e_state_t e2e;
    can_e2e_init(&e2e);
    can_e2e_status_t es;
    uint8_t buf[8];
    canmsg_ft_data_t m = {.alive = 4, .valid = 1, .fx = 100, .fy = -100, .sample_index = 7};
    canmsg_ft_data_t r;
    assert_int_equal(canmsg_ft_data_encode(buf, 8, &m), CANMSG_OK);
    assert_int_equal(canmsg_ft_data_decode(&r, buf, 8, &e2e, &es), CANMSG_OK);
    assert_int_equal(canmsg_ft_data_decode(&r, buf, 8, &e2e, &es), CANMSG_ERR_E2E);
    assert_int_equal(es, CAN_E2E_REPEATED);
    m.alive = 5;
    assert_int_equal(canmsg_ft_data_encode(buf, 8, &m), CANMSG_OK);
    buf[3] ^= 0x10; /* corrupt Fx */
    assert_int_equal(canmsg_ft_data_decode(&r, buf, 8, &e2e, &es), CANMSG_ERR_E2E);
    assert_int_equal(es, CAN_E2E_BAD_CRC);
    assert_int_equal(e2e.crc_errors, 1);
    assert_int_equal(e2e.repeated, 1);
}

static void test_table(void **state)
{
    (void)state;
    assert_int_equal(canmsg_find(0x184), CANMSG_IDX_FT_DATA);
    assert_int_equal(canmsg_find(0x185), -1);
    const canmsg_info_t *i = canmsg_info(CANMSG_IDX_FT_DATA);
    assert_non_null(i);
    assert_string_equal(i->name, "FT_Data");
    assert_int_equal(i->len, 8);
    assert_int_equal(i->cycle_ms, 1);
    assert_int_equal(i->e2e.data_id, CANMSG_FT_DATA_DATA_ID);
    assert_true(i->fd);
    assert_null(canmsg_info(CANMSG_COUNT));
    const uint8_t ft[8] = {0xE1, 0x5F, 0xFF, 0xFF, 0x00, 0x80, 0xEF, 0xBE};
    assert_int_equal(canmsg_get_raw(CANMSG_IDX_FT_DATA, 5, ft), -1);     /* Fx */
    assert_int_equal(canmsg_get_raw(CANMSG_IDX_FT_DATA, 6, ft), -32768); /* Fy */
    assert_int_equal(canmsg_get_raw(CANMSG_IDX_FT_DATA, 7, ft), 0xBEEF);
    /* every data id distinct, every message with E2E carries CRC then Alive; the others are
     * the CANopen frames (NMT, SYNC, heartbeats) */
    int canopen = 0;
    for (uint32_t a = 0; a < CANMSG_COUNT; a++) {
        const canmsg_info_t *ia = canmsg_info(a);
        if (ia->e2e.data_id == 0u) {
            assert_true(ia->id == 0x000u || ia->id == 0x080u || (ia->id > 0x700u && ia->id < 0x780u));
            canopen++;
            continue;
        }
        assert_string_equal(ia->signals[0].name, "CRC");
        assert_string_equal(ia->signals[1].name, "Alive");
        for (uint32_t b = a + 1; b < CANMSG_COUNT; b++) {
            assert_int_not_equal(ia->e2e.data_id, canmsg_info(b)->e2e.data_id);
        }
    }
    assert_int_equal(canopen, 6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_canopen_vectors),     cmocka_unit_test(test_ft_signed_vector),
        cmocka_unit_test(test_drive_vectors),   cmocka_unit_test(test_range_checks),
        cmocka_unit_test(test_lengths),         cmocka_unit_test(test_e2e_stale_through_decode),
        cmocka_unit_test(test_table),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
