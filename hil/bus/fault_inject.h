/*
 * fault_inject.h — frame faults a bus node injects into the frames it sends (HIL tests).
 *
 *   SPEC = KIND:FRAME:every=N:count=M:from=T_S
 *   KIND = corrupt_crc     flip the CRC byte (the receiver must count a CRC error)
 *          stale_counter   send with the previous frame's alive counter, CRC recomputed
 *                          (the receiver must see a repeated counter = a stale sample); on
 *                          SYNC (CANopen, no E2E) its counter byte repeated
 *   (NMT and the heartbeats have no CRC nor counter: drop_frame only; SYNC: no corrupt_crc)
 *          drop_frame      do not send the frame (the receiver must count it lost / stale)
 *   FRAME = a DBC message name (e.g. FT_Data); every = apply to every N-th frame of that id
 *   from T_S; count = at most M times (0 = unlimited); T_S in simulated seconds.
 * The same syntax as the runner's scenario faults (docs/scenarios.md).
 */
#ifndef SCARA_HIL_FAULT_INJECT_H
#define SCARA_HIL_FAULT_INJECT_H

#include <stddef.h>
#include <stdint.h>

#include "transport.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HIL_MAX_FAULTS 16

typedef enum { HIL_FAULT_CORRUPT_CRC = 1, HIL_FAULT_STALE_COUNTER, HIL_FAULT_DROP } hil_fault_kind_t;

typedef struct {
    hil_fault_kind_t kind;
    uint32_t can_id;
    uint16_t data_id; /* 0: no E2E (a CANopen frame) */
    int sync_counter; /* the frame is SYNC: its counter is byte 0 */
    uint32_t every, count;
    uint64_t from_tick;
    /* state */
    uint64_t seen, applied;
    uint8_t last_counter;
    int have_last;
} hil_fault_t;

/* parse one SPEC; 0, or -1 with a message naming the part that is wrong */
int hil_fault_parse(const char *spec, hil_fault_t *f, char *err, size_t errlen);

/* Apply the faults to a frame about to be sent at `tick`.  Returns 1 if the frame is to be
 * sent (possibly modified), 0 if it is dropped. */
int hil_fault_apply(hil_fault_t *faults, int n, hil_can_frame_t *frame, uint64_t tick);

#ifdef __cplusplus
}
#endif

#endif
