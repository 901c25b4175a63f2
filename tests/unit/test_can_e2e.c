/*
 * test_can_e2e.c — CRC-8 SAE J1850 and the alive-counter check (hil/bus/can_e2e.h).
 *
 * Oracles: the published check value 0x4B for "123456789"; a bitwise (table-free) CRC written
 * here from the polynomial; frame CRCs computed independently with Python's crccheck
 * (Crc8SaeJ1850) over data id + payload (vectors below).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "can_e2e.h"

/* bitwise reference: poly 0x1D, init 0xFF, xorout 0xFF, MSB first */
static uint8_t crc8_bitwise(const uint8_t *d, size_t n)
{
    uint8_t c = 0xFF;
    for (size_t i = 0; i < n; i++) {
        c ^= d[i];
        for (int b = 0; b < 8; b++) {
            c = (c & 0x80) ? (uint8_t)((c << 1) ^ 0x1D) : (uint8_t)(c << 1);
        }
    }
    return (uint8_t)(c ^ 0xFF);
}

static void test_check_value(void **state)
{
    (void)state;
    const uint8_t s[] = "123456789";
    assert_int_equal(can_e2e_crc8(s, 9), 0x4B);
    /* chaining gives the same as one call */
    uint8_t reg = can_e2e_crc8_update(0xFF, s, 4);
    reg = can_e2e_crc8_update(reg, s + 4, 5);
    assert_int_equal(can_e2e_crc8_final(reg), 0x4B);
    /* empty input: init ^ xorout */
    assert_int_equal(can_e2e_crc8(s, 0), 0x00);
}

static void test_table_matches_bitwise(void **state)
{
    (void)state;
    uint8_t buf[64];
    uint32_t x = 12345u;
    for (int trial = 0; trial < 2000; trial++) {
        const size_t n = (size_t)(trial % 65);
        for (size_t i = 0; i < n; i++) {
            x = x * 1103515245u + 12345u;
            buf[i] = (uint8_t)(x >> 16);
        }
        assert_int_equal(can_e2e_crc8(buf, n), crc8_bitwise(buf, n));
    }
    /* every single byte value (exercises every table entry) */
    for (int v = 0; v < 256; v++) {
        const uint8_t b = (uint8_t)v;
        assert_int_equal(can_e2e_crc8(&b, 1), crc8_bitwise(&b, 1));
    }
}

/* vectors: frame bytes with byte 0 as computed by crccheck over (id lo, id hi, bytes 1..) */
static void test_frame_crc_vectors(void **state)
{
    (void)state;
    const uint8_t sync[6] = {0xC9, 0x08, 0x78, 0x56, 0x34, 0x12};        /* data id 0x1080 */
    const uint8_t d1[8] = {0x9C, 0x55, 0xEF, 0xBE, 0xAD, 0xDE, 0xFE, 0xFF}; /* 0x1182 */
    const uint8_t d2[8] = {0xF9, 0x55, 0xEF, 0xBE, 0xAD, 0xDE, 0xFE, 0xFF}; /* 0x1183 */
    assert_int_equal(can_e2e_frame_crc(0x1080, sync, 6), 0xC9);
    assert_int_equal(can_e2e_frame_crc(0x1182, d1, 8), 0x9C);
    assert_int_equal(can_e2e_frame_crc(0x1183, d2, 8), 0xF9);
    /* same payload, other data id: the CRC differs (a frame under the wrong id is caught) */
    assert_int_not_equal(can_e2e_frame_crc(0x1182, d2, 8), d2[0]);
}

static void test_protect(void **state)
{
    (void)state;
    uint8_t f[8] = {0, 0xA0, 1, 2, 3, 4, 5, 6};
    assert_true(can_e2e_protect(0x1234, 0x1B, f, sizeof f)); /* counter taken mod 16 */
    assert_int_equal(f[1], 0xAB);                             /* upper nibble kept */
    const uint8_t pre[] = {0x34, 0x12, 0xAB, 1, 2, 3, 4, 5, 6};
    assert_int_equal(f[0], crc8_bitwise(pre, sizeof pre));
    assert_int_equal(can_e2e_counter(f), 0x0B);
    uint8_t shortf[1] = {0x55};
    assert_false(can_e2e_protect(0x1234, 1, shortf, 1));
    assert_int_equal(shortf[0], 0x55); /* untouched */
}

static const can_e2e_config_t cfg = {.data_id = 0x1184, .len = 8, .max_delta = 2};

static void make(uint8_t *f, uint8_t counter, uint8_t payload)
{
    memset(f, payload, 8);
    f[1] = 0x50; /* flag bits in the upper nibble */
    (void)can_e2e_protect(cfg.data_id, counter, f, 8);
}

static void test_sequence_ok_and_wrap(void **state)
{
    (void)state;
    can_e2e_state_t st;
    can_e2e_init(&st);
    uint8_t f[8];
    make(f, 14, 1);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_INITIAL);
    make(f, 15, 2);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_OK);
    make(f, 0, 3); /* wraps 15 → 0 */
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_OK);
    for (int k = 1; k < 40; k++) {
        make(f, (uint8_t)k, (uint8_t)k);
        assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_OK);
    }
    assert_int_equal(st.ok, 42);
    assert_int_equal(st.crc_errors + st.repeated + st.wrong_sequence + st.lost, 0);
}

static void test_bad_crc_detected(void **state)
{
    (void)state;
    can_e2e_state_t st;
    can_e2e_init(&st);
    uint8_t f[8];
    make(f, 3, 7);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_INITIAL);
    /* every single-bit flip anywhere in the next frame is detected (CRC-8 detects all 1-bit
     * errors), and a rejected frame does not move the reference counter */
    for (int bit = 0; bit < 64; bit++) {
        make(f, 4, 9);
        f[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_BAD_CRC);
    }
    assert_int_equal(st.crc_errors, 64);
    assert_int_equal(st.last_counter, 3);
    make(f, 4, 9);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_OK);
    /* a frame protected with another data id fails */
    (void)can_e2e_protect(0x1183, 5, f, 8);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_BAD_CRC);
    assert_int_equal(st.crc_errors, 65);
}

static void test_repeated_and_stale(void **state)
{
    (void)state;
    can_e2e_state_t st;
    can_e2e_init(&st);
    uint8_t f[8];
    make(f, 9, 1);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_INITIAL);
    /* the very same frame again (a stuck sender) */
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_REPEATED);
    /* new data but the counter did not advance: stale too */
    make(f, 9, 2);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_REPEATED);
    assert_int_equal(st.repeated, 2);
    make(f, 10, 3);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_OK);
}

static void test_lost_and_wrong_sequence(void **state)
{
    (void)state;
    can_e2e_state_t st;
    can_e2e_init(&st);
    uint8_t f[8];
    make(f, 0, 1);
    (void)can_e2e_check(&cfg, &st, f, 8);
    make(f, 2, 1); /* one frame lost, within max_delta = 2 */
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_OK_SOME_LOST);
    assert_int_equal(st.lost, 1);
    make(f, 6, 1); /* jump by 4 > max_delta */
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_WRONG_SEQUENCE);
    assert_int_equal(st.wrong_sequence, 1);
    make(f, 7, 1); /* resynchronised on 6 */
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_OK);
    make(f, 6, 1); /* backwards = jump by 15 */
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_WRONG_SEQUENCE);
    assert_false(can_e2e_accepted(CAN_E2E_WRONG_SEQUENCE));
    assert_true(can_e2e_accepted(CAN_E2E_OK_SOME_LOST));
}

static void test_bad_length(void **state)
{
    (void)state;
    can_e2e_state_t st;
    can_e2e_init(&st);
    uint8_t f[8];
    make(f, 1, 1);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 7), CAN_E2E_BAD_LENGTH);
    assert_int_equal(can_e2e_check(&cfg, &st, f, 0), CAN_E2E_BAD_LENGTH);
    assert_int_equal(st.length_errors, 2);
    assert_false(st.synced);
    assert_string_equal(can_e2e_status_name(CAN_E2E_BAD_LENGTH), "bad-length");
}

static void test_counters_saturate(void **state)
{
    (void)state;
    can_e2e_state_t st;
    can_e2e_init(&st);
    st.crc_errors = UINT32_MAX;
    uint8_t f[8];
    make(f, 1, 1);
    f[0] ^= 1u;
    assert_int_equal(can_e2e_check(&cfg, &st, f, 8), CAN_E2E_BAD_CRC);
    assert_true(st.crc_errors == UINT32_MAX);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_check_value),        cmocka_unit_test(test_table_matches_bitwise),
        cmocka_unit_test(test_frame_crc_vectors),  cmocka_unit_test(test_protect),
        cmocka_unit_test(test_sequence_ok_and_wrap), cmocka_unit_test(test_bad_crc_detected),
        cmocka_unit_test(test_repeated_and_stale), cmocka_unit_test(test_lost_and_wrong_sequence),
        cmocka_unit_test(test_bad_length),         cmocka_unit_test(test_counters_saturate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
