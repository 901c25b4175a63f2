/* A deliberate variable-length array in "core" code: -fstack-usage reports a dynamic frame and
 * `make cross` must fail naming the function (tests/cross/test_cross.py). */
#include <stdint.h>

int32_t scratch_vla(int32_t n);

int32_t scratch_vla(int32_t n)
{
    volatile int32_t buf[n > 0 ? n : 1];
    buf[0] = n;
    return buf[0];
}
