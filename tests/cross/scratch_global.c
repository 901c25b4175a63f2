/* A deliberate writable global in "core" code: the core-source check of `make lint` must name
 * it (tests/cross/test_cross.py). */
#include <stdint.h>

int32_t scratch_count(void);

static int32_t scratch_counter;

int32_t scratch_count(void)
{
    return ++scratch_counter;
}
