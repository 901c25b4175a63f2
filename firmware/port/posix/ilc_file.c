/*
 * ilc_file.c — ILC tables in a file: atomic save (temp, fsync, rename, fsync dir), checked load
 * that moves a refused file aside. See ilc_file.h.
 */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include "ilc_file.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ilc_persist.h"

static void say(char *msg, size_t len, const char *fmt, ...)
{
    if (msg == NULL || len == 0) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    (void)vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

static void describe(const ilc_persist_result_t *r, char *out, size_t len)
{
    const char *what = ilc_persist_code_str(r->code);
    switch (r->code) {
    case ILC_PERSIST_TRUNCATED:
    case ILC_PERSIST_TRAILING:
        snprintf(out, len, "%s: %" PRId64 " bytes, expected %" PRId64, what, r->got, r->expected);
        break;
    case ILC_PERSIST_BAD_MAGIC:
        snprintf(out, len, "%s: %s 0x%08" PRIx64 ", expected 0x%08" PRIx64 " (\"%s\")", what,
                 r->field, (uint64_t)r->got, (uint64_t)r->expected,
                 r->expected == 0x50434C49 ? "ILCP" : "ILCT");
        break;
    case ILC_PERSIST_INDEX_MISMATCH:
        snprintf(out, len, "%s: the file holds the %s table, ilc_index = %s is configured", what,
                 r->got == ILC_PERSIST_INDEX_PATH ? "contour-position (path)"
                                                  : "paper's (q2, theta_r)",
                 r->expected == ILC_PERSIST_INDEX_PATH ? "1 (path)" : "0 (paper)");
        break;
    case ILC_PERSIST_BAD_VERSION:
        snprintf(out, len, "%s: version %" PRId64 " in the file, %" PRId64 " supported%s", what,
                 r->got, r->expected,
                 r->got == 1 ? " (version 1 tables were learned without the phase lead and "
                               "Q-filter fields)"
                             : "");
        break;
    case ILC_PERSIST_BAD_CRC:
        snprintf(out, len, "%s: stored 0x%08" PRIx64 ", computed 0x%08" PRIx64, what,
                 (uint64_t)r->got, (uint64_t)r->expected);
        break;
    case ILC_PERSIST_GEOMETRY_MISMATCH:
        snprintf(out, len, "%s: %s = %.6f m in the file, %.6f m configured", what, r->field,
                 (double)r->got / 16777216.0, (double)r->expected / 16777216.0);
        break;
    case ILC_PERSIST_GRID_MISMATCH:
        if (r->field != NULL && strncmp(r->field, "q2_", 3) == 0) {
            snprintf(out, len, "%s: %s = %.6f deg in the file, %.6f deg configured", what, r->field,
                     (double)r->got * 180.0 / 2147483648.0,
                     (double)r->expected * 180.0 / 2147483648.0);
        } else {
            snprintf(out, len, "%s: %s = %" PRId64 " in the file, %" PRId64 " configured", what,
                     r->field, r->got, r->expected);
        }
        break;
    case ILC_PERSIST_BAD_CELL:
    case ILC_PERSIST_DUPLICATE_CELL:
    case ILC_PERSIST_DOES_NOT_FIT:
        snprintf(out, len, "%s: cell %" PRIu32 ", %s = %" PRId64, what, r->index, r->field, r->got);
        break;
    default:
        if (r->field != NULL) {
            snprintf(out, len, "%s: %s = %" PRId64 " in the file, %" PRId64 " expected", what,
                     r->field, r->got, r->expected);
        } else {
            snprintf(out, len, "%s: %" PRId64 ", expected %" PRId64, what, r->got, r->expected);
        }
        break;
    }
}

/* the largest image of either index */
#define FILE_MAX ((ILC_PERSIST_MAX > ILC_PATH_PERSIST_MAX) ? ILC_PERSIST_MAX : ILC_PATH_PERSIST_MAX)

/* Read the whole file (at most FILE_MAX + 1 bytes, so a too-long file is seen). */
static int read_file(const char *path, uint8_t *buf, size_t cap, size_t *len)
{
    const int fd = open(path, O_RDONLY);
    if (fd < 0) {
        return -1;
    }
    size_t n = 0;
    while (n < cap) {
        const ssize_t r = read(fd, buf + n, cap - n);
        if (r < 0) {
            if (errno == EINTR) {
                continue;
            }
            const int e = errno;
            close(fd);
            errno = e;
            return -1;
        }
        if (r == 0) {
            break;
        }
        n += (size_t)r;
    }
    close(fd);
    *len = n;
    return 0;
}

/* Move a refused file to "<path>.rejected.<N>" without overwriting anything: link() fails
 * with EEXIST when the name is taken. */
static int move_aside(const char *path, char *dst, size_t dstlen)
{
    for (unsigned n = 1; n < 1000; ++n) {
        snprintf(dst, dstlen, "%s.rejected.%u", path, n);
        if (link(path, dst) == 0) {
            if (unlink(path) != 0) {
                return -1;
            }
            return 0;
        }
        if (errno != EEXIST) {
            return -1;
        }
    }
    errno = EEXIST;
    return -1;
}

/* The learner a file belongs to: the paper's (cfg, st) or the path's (pcfg, pst). */
typedef struct {
    const ilc_config_t *cfg;
    const ilc_state_t *st;
    const ilc_path_config_t *pcfg;
    const ilc_path_state_t *pst;
} learner_t;

/* where a load writes (the same learner, mutable) */
typedef struct {
    const ilc_config_t *cfg;
    ilc_state_t *st;
    const ilc_path_config_t *pcfg;
    ilc_path_state_t *pst;
} learner_mut_t;

static void learner_clear(const learner_mut_t *l)
{
    if (l->pst != NULL) {
        ilc_path_init(l->pst);
    } else {
        (void)ilc_init(l->cfg, l->st);
    }
}

static size_t learner_max(const ilc_path_config_t *pcfg)
{
    return (pcfg != NULL) ? ILC_PATH_PERSIST_MAX : ILC_PERSIST_MAX;
}

static ilc_persist_result_t too_long(size_t len, size_t max)
{
    ilc_persist_result_t r;
    r.code = ILC_PERSIST_TRAILING;
    r.field = NULL;
    r.got = (int64_t)len;
    r.expected = (int64_t)max;
    r.index = 0;
    return r;
}

static ilc_file_status_t load(const char *path, const learner_mut_t *l, char *msg, size_t msglen)
{
    learner_clear(l);
    uint8_t *buf = malloc(FILE_MAX + 1u);
    if (buf == NULL) {
        say(msg, msglen, "ILC table %s: out of memory", path);
        return ILC_FILE_IO_ERROR;
    }
    size_t len = 0;
    if (read_file(path, buf, FILE_MAX + 1u, &len) != 0) {
        const int e = errno;
        free(buf);
        if (e == ENOENT) {
            say(msg, msglen, "ILC table %s: none yet; learning starts from zero", path);
            return ILC_FILE_ABSENT;
        }
        say(msg, msglen, "ILC table %s: open/read: %s; learning starts from zero", path,
            strerror(e));
        return ILC_FILE_IO_ERROR;
    }
    ilc_persist_result_t r;
    if (len > FILE_MAX) {
        r = too_long(len, learner_max(l->pcfg));
        learner_clear(l);
    } else if (l->pst != NULL) {
        r = ilc_path_persist_load(l->pcfg, l->pst, buf, len);
    } else {
        r = ilc_persist_load(l->cfg, l->st, buf, len);
    }
    free(buf);
    if (r.code == ILC_PERSIST_OK) {
        if (l->pst != NULL) {
            say(msg, msglen,
                "ILC table %s: loaded the contour-position table, %" PRIu32 " cells, %" PRIu32
                " repetitions",
                path, l->pst->n_committed, l->pst->reps_learned);
        } else {
            say(msg, msglen, "ILC table %s: loaded %" PRIu32 " cells, %" PRIu32 " repetitions",
                path, l->st->cells_used, l->st->reps_learned);
        }
        return ILC_FILE_OK;
    }
    char why[240];
    describe(&r, why, sizeof why);
    char dst[4096];
    if (move_aside(path, dst, sizeof dst) == 0) {
        say(msg, msglen, "ILC table %s refused: %s; kept as %s; learning starts from zero", path,
            why, dst);
    } else {
        say(msg, msglen,
            "ILC table %s refused: %s; could not move it aside (%s), left in place and will not "
            "be overwritten; learning starts from zero",
            path, why, strerror(errno));
    }
    return ILC_FILE_REFUSED;
}

ilc_file_status_t ilc_file_load(const char *path, const ilc_config_t *cfg, ilc_state_t *st,
                                char *msg, size_t msglen)
{
    const learner_mut_t l = {cfg, st, NULL, NULL};
    return load(path, &l, msg, msglen);
}

ilc_file_status_t ilc_path_file_load(const char *path, const ilc_path_config_t *cfg,
                                     ilc_path_state_t *st, char *msg, size_t msglen)
{
    const learner_mut_t l = {NULL, NULL, cfg, st};
    return load(path, &l, msg, msglen);
}

/* An existing file at path that is not a valid table for cfg must not be replaced. */
static int existing_is_foreign(const char *path, const learner_t *l, char *why, size_t whylen)
{
    uint8_t *buf = malloc(FILE_MAX + 1u);
    if (buf == NULL) {
        snprintf(why, whylen, "out of memory");
        return 1;
    }
    size_t len = 0;
    if (read_file(path, buf, FILE_MAX + 1u, &len) != 0) {
        const int e = errno;
        free(buf);
        if (e == ENOENT) {
            return 0;
        }
        snprintf(why, whylen, "cannot read it: %s", strerror(e));
        return 1;
    }
    ilc_persist_result_t r;
    if (len > FILE_MAX) {
        r = too_long(len, learner_max(l->pcfg));
    } else if (l->pcfg != NULL) {
        r = ilc_path_persist_check(l->pcfg, buf, len);
    } else {
        r = ilc_persist_check(l->cfg, buf, len);
    }
    free(buf);
    if (r.code == ILC_PERSIST_OK) {
        return 0;
    }
    describe(&r, why, whylen);
    return 1;
}

static ilc_file_status_t save(const char *path, const learner_t *l, size_t crash_after, char *msg,
                              size_t msglen)
{
    char why[240];
    if (existing_is_foreign(path, l, why, sizeof why)) {
        say(msg, msglen,
            "ILC table %s: not saved, the file there is not a table for this "
            "configuration (%s) and is kept for inspection",
            path, why);
        return ILC_FILE_REFUSED;
    }
    uint8_t *buf = malloc(FILE_MAX);
    if (buf == NULL) {
        say(msg, msglen, "ILC table %s: out of memory", path);
        return ILC_FILE_IO_ERROR;
    }
    size_t len = 0;
    const ilc_persist_result_t r = (l->pcfg != NULL)
                                       ? ilc_path_persist_save(l->pcfg, l->pst, buf, FILE_MAX, &len)
                                       : ilc_persist_save(l->cfg, l->st, buf, FILE_MAX, &len);
    if (r.code != ILC_PERSIST_OK) {
        free(buf);
        say(msg, msglen, "ILC table %s: %s", path, ilc_persist_code_str(r.code));
        return ILC_FILE_IO_ERROR;
    }
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    const int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) {
        say(msg, msglen, "ILC table %s: open %s: %s", path, tmp, strerror(errno));
        free(buf);
        return ILC_FILE_IO_ERROR;
    }
    const size_t todo = (crash_after < len) ? crash_after : len;
    size_t n = 0;
    while (n < todo) {
        const ssize_t w = write(fd, buf + n, todo - n);
        if (w < 0) {
            if (errno == EINTR) {
                continue;
            }
            say(msg, msglen, "ILC table %s: write %s: %s", path, tmp, strerror(errno));
            close(fd);
            free(buf);
            return ILC_FILE_IO_ERROR;
        }
        n += (size_t)w;
    }
    free(buf);
    if (crash_after != SIZE_MAX) {
        close(fd); /* simulated power cut: the temp file holds crash_after bytes */
        say(msg, msglen, "ILC table %s: simulated crash after %zu of %zu bytes", path, todo, len);
        return ILC_FILE_IO_ERROR;
    }
    if (fsync(fd) != 0) {
        say(msg, msglen, "ILC table %s: fsync %s: %s", path, tmp, strerror(errno));
        close(fd);
        return ILC_FILE_IO_ERROR;
    }
    if (close(fd) != 0) {
        say(msg, msglen, "ILC table %s: close %s: %s", path, tmp, strerror(errno));
        return ILC_FILE_IO_ERROR;
    }
    if (rename(tmp, path) != 0) {
        say(msg, msglen, "ILC table %s: rename %s: %s", path, tmp, strerror(errno));
        return ILC_FILE_IO_ERROR;
    }
    /* make the rename durable: fsync the directory */
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash == NULL) {
        snprintf(dir, sizeof dir, ".");
    } else if (slash == dir) {
        dir[1] = '\0';
    } else {
        *slash = '\0';
    }
    const int dfd = open(dir, O_RDONLY);
    if (dfd >= 0) {
        (void)fsync(dfd);
        close(dfd);
    }
    say(msg, msglen, "ILC table %s: saved %" PRIu32 " cells (%zu bytes)", path,
        (l->pst != NULL) ? l->pst->n_committed : l->st->cells_used, len);
    return ILC_FILE_OK;
}

ilc_file_status_t ilc_file_save(const char *path, const ilc_config_t *cfg, const ilc_state_t *st,
                                char *msg, size_t msglen)
{
    const learner_t l = {cfg, st, NULL, NULL};
    return save(path, &l, SIZE_MAX, msg, msglen);
}

ilc_file_status_t ilc_file_save_crash(const char *path, const ilc_config_t *cfg,
                                      const ilc_state_t *st, size_t crash_after, char *msg,
                                      size_t msglen)
{
    const learner_t l = {cfg, st, NULL, NULL};
    return save(path, &l, crash_after, msg, msglen);
}

ilc_file_status_t ilc_path_file_save(const char *path, const ilc_path_config_t *cfg,
                                     const ilc_path_state_t *st, char *msg, size_t msglen)
{
    const learner_t l = {NULL, NULL, cfg, st};
    return save(path, &l, SIZE_MAX, msg, msglen);
}
