// kvfile.h — the plant's one reader of `key = value` text files (the plant parameter file,
// sim/params.cc, and the workpiece files, sim/workpiece.cc).
//
// Format: one `key = value` per line; '#' starts a comment; blank lines are skipped; key and
// value are trimmed of blanks (space, tab, CR). Errors throw PlantError whose what() names the
// file and the line: "<path>: cannot open <what>", "<path>:<n>: '<line>': expected 'key = value'",
// "<path>:<n>: contains a NUL byte: not a text file", and, with refuse_twice,
// "<path>:<n>: key '<key>' given twice (first on line <m>, again on line <n>)".
#ifndef SCARA_SIM_KVFILE_H
#define SCARA_SIM_KVFILE_H

#include <string>
#include <vector>

namespace scara {

struct KvLine {
  std::string key, value;
  std::string where;  // "<path>:<line>", for the caller's messages about the value
  int line;
};

std::vector<KvLine> read_kv_file(const std::string& path, const std::string& what, bool refuse_twice);

// s without leading and trailing blanks (space, tab, CR)
std::string trim_blanks(const std::string& s);

}  // namespace scara

#endif  // SCARA_SIM_KVFILE_H
