/* transport_impl.h — the contract between the factory (transport.c) and the backends
 * (transport_socketcan.c, transport_lcm.c, transport_loopback.c): the operations table, the
 * endpoint struct and the shared helpers.  Internal to hil/bus; includes only transport.h and
 * knows no backend (their constructors are in transport_backends.h).  See bus.h for the tree. */
#ifndef SCARA_HIL_TRANSPORT_IMPL_H
#define SCARA_HIL_TRANSPORT_IMPL_H

#include <stdarg.h>

#include "transport.h"

typedef struct {
    int (*send)(hil_transport_t *t, const hil_can_frame_t *f);
    int (*recv)(hil_transport_t *t, hil_can_frame_t *f, int64_t timeout_us);
    void (*close)(hil_transport_t *t);
    /* optional (NULL: send one by one): n frames at once, e.g. one wake-up of the receiver */
    int (*send_many)(hil_transport_t *t, const hil_can_frame_t *f, int n);
} hil_transport_ops_t;

struct hil_transport {
    const hil_transport_ops_t *ops;
    char name[256];
    char iface[32];
    char error[512];
    hil_transport_stats_t stats;
    void *impl;
};

void hil_set_error(hil_transport_t *t, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
int64_t hil_now_realtime_us(void);
int64_t hil_now_monotonic_us(void);

#endif
