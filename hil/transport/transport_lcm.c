/* transport_lcm.c — the LCM tunnel: each CAN frame one scara_can_frame_t on the sender's channel
 * SCARA_CAN_<sender id, 8 hex digits>; every endpoint subscribes to all such channels but its own.
 *
 * For kernels without SocketCAN.  LCM's defaults lose messages silently under load, so:
 *  - the subscription queue is raised from 30 to HIL_LCM_QUEUE messages;
 *  - recv_buf_size=4194304 is added to the URL unless the URL sets it;
 *  - every frame carries the sender's sequence number: a gap is counted in rx_dropped.
 * Frames an endpoint sent itself come back through multicast loopback and are dropped by
 * sender id, as a CAN controller does not receive its own frames.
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

#include "scara_can_frame_t.h"
#include "transport_impl.h"

#define HIL_LCM_CHANNEL "SCARA_CAN"
#define HIL_LCM_QUEUE 10000
#define RING 16384u
#define MAX_PEERS 16

typedef struct {
    int32_t sender;
    int32_t next_seq;
} peer_t;

typedef struct {
    lcm_t *lcm;
    char channel[32]; /* SCARA_CAN_<self as 8 hex digits>: what this endpoint publishes on */
    scara_can_frame_t_subscription_t *sub;
    int32_t self;
    int32_t seq;
    hil_can_frame_t ring[RING];
    uint32_t head, count;
    peer_t peers[MAX_PEERS];
    int n_peers;
    hil_transport_t *t;
} tl_t;

static void on_frame(const lcm_recv_buf_t *rbuf, const char *channel, const scara_can_frame_t *m,
                     void *user)
{
    (void)rbuf;
    (void)channel;
    tl_t *s = user;
    if (m->sender == s->self) {
        return;
    }
    peer_t *p = NULL;
    for (int i = 0; i < s->n_peers; i++) {
        if (s->peers[i].sender == m->sender) {
            p = &s->peers[i];
        }
    }
    if (p == NULL) {
        if (s->n_peers < MAX_PEERS) {
            p = &s->peers[s->n_peers++];
            p->sender = m->sender;
            p->next_seq = m->seq;
        }
    }
    if (p != NULL) {
        if (m->seq != p->next_seq) {
            const uint32_t gap = (uint32_t)m->seq - (uint32_t)p->next_seq;
            if (gap < 0x80000000u) {
                s->t->stats.rx_dropped += gap;
            }
        }
        p->next_seq = (int32_t)((uint32_t)m->seq + 1u);
    }
    if (m->id < 0 || m->id > 0x7FF || m->len < 0 ||
        !hil_can_valid_len((uint8_t)m->len, (uint8_t)m->flags)) {
        s->t->stats.rx_malformed++;
        return;
    }
    if (s->count == RING) {
        s->t->stats.rx_dropped++;
        return;
    }
    hil_can_frame_t *f = &s->ring[(s->head + s->count) % RING];
    memset(f, 0, sizeof *f);
    f->id = (uint32_t)m->id;
    f->len = (uint8_t)m->len;
    f->flags = (uint8_t)(m->flags & (HIL_CAN_FD | HIL_CAN_BRS));
    memcpy(f->data, m->data, f->len);
    f->t_us = hil_now_realtime_us();
    s->count++;
}

static int tl_send(hil_transport_t *t, const hil_can_frame_t *f)
{
    tl_t *s = t->impl;
    uint8_t data[HIL_CAN_MAX_LEN];
    memcpy(data, f->data, f->len);
    scara_can_frame_t m = {
        .utime = hil_now_realtime_us(),
        .sender = s->self,
        .seq = s->seq,
        .id = (int32_t)f->id,
        .flags = (int8_t)f->flags,
        .len = (int8_t)f->len,
        .data = data,
    };
    if (scara_can_frame_t_publish(s->lcm, s->channel, &m) != 0) {
        hil_set_error(t, "%s: lcm publish failed", t->name);
        return -1;
    }
    s->seq = (int32_t)((uint32_t)s->seq + 1u);
    return 0;
}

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
            scara_can_frame_t_unsubscribe(s->lcm, s->sub);
        }
        lcm_destroy(s->lcm);
        free(s);
    }
}

static const hil_transport_ops_t tl_ops = {tl_send, tl_recv, tl_close, NULL};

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
    s->sub = scara_can_frame_t_subscribe(s->lcm, re, on_frame, s);
    if (s->sub == NULL ||
        scara_can_frame_t_subscription_set_queue_capacity(s->sub, HIL_LCM_QUEUE) != 0) {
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
