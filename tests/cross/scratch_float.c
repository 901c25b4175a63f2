/* A deliberate single-precision float in "core" code: `make cross` must fail naming the
 * floating-point instruction and the function (tests/cross/test_cross.py). */
#include <stdint.h>

int32_t scratch_float(int32_t a);

int32_t scratch_float(int32_t a)
{
    const float x = (float)a * 0.5f;
    return (int32_t)x;
}
