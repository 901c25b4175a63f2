/*
 * codec_helper — drives the generated codec ($(BUILD)/gen/bus/canmsg.[ch]) from stdin, one
 * command per line, one answer per line; for tests/hil/test_codec_cantools.py.
 *
 *   T                       the message table: "M idx id name len fd cycle_ms delay_ms data_id
 *                           max_delta nsig" then per signal "S name start length signed
 *                           raw_min raw_max"; then "END"
 *   U idx HEX               typed unpack of a frame  -> "OK v0 v1 ..." | "ERR code"
 *   P idx v0 v1 ...         typed pack of raw values -> "OK HEX" | "ERR code"
 *   E idx v0 v1 ...         encode (pack + E2E CRC)  -> "OK HEX" | "ERR code"
 *   C idx HEX               E2E check of one frame with a fresh state -> "OK status-name"
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "canmsg.h"
#include "canmsg_dispatch.h"

static int parse_hex(const char *s, uint8_t *out, size_t cap, size_t *len)
{
    size_t n = strlen(s), k = 0;
    while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == ' ')) {
        n--;
    }
    if (n % 2 != 0 || n / 2 > cap) {
        return -1;
    }
    for (size_t i = 0; i < n; i += 2) {
        char b[3] = {s[i], s[i + 1], 0};
        char *end;
        out[k++] = (uint8_t)strtoul(b, &end, 16);
        if (*end != '\0') {
            return -1;
        }
    }
    *len = k;
    return 0;
}

int main(void)
{
    char line[4096];
    while (fgets(line, sizeof line, stdin) != NULL) {
        char *save = NULL;
        char *cmd = strtok_r(line, " \n", &save);
        if (cmd == NULL) {
            continue;
        }
        if (strcmp(cmd, "T") == 0) {
            for (uint32_t i = 0; i < CANMSG_COUNT; i++) {
                const canmsg_info_t *m = canmsg_info(i);
                printf("M %u %u %s %u %d %u %u %u %u %u\n", i, m->id, m->name, m->len, m->fd,
                       m->cycle_ms, m->delay_ms, m->e2e.data_id, m->e2e.max_delta, m->n_signals);
                for (uint32_t j = 0; j < m->n_signals; j++) {
                    const canmsg_signal_info_t *s = &m->signals[j];
                    printf("S %s %u %u %d %" PRId64 " %" PRId64 "\n", s->name, s->start, s->length,
                           s->is_signed, s->raw_min, s->raw_max);
                }
            }
            printf("END\n");
            fflush(stdout);
            continue;
        }
        char *a = strtok_r(NULL, " \n", &save);
        if (a == NULL) {
            printf("ERR usage\n");
            fflush(stdout);
            continue;
        }
        const uint32_t idx = (uint32_t)strtoul(a, NULL, 10);
        const canmsg_info_t *m = canmsg_info(idx);
        if (m == NULL) {
            printf("ERR index\n");
            fflush(stdout);
            continue;
        }
        uint8_t buf[64];
        size_t len = 0;
        if (strcmp(cmd, "U") == 0 || strcmp(cmd, "C") == 0) {
            char *h = strtok_r(NULL, " \n", &save);
            if (h == NULL || parse_hex(h, buf, sizeof buf, &len) != 0) {
                printf("ERR hex\n");
            } else if (cmd[0] == 'C') {
                can_e2e_state_t st;
                can_e2e_init(&st);
                printf("OK %s\n", can_e2e_status_name(can_e2e_check(&m->e2e, &st, buf, len)));
            } else {
                int64_t raw[64];
                const canmsg_status_t s = canmsg_dispatch_unpack(idx, buf, len, raw);
                if (s != CANMSG_OK) {
                    printf("ERR %d\n", (int)s);
                } else {
                    printf("OK");
                    for (uint32_t j = 0; j < m->n_signals; j++) {
                        printf(" %" PRId64, raw[j]);
                    }
                    printf("\n");
                }
            }
        } else if (strcmp(cmd, "P") == 0 || strcmp(cmd, "E") == 0) {
            int64_t raw[64];
            uint32_t j = 0;
            for (char *v; j < m->n_signals && (v = strtok_r(NULL, " \n", &save)) != NULL; j++) {
                raw[j] = strtoll(v, NULL, 10);
            }
            if (j != m->n_signals) {
                printf("ERR count\n");
            } else {
                const canmsg_status_t s =
                    canmsg_dispatch_pack(idx, raw, buf, sizeof buf, cmd[0] == 'E');
                if (s != CANMSG_OK) {
                    printf("ERR %d\n", (int)s);
                } else {
                    printf("OK ");
                    for (uint32_t k = 0; k < m->len; k++) {
                        printf("%02x", buf[k]);
                    }
                    printf("\n");
                }
            }
        } else {
            printf("ERR command\n");
        }
        fflush(stdout);
    }
    return 0;
}
