/* test_pil_codec.c — the step frames' coding of processor-in-the-loop (firmware/port/pil/
 * pil_codec.h, docs/pil.md): XOR with the previous structure, zero runs as 0x00 + length.
 * Round trips over random sequences, the sizes the link relies on, and every malformed payload
 * refused (a bad frame must never decode to a structure). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "../../firmware/port/pil/pil_codec.h"

static uint64_t rs = 0x9E3779B97F4A7C15ULL;
static uint8_t rnd(void)
{
    rs ^= rs << 13;
    rs ^= rs >> 7;
    rs ^= rs << 17;
    return (uint8_t)(rs >> 56);
}

#define N 600

/* a sequence of structures, each a few random bytes changed from the last: decoded = sent */
static void test_round_trip(void **state)
{
    (void)state;
    static uint8_t a[N], tx_prev[N], rx_prev[N], out[N], coded[2 * N];
    memset(tx_prev, 0, sizeof tx_prev);
    memset(rx_prev, 0, sizeof rx_prev);
    memset(a, 0, sizeof a);
    for (int k = 0; k < 2000; k++) {
        const size_t changes = (size_t)(rnd() % 40U);
        for (size_t c = 0; c < changes; c++) {
            a[((size_t)rnd() << 8 | rnd()) % N] = rnd();
        }
        const size_t len = pil_pack(a, tx_prev, N, coded);
        assert_true(len <= 2 * N);
        assert_memory_equal(tx_prev, a, N);
        assert_int_equal(pil_unpack(coded, len, rx_prev, N, out), 0);
        assert_memory_equal(out, a, N);
    }
}

/* identical structures code to the zero runs only; the worst case is 2n */
static void test_sizes(void **state)
{
    (void)state;
    uint8_t a[N], prev[N], coded[2 * N];
    memset(a, 0x5A, sizeof a);
    memcpy(prev, a, sizeof prev);
    assert_int_equal(pil_pack(a, prev, N, coded), 2 * ((N + 254) / 255)); /* 3 runs: 255 255 90 */
    for (size_t i = 0; i < N; i++) {
        prev[i] = (uint8_t)((i & 1U) ? a[i] : (uint8_t)~a[i]); /* every other byte differs */
    }
    const size_t len = pil_pack(a, prev, N, coded);
    assert_int_equal(len, N / 2 + 2 * (N / 2)); /* each differing byte 1, each equal one 2 */
    assert_true(len <= 2 * N);
}

/* malformed payloads: each refused */
static void test_malformed_refused(void **state)
{
    (void)state;
    uint8_t prev[8] = {0}, out[8];
    const uint8_t trunc[] = {1, 2, 0};                  /* a zero without its run length */
    const uint8_t run0[] = {0, 0, 0, 8};                /* a run of 0 */
    const uint8_t past[] = {1, 0, 8};                   /* a run past the end */
    const uint8_t many[] = {1, 2, 3, 4, 5, 6, 7, 8, 9}; /* 9 bytes for 8 */
    const uint8_t shrt[] = {0, 7};                      /* 7 bytes for 8 */
    const uint8_t ok[] = {0, 4, 9, 9, 9, 9};            /* 8 bytes */
    assert_int_equal(pil_unpack(trunc, sizeof trunc, prev, 8, out), -1);
    assert_int_equal(pil_unpack(run0, sizeof run0, prev, 8, out), -1);
    assert_int_equal(pil_unpack(past, sizeof past, prev, 8, out), -1);
    assert_int_equal(pil_unpack(many, sizeof many, prev, 8, out), -1);
    assert_int_equal(pil_unpack(shrt, sizeof shrt, prev, 8, out), -1);
    assert_int_equal(pil_unpack(NULL, 0, prev, 8, out), -1);
    memset(prev, 0, sizeof prev);
    assert_int_equal(pil_unpack(ok, sizeof ok, prev, 8, out), 0);
    const uint8_t want[8] = {0, 0, 0, 0, 9, 9, 9, 9};
    assert_memory_equal(out, want, 8);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_sizes),
        cmocka_unit_test(test_malformed_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
