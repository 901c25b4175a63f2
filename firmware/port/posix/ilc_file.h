/*
 * ilc_file.h — the ILC tables in a file (POSIX): atomic save, checked load.
 *
 * Save: the image (firmware/core/ilc_persist.h) goes to "<path>.tmp", is fsync'ed, then renamed
 * over <path> and the directory fsync'ed. A crash at any point leaves either the old or the new
 * table at <path>, never a mix. Save refuses to replace an existing <path> that is not a valid
 * table for this config (it is kept for inspection).
 * Load: an absent file is not an error (learning starts from zero). A file that is refused
 * (truncated, corrupted, another grid or geometry, …) is renamed to "<path>.rejected.<N>" (the
 * first free N; never overwriting anything), the message says why and where it went, and the
 * state is left empty: learning starts from zero.
 */
#ifndef SCARA_ILC_FILE_H
#define SCARA_ILC_FILE_H

#include <stddef.h>

#include "ilc.h"
#include "ilc_path.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    ILC_FILE_OK = 0,   /* loaded / saved */
    ILC_FILE_ABSENT,   /* load: no file; state empty */
    ILC_FILE_REFUSED,  /* load: bad file, moved aside (or kept), state empty; save: refused */
    ILC_FILE_IO_ERROR, /* an I/O error; msg has the call, the path and errno's text */
} ilc_file_status_t;

/* msg (may be NULL) receives one line for the operator, e.g.
 * "ILC table t.ilc refused: CRC-32 mismatch (corrupted): crc32 stored 0x1234abcd, computed
 *  0x9e2f0011; kept as t.ilc.rejected.1; learning starts from zero" */
ilc_file_status_t ilc_file_load(const char *path, const ilc_config_t *cfg, ilc_state_t *st,
                                char *msg, size_t msglen);
ilc_file_status_t ilc_file_save(const char *path, const ilc_config_t *cfg, const ilc_state_t *st,
                                char *msg, size_t msglen);

/* The same for the contour-position table (ilc_path.h): a file holding the paper's table (or the
 * paper's loader given a path table) is refused with "learned on another ILC index". */
ilc_file_status_t ilc_path_file_load(const char *path, const ilc_path_config_t *cfg,
                                     ilc_path_state_t *st, char *msg, size_t msglen);
ilc_file_status_t ilc_path_file_save(const char *path, const ilc_path_config_t *cfg,
                                     const ilc_path_state_t *st, char *msg, size_t msglen);

/* Test hook: a save that "crashes" after writing crash_after bytes of the temporary file
 * (no fsync, no rename), as a power cut would. Returns ILC_FILE_IO_ERROR. */
ilc_file_status_t ilc_file_save_crash(const char *path, const ilc_config_t *cfg,
                                      const ilc_state_t *st, size_t crash_after, char *msg,
                                      size_t msglen);

#ifdef __cplusplus
}
#endif

#endif /* SCARA_ILC_FILE_H */
