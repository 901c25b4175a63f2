/*
 * pil_codec.h — the step frames' payload coding of processor-in-the-loop (pil_proto.h): each
 * side keeps the previous structure of each direction; a payload is the XOR with it, the
 * runs of zero bytes written as 0x00 + run length (1..255). Consecutive ticks differ in a few
 * bytes, so the frames shrink (464 → ~150 bytes for ctl_outputs_t), and on QEMU's UART every
 * byte costs (docs/pil.md). Shared by the target (pil_target.c) and the host (pil_link.c).
 */
#ifndef SCARA_PIL_CODEC_H
#define SCARA_PIL_CODEC_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* dst (room for 2n bytes) = the coding of a against prev; prev = a. Returns the length. */
static inline size_t pil_pack(const uint8_t *a, uint8_t *prev, size_t n, uint8_t *dst)
{
    size_t o = 0U;
    size_t i = 0U;
    while (i < n) {
        const uint8_t x = (uint8_t)(a[i] ^ prev[i]);
        if (x != 0U) {
            dst[o++] = x;
            i++;
        } else {
            size_t run = 0U;
            while (i < n && run < 255U && a[i] == prev[i]) {
                run++;
                i++;
            }
            dst[o++] = 0U;
            dst[o++] = (uint8_t)run;
        }
    }
    memcpy(prev, a, n);
    return o;
}

/* out = prev = the structure src codes against prev. 0, or -1 if src does not decode to
 * exactly n bytes (prev then unspecified). */
static inline int pil_unpack(const uint8_t *src, size_t len, uint8_t *prev, size_t n, uint8_t *out)
{
    size_t o = 0U;
    size_t i = 0U;
    while (i < len) {
        if (src[i] != 0U) {
            if (o >= n) {
                return -1;
            }
            prev[o] = (uint8_t)(prev[o] ^ src[i]);
            o++;
            i++;
        } else {
            if (i + 1U >= len) {
                return -1;
            }
            const size_t run = src[i + 1U];
            if (run == 0U || run > n - o) {
                return -1;
            }
            o += run;
            i += 2U;
        }
    }
    if (o != n) {
        return -1;
    }
    memcpy(out, prev, n);
    return 0;
}

#endif /* SCARA_PIL_CODEC_H */
