/* transport_lcm.c — the LCM tunnel: the frames an endpoint sends together (hil_transport_send_many,
 * or one hil_transport_send) travel as one scara_can_burst_t (hil/lcm/can_burst_t.lcm) on the
 * sender's channel SCARA_CAN_<sender id, 8 hex digits>; every endpoint subscribes to all such
 * channels but its own.  Each frame inside is a complete scara_can_frame_t.
 *
 * For kernels without SocketCAN.  LCM's defaults lose messages silently under load, so:
 *  - the subscription queue is raised from 30 to HIL_LCM_QUEUE messages;
 *  - recv_buf_size=4194304 is added to the URL unless the URL sets it;
 *  - every frame carries the sender's sequence number: a gap (a lost burst, or frames the
 *    receive ring had no room for) is counted in rx_dropped, frame by frame;
 *  - a message that does not decode strictly as a burst (another type, truncated, a bad count
 *    or length) is counted in rx_malformed, and none of its frames is delivered.
 * Frames an endpoint sent itself come back through multicast loopback and are dropped by
 * sender id, as a CAN controller does not receive its own frames.
 *
 * One message per burst instead of per frame: liblcm 1.3.1 costs every received message a
 * select + recvmsg in its receive thread, a pipe write, and a poll + pipe read in ours, in each
 * process (own messages included); docs/bus.md "Lockstep speed" has the figures.  Sending
 * encodes into a buffer of the endpoint (no allocation); receiving decodes the burst in place
 * with bounds checks (lcm-gen's decoder allocates per frame and trusts the length fields).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "scara_can_burst_t.h"
#include "transport_backends.h"
#include "transport_impl.h"

#define HIL_LCM_CHANNEL "SCARA_CAN"
#define HIL_LCM_QUEUE 10000
#define HIL_LCM_BURST_MAX 64 /* frames per message (can_burst_t.lcm); more are split */
#define RING 16384u
#define MAX_PEERS 16

typedef struct {
    int32_t sender;
    int32_t next_seq;
} peer_t;

typedef struct {
    lcm_t *lcm;
    char channel[32]; /* SCARA_CAN_<self as 8 hex digits>: what this endpoint publishes on */
    lcm_subscription_t *sub;
    int32_t self;
    int32_t seq;
    hil_can_frame_t ring[RING];
    uint32_t head, count;
    peer_t peers[MAX_PEERS];
    int n_peers;
    hil_transport_t *t;
    /* send side: the burst being encoded and its wire image */
    scara_can_frame_t tx_frames[HIL_LCM_BURST_MAX];
    uint8_t tx_data[HIL_LCM_BURST_MAX][HIL_CAN_MAX_LEN];
    uint8_t tx_buf[64 + HIL_LCM_BURST_MAX * (22 + HIL_CAN_MAX_LEN)];
} tl_t;

/* ---- strict decoding of one scara_can_burst_t (LCM encoding: big-endian, a fingerprint first) */

typedef struct {
    const uint8_t *p;
    size_t left;
} rd_t;

static int rd_bytes(rd_t *r, size_t n, const uint8_t **out)
{
    if (r->left < n) {
        return -1;
    }
    *out = r->p;
    r->p += n;
    r->left -= n;
    return 0;
}

static int rd_be(rd_t *r, size_t n, uint64_t *v)
{
    const uint8_t *b;
    if (rd_bytes(r, n, &b) != 0) {
        return -1;
    }
    uint64_t x = 0;
    for (size_t i = 0; i < n; i++) {
        x = (x << 8) | b[i];
    }
    *v = x;
    return 0;
}

/* the low `bits` bits of v as a two's complement number */
static int64_t sext(uint64_t v, unsigned bits)
{
    if (bits >= 64u) {
        int64_t r;
        memcpy(&r, &v, sizeof r);
        return r;
    }
    v &= (1ull << bits) - 1u;
    return (v & (1ull << (bits - 1u))) ? (int64_t)v - (int64_t)(1ull << bits) : (int64_t)v;
}

typedef struct {
    int32_t sender, seq, id;
    int8_t flags, len;
    const uint8_t *data;
} wire_frame_t;

/* Decodes the whole message into frames[]; returns the number of frames, or -1 with why set. */
static int decode_burst(const uint8_t *buf, size_t size, int32_t *sender, wire_frame_t *frames,
                        const char **why)
{
    rd_t r = {buf, size};
    uint64_t v;
    if (rd_be(&r, 8, &v) != 0 || sext(v, 64) != __scara_can_burst_t_get_hash()) {
        *why = "not a scara.can_burst_t (fingerprint)";
        return -1;
    }
    if (rd_be(&r, 4, &v) != 0) {
        *why = "truncated";
        return -1;
    }
    *sender = (int32_t)sext(v, 32);
    if (rd_be(&r, 2, &v) != 0) {
        *why = "truncated";
        return -1;
    }
    const int64_t n = sext(v, 16);
    if (n < 1 || n > HIL_LCM_BURST_MAX) {
        *why = "frame count outside 1..64";
        return -1;
    }
    for (int64_t k = 0; k < n; k++) {
        wire_frame_t *f = &frames[k];
        uint64_t utime, snd, seq, id, flags, len;
        if (rd_be(&r, 8, &utime) != 0 || rd_be(&r, 4, &snd) != 0 || rd_be(&r, 4, &seq) != 0 ||
            rd_be(&r, 4, &id) != 0 || rd_be(&r, 1, &flags) != 0 || rd_be(&r, 1, &len) != 0) {
            *why = "truncated";
            return -1;
        }
        f->sender = (int32_t)sext(snd, 32);
        f->seq = (int32_t)sext(seq, 32);
        f->id = (int32_t)sext(id, 32);
        f->flags = (int8_t)sext(flags, 8);
        f->len = (int8_t)sext(len, 8);
        if (f->len < 0 || rd_bytes(&r, (size_t)f->len, &f->data) != 0) {
            *why = f->len < 0 ? "negative frame length" : "truncated";
            return -1;
        }
        if (f->sender != *sender) {
            *why = "a frame's sender differs from the burst's";
            return -1;
        }
    }
    if (r.left != 0) {
        *why = "trailing bytes";
        return -1;
    }
    return (int)n;
}

static peer_t *peer_of(tl_t *s, int32_t sender, int32_t first_seq)
{
    for (int i = 0; i < s->n_peers; i++) {
        if (s->peers[i].sender == sender) {
            return &s->peers[i];
        }
    }
    if (s->n_peers < MAX_PEERS) {
        peer_t *p = &s->peers[s->n_peers++];
        p->sender = sender;
        p->next_seq = first_seq;
        return p;
    }
    return NULL;
}

static void on_burst(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    tl_t *s = user;
    wire_frame_t w[HIL_LCM_BURST_MAX];
    int32_t sender = 0;
    const char *why = "";
    const int n = decode_burst(rbuf->data, rbuf->data_size, &sender, w, &why);
    if (n < 0) {
        /* named on stderr (the first few: a flood would drown the log), counted always */
        if (++s->t->stats.rx_malformed <= 20) {
            fprintf(stderr, "%s: tunnel message on %s refused (%u bytes): %s%s\n", s->t->name,
                    channel, (unsigned)rbuf->data_size, why,
                    s->t->stats.rx_malformed == 20 ? " (further refusals only counted)" : "");
        }
        return;
    }
    if (sender == s->self) {
        return; /* our own, back through multicast loopback */
    }
    peer_t *p = peer_of(s, sender, w[0].seq);
    for (int k = 0; k < n; k++) {
        if (p != NULL) {
            if (w[k].seq != p->next_seq) {
                const uint32_t gap = (uint32_t)w[k].seq - (uint32_t)p->next_seq;
                if (gap < 0x80000000u) {
                    s->t->stats.rx_dropped += gap;
                }
            }
            p->next_seq = (int32_t)((uint32_t)w[k].seq + 1u);
        }
        if (w[k].id < 0 || w[k].id > 0x7FF ||
            !hil_can_valid_len((uint8_t)w[k].len, (uint8_t)w[k].flags)) {
            s->t->stats.rx_malformed++;
            continue;
        }
        if (s->count == RING) {
            s->t->stats.rx_dropped++;
            continue;
        }
        hil_can_frame_t *f = &s->ring[(s->head + s->count) % RING];
        f->id = (uint32_t)w[k].id;
        f->len = (uint8_t)w[k].len;
        f->flags = (uint8_t)(w[k].flags & (HIL_CAN_FD | HIL_CAN_BRS));
        memcpy(f->data, w[k].data, f->len);
        memset(f->data + f->len, 0, HIL_CAN_MAX_LEN - f->len);
        f->t_us = rbuf->recv_utime; /* the datagram's receive time (CLOCK_REALTIME) */
        s->count++;
    }
}

/* n frames (1..HIL_LCM_BURST_MAX) as one message */
static int publish_burst(hil_transport_t *t, const hil_can_frame_t *f, int n)
{
    tl_t *s = t->impl;
    const int64_t now = hil_now_realtime_us();
    for (int k = 0; k < n; k++) {
        memcpy(s->tx_data[k], f[k].data, f[k].len);
        s->tx_frames[k] = (scara_can_frame_t){
            .utime = now,
            .sender = s->self,
            .seq = (int32_t)((uint32_t)s->seq + (uint32_t)k),
            .id = (int32_t)f[k].id,
            .flags = (int8_t)f[k].flags,
            .len = (int8_t)f[k].len,
            .data = s->tx_data[k],
        };
    }
    const scara_can_burst_t m = {.sender = s->self, .n = (int16_t)n, .frames = s->tx_frames};
    const int len = scara_can_burst_t_encoded_size(&m);
    if (len <= 0 || len > (int)sizeof s->tx_buf ||
        scara_can_burst_t_encode(s->tx_buf, 0, len, &m) != len) {
        hil_set_error(t, "%s: encoding a burst of %d frames failed", t->name, n);
        return -1;
    }
    if (lcm_publish(s->lcm, s->channel, s->tx_buf, (unsigned)len) != 0) {
        hil_set_error(t, "%s: lcm publish failed", t->name);
        return -1;
    }
    s->seq = (int32_t)((uint32_t)s->seq + (uint32_t)n);
    return 0;
}

static int tl_send_many(hil_transport_t *t, const hil_can_frame_t *f, int n)
{
    for (int k = 0; k < n; k += HIL_LCM_BURST_MAX) {
        const int m = n - k < HIL_LCM_BURST_MAX ? n - k : HIL_LCM_BURST_MAX;
        if (publish_burst(t, f + k, m) != 0) {
            return -1;
        }
    }
    return 0;
}

static int tl_send(hil_transport_t *t, const hil_can_frame_t *f) { return publish_burst(t, f, 1); }

/* Waits on liblcm's descriptor (readable when a message is queued) only while the ring is
 * empty: a burst's frames after the first are taken without a system call. */
static int tl_recv(hil_transport_t *t, hil_can_frame_t *f, int64_t timeout_us)
{
    tl_t *s = t->impl;
    const int64_t deadline = hil_now_monotonic_us() + timeout_us;
    const int fd = lcm_get_fileno(s->lcm);
    while (s->count == 0) {
        const int64_t left = deadline - hil_now_monotonic_us();
        struct pollfd p = {.fd = fd, .events = POLLIN};
        const struct timespec ts = {.tv_sec = (left > 0 ? left : 0) / 1000000,
                                    .tv_nsec = ((left > 0 ? left : 0) % 1000000) * 1000};
        const int pr = ppoll(&p, 1, &ts, NULL);
        if (pr < 0) {
            if (errno == EINTR) {
                return 0;
            }
            hil_set_error(t, "%s: poll: %s", t->name, strerror(errno));
            return -1;
        }
        if (pr == 0) {
            return 0;
        }
        if (lcm_handle(s->lcm) != 0) {
            hil_set_error(t, "%s: lcm_handle failed", t->name);
            return -1;
        }
    }
    *f = s->ring[s->head];
    s->head = (s->head + 1u) % RING;
    s->count--;
    return 1;
}

static void tl_close(hil_transport_t *t)
{
    tl_t *s = t->impl;
    if (s != NULL) {
        if (s->sub != NULL) {
            lcm_unsubscribe(s->lcm, s->sub);
        }
        lcm_destroy(s->lcm);
        free(s);
    }
}

static const hil_transport_ops_t tl_ops = {tl_send, tl_recv, tl_close, tl_send_many};

int hil_lcm_open(hil_transport_t *t, const char *url, char *err, size_t errlen)
{
    if (strncmp(url, "udpm://", 7) != 0 && strncmp(url, "memq://", 7) != 0) {
        snprintf(err, errlen, "transport lcm:%s: unsupported LCM URL (expected "
                              "udpm://239.255.76.67:7667?ttl=0)", url);
        return -1;
    }
    if (strncmp(url, "udpm://", 7) == 0 && strstr(url, "ttl=0") == NULL) {
        snprintf(err, errlen, "transport lcm:%s: the tunnel must stay on this host: add "
                              "ttl=0 (e.g. udpm://239.255.76.67:7667?ttl=0)", url);
        return -1;
    }
    char full[512];
    if (strstr(url, "recv_buf_size=") != NULL) {
        snprintf(full, sizeof full, "%s", url);
    } else {
        snprintf(full, sizeof full, "%s%crecv_buf_size=4194304", url,
                 strchr(url, '?') ? '&' : '?');
    }
    tl_t *s = calloc(1, sizeof *s);
    if (s == NULL) {
        snprintf(err, errlen, "transport lcm:%s: out of memory", url);
        return -1;
    }
    s->lcm = lcm_create(full);
    if (s->lcm == NULL) {
        snprintf(err, errlen, "transport lcm:%s: lcm_create(\"%s\") failed (is multicast "
                              "routed on lo? see docs/bus.md)", url, full);
        free(s);
        return -1;
    }
    s->t = t;
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    s->self = (int32_t)(((uint32_t)getpid() << 16) ^ (uint32_t)ts.tv_nsec ^
                        (uint32_t)(uintptr_t)s);
    /* every channel SCARA_CAN_<8 hex digits> but our own: liblcm then drops our own frames
     * (multicast loopback) in its receive thread instead of waking us for each */
    snprintf(s->channel, sizeof s->channel, HIL_LCM_CHANNEL "_%08x", (unsigned)s->self);
    char re[512];
    size_t pos = (size_t)snprintf(re, sizeof re, HIL_LCM_CHANNEL "_(");
    const char *hex = s->channel + strlen(HIL_LCM_CHANNEL) + 1;
    for (int i = 0; i < 8; i++) {
        pos += (size_t)snprintf(re + pos, sizeof re - pos, "%s%.*s[^%c][0-9a-f]{%d}", i ? "|" : "",
                                i, hex, hex[i], 7 - i);
    }
    snprintf(re + pos, sizeof re - pos, ")");
    s->sub = lcm_subscribe(s->lcm, re, on_burst, s);
    if (s->sub == NULL || lcm_subscription_set_queue_capacity(s->sub, HIL_LCM_QUEUE) != 0) {
        snprintf(err, errlen, "transport lcm:%s: subscribing to %s failed", url, HIL_LCM_CHANNEL);
        lcm_destroy(s->lcm);
        free(s);
        return -1;
    }
    t->impl = s;
    t->ops = &tl_ops;
    snprintf(t->iface, sizeof t->iface, "lcm0");
    return 0;
}
