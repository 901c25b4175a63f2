/*
 * buslog.h — the session logs a bus node writes: a candump -L file of every frame and an LCM
 * log file (the format lcm-logger writes, readable by lcm-logplayer and the runner).
 * Timestamps are given by the caller: simulated time in lockstep (bit-reproducible logs),
 * wall-clock time in real time.
 */
#ifndef SCARA_HIL_BUSLOG_H
#define SCARA_HIL_BUSLOG_H

#include <stddef.h>
#include <stdint.h>

#include "transport.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hil_candump hil_candump_t;
typedef struct hil_lcmlog hil_lcmlog_t;

/* open for writing (truncates); NULL with a message naming the path on failure */
hil_candump_t *hil_candump_open(const char *path, const char *iface, char *err, size_t errlen);
/* one line "(t) iface ID#DATA"; t_us is the frame's time stamp */
int hil_candump_write(hil_candump_t *c, const hil_can_frame_t *f, int64_t t_us);
void hil_candump_flush(hil_candump_t *c);
void hil_candump_close(hil_candump_t *c);

hil_lcmlog_t *hil_lcmlog_open(const char *path, char *err, size_t errlen);
int hil_lcmlog_write(hil_lcmlog_t *l, const char *channel, const void *data, int32_t len,
                     int64_t t_us);
void hil_lcmlog_flush(hil_lcmlog_t *l);
void hil_lcmlog_close(hil_lcmlog_t *l);

#ifdef __cplusplus
}
#endif

#endif
