/* fault_inject.c — see fault_inject.h. */
#define _GNU_SOURCE
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_e2e.h"
#include "canmsg.h"
#include "fault_inject.h"

static int parse_u64(const char *s, uint64_t *out)
{
    char *end;
    errno = 0;
    const unsigned long long v = strtoull(s, &end, 10);
    if (errno || end == s || *end != '\0' || s[0] == '-') {
        return -1;
    }
    *out = v;
    return 0;
}

int hil_fault_parse(const char *spec, hil_fault_t *f, char *err, size_t errlen)
{
    char buf[256];
    if (strlen(spec) >= sizeof buf) {
        snprintf(err, errlen, "fault '%.40s...': too long", spec);
        return -1;
    }
    strcpy(buf, spec);
    memset(f, 0, sizeof *f);
    f->every = 1;
    char *save = NULL;
    char *kind = strtok_r(buf, ":", &save);
    char *frame = strtok_r(NULL, ":", &save);
    if (kind == NULL || frame == NULL) {
        snprintf(err, errlen, "fault '%s': expected KIND:FRAME[:every=N][:count=M][:from=T_S]",
                 spec);
        return -1;
    }
    if (strcmp(kind, "corrupt_crc") == 0) {
        f->kind = HIL_FAULT_CORRUPT_CRC;
    } else if (strcmp(kind, "stale_counter") == 0) {
        f->kind = HIL_FAULT_STALE_COUNTER;
    } else if (strcmp(kind, "drop_frame") == 0) {
        f->kind = HIL_FAULT_DROP;
    } else if (strcmp(kind, "delay_frame") == 0) {
        f->kind = HIL_FAULT_DELAY;
        f->delay = 1;
    } else if (strcmp(kind, "reorder_frame") == 0) {
        f->kind = HIL_FAULT_REORDER;
    } else {
        snprintf(err, errlen, "fault '%s': kind '%s' unknown (expected corrupt_crc, "
                              "stale_counter, drop_frame, delay_frame or reorder_frame)", spec, kind);
        return -1;
    }
    int idx = -1;
    for (uint32_t i = 0; i < CANMSG_COUNT; i++) {
        if (strcmp(canmsg_info(i)->name, frame) == 0) {
            idx = (int)i;
        }
    }
    if (idx < 0) {
        char names[512] = "";
        for (uint32_t i = 0; i < CANMSG_COUNT; i++) {
            strncat(names, canmsg_info(i)->name, sizeof names - strlen(names) - 3);
            if (i + 1 < CANMSG_COUNT) {
                strncat(names, ", ", sizeof names - strlen(names) - 1);
            }
        }
        snprintf(err, errlen, "fault '%s': frame '%s' is not in hil/bus/scara.dbc (expected one "
                              "of %s)", spec, frame, names);
        return -1;
    }
    f->can_id = canmsg_info((uint32_t)idx)->id;
    f->data_id = canmsg_info((uint32_t)idx)->e2e.data_id;
    /* the CANopen frames have no E2E (docs/bus.md): SYNC's counter is its byte 0, NMT and the
     * heartbeats have neither CRC nor counter */
    f->sync_counter = f->can_id == CANMSG_SYNC_ID;
    if (f->data_id == 0u && f->kind == HIL_FAULT_CORRUPT_CRC) {
        snprintf(err, errlen, "fault '%s': frame %s has no E2E CRC to corrupt (a CANopen frame, "
                              "docs/bus.md; expected stale_counter (SYNC only) or drop_frame)",
                 spec, frame);
        return -1;
    }
    if (f->data_id == 0u && f->kind == HIL_FAULT_STALE_COUNTER && !f->sync_counter) {
        snprintf(err, errlen, "fault '%s': frame %s has no counter to repeat (a CANopen frame, "
                              "docs/bus.md; expected drop_frame)", spec, frame);
        return -1;
    }
    for (char *kv; (kv = strtok_r(NULL, ":", &save)) != NULL;) {
        char *eq = strchr(kv, '=');
        if (eq == NULL) {
            snprintf(err, errlen, "fault '%s': '%s' is not key=value", spec, kv);
            return -1;
        }
        *eq = '\0';
        const char *v = eq + 1;
        uint64_t u = 0;
        if (strcmp(kv, "from") == 0) {
            char *end;
            errno = 0;
            const double t = strtod(v, &end);
            if (errno || end == v || *end != '\0' || !(t >= 0.0) || t > 1e9) {
                snprintf(err, errlen, "fault '%s': from=%s: expected a time >= 0 in seconds",
                         spec, v);
                return -1;
            }
            f->from_tick = (uint64_t)(t * 1000.0 + 0.5);
        } else if (strcmp(kv, "every") == 0 || strcmp(kv, "count") == 0) {
            if (parse_u64(v, &u) != 0 || u > 0xFFFFFFFFu || (kv[0] == 'e' && u == 0)) {
                snprintf(err, errlen, "fault '%s': %s=%s: expected an integer %s", spec, kv, v,
                         kv[0] == 'e' ? ">= 1" : ">= 0 (0 = unlimited)");
                return -1;
            }
            if (kv[0] == 'e') {
                f->every = (uint32_t)u;
            } else {
                f->count = (uint32_t)u;
            }
        } else if (strcmp(kv, "delay") == 0 && f->kind == HIL_FAULT_DELAY) {
            if (parse_u64(v, &u) != 0 || u < 1 || u > HIL_FAULT_HOLD) {
                snprintf(err, errlen, "fault '%s': delay=%s: expected an integer 1..%d (ticks)",
                         spec, v, HIL_FAULT_HOLD);
                return -1;
            }
            f->delay = (uint32_t)u;
        } else {
            snprintf(err, errlen, "fault '%s': key '%s' unknown (expected every, count, from%s)",
                     spec, kv, f->kind == HIL_FAULT_DELAY ? ", delay" : "");
            return -1;
        }
    }
    return 0;
}

static void hold(hil_fault_t *f, const hil_can_frame_t *frame, uint64_t tick)
{
    if (f->n_held >= HIL_FAULT_HOLD) {
        f->overflow++; /* dropped: the header's rule */
        return;
    }
    hil_fault_held_t *h = &f->held[f->n_held++];
    h->frame = *frame;
    h->due_tick = tick + (f->kind == HIL_FAULT_DELAY ? f->delay : 0u);
    h->armed = 0;
}

int hil_fault_take(hil_fault_t *faults, int n, uint64_t tick, hil_can_frame_t *out)
{
    for (int i = 0; i < n; i++) {
        hil_fault_t *f = &faults[i];
        for (uint32_t k = 0; k < f->n_held; k++) {
            const hil_fault_held_t *h = &f->held[k];
            if (f->kind == HIL_FAULT_DELAY ? tick >= h->due_tick : h->armed) {
                *out = h->frame;
                memmove(&f->held[k], &f->held[k + 1], (f->n_held - k - 1u) * sizeof f->held[0]);
                f->n_held--;
                return 1;
            }
        }
    }
    return 0;
}

int hil_fault_send(hil_fault_t *faults, int n, const hil_can_frame_t *frame, uint64_t tick,
                   hil_fault_emit_fn emit, void *ctx)
{
    hil_can_frame_t f;
    int rc;
    while (hil_fault_take(faults, n, tick, &f)) {
        if ((rc = emit(ctx, &f)) != 0) {
            return rc;
        }
    }
    f = *frame;
    if (hil_fault_apply(faults, n, &f, tick) && (rc = emit(ctx, &f)) != 0) {
        return rc;
    }
    while (hil_fault_take(faults, n, tick, &f)) {
        if ((rc = emit(ctx, &f)) != 0) {
            return rc;
        }
    }
    return 0;
}

int hil_fault_apply(hil_fault_t *faults, int n, hil_can_frame_t *frame, uint64_t tick)
{
    int send = 1;
    /* a frame sent after a held reorder frame releases it (hil_fault_take, after this one) */
    for (int i = 0; i < n; i++) {
        for (uint32_t k = 0; k < faults[i].n_held; k++) {
            faults[i].held[k].armed = 1;
        }
    }
    for (int i = 0; i < n; i++) {
        hil_fault_t *f = &faults[i];
        const int e2e = f->data_id != 0u;
        if (f->can_id != frame->id || (e2e && frame->len < CAN_E2E_MIN_LEN) ||
            (f->sync_counter && frame->len < 1u)) {
            continue;
        }
        const uint8_t counter = e2e ? can_e2e_counter(frame->data)
                                : f->sync_counter ? frame->data[0] : 0u;
        int apply = 0;
        if (tick >= f->from_tick && (f->count == 0 || f->applied < f->count)) {
            f->seen++;
            apply = (f->seen % f->every) == 0;
        }
        if (apply && !(f->kind == HIL_FAULT_STALE_COUNTER && !f->have_last)) {
            f->applied++;
            switch (f->kind) {
            case HIL_FAULT_CORRUPT_CRC:
                frame->data[0] ^= 0xA5u;
                break;
            case HIL_FAULT_STALE_COUNTER:
                if (e2e) {
                    (void)can_e2e_protect(f->data_id, f->last_counter, frame->data, frame->len);
                } else {
                    frame->data[0] = f->last_counter; /* SYNC: the counter repeated */
                }
                break;
            case HIL_FAULT_DROP:
                send = 0;
                break;
            case HIL_FAULT_DELAY:
            case HIL_FAULT_REORDER:
                if (send) {
                    hold(f, frame, tick);
                }
                send = 0;
                break;
            }
        }
        f->last_counter = counter;
        f->have_last = 1;
    }
    return send;
}
