/*
 * candump_format_check — hil_candump_format (hand-formatted, hil/bus/transport.c) against
 * the printf definition of a candump -L line, for random frames (classic and FD, 11- and
 * 29-bit ids, every length, times up to 10^7 s).  Exit 0 when all agree; prints the first
 * mismatch otherwise.  Run by tests/hil/test_transport.py.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "transport.h"

static void reference(char *out, size_t outlen, const char *iface, const hil_can_frame_t *f)
{
    const int64_t s = f->t_us / 1000000, us = f->t_us % 1000000;
    int n = snprintf(out, outlen, "(%lld.%06lld) %s %03X#", (long long)s, (long long)us, iface,
                     (unsigned)f->id);
    size_t pos = (size_t)n;
    if (f->flags & HIL_CAN_FD) {
        n = snprintf(out + pos, outlen - pos, "#%X", (unsigned)((f->flags & HIL_CAN_BRS) ? 1 : 0));
        pos += (size_t)n;
    }
    for (unsigned i = 0; i < f->len; i++) {
        snprintf(out + pos, outlen - pos, "%02X", (unsigned)f->data[i]);
        pos += 2;
    }
}

static uint64_t rng = 88172645463325252ull;
static uint64_t next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

int main(void)
{
    static const uint8_t fd_lens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
    const char *ifaces[] = {"lcm0", "loop0", "vcan0", "can0"};
    for (long i = 0; i < 200000; i++) {
        hil_can_frame_t f;
        memset(&f, 0, sizeof f);
        const uint64_t r = next();
        f.id = (r & 1u) ? (uint32_t)(next() & 0x7FFu) : (uint32_t)(next() & 0x1FFFFFFFu);
        f.flags = (r & 2u) ? (uint8_t)(HIL_CAN_FD | ((r & 4u) ? HIL_CAN_BRS : 0u)) : 0u;
        f.len = (f.flags & HIL_CAN_FD) ? fd_lens[(r >> 8) % 16u] : (uint8_t)((r >> 8) % 9u);
        for (unsigned k = 0; k < f.len; k++) {
            f.data[k] = (uint8_t)next();
        }
        f.t_us = (r & 8u) ? (int64_t)(next() % 10000000000000ull) : (int64_t)(next() % 3000000u);
        const char *ifc = ifaces[(r >> 16) % 4u];
        char a[300], b[300];
        reference(a, sizeof a, ifc, &f);
        hil_candump_format(b, sizeof b, ifc, &f);
        if (strcmp(a, b) != 0) {
            printf("mismatch at frame %ld:\n  printf: %s\n  ours:   %s\n", i, a, b);
            return 1;
        }
    }
    printf("200000 random frames: hil_candump_format = the printf definition\n");
    return 0;
}
