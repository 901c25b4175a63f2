/*
 * g4_ilcstore.h — the ILC table in flash: two slots, the old table kept until the new one is
 * whole. The table itself is the core's byte image (firmware/core/ilc_persist.h: its own magic,
 * version, CRC-32 and the checks against the configuration); this store only keeps it safe.
 *
 * Slot = [header 32 B][image, padded with 0xFF to a double word], on whole 2 KB pages of bank 2:
 *   0   4  magic "G4IL" (0x4C493447)
 *   4   2  store format version (1)
 *   6   2  header size (32)
 *   8   4  sequence number (the newer slot has the larger one, modulo 2^32)
 *   12  4  image length [bytes]
 *   16  4  CRC-32 (ilc_crc32) of the image
 *   20  4  CRC-32 of bytes 0..19
 *   24  8  zero
 * Save: erase the slot that does NOT hold the newest valid table, program the image, program
 * the header LAST, read both back. Until the header's last double word is programmed the slot
 * does not validate (erased magic / wrong CRC), so a reset or power loss anywhere in the save
 * leaves the previous table as the newest valid one. The previous slot is never touched by a
 * save; it stays as the fall-back until the save after next.
 */
#ifndef SCARA_G4_ILCSTORE_H
#define SCARA_G4_ILCSTORE_H

#include <stdint.h>

#include "g4_flash.h"

#define ILCSTORE_MAGIC 0x4C493447U
#define ILCSTORE_VERSION 1U
#define ILCSTORE_HEADER 32U

typedef struct {
    flash_regs_t *regs;
    uint8_t *slot[2];       /* flash address of each slot (page aligned) */
    uint32_t bank;          /* flash bank of both slots (2 on the part) */
    uint32_t first_page[2]; /* page number (in the bank) of each slot's first page */
    uint32_t pages;         /* pages per slot */
} ilcstore_t;

typedef enum {
    ILCSTORE_OK = 0,
    ILCSTORE_EMPTY, /* find: no valid slot (first start, or both erased) */
    ILCSTORE_ERR_NULL,
    ILCSTORE_ERR_TOO_BIG, /* save: image longer than a slot holds */
    ILCSTORE_ERR_FLASH,   /* save: the flash driver failed: see flash */
    ILCSTORE_ERR_VERIFY,  /* save: the slot does not read back as the new table */
} ilcstore_status_t;

typedef struct {
    ilcstore_status_t code;
    g4_flash_result_t flash; /* the flash driver's result (ILCSTORE_ERR_FLASH) */
    int slot;                /* the slot found / written (−1: none) */
    uint32_t seq;            /* its sequence number */
    uint32_t len;            /* its image length [bytes] */
    const uint8_t *image;    /* find: the image in flash (memory mapped, read in place) */
} ilcstore_result_t;

const char *ilcstore_status_str(ilcstore_status_t s);

/* Bytes one slot can hold for an image. */
uint32_t ilcstore_capacity(const ilcstore_t *s);

/* 1 if slot i holds a whole table (magic, version, header CRC, length, image CRC), else 0. */
int ilcstore_slot_valid(const ilcstore_t *s, int i, uint32_t *seq, uint32_t *len);

/* The newest valid slot: ILCSTORE_OK with slot/seq/len/image, or ILCSTORE_EMPTY. */
ilcstore_result_t ilcstore_find(const ilcstore_t *s);

/* Write image (len bytes) as the new newest table, as described above. Blocking (bounded by
 * G4_FLASH_WAIT_READS per flash operation): call from thread mode, the tick interrupt preempts it;
 * the code runs from bank 1, so the tick is not stalled by the bank-2 operations. */
ilcstore_result_t ilcstore_save(const ilcstore_t *s, const uint8_t *image, uint32_t len);

#endif /* SCARA_G4_ILCSTORE_H */
