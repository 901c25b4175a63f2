/* fuzz_util.h — what the C++ harnesses share: the contract check and a private scratch file. */
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

#define FUZZ_CHECK(cond)                                                                           \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      std::fprintf(stderr, "%s: contract broken at %s:%d: %s\n", fuzz_name, __FILE__, __LINE__,   \
                   #cond);                                                                         \
      std::abort();                                                                                \
    }                                                                                              \
  } while (0)

// A folder of our own under $TMPDIR (or /tmp) for the files the parsers read.
std::string fuzz_scratch_dir(const char* name);
// Writes len bytes to path; aborts on an I/O error (not a finding of the parser).
void fuzz_write_file(const std::string& path, const void* data, size_t len);
