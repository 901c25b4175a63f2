/* A deliberate 9 KiB stack frame in "core" code: the worst-case stack analysis of `make cross`
 * must report that it exceeds the 8 KiB reserve (tests/cross/test_cross.py, which adds
 * scratch_big_frame to the stack roots). */
#include <stdint.h>
#include <string.h>

int32_t scratch_big_frame(int32_t n);

int32_t scratch_big_frame(int32_t n)
{
    volatile int32_t buf[2304]; /* 9216 B */
    memset((void *)buf, 0, sizeof buf);
    buf[(uint32_t)n % 2304U] = n;
    return buf[0];
}
