/* transport_loopback.c — the in-process bus: every "loopback" endpoint of a process sees the
 * frames the other endpoints send (not its own), in order.  Thread-safe, so plant and firmware
 * may run in one thread (lockstep, alternating) or in two.  A full receive queue drops the
 * frame and counts it in rx_dropped. */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "transport_backends.h"
#include "transport_impl.h"

#define LB_RING 4096u
#define LB_MAX_ENDPOINTS 8

typedef struct lb_ep {
    hil_can_frame_t ring[LB_RING];
    uint32_t head, count;
    hil_transport_t *t;
    int used;
} lb_ep_t;

/* The one bus of the process (outside the firmware core: a global is the point here). */
static pthread_mutex_t lb_mutex = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t lb_cond;
static pthread_once_t lb_once = PTHREAD_ONCE_INIT;
static lb_ep_t *lb_eps[LB_MAX_ENDPOINTS];

static void lb_init(void)
{
    pthread_condattr_t a;
    pthread_condattr_init(&a);
    pthread_condattr_setclock(&a, CLOCK_MONOTONIC);
    pthread_cond_init(&lb_cond, &a);
    pthread_condattr_destroy(&a);
}

/* n frames under one lock and one wake-up of the receivers */
static int lb_send_many(hil_transport_t *t, const hil_can_frame_t *f, int n)
{
    lb_ep_t *self = t->impl;
    const int64_t now = hil_now_realtime_us();
    pthread_mutex_lock(&lb_mutex);
    for (int k = 0; k < n; k++) {
        hil_can_frame_t g = f[k];
        g.t_us = now;
        for (int i = 0; i < LB_MAX_ENDPOINTS; i++) {
            lb_ep_t *e = lb_eps[i];
            if (e == NULL || e == self) {
                continue;
            }
            if (e->count == LB_RING) {
                e->t->stats.rx_dropped++;
                continue;
            }
            e->ring[(e->head + e->count) % LB_RING] = g;
            e->count++;
        }
    }
    pthread_cond_broadcast(&lb_cond);
    pthread_mutex_unlock(&lb_mutex);
    return 0;
}

static int lb_send(hil_transport_t *t, const hil_can_frame_t *f)
{
    return lb_send_many(t, f, 1);
}

static int lb_recv(hil_transport_t *t, hil_can_frame_t *f, int64_t timeout_us)
{
    lb_ep_t *self = t->impl;
    struct timespec dl;
    clock_gettime(CLOCK_MONOTONIC, &dl);
    dl.tv_sec += (time_t)(timeout_us / 1000000);
    dl.tv_nsec += (long)(timeout_us % 1000000) * 1000;
    if (dl.tv_nsec >= 1000000000L) {
        dl.tv_sec++;
        dl.tv_nsec -= 1000000000L;
    }
    pthread_mutex_lock(&lb_mutex);
    while (self->count == 0) {
        if (timeout_us == 0 || pthread_cond_timedwait(&lb_cond, &lb_mutex, &dl) == ETIMEDOUT) {
            if (self->count == 0) {
                pthread_mutex_unlock(&lb_mutex);
                return 0;
            }
        }
    }
    *f = self->ring[self->head];
    self->head = (self->head + 1u) % LB_RING;
    self->count--;
    pthread_mutex_unlock(&lb_mutex);
    return 1;
}

static void lb_close(hil_transport_t *t)
{
    lb_ep_t *self = t->impl;
    pthread_mutex_lock(&lb_mutex);
    for (int i = 0; i < LB_MAX_ENDPOINTS; i++) {
        if (lb_eps[i] == self) {
            lb_eps[i] = NULL;
        }
    }
    pthread_mutex_unlock(&lb_mutex);
    free(self);
}

static const hil_transport_ops_t lb_ops = {lb_send, lb_recv, lb_close, lb_send_many};

int hil_loopback_open(hil_transport_t *t, char *err, size_t errlen)
{
    pthread_once(&lb_once, lb_init);
    lb_ep_t *e = calloc(1, sizeof *e);
    if (e == NULL) {
        snprintf(err, errlen, "transport loopback: out of memory");
        return -1;
    }
    e->t = t;
    pthread_mutex_lock(&lb_mutex);
    int slot = -1;
    for (int i = 0; i < LB_MAX_ENDPOINTS && slot < 0; i++) {
        if (lb_eps[i] == NULL) {
            slot = i;
        }
    }
    if (slot >= 0) {
        lb_eps[slot] = e;
    }
    pthread_mutex_unlock(&lb_mutex);
    if (slot < 0) {
        snprintf(err, errlen, "transport loopback: more than %d endpoints in one process",
                 LB_MAX_ENDPOINTS);
        free(e);
        return -1;
    }
    t->impl = e;
    t->ops = &lb_ops;
    snprintf(t->iface, sizeof t->iface, "loop0");
    return 0;
}
