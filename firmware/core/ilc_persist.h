/*
 * ilc_persist.h — the ILC tables as a byte image (pure: serialize into / parse from a
 * caller-provided buffer; the file or flash I/O is the port's: firmware/port/posix/ilc_file.h).
 *
 * Image format, version 2, little-endian, no padding (version 1, before the learner's front
 * end, had 0 at 44..47 and is refused: its cells were learned without lead and Q-filter
 * information):
 *   off  size  field
 *   0    4     magic "ILCT"
 *   4    2     format version (2)
 *   6    2     header size in bytes (48)
 *   8    2     N1                          } grid definition: must equal the config's
 *   10   2     N2                          }
 *   12   4     q2_min, signed binary angle }
 *   16   4     q2_max, signed binary angle }
 *   20   4     l1 [m] Q7.24                } robot geometry the table was learned for:
 *   24   4     l2 [m] Q7.24                } must equal the config's
 *   28   4     number of cells n (≤ ILC_CELLS_MAX)
 *   32   4     repetitions learned
 *   36   4     repetitions faulted
 *   40   4     λ it was learned with, Q16 (information only)
 *   44   2     phase lead L [ticks]          } the learner the cells were learned with:
 *   46   2     Q-filter M [ticks], 1 = none  } must equal the config's (cfg.lead, cfg.qf_len)
 *   48   16·n  cells in slot order: key u32 (1 + i·N2 + j), ΔF/W i32 Q7.24, E/W i32 Q7.24,
 *              W u32 Q16
 *   ..   4     CRC-32 (IEEE 802.3, reflected 0xEDB88320, init and final xor 0xFFFFFFFF) of
 *              every byte before it
 * Only the committed tables (what the next repetition reads) are saved: call after
 * ilc_end_repetition.
 */
#ifndef SCARA_ILC_PERSIST_H
#define SCARA_ILC_PERSIST_H

#include <stddef.h>
#include <stdint.h>

#include "ilc.h"
#include "ilc_path.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ILC_PERSIST_VERSION 2u
#define ILC_PERSIST_HEADER 48u
#define ILC_PERSIST_CELL 16u
/* the largest image: 48 + 16·1920 + 4 = 30 772 bytes */
#define ILC_PERSIST_MAX (ILC_PERSIST_HEADER + ILC_PERSIST_CELL * ILC_CELLS_MAX + 4u)

typedef enum {
    ILC_PERSIST_OK = 0,
    ILC_PERSIST_NULL,              /* a NULL pointer */
    ILC_PERSIST_BUFFER_SMALL,      /* save: buffer of `got` bytes, `expected` needed */
    ILC_PERSIST_TRUNCATED,         /* image of `got` bytes, `expected` needed */
    ILC_PERSIST_TRAILING,          /* image of `got` bytes, `expected` for its cell count */
    ILC_PERSIST_BAD_MAGIC,         /* not an ILC table: `got` = first 4 bytes (LE) */
    ILC_PERSIST_BAD_VERSION,       /* format version `got`, `expected` supported */
    ILC_PERSIST_BAD_HEADER,        /* header size `got`, `expected` */
    ILC_PERSIST_TOO_MANY_CELLS,    /* `got` cells, at most `expected` */
    ILC_PERSIST_BAD_CRC,           /* stored `got`, computed `expected` */
    ILC_PERSIST_GRID_MISMATCH,     /* `field` differs: table `got`, config `expected` */
    ILC_PERSIST_GEOMETRY_MISMATCH, /* `field` differs: table `got`, config `expected` */
    ILC_PERSIST_BAD_CELL,          /* cell `index`: `field` = `got`, allowed up to `expected` */
    ILC_PERSIST_DUPLICATE_CELL,    /* cell `index` repeats key `got` */
    ILC_PERSIST_DOES_NOT_FIT,      /* cell `index` finds no slot in this store */
    ILC_PERSIST_BUSY,              /* save: the end of a repetition is still being merged */
    ILC_PERSIST_LEARNER_MISMATCH, /* `field` (lead, qf_len) differs: table `got`, config `expected` */
    ILC_PERSIST_INDEX_MISMATCH,   /* the file holds index `got`, the config uses `expected`
                                     (ILC_PERSIST_INDEX_PAPER / _PATH) */
} ilc_persist_code_t;

/* Which index a table holds: the image's magic says it ("ILCT" the paper's (q2, θr) table, "ILCP"
 * the contour-position table of ilc_path.h); each loader refuses the other's. */
#define ILC_PERSIST_INDEX_PAPER 1
#define ILC_PERSIST_INDEX_PATH 2

typedef struct {
    ilc_persist_code_t code;
    const char *field; /* the header field or cell field concerned, or NULL */
    int64_t got;
    int64_t expected;
    uint32_t index; /* cell index for the cell errors */
} ilc_persist_result_t;

/* A short English description of a code, e.g. "CRC-32 mismatch" (static string). */
const char *ilc_persist_code_str(ilc_persist_code_t code);

/* CRC-32 (IEEE) of len bytes; crc32("123456789") = 0xCBF43926. Nibble table, bounded loop. */
uint32_t ilc_crc32(const uint8_t *buf, size_t len);

/* Bytes ilc_persist_save will write for this state. */
size_t ilc_persist_size(const ilc_state_t *st);

/* Serialize the committed tables into buf (capacity cap); *len = bytes written. */
ilc_persist_result_t ilc_persist_save(const ilc_config_t *cfg, const ilc_state_t *st, uint8_t *buf,
                                      size_t cap, size_t *len);

/* Validate an image against cfg without touching any state: everything ilc_persist_load checks
 * except duplicates and fitting (which need the store). */
ilc_persist_result_t ilc_persist_check(const ilc_config_t *cfg, const uint8_t *buf, size_t len);

/* Validate, then load the image into st (replacing its tables). On any error st is left empty
 * (as after ilc_init): learning starts from zero, nothing is half-applied. */
ilc_persist_result_t ilc_persist_load(const ilc_config_t *cfg, ilc_state_t *st, const uint8_t *buf,
                                      size_t len);

/*
 * The contour-position table (ilc_path.h) as a byte image, version 1, little-endian:
 *   off  size  field
 *   0    4     magic "ILCP"
 *   4    2     format version (1)
 *   6    2     header size in bytes (48)
 *   8    2     index (ILC_PERSIST_INDEX_PATH)
 *   10   2     Q filter M [cells]        } the learner the cells were learned with:
 *   12   4     cell length [m] Q7.24     } must equal the config's
 *   16   4     lead [cells] Q8           }
 *   20   4     l1 [m] Q7.24              } robot geometry the points were traced with:
 *   24   4     l2 [m] Q7.24              } must equal the config's
 *   28   4     number of cells n (≤ ILC_PATH_CELLS)
 *   32   4     repetitions learned
 *   36   4     repetitions faulted
 *   40   4     tol [m] Q7.24 (information only)
 *   44   4     repeatability floor [N] Q16 (information only)
 *   48   14·n  cells in path order: x i32 Q24, y i32 Q24, a i32 Q16, d′ i16 Q8
 *   ..   4     CRC-32 (as above) of every byte before it
 * Only the committed table is saved (not while ilc_path_committing).
 */
#define ILC_PATH_PERSIST_VERSION 1u
#define ILC_PATH_PERSIST_HEADER 48u
#define ILC_PATH_PERSIST_CELL 14u
#define ILC_PATH_PERSIST_MAX                                                                       \
    (ILC_PATH_PERSIST_HEADER + ILC_PATH_PERSIST_CELL * ILC_PATH_CELLS + 4u) /* 43 060 */

size_t ilc_path_persist_size(const ilc_path_state_t *st);
ilc_persist_result_t ilc_path_persist_save(const ilc_path_config_t *cfg, const ilc_path_state_t *st,
                                           uint8_t *buf, size_t cap, size_t *len);
/* Validate an image against cfg (an "ILCT" image: ILC_PERSIST_INDEX_MISMATCH). */
ilc_persist_result_t ilc_path_persist_check(const ilc_path_config_t *cfg, const uint8_t *buf,
                                            size_t len);
/* Validate, then load (replacing the table); on any error st is left empty (ilc_path_init). */
ilc_persist_result_t ilc_path_persist_load(const ilc_path_config_t *cfg, ilc_path_state_t *st,
                                           const uint8_t *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_ILC_PERSIST_H */
