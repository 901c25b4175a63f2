/* fuzz_can.c — libFuzzer harness: the generated CAN codec (build/gen/bus/canmsg.c, from hil/bus/scara.dbc)
 * with its E2E check (hil/bus/can_e2e.c), as the firmware and the plant node decode frames.
 *
 * Input: byte 0 selects the message (mod CANMSG_COUNT), byte 1 the E2E state before the first
 * frame (bit 4: synced, bits 3..0: last counter), then frames of the message's length one after
 * the other (a shorter tail is one more frame, of the wrong length), at most 16.
 *
 * Contract checked on every frame (abort = a finding):
 *  - a frame without E2E (data id 0, the CANopen frames): decode = unpack, status OK, the E2E
 *    state untouched;
 *  - E2E: BAD_LENGTH exactly when the length differs; BAD_CRC exactly when the CRC byte differs
 *    from can_e2e_frame_crc; otherwise the status follows from the counter step (mod 16) and the
 *    state; exactly one counter of the state advances; the reference counter moves only on an
 *    accepted or wrong-sequence frame.
 *  - decode: on any error the output struct is untouched; on success encode(decoded) gives back the frame at every bit a signal covers (the whole frame,
 *    CRC included, when the frame's unused bits are 0).
 *  - the by-index front end (canmsg_dispatch_unpack / _pack) agrees with the typed decoder and
 *    packs the same bits back.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_e2e.h"
#include "canmsg.h"
#include "canmsg_dispatch.h"

#include "fuzz_check.h"

static const char *fuzz_name = "fuzz_can";

#define MSGS(X)                                                                                    \
    X(CANMSG_IDX_NMT, nmt)                                                                         \
    X(CANMSG_IDX_SYNC, sync)                                                                       \
    X(CANMSG_IDX_DRIVE1_FEEDBACK, drive1_feedback)                                                 \
    X(CANMSG_IDX_DRIVE2_FEEDBACK, drive2_feedback)                                                 \
    X(CANMSG_IDX_FT_DATA, ft_data)                                                                 \
    X(CANMSG_IDX_DRIVE_COMMAND, drive_command)                                                     \
    X(CANMSG_IDX_HEARTBEAT_CONTROLLER, heartbeat_controller)                                       \
    X(CANMSG_IDX_HEARTBEAT_DRIVE1, heartbeat_drive1)                                               \
    X(CANMSG_IDX_HEARTBEAT_DRIVE2, heartbeat_drive2)                                               \
    X(CANMSG_IDX_HEARTBEAT_FT_SENSOR, heartbeat_ft_sensor)

/* the typed decode of message idx; on success the re-encoded frame in re[] */
static canmsg_status_t decode_typed(uint32_t idx, const uint8_t *f, size_t len,
                                    can_e2e_state_t *st, can_e2e_status_t *es, uint8_t *re,
                                    size_t recap)
{
    switch (idx) {
#define CASE(IDX, n)                                                                               \
    case IDX: {                                                                                    \
        canmsg_##n##_t m, m0;                                                                      \
        memset(&m, 0xA5, sizeof m);                                                                \
        m0 = m;                                                                                    \
        const canmsg_status_t rc = canmsg_##n##_decode(&m, f, len, st, es);                        \
        if (rc != CANMSG_OK) {                                                                     \
            FUZZ_CHECK(memcmp(&m, &m0, sizeof m) == 0);                                            \
            return rc;                                                                             \
        }                                                                                          \
        FUZZ_CHECK(canmsg_##n##_check(&m) < 0);                                                    \
        FUZZ_CHECK(canmsg_##n##_encode(re, recap, &m) == CANMSG_OK);                               \
        return rc;                                                                                 \
    }
        MSGS(CASE)
#undef CASE
    default: abort();
    }
}

/* the bits of the frame some signal covers (Intel byte order, as canmsg.h says) */
static void used_mask(const canmsg_info_t *info, uint8_t *mask)
{
    memset(mask, 0, CAN_E2E_MAX_LEN);
    for (unsigned s = 0; s < info->n_signals; s++) {
        const canmsg_signal_info_t *sg = &info->signals[s];
        for (unsigned b = sg->start; b < (unsigned)sg->start + sg->length; b++) {
            FUZZ_CHECK(b / 8u < info->len);
            mask[b / 8u] = (uint8_t)(mask[b / 8u] | (1u << (b % 8u)));
        }
    }
}

static uint32_t counters_sum(const can_e2e_state_t *s)
{
    return s->ok + s->crc_errors + s->length_errors + s->repeated + s->wrong_sequence;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 2u) {
        return 0;
    }
    const uint32_t idx = data[0] % CANMSG_COUNT;
    const canmsg_info_t *info = canmsg_info(idx);
    FUZZ_CHECK(info != NULL);
    FUZZ_CHECK(canmsg_find(info->id) == (int)idx);
    uint8_t mask[CAN_E2E_MAX_LEN];
    used_mask(info, mask);
    can_e2e_state_t st;
    can_e2e_init(&st);
    st.synced = (data[1] & 0x10u) != 0u;
    st.last_counter = (uint8_t)(data[1] & 0x0Fu);
    const uint8_t *p = data + 2;
    size_t left = size - 2u;
    for (int k = 0; k < 16 && left > 0u; k++) {
        const size_t len = left < info->len ? left : info->len;
        const uint8_t *f = p;
        p += len;
        left -= len;

        const can_e2e_state_t before = st;
        can_e2e_status_t es = (can_e2e_status_t)-1;
        uint8_t re[CAN_E2E_MAX_LEN];
        const canmsg_status_t rc = decode_typed(idx, f, len, &st, &es, re, sizeof re);

        const int e2e = info->e2e.data_id != 0u;
        if (e2e) {
            FUZZ_CHECK(counters_sum(&st) == counters_sum(&before) + 1u);
        }
        if (!e2e) {
            FUZZ_CHECK(es == CAN_E2E_OK && memcmp(&st, &before, sizeof st) == 0);
            FUZZ_CHECK((len != info->len) == (rc == CANMSG_ERR_LENGTH));
        } else if (len != info->len) {
            FUZZ_CHECK(es == CAN_E2E_BAD_LENGTH && rc == CANMSG_ERR_LENGTH);
            FUZZ_CHECK(st.length_errors == before.length_errors + 1u);
        } else if (f[0] != can_e2e_frame_crc(info->e2e.data_id, f, len)) {
            FUZZ_CHECK(es == CAN_E2E_BAD_CRC && rc == CANMSG_ERR_E2E);
        } else {
            const uint8_t c = (uint8_t)(f[1] & 0x0Fu);
            const unsigned d = (unsigned)((c - before.last_counter) & 0x0Fu);
            if (!before.synced) {
                FUZZ_CHECK(es == CAN_E2E_INITIAL);
            } else if (d == 0u) {
                FUZZ_CHECK(es == CAN_E2E_REPEATED);
            } else if (d == 1u) {
                FUZZ_CHECK(es == CAN_E2E_OK);
            } else if (d <= info->e2e.max_delta) {
                FUZZ_CHECK(es == CAN_E2E_OK_SOME_LOST && st.lost == before.lost + d - 1u);
            } else {
                FUZZ_CHECK(es == CAN_E2E_WRONG_SEQUENCE);
            }
            FUZZ_CHECK(st.synced);
            FUZZ_CHECK(st.last_counter == (es == CAN_E2E_REPEATED ? before.last_counter : c));
            FUZZ_CHECK(can_e2e_accepted(es) ? (rc == CANMSG_OK || rc == CANMSG_ERR_RANGE)
                                            : rc == CANMSG_ERR_E2E);
        }
        if (e2e && !can_e2e_accepted(es) && es != CAN_E2E_WRONG_SEQUENCE) {
            FUZZ_CHECK(st.last_counter == before.last_counter && st.synced == before.synced);
        }

        /* the by-index front end: same verdict as the typed unpack */
        int64_t raw[64];
        const canmsg_status_t rd = canmsg_dispatch_unpack(idx, f, len, raw);
        if (can_e2e_accepted(es)) {
            FUZZ_CHECK(rd == rc);
        }
        if (rd == CANMSG_OK) {
            for (unsigned s = 0; s < info->n_signals; s++) {
                FUZZ_CHECK(raw[s] == canmsg_get_raw(idx, s, f));
                FUZZ_CHECK(raw[s] >= info->signals[s].raw_min && raw[s] <= info->signals[s].raw_max);
            }
            uint8_t pk[CAN_E2E_MAX_LEN];
            FUZZ_CHECK(canmsg_dispatch_pack(idx, raw, pk, sizeof pk, false) == CANMSG_OK);
            for (size_t i = 0; i < len; i++) {
                FUZZ_CHECK((pk[i] & mask[i]) == (f[i] & mask[i]));
                FUZZ_CHECK((pk[i] & (uint8_t)~mask[i]) == 0u);
            }
        }

        /* the codec: decoded then encoded = the frame at every signal bit */
        if (rc == CANMSG_OK) {
            int unused_zero = 1;
            for (size_t i = 0; i < len; i++) {
                FUZZ_CHECK((re[i] & mask[i]) == (f[i] & mask[i]) || (e2e && i == CAN_E2E_CRC_BYTE));
                if ((f[i] & (uint8_t)~mask[i]) != 0u) {
                    unused_zero = 0;
                }
            }
            if (unused_zero) {
                FUZZ_CHECK(memcmp(re, f, len) == 0);
            }
        }
    }
    return 0;
}
