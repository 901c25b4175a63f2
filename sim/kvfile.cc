// kvfile.cc — the plant's one reader of `key = value` text files (see kvfile.h).
#include "kvfile.h"

#include <fstream>
#include <map>

#include "plant.h"

namespace scara {

std::string trim_blanks(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::vector<KvLine> read_kv_file(const std::string& path, const std::string& what, bool refuse_twice) {
  std::ifstream in(path);
  if (!in) throw PlantError(path + ": cannot open " + what);
  std::vector<KvLine> out;
  std::map<std::string, int> line_of;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string where = path + ":" + std::to_string(n);
    // a NUL would cut every message that quotes the line or the name (what() is a C string),
    // losing the file and the reason (found by tests/fuzz/fuzz_workpiece)
    if (line.find('\0') != std::string::npos)
      throw PlantError(where + ": contains a NUL byte: not a text file");
    size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    line = trim_blanks(line);
    if (line.empty()) continue;
    size_t eq = line.find('=');
    if (eq == std::string::npos) throw PlantError(where + ": '" + line + "': expected 'key = value'");
    KvLine kv{trim_blanks(line.substr(0, eq)), trim_blanks(line.substr(eq + 1)), where, n};
    if (refuse_twice) {
      auto seen = line_of.find(kv.key);
      if (seen != line_of.end())
        throw PlantError(where + ": key '" + kv.key + "' given twice (first on line " +
                         std::to_string(seen->second) + ", again on line " + std::to_string(n) + ")");
      line_of[kv.key] = n;
    }
    out.push_back(std::move(kv));
  }
  return out;
}

}  // namespace scara
