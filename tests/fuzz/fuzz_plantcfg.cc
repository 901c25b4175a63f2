// fuzz_plantcfg.cc — libFuzzer harness: the plant configuration file (sim/params.cc,
// load_config_file: `key = value` lines on top of the defaults, all or nothing).
//
// Input: the file's bytes.
// Contract (abort = a finding):
//  - the loader throws nothing but scara::PlantError, whose message starts with the file's path;
//  - an accepted config passes validate_config and every parameter lies in its table range;
//  - written back as a file (param_value of every parameter) it loads again, onto the defaults,
//    to the same text for every parameter (the dump is a fixed point).
#include <cmath>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "plant.h"

static const char* fuzz_name = "fuzz_plantcfg";
static std::string g_dir;
static std::vector<std::string> g_defaults;  // param_value of every parameter at its default

static std::vector<std::string> values(const scara::PlantConfig& c) {
  std::vector<std::string> v;
  for (const scara::ParamInfo& p : scara::param_table()) v.push_back(scara::param_value(c, p.name));
  return v;
}

// text loaded onto the defaults gives the values `want`
static bool same_after_reload(const std::string& text, const std::vector<std::string>& want) {
  const std::string path2 = g_dir + "/back.cfg";
  fuzz_write_file(path2, text.data(), text.size());
  scara::PlantConfig c2;
  try {
    c2 = scara::load_config_file(path2, scara::PlantConfig::defaults());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_plantcfg: the accepted config, written back, is refused: %s\n",
                 e.what());
    return false;
  }
  const std::vector<std::string> got = values(c2);
  const auto& table = scara::param_table();
  for (size_t i = 0; i < table.size(); ++i) {
    if (got[i] != want[i]) {
      std::fprintf(stderr, "fuzz_plantcfg: '%s' = '%s' reloads as '%s'\n", table[i].name,
                   want[i].c_str(), got[i].c_str());
      return false;
    }
  }
  return true;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_dir = fuzz_scratch_dir("fuzz_plantcfg");
  g_defaults = values(scara::PlantConfig::defaults());
  std::ostringstream all;
  const auto& table = scara::param_table();
  for (size_t i = 0; i < table.size(); ++i) all << table[i].name << " = " << g_defaults[i] << "\n";
  if (!same_after_reload(all.str(), g_defaults)) std::abort();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = g_dir + "/p.cfg";
  fuzz_write_file(path, data, size);
  const scara::PlantConfig base = scara::PlantConfig::defaults();
  scara::PlantConfig c;
  try {
    c = scara::load_config_file(path, base);
  } catch (const scara::PlantError& e) {
    const std::string m = e.what();
    FUZZ_CHECK(m.rfind(path, 0) == 0);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_plantcfg: not a PlantError: %s\n", e.what());
    std::abort();
  }
  scara::validate_config(c, "accepted");  // throws (uncaught: a finding) if not
  const std::vector<std::string> v1 = values(c);
  // written back: the parameters whose text differs from the defaults' (the others reload as
  // the defaults; LLVMFuzzerInitialize checks the whole default set once): every line costs
  // find_entry's string compares, which libFuzzer's hooks make slow
  std::ostringstream back;
  const auto& table = scara::param_table();
  for (size_t i = 0; i < table.size(); ++i) {
    const scara::ParamInfo& p = table[i];
    if (!p.is_string) {
      const double x = std::strtod(v1[i].c_str(), nullptr);
      FUZZ_CHECK(std::isfinite(x) && x >= p.min && x <= p.max);
      if (p.integer) FUZZ_CHECK(x == std::floor(x));
    }
    if (v1[i] != g_defaults[i]) back << p.name << " = " << v1[i] << "\n";
  }
  if (!same_after_reload(back.str(), v1)) std::abort();
  return 0;
}
