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
    } else {
        snprintf(err, errlen, "fault '%s': kind '%s' unknown (expected corrupt_crc, "
                              "stale_counter or drop_frame)", spec, kind);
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
        } else {
            snprintf(err, errlen, "fault '%s': key '%s' unknown (expected every, count, from)",
                     spec, kv);
            return -1;
        }
    }
    return 0;
}

int hil_fault_apply(hil_fault_t *faults, int n, hil_can_frame_t *frame, uint64_t tick)
{
    int send = 1;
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
            }
        }
        f->last_counter = counter;
        f->have_last = 1;
    }
    return send;
}
