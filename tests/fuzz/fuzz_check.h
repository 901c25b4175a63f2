/* fuzz_check.h — the harnesses' contract check (C and C++): a broken contract is a finding, so it
 * names the harness, the place and the condition, and aborts (libFuzzer saves the input).
 * Each harness defines `static const char *fuzz_name`. */
#ifndef SCARA_FUZZ_CHECK_H
#define SCARA_FUZZ_CHECK_H

#include <stdio.h>
#include <stdlib.h>

#define FUZZ_CHECK(cond)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "%s: contract broken at %s:%d: %s\n", fuzz_name, __FILE__, __LINE__,  \
                    #cond);                                                                        \
            abort();                                                                               \
        }                                                                                          \
    } while (0)

#endif
