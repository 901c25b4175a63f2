// fuzz_util.cc — see fuzz_util.h.
#include "fuzz_util.h"

#include <cstring>
#include <filesystem>
#include <unistd.h>

static std::string g_scratch;  // removed at exit (a crash leaves it, with the input that crashed)
static void remove_scratch() {
  std::error_code ec;
  std::filesystem::remove_all(g_scratch, ec);
}

std::string fuzz_scratch_dir(const char* name) {
  const char* tmp = std::getenv("TMPDIR");
  std::string t = std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/" + name + ".XXXXXX";
  std::string buf = t;
  if (mkdtemp(&buf[0]) == nullptr) {
    std::perror("mkdtemp");
    std::abort();
  }
  g_scratch = buf;
  std::atexit(remove_scratch);
  return buf;
}

void fuzz_write_file(const std::string& path, const void* data, size_t len) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr || std::fwrite(data, 1, len, f) != len || std::fclose(f) != 0) {
    std::perror(path.c_str());
    std::abort();
  }
}
