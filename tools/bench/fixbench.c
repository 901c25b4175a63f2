/*
 * fixbench.c — the loops that tools/bench/fixbench.py measures with valgrind's callgrind: one
 * noinline function per fixed-point operation, each calling it FIXBENCH_N times on prepared
 * inputs, plus a baseline loop with the same loads and accumulation but no operation.
 * Instructions per call = (Ir(bench_<op>) − Ir(bench_baseline)) / FIXBENCH_N.
 * Run without valgrind it only prints a checksum (so the loops cannot be optimised away).
 */
#include <stdint.h>

#include "fix.h"

#define FIXBENCH_N 4096

static int32_t in_a[FIXBENCH_N];
static int32_t in_b[FIXBENCH_N];
static uint64_t in_u64[FIXBENCH_N];

#define NOINLINE __attribute__((noinline))

NOINLINE static void prepare(void)
{
    uint64_t s = 0x9E3779B97F4A7C15ULL;
    for (int i = 0; i < FIXBENCH_N; ++i) {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        const uint64_t r = s * 2685821657736338717ULL;
        const unsigned sh = (unsigned)(r & 31U); /* random magnitudes */
        in_a[i] = (int32_t)((int64_t)(int32_t)(uint32_t)(r >> 32) >> sh);
        in_b[i] = (int32_t)((int64_t)(int32_t)(uint32_t)r >> ((sh * 7U) & 31U));
        in_u64[i] = r >> (r & 63U);
    }
}

static inline int32_t sincos_sum(bang_t a)
{
    q30_t s;
    q30_t c;
    fix_sincos(a, &s, &c);
    return s ^ c;
}

#define LOOP(name, expr)                                                                           \
    NOINLINE uint32_t bench_##name(void)                                                           \
    {                                                                                              \
        uint32_t acc = 0;                                                                          \
        for (int i = 0; i < FIXBENCH_N; ++i) {                                                     \
            const int32_t a = in_a[i];                                                             \
            const int32_t b = in_b[i];                                                             \
            const uint64_t u = in_u64[i];                                                          \
            (void)a;                                                                               \
            (void)b;                                                                               \
            (void)u;                                                                               \
            acc = acc * 31U + (uint32_t)(expr);                                                    \
        }                                                                                          \
        return acc;                                                                                \
    }

/* the baseline: the same loads and accumulation */
LOOP(baseline, a ^ b ^ (int32_t)u)
LOOP(fix_sat32, fix_sat32((int64_t)a * 4 + b))
LOOP(fix_add_sat, fix_add_sat(a, b))
LOOP(fix_sub_sat, fix_sub_sat(a, b))
LOOP(fix_abs_sat, fix_abs_sat(a) ^ b)
LOOP(fix_mul_q16, fix_mul(a, b, 16))
LOOP(fix_mul_q30, fix_mul(a, b, 30))
LOOP(fix_shift_sat, fix_shift_sat(a, (int)(b & 15) - 8))
LOOP(fix_div, fix_div(a, b, 16))
LOOP(fix_isqrt64, fix_isqrt64(u) ^ (uint32_t)a)
LOOP(fix_hypot, fix_hypot(a, b))
LOOP(fix_sin, fix_sin((bang_t)a) ^ b)
LOOP(fix_cos, fix_cos((bang_t)a) ^ b)
LOOP(fix_sincos, sincos_sum((bang_t)a) ^ b)
LOOP(fix_atan2, fix_atan2(a, b))
LOOP(fix_bang_diff, fix_bang_diff((bang_t)a, (bang_t)b))

typedef uint32_t (*bench_fn)(void);
static const struct {
    const char *name;
    bench_fn fn;
} benches[] = {
    {"baseline", bench_baseline},       {"fix_sat32", bench_fix_sat32},
    {"fix_add_sat", bench_fix_add_sat}, {"fix_sub_sat", bench_fix_sub_sat},
    {"fix_abs_sat", bench_fix_abs_sat}, {"fix_mul_q16", bench_fix_mul_q16},
    {"fix_mul_q30", bench_fix_mul_q30}, {"fix_shift_sat", bench_fix_shift_sat},
    {"fix_div", bench_fix_div},         {"fix_isqrt64", bench_fix_isqrt64},
    {"fix_hypot", bench_fix_hypot},     {"fix_sin", bench_fix_sin},
    {"fix_cos", bench_fix_cos},         {"fix_sincos", bench_fix_sincos},
    {"fix_atan2", bench_fix_atan2},     {"fix_bang_diff", bench_fix_bang_diff},
};
#define N_BENCHES (sizeof benches / sizeof benches[0])

#ifndef FIXBENCH_TARGET
#include <stdio.h>

/* host: run every loop once (callgrind counts them from outside) */
int main(void)
{
    prepare();
    uint32_t sum = 0;
    for (unsigned i = 0; i < N_BENCHES; ++i) {
        sum ^= benches[i].fn();
    }
    printf("fixbench: %d calls per function, checksum 0x%08x\n", FIXBENCH_N, (unsigned)sum);
    return 0;
}
#else
#include "cm4.h"
#include "semihost.h"

/*
 * Cortex-M4 under qemu-system-arm -icount shift=0 (one instruction = 1 ns of virtual time):
 * SysTick, free-running from the 25 MHz processor clock, advances once per 40 instructions, so
 * (SysTick counts) × 40 / FIXBENCH_N is the number of Thumb-2 instructions per iteration.
 */
int main(void)
{
    prepare();
    SYST_CSR = 0U;
    SYST_RVR = 0x00FFFFFFU;
    SYST_CVR = 0U;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_ENABLE; /* no interrupt */
    uint32_t sum = 0;
    for (unsigned i = 0; i < N_BENCHES; ++i) {
        const uint32_t t0 = SYST_CVR;
        sum ^= benches[i].fn();
        const uint32_t t1 = SYST_CVR;
        semihost_write0(benches[i].name);
        semihost_write_hex(" ", (t0 - t1) & 0x00FFFFFFU); /* counts down */
    }
    semihost_write_hex("checksum ", sum);
    semihost_exit(0U);
}
#endif
