// Parameter table, loader and error messages.
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "plant.h"
#include "runner.h"

namespace {
std::string write_tmp(const std::string& name, const std::string& text) {
  std::string p = "/tmp/simtest_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST(params_defaults_valid) {
  scara::PlantConfig c = scara::PlantConfig::defaults();
  scara::validate_config(c, "defaults");
  CHECK(c.substeps == 10);
  CHECK(c.drive[0].gear_ratio == 100);
  CHECK(c.enc_counts_per_rev == 8000);
  CHECK(c.dsp_rate_hz == 7800);
  CHECK(scara::param_table().size() > 40);
}

TEST(params_file_overrides) {
  std::string f = write_tmp("ok.cfg", "# comment\n j1.coulomb = 2.5  # N·m\n\nsim.substeps=20\n");
  scara::PlantConfig c = scara::load_config_file(f, scara::PlantConfig::defaults());
  CHECK(c.drive[0].coulomb == 2.5);
  CHECK(c.substeps == 20);
  CHECK(c.drive[1].coulomb == scara::PlantConfig::defaults().drive[1].coulomb);
  std::remove(f.c_str());
}

TEST(params_bad_inputs_refused) {
  scara::PlantConfig d = scara::PlantConfig::defaults();
  std::string f1 = write_tmp("range.cfg", "j1.kt = 0.09\nj2.backlash = 0.5\n");
  CHECK_THROWS_WITH(scara::load_config_file(f1, d), f1.c_str(), ":2:", "j2.backlash", "0.5", "allowed [0, 0.02]");
  std::string f2 = write_tmp("key.cfg", "j3.kt = 1\n");
  CHECK_THROWS_WITH(scara::load_config_file(f2, d), ":1:", "j3.kt", "unknown parameter");
  std::string f3 = write_tmp("num.cfg", "ft.noise_std = 0.03N\n");
  CHECK_THROWS_WITH(scara::load_config_file(f3, d), "ft.noise_std", "0.03N", "not a number");
  std::string f4 = write_tmp("int.cfg", "sim.substeps = 10.5\n");
  CHECK_THROWS_WITH(scara::load_config_file(f4, d), "sim.substeps", "integer");
  std::string f5 = write_tmp("syntax.cfg", "sim.substeps 10\n");
  CHECK_THROWS_WITH(scara::load_config_file(f5, d), ":1:", "expected 'key = value'");
  std::string f6 = write_tmp("fric.cfg", "j1.static_friction = 1\n");
  CHECK_THROWS_WITH(scara::load_config_file(f6, d), "j1.static_friction", ">= j1.coulomb");
  CHECK_THROWS_WITH(scara::load_config_file("/nonexistent/plant.cfg", d), "/nonexistent/plant.cfg", "cannot open");
  // issue 18: a key given twice names both lines; only decimal numbers (0x14 is not 20)
  std::string f7 = write_tmp("dup.cfg", "j1.coulomb = 2\n# x\nsim.substeps = 20\nj1.coulomb = 3\n");
  CHECK_THROWS_WITH(scara::load_config_file(f7, d), f7.c_str(), ":4:", "'j1.coulomb' given twice",
                    "first on line 1", "again on line 4");
  std::string f8 = write_tmp("hex.cfg", "sim.substeps = 0x14\n");
  CHECK_THROWS_WITH(scara::load_config_file(f8, d), ":1:", "sim.substeps", "0x14", "decimal only");
  std::string f9 = write_tmp("dec.cfg", "j1.coulomb = +2.5e0\nj2.coulomb = .5\n");
  scara::PlantConfig c9 = scara::load_config_file(f9, d);
  CHECK(c9.drive[0].coulomb == 2.5 && c9.drive[1].coulomb == 0.5);
  for (auto& f : {f1, f2, f3, f4, f5, f6, f7, f8, f9}) std::remove(f.c_str());
  // programmatic config
  d.dsp_cutoff_hz = -3;
  CHECK_THROWS_WITH(scara::Plant(d, nullptr), "dsp.cutoff_hz", "-3", "allowed");
}

TEST(params_default_file_matches_table) {
  // sim/models/plant.cfg lists every parameter at its default: loading it changes nothing
  scara::PlantConfig d = scara::PlantConfig::defaults();
  std::string path = std::string(PLANT_MODEL_DIR) + "/plant.cfg";
  scara::PlantConfig c = scara::load_config_file(path, d);
  int n = 0;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#' && line.find('=') != std::string::npos) ++n;
  CHECK(n == static_cast<int>(scara::param_table().size()));
  for (const scara::ParamInfo& p : scara::param_table())
    if (std::string(p.name) != "model.scara") CHECK(scara::param_value(c, p.name) == scara::param_value(d, p.name));
}
