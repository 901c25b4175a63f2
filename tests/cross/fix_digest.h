/*
 * fix_digest.h — one number that summarises the outputs of every fixed-point function over a
 * deterministic input sequence. Computed on the host (x86-64) and on the Cortex-M4 under QEMU;
 * equal digests show that the core gives the same bits on both (tests/cross/test_cross.py).
 */
#ifndef SCARA_FIX_DIGEST_H
#define SCARA_FIX_DIGEST_H

#include <stdint.h>

#define FIX_DIGEST_ROUNDS 4000U

/* FNV-1a over the outputs of `rounds` rounds of every function in fix.h */
uint32_t fix_digest(uint32_t rounds);

#endif /* SCARA_FIX_DIGEST_H */
