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
 *          delay_frame     hold the frame and send it delay=K ticks later (1..8; default 1), with
 *                          its own counter and CRC: the receiver sees the sample of another tick
 *                          (a stale sample now, an old one later)
 *          reorder_frame   hold the frame and send it right after the next frame this node
 *                          sends (within the burst when there is one, else at the next tick)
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

#define HIL_FAULT_HOLD 8 /* frames a delay_frame / reorder_frame fault holds at once */

typedef enum {
    HIL_FAULT_CORRUPT_CRC = 1,
    HIL_FAULT_STALE_COUNTER,
    HIL_FAULT_DROP,
    HIL_FAULT_DELAY,
    HIL_FAULT_REORDER
} hil_fault_kind_t;

typedef struct {
    hil_can_frame_t frame;
    uint64_t due_tick; /* delay: sent at the first send at or after this tick */
    int armed;         /* reorder: a frame has been sent after it */
} hil_fault_held_t;

typedef struct {
    hil_fault_kind_t kind;
    uint32_t can_id;
    uint16_t data_id; /* 0: no E2E (a CANopen frame) */
    int sync_counter; /* the frame is SYNC: its counter is byte 0 */
    uint32_t every, count;
    uint64_t from_tick;
    uint32_t delay; /* delay_frame: ticks */
    /* state */
    uint64_t seen, applied;
    uint8_t last_counter;
    int have_last;
    hil_fault_held_t held[HIL_FAULT_HOLD]; /* delay_frame / reorder_frame, oldest first */
    uint32_t n_held, overflow;
} hil_fault_t;

/* parse one SPEC; 0, or -1 with a message naming the part that is wrong */
int hil_fault_parse(const char *spec, hil_fault_t *f, char *err, size_t errlen);

/* Apply the faults to a frame about to be sent at `tick`.  Returns 1 if the frame is to be
 * sent (possibly modified), 0 if it is dropped or held (delay_frame, reorder_frame: it comes
 * back from hil_fault_take). */
int hil_fault_apply(hil_fault_t *faults, int n, hil_can_frame_t *frame, uint64_t tick);

/* One held frame that is due at `tick` (a delay that has run out, a reorder with a frame sent
 * after it): copied to *out and released, returns 1; 0 when none is due. */
int hil_fault_take(hil_fault_t *faults, int n, uint64_t tick, hil_can_frame_t *out);

/* Send a frame through the faults: the held frames now due, then the frame itself (unless the
 * faults drop or hold it), then the held frames it made due (a reorder), each through emit.
 * Returns 0, or the first non-zero result of emit. The one way a node sends with faults. */
typedef int (*hil_fault_emit_fn)(void *ctx, const hil_can_frame_t *frame);
int hil_fault_send(hil_fault_t *faults, int n, const hil_can_frame_t *frame, uint64_t tick,
                   hil_fault_emit_fn emit, void *ctx);

#ifdef __cplusplus
}
#endif

#endif
