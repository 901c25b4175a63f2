/*
 * can_e2e.h — end-to-end protection of the scara-fc CAN frames (CRC-8 + alive counter).
 *
 * Frame layout shared by every frame of hil/bus/scara.dbc (the codec generator refuses a DBC
 * that breaks it):
 *   byte 0        CRC-8 SAE J1850 over: data id low byte, data id high byte, bytes 1..n-1
 *   byte 1 [3:0]  alive counter, 0..15, wraps
 * The data id is a per-frame 16-bit constant (DBC attribute E2E_DataID): a frame whose bytes
 * happen to be valid for another frame, or that arrives under another CAN id, fails the CRC.
 *
 * CRC-8 SAE J1850: polynomial 0x1D, initial value 0xFF, final XOR 0xFF, no reflection;
 * check value crc("123456789") = 0x4B.  Same parameters as AUTOSAR E2E Profile 1/2's
 * Crc_CalculateCRC8.
 *
 * Alive counter check (AUTOSAR-style delta): with d = (received − last) mod 16
 *   d == 1                  → OK
 *   2 <= d <= max_delta     → OK_SOME_LOST (d − 1 frames lost, counted)
 *   d == 0                  → REPEATED (stale: the same frame again)
 *   d >  max_delta          → WRONG_SEQUENCE
 * The first frame after init (or after resync) has no reference → INITIAL (accepted).
 * A frame with a bad length or CRC never updates the reference counter.
 *
 * All functions are pure: no globals, no heap, no floating point; the state is owned by the
 * caller.  Counters saturate at UINT32_MAX.
 */
#ifndef SCARA_CAN_E2E_H
#define SCARA_CAN_E2E_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define CAN_E2E_CRC_BYTE 0u     /* compile-time constant: byte index of the CRC */
#define CAN_E2E_COUNTER_BYTE 1u /* compile-time constant: byte index of the counter nibble */
#define CAN_E2E_COUNTER_MASK 0x0Fu
#define CAN_E2E_MIN_LEN 2u /* a protected frame has at least the CRC and the counter byte */
#define CAN_E2E_MAX_LEN 64u

typedef enum {
    CAN_E2E_OK = 0,         /* CRC good, counter advanced by exactly 1 */
    CAN_E2E_OK_SOME_LOST,   /* CRC good, counter advanced by 2..max_delta */
    CAN_E2E_INITIAL,        /* CRC good, first frame: no reference counter yet */
    CAN_E2E_REPEATED,       /* CRC good, counter unchanged: stale frame */
    CAN_E2E_WRONG_SEQUENCE, /* CRC good, counter jumped by more than max_delta */
    CAN_E2E_BAD_CRC,        /* CRC mismatch */
    CAN_E2E_BAD_LENGTH      /* length differs from the configured frame length */
} can_e2e_status_t;

typedef struct {
    uint16_t data_id;  /* per-frame data id (DBC attribute E2E_DataID) */
    uint8_t len;       /* expected frame length [bytes], CAN_E2E_MIN_LEN..CAN_E2E_MAX_LEN */
    uint8_t max_delta; /* largest accepted counter step, 1..15 (1: no frame may be lost) */
} can_e2e_config_t;

typedef struct {
    uint8_t last_counter; /* counter of the last accepted frame */
    bool synced;          /* false until a frame has been accepted */
    uint32_t ok;          /* frames accepted (OK, OK_SOME_LOST, INITIAL) */
    uint32_t crc_errors;
    uint32_t length_errors;
    uint32_t repeated;       /* stale frames (counter did not advance) */
    uint32_t wrong_sequence; /* counter jumps beyond max_delta */
    uint32_t lost;           /* frames missing inside accepted jumps (d − 1 each) */
} can_e2e_state_t;

/* can_e2e_crc8_update: feeds len bytes into a running CRC register (no final XOR).
 * Start with 0xFF; finish with can_e2e_crc8_final.  Integer only, no overflow. */
uint8_t can_e2e_crc8_update(uint8_t reg, const uint8_t *data, size_t len);

/* can_e2e_crc8_final: applies the final XOR 0xFF. */
static inline uint8_t can_e2e_crc8_final(uint8_t reg)
{
    return (uint8_t)(reg ^ 0xFFu);
}

/* can_e2e_crc8: CRC-8 SAE J1850 of a buffer; can_e2e_crc8("123456789", 9) == 0x4B. */
uint8_t can_e2e_crc8(const uint8_t *data, size_t len);

/* can_e2e_frame_crc: the CRC byte a frame must carry: over data_id (low, high) and
 * frame[1..len-1].  len >= 1 (len 1 covers the data id only). */
uint8_t can_e2e_frame_crc(uint16_t data_id, const uint8_t *frame, size_t len);

/* can_e2e_protect: writes counter (mod 16) into frame[1] bits 3..0 (bits 7..4 kept) and then
 * the CRC into frame[0].  len >= CAN_E2E_MIN_LEN; a shorter frame is left untouched and
 * false is returned. */
bool can_e2e_protect(uint16_t data_id, uint8_t counter, uint8_t *frame, size_t len);

/* can_e2e_counter: the alive counter of a frame (frame[1] bits 3..0); len >= 2. */
static inline uint8_t can_e2e_counter(const uint8_t *frame)
{
    return (uint8_t)(frame[CAN_E2E_COUNTER_BYTE] & CAN_E2E_COUNTER_MASK);
}

/* can_e2e_init: clears the state (no reference counter, counters zero). */
void can_e2e_init(can_e2e_state_t *st);

/* can_e2e_check: checks one received frame against cfg and the state; updates the state
 * (reference counter only for frames with good length and CRC, and not for REPEATED) and
 * the error counters.  WRONG_SEQUENCE resynchronises on the received counter, so one bad
 * jump is counted once.  Scaling and overflow: counters saturate at UINT32_MAX; the
 * counter difference is computed mod 16. */
can_e2e_status_t can_e2e_check(const can_e2e_config_t *cfg, can_e2e_state_t *st,
                               const uint8_t *frame, size_t len);

/* can_e2e_accepted: true for OK, OK_SOME_LOST and INITIAL (the data may be used). */
static inline bool can_e2e_accepted(can_e2e_status_t s)
{
    return s == CAN_E2E_OK || s == CAN_E2E_OK_SOME_LOST || s == CAN_E2E_INITIAL;
}

/* can_e2e_status_name: a short constant name for messages ("ok", "bad-crc", ...). */
const char *can_e2e_status_name(can_e2e_status_t s);

#endif /* SCARA_CAN_E2E_H */
