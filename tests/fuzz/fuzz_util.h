/* fuzz_util.h — what the C++ harnesses share: the contract check (fuzz_check.h) and a private
 * scratch folder. */
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_check.h"

// A folder of our own under $TMPDIR (or /tmp) for the files the parsers read; removed at exit.
std::string fuzz_scratch_dir(const char* name);
// Writes len bytes to path; aborts on an I/O error (not a finding of the parser).
void fuzz_write_file(const std::string& path, const void* data, size_t len);
