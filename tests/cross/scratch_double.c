/* A deliberate double in "core" code: on the Cortex-M4F (single-precision FPU) this needs
 * soft-float helpers, and `make cross` must fail naming them (tests/cross/test_cross.py). */
#include <stdint.h>

int32_t scratch_double(int32_t a);

int32_t scratch_double(int32_t a)
{
    const double x = (double)a * 0.25;
    return (int32_t)x;
}
