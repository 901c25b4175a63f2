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
        snprintf(out, len, "%s: %s 0x%08" PRIx64 ", expected 0x%08" PRIx64 " (\"ILCT\")", what,
                 r->field, (uint64_t)r->got, (uint64_t)r->expected);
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

/* Read the whole file (at most ILC_PERSIST_MAX + 1 bytes, so a too-long file is seen). */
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

ilc_file_status_t ilc_file_load(const char *path, const ilc_config_t *cfg, ilc_state_t *st,
                                char *msg, size_t msglen)
{
    (void)ilc_init(cfg, st);
    uint8_t *buf = malloc(ILC_PERSIST_MAX + 1u);
    if (buf == NULL) {
        say(msg, msglen, "ILC table %s: out of memory", path);
        return ILC_FILE_IO_ERROR;
    }
    size_t len = 0;
    if (read_file(path, buf, ILC_PERSIST_MAX + 1u, &len) != 0) {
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
    if (len > ILC_PERSIST_MAX) {
        r.code = ILC_PERSIST_TRAILING;
        r.field = NULL;
        r.got = (int64_t)len;
        r.expected = ILC_PERSIST_MAX;
        r.index = 0;
        (void)ilc_init(cfg, st);
    } else {
        r = ilc_persist_load(cfg, st, buf, len);
    }
    free(buf);
    if (r.code == ILC_PERSIST_OK) {
        say(msg, msglen, "ILC table %s: loaded %" PRIu32 " cells, %" PRIu32 " repetitions", path,
            st->cells_used, st->reps_learned);
        return ILC_FILE_OK;
    }
    char why[200];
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

/* An existing file at path that is not a valid table for cfg must not be replaced. */
static int existing_is_foreign(const char *path, const ilc_config_t *cfg, char *why, size_t whylen)
{
    uint8_t *buf = malloc(ILC_PERSIST_MAX + 1u);
    if (buf == NULL) {
        snprintf(why, whylen, "out of memory");
        return 1;
    }
    size_t len = 0;
    if (read_file(path, buf, ILC_PERSIST_MAX + 1u, &len) != 0) {
        const int e = errno;
        free(buf);
        if (e == ENOENT) {
            return 0;
        }
        snprintf(why, whylen, "cannot read it: %s", strerror(e));
        return 1;
    }
    ilc_persist_result_t r;
    if (len > ILC_PERSIST_MAX) {
        r.code = ILC_PERSIST_TRAILING;
        r.field = NULL;
        r.got = (int64_t)len;
        r.expected = ILC_PERSIST_MAX;
        r.index = 0;
    } else {
        r = ilc_persist_check(cfg, buf, len);
    }
    free(buf);
    if (r.code == ILC_PERSIST_OK) {
        return 0;
    }
    describe(&r, why, whylen);
    return 1;
}

static ilc_file_status_t save(const char *path, const ilc_config_t *cfg, const ilc_state_t *st,
                              size_t crash_after, char *msg, size_t msglen)
{
    char why[200];
    if (existing_is_foreign(path, cfg, why, sizeof why)) {
        say(msg, msglen,
            "ILC table %s: not saved, the file there is not a table for this "
            "configuration (%s) and is kept for inspection",
            path, why);
        return ILC_FILE_REFUSED;
    }
    uint8_t *buf = malloc(ILC_PERSIST_MAX);
    if (buf == NULL) {
        say(msg, msglen, "ILC table %s: out of memory", path);
        return ILC_FILE_IO_ERROR;
    }
    size_t len = 0;
    const ilc_persist_result_t r = ilc_persist_save(cfg, st, buf, ILC_PERSIST_MAX, &len);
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
    say(msg, msglen, "ILC table %s: saved %" PRIu32 " cells (%zu bytes)", path, st->cells_used,
        len);
    return ILC_FILE_OK;
}

ilc_file_status_t ilc_file_save(const char *path, const ilc_config_t *cfg, const ilc_state_t *st,
                                char *msg, size_t msglen)
{
    return save(path, cfg, st, SIZE_MAX, msg, msglen);
}

ilc_file_status_t ilc_file_save_crash(const char *path, const ilc_config_t *cfg,
                                      const ilc_state_t *st, size_t crash_after, char *msg,
                                      size_t msglen)
{
    return save(path, cfg, st, crash_after, msg, msglen);
}
