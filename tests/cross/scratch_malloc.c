/* A deliberate heap allocation in "core" code: `make cross` must fail naming malloc/free
 * (tests/cross/test_cross.py). Never part of the real build. */
#include <stdint.h>
#include <stdlib.h>

int32_t scratch_malloc(int32_t n);

int32_t scratch_malloc(int32_t n)
{
    int32_t *p = malloc((size_t)n * sizeof *p);
    if (p == NULL) {
        return -1;
    }
    p[0] = n;
    const int32_t v = p[0];
    free(p);
    return v;
}
