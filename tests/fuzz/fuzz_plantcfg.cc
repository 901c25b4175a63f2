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

#include "fuzz_util.h"
#include "plant.h"

static const char* fuzz_name = "fuzz_plantcfg";
static std::string g_dir;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_dir = fuzz_scratch_dir("fuzz_plantcfg");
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
  std::ostringstream back;
  for (const scara::ParamInfo& p : scara::param_table()) {
    const std::string v = scara::param_value(c, p.name);
    if (!p.is_string) {
      const double x = std::strtod(v.c_str(), nullptr);
      FUZZ_CHECK(std::isfinite(x) && x >= p.min && x <= p.max);
      if (p.integer) FUZZ_CHECK(x == std::floor(x));
    }
    back << p.name << " = " << v << "\n";
  }
  const std::string path2 = g_dir + "/back.cfg";
  const std::string text = back.str();
  fuzz_write_file(path2, text.data(), text.size());
  scara::PlantConfig c2;
  try {
    c2 = scara::load_config_file(path2, base);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_plantcfg: the accepted config, written back, is refused: %s\n",
                 e.what());
    std::abort();
  }
  for (const scara::ParamInfo& p : scara::param_table()) {
    if (scara::param_value(c2, p.name) != scara::param_value(c, p.name)) {
      std::fprintf(stderr, "fuzz_plantcfg: '%s' = '%s' reloads as '%s'\n", p.name,
                   scara::param_value(c, p.name).c_str(), scara::param_value(c2, p.name).c_str());
      std::abort();
    }
  }
  return 0;
}
