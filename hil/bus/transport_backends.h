/* transport_backends.h — the backends' constructors, for the factory (transport.c) that picks
 * one by name and for the backends that define them.  Internal to hil/bus; includes only
 * transport.h (a backend's own internals are in its .c file).  See bus.h for the tree. */
#ifndef SCARA_HIL_TRANSPORT_BACKENDS_H
#define SCARA_HIL_TRANSPORT_BACKENDS_H

#include <stddef.h>

#include "transport.h"

/* constructors: fill t->ops, t->impl, t->iface and return 0, or write err and return -1 */
int hil_socketcan_open(hil_transport_t *t, const char *ifname, char *err, size_t errlen);
int hil_lcm_open(hil_transport_t *t, const char *url, char *err, size_t errlen);
int hil_loopback_open(hil_transport_t *t, char *err, size_t errlen);

#endif
