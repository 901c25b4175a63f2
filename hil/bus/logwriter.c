/* logwriter.c — see logwriter.h. */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "logwriter.h"

static size_t g_ring_bytes; /* hil_logwriter_enable: a process-wide setting of the HIL library */

void hil_logwriter_enable(size_t ring_bytes)
{
    g_ring_bytes = ring_bytes;
}

size_t hil_logwriter_ring(void)
{
    return g_ring_bytes;
}

typedef struct {
    FILE *real;
    int fd;
    char *ring;
    size_t size;
    size_t head, tail; /* bytes copied in / written out since the start */
    int closing, err;
    pthread_mutex_t mu; /* priority inheritance: the writer holds it only to move indices */
    pthread_cond_t more, space;
    pthread_t th;
} logw_t;

static void *writer(void *p)
{
    logw_t *w = p;
    pthread_mutex_lock(&w->mu);
    for (;;) {
        while (w->head == w->tail && !w->closing) {
            pthread_cond_wait(&w->more, &w->mu);
        }
        if (w->head == w->tail) {
            break; /* closing and drained */
        }
        const size_t head = w->head, tail = w->tail;
        pthread_mutex_unlock(&w->mu);
        /* the bytes tail..head, at most two pieces of the ring */
        size_t done = 0;
        int err = 0;
        while (tail + done < head && err == 0) {
            const size_t pos = (tail + done) % w->size;
            size_t n = head - tail - done;
            if (n > w->size - pos) {
                n = w->size - pos;
            }
            const ssize_t r = write(w->fd, w->ring + pos, n);
            if (r < 0 && errno == EINTR) {
                continue;
            }
            if (r <= 0) {
                err = r < 0 ? errno : EIO;
            } else {
                done += (size_t)r;
            }
        }
        pthread_mutex_lock(&w->mu);
        w->tail = head;
        if (err != 0 && w->err == 0) {
            w->err = err;
        }
        pthread_cond_broadcast(&w->space);
    }
    pthread_mutex_unlock(&w->mu);
    return NULL;
}

static ssize_t cookie_write(void *c, const char *buf, size_t n)
{
    logw_t *w = c;
    size_t done = 0;
    pthread_mutex_lock(&w->mu);
    while (done < n && w->err == 0) {
        while (w->head - w->tail == w->size && w->err == 0) {
            pthread_cond_wait(&w->space, &w->mu); /* the ring is full: the log stays lossless */
        }
        if (w->err != 0) {
            break;
        }
        const size_t pos = w->head % w->size;
        size_t k = w->size - (w->head - w->tail);
        if (k > n - done) {
            k = n - done;
        }
        if (k > w->size - pos) {
            k = w->size - pos;
        }
        memcpy(w->ring + pos, buf + done, k);
        w->head += k;
        done += k;
        pthread_cond_signal(&w->more);
    }
    const int err = w->err;
    pthread_mutex_unlock(&w->mu);
    if (done == 0 && err != 0) {
        errno = err;
        return -1;
    }
    return (ssize_t)done;
}

static int cookie_close(void *c)
{
    logw_t *w = c;
    pthread_mutex_lock(&w->mu);
    w->closing = 1;
    pthread_cond_signal(&w->more);
    pthread_mutex_unlock(&w->mu);
    pthread_join(w->th, NULL);
    const int err = w->err;
    const int rc = fclose(w->real);
    pthread_cond_destroy(&w->more);
    pthread_cond_destroy(&w->space);
    pthread_mutex_destroy(&w->mu);
    free(w->ring);
    free(w);
    if (err != 0) {
        errno = err;
        return -1;
    }
    return rc;
}

FILE *hil_logwriter_wrap(FILE *real, size_t ring_bytes)
{
    logw_t *w = calloc(1, sizeof *w);
    char *ring = ring_bytes > 0 ? malloc(ring_bytes) : NULL;
    if (w == NULL || ring == NULL) {
        free(w);
        free(ring);
        errno = ENOMEM;
        return NULL;
    }
    w->real = real;
    w->fd = fileno(real);
    w->ring = ring;
    w->size = ring_bytes;
    memset(ring, 0, ring_bytes); /* touch every page now, not in the loop */
    pthread_mutexattr_t ma;
    pthread_mutexattr_init(&ma);
    (void)pthread_mutexattr_setprotocol(&ma, PTHREAD_PRIO_INHERIT);
    pthread_mutex_init(&w->mu, &ma);
    pthread_mutexattr_destroy(&ma);
    pthread_cond_init(&w->more, NULL);
    pthread_cond_init(&w->space, NULL);
    /* the writer is an ordinary thread, whatever policy its creator runs under */
    pthread_attr_t ta;
    pthread_attr_init(&ta);
    pthread_attr_setinheritsched(&ta, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&ta, SCHED_OTHER);
    struct sched_param sp = {.sched_priority = 0};
    pthread_attr_setschedparam(&ta, &sp);
    const int rc = pthread_create(&w->th, &ta, writer, w);
    pthread_attr_destroy(&ta);
    if (rc != 0) {
        pthread_cond_destroy(&w->more);
        pthread_cond_destroy(&w->space);
        pthread_mutex_destroy(&w->mu);
        free(ring);
        free(w);
        errno = rc;
        return NULL;
    }
    cookie_io_functions_t io = {.read = NULL, .write = cookie_write, .seek = NULL, .close = cookie_close};
    FILE *f = fopencookie(w, "w", io);
    if (f == NULL) {
        const int e = errno;
        pthread_mutex_lock(&w->mu);
        w->closing = 1;
        pthread_cond_signal(&w->more);
        pthread_mutex_unlock(&w->mu);
        pthread_join(w->th, NULL);
        free(ring);
        free(w);
        errno = e;
        return NULL;
    }
    return f;
}
