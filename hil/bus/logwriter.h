/* logwriter.h — a log file written by a thread of its own (real time, docs/realtime.md).
 *
 * The session logs (buslog.h) are written per frame and per tick into a stdio buffer and flushed
 * every few hundred ticks; on a loaded machine one write(2) of that flush took 0.5-30 ms (dirty
 * page throttling of the disk every other engineer's build writes to), a stall of the 1 kHz
 * loop.  Wrapped, the FILE's writes only copy into a memory ring (allocated once, locked with the
 * rest of the process by mlockall) and a SCHED_OTHER thread does the write(2).  The caller's
 * bytes and their order are unchanged; when the ring is full the caller waits (counted), so the
 * log stays lossless.  Not part of the firmware core. */
#ifndef SCARA_HIL_LOGWRITER_H
#define SCARA_HIL_LOGWRITER_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* From now on, logs opened by buslog.h are wrapped with a ring of ring_bytes (0: no longer). */
void hil_logwriter_enable(size_t ring_bytes);
/* the ring size hil_logwriter_enable set (0: logs are written directly) */
size_t hil_logwriter_ring(void);

/* A FILE whose writes go through a ring of ring_bytes to `real` (written with write(2) on its
 * descriptor by a SCHED_OTHER thread; fclose of the returned FILE drains the ring, ends the
 * thread and closes `real`).  NULL (with errno) if the ring or the thread cannot be made; `real`
 * is then untouched. */
FILE *hil_logwriter_wrap(FILE *real, size_t ring_bytes);

#ifdef __cplusplus
}
#endif

#endif
