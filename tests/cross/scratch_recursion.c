/* A deliberate recursion in "core" code (not a tail call, so the compiler keeps it): the
 * worst-case stack analysis of `make cross` must report it (tests/cross/test_cross.py, which
 * adds scratch_recursion to the stack roots). */
#include <stdint.h>

int32_t scratch_recursion(int32_t n);

int32_t scratch_recursion(int32_t n)
{
    if (n <= 1) {
        return n;
    }
    return scratch_recursion(n - 1) + scratch_recursion(n - 2);
}
