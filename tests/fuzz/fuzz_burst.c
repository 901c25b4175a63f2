/* fuzz_burst.c — libFuzzer harness: the LCM tunnel's strict burst decoder (decode_burst and the
 * receive callback on_burst of hil/bus/transport_lcm.c, included here to reach its static
 * functions; nothing of liblcm's networking runs).
 *
 * Input: one received LCM message (a scara.can_burst_t image).
 * Contract (abort = a finding):
 *  - decode_burst accepts a message only if lcm-gen's own decoder (scara_can_burst_t_decode)
 *    reads it whole, to the same fields, and lcm-gen's encoder writes back the same bytes;
 *  - on_burst: a refused message counts one rx_malformed and delivers nothing; an accepted one
 *    (from another sender) delivers, in order and byte for byte, exactly its frames with an
 *    11-bit id and a valid (classic or FD) length, counts each other frame as malformed, and
 *    clears the payload bytes past each frame's length; our own messages deliver nothing.
 */
#include "../../hil/bus/transport_lcm.c"

#include "fuzz_check.h"

static const char *fuzz_name = "fuzz_burst";

#define SELF 0x5CA2AF00

static tl_t g_s;
static hil_transport_t g_t;
static uint8_t g_re[64 + HIL_LCM_BURST_MAX * (22 + 127)];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 65536u) {
        return 0;
    }
    wire_frame_t w[HIL_LCM_BURST_MAX];
    int32_t sender = 0;
    const char *why = NULL;
    const int n = decode_burst(data, size, &sender, w, &why);
    if (n < 0) {
        FUZZ_CHECK(n == -1 && why != NULL && why[0] != '\0');
    } else {
        FUZZ_CHECK(n >= 1 && n <= HIL_LCM_BURST_MAX);
    }
    /* lcm-gen's decoder (liblcm's lcm_coretypes.h) passes NULL to memcpy for an empty payload
     * (undefined behaviour in the oracle, not in the tunnel, which never calls it): the
     * cross-check runs on bursts whose frames all carry data */
    int all_data = n > 0;
    for (int k = 0; k < n; k++) {
        all_data = all_data && w[k].len > 0;
    }
    if (all_data) {
        scara_can_burst_t m;
        memset(&m, 0, sizeof m);
        FUZZ_CHECK(scara_can_burst_t_decode(data, 0, (int)size, &m) == (int)size);
        FUZZ_CHECK(m.sender == sender && m.n == n);
        for (int k = 0; k < n; k++) {
            const scara_can_frame_t *f = &m.frames[k];
            FUZZ_CHECK(f->sender == w[k].sender && f->seq == w[k].seq && f->id == w[k].id);
            FUZZ_CHECK(f->flags == w[k].flags && f->len == w[k].len);
            FUZZ_CHECK(w[k].len == 0 || memcmp(f->data, w[k].data, (size_t)w[k].len) == 0);
        }
        FUZZ_CHECK(scara_can_burst_t_encoded_size(&m) == (int)size);
        FUZZ_CHECK(size <= sizeof g_re);
        FUZZ_CHECK(scara_can_burst_t_encode(g_re, 0, (int)sizeof g_re, &m) == (int)size);
        FUZZ_CHECK(memcmp(g_re, data, size) == 0);
        scara_can_burst_t_decode_cleanup(&m);
    }

    /* the receive callback on a fresh endpoint */
    memset(&g_s.peers, 0, sizeof g_s.peers);
    g_s.n_peers = 0;
    g_s.head = 0;
    g_s.count = 0;
    g_s.self = SELF;
    g_s.t = &g_t;
    memset(&g_t.stats, 0, sizeof g_t.stats);
    g_t.stats.rx_malformed = 100; /* past the 20 refusals it names on stderr (speed) */
    (void)snprintf(g_t.name, sizeof g_t.name, "fuzz");
    lcm_recv_buf_t rb;
    memset(&rb, 0, sizeof rb);
    rb.data = (void *)(uintptr_t)data;
    rb.data_size = (uint32_t)size;
    rb.recv_utime = 1234;
    on_burst(&rb, "SCARA_CAN_FUZZ", &g_s);
    if (n < 0) {
        FUZZ_CHECK(g_t.stats.rx_malformed == 101u && g_s.count == 0u);
        return 0;
    }
    if (sender == SELF) {
        FUZZ_CHECK(g_s.count == 0u && g_t.stats.rx_malformed == 100u);
        return 0;
    }
    uint32_t delivered = 0, bad = 0;
    for (int k = 0; k < n; k++) {
        const int ok = w[k].id >= 0 && w[k].id <= 0x7FF &&
                       hil_can_valid_len((uint8_t)w[k].len, (uint8_t)w[k].flags);
        if (!ok) {
            bad++;
            continue;
        }
        const hil_can_frame_t *f = &g_s.ring[delivered];
        FUZZ_CHECK(f->id == (uint32_t)w[k].id && f->len == (uint8_t)w[k].len);
        FUZZ_CHECK(f->flags == ((uint8_t)w[k].flags & (HIL_CAN_FD | HIL_CAN_BRS)));
        FUZZ_CHECK(memcmp(f->data, w[k].data, f->len) == 0);
        for (unsigned i = f->len; i < HIL_CAN_MAX_LEN; i++) {
            FUZZ_CHECK(f->data[i] == 0u);
        }
        FUZZ_CHECK(f->t_us == 1234);
        delivered++;
    }
    FUZZ_CHECK(g_s.count == delivered && g_t.stats.rx_malformed == 100u + bad);
    FUZZ_CHECK(g_s.n_peers == 1 && g_s.peers[0].sender == sender);
    FUZZ_CHECK(g_s.peers[0].next_seq == (int32_t)((uint32_t)w[n - 1].seq + 1u));
    return 0;
}
