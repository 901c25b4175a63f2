/*
 * bus.h — the scara-fc bus library (hil/bus/, docs/bus-library.md): the DBC (scara.dbc), the
 * codec generated from it, E2E, the transports, the bus log and fault injection.  One library
 * used by the firmware ports, the plant and the tools; the firmware core includes none of it
 * (the ports decode the frames and hand the core decoded inputs).
 *
 * Two halves, two archives (hil/bus/module.mk):
 *   portable  libbus.a   can_e2e.c, canmsg.c (generated): C11 under the core's rules (no heap,
 *                        no float, no globals); built per core configuration and for the
 *                        Cortex-M targets; what the G474 port and the PIL port link.
 *   host      libbusio.a transports, bus log, log writer, fault injection, canmsg_dispatch.c
 *                        (generated): POSIX, heap, threads; scara-fc, scara-plant, scara-sil and
 *                        the tools link it (with libbus.a).
 *
 * Which header may include which (a tree; an arrow points at what is included).  No header of
 * the library includes one of the firmware core, and no header of the core includes one of these.
 *
 *   portable
 *     can_e2e.h                          <stdint.h> <stddef.h> <stdbool.h> only
 *     canmsg.h (generated)          ──►  can_e2e.h
 *   host
 *     transport.h                        <stdint.h> <stddef.h> only: the public frame interface
 *     transport_impl.h  (internal)  ──►  transport.h   (ops table, endpoint struct, helpers)
 *     transport_backends.h (internal)──► transport.h   (the backends' constructors)
 *     transport_{socketcan,lcm,loopback}.c ──► transport_impl.h, transport_backends.h
 *                                          (transport_lcm.c also the LCM type scara_can_burst_t.h)
 *     transport.c (the factory)     ──►  transport_impl.h, transport_backends.h
 *     logwriter.h                        <stdio.h> only
 *     buslog.h                      ──►  transport.h          (buslog.c also logwriter.h)
 *     fault_inject.h                ──►  transport.h          (fault_inject.c also canmsg.h)
 *     canmsg_dispatch.h (generated) ──►  canmsg.h
 *     bus.h (this file)             ──►  every public header above (for host programs)
 *
 * Rules: a backend never includes another backend or the factory; transport.h includes no
 * other header of the library; the portable headers include no host header.  hil/rt/
 * (real-time set-up) may include logwriter.h; the library includes nothing of hil/rt/.
 */
#ifndef SCARA_HIL_BUS_H
#define SCARA_HIL_BUS_H

#include "buslog.h"
#include "can_e2e.h"
#include "canmsg.h"
#include "canmsg_dispatch.h"
#include "fault_inject.h"
#include "logwriter.h"
#include "transport.h"

#endif /* SCARA_HIL_BUS_H */
