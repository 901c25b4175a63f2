// fuzz_workpiece.cc — libFuzzer harness: the workpiece file (sim/workpiece.cc, Workpiece::load:
// name, material, shape polygon / circle / ellipse, points, fillet, radius, axes, pose) and the
// plant's acceptance check of it (check_workpiece, sim/kinematics.cc).
//
// Input: the file's bytes.  Inputs that name the mjcf shape are skipped: that shape hands a
// file path to MuJoCo's XML loader (not this project's parser) and a fuzzer must not open
// arbitrary files.
// Contract (abort = a finding):
//  - load and check_workpiece throw nothing but scara::PlantError, naming the file;
//  - a workpiece the plant accepts has a finite outline: the ball-centre path has a finite
//    positive length, its points are finite with unit normals and no farther than the ball
//    radius from the surface, and the boundary samples lie on the surface (|distance| < 1 µm).
#include <cmath>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "plant.h"

static const char* fuzz_name = "fuzz_workpiece";
static std::string g_dir;
static scara::ArmGeometry g_arm;
static scara::PlantConfig g_cfg;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_dir = fuzz_scratch_dir("fuzz_workpiece");
  g_cfg = scara::PlantConfig::defaults();
  g_arm = scara::load_arm_geometry(g_cfg.model_file);
  return 0;
}

static bool finite(scara::Vec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 8192 || memmem(data, size, "mjcf", 4) != nullptr) return 0;
  const std::string path = g_dir + "/w.wp";
  fuzz_write_file(path, data, size);
  scara::Workpiece wp;
  try {
    wp = scara::Workpiece::load(path);
    scara::check_workpiece(wp, g_arm, g_cfg);
  } catch (const scara::PlantError& e) {
    FUZZ_CHECK(std::strstr(e.what(), path.c_str()) != nullptr);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_workpiece: not a PlantError: %s\n", e.what());
    std::abort();
  }
  const double r = g_cfg.ball_radius;
  const double len = wp.offset_length(r);
  FUZZ_CHECK(std::isfinite(len) && len > 0);
  for (int k = 0; k < 32; ++k) {
    scara::Vec2 p{}, n{};
    wp.offset_point(len * k / 32.0, r, &p, &n);
    FUZZ_CHECK(finite(p) && finite(n));
    FUZZ_CHECK(std::fabs(std::hypot(n.x, n.y) - 1.0) < 1e-9);
    const scara::Workpiece::Contact c = wp.nearest(p);
    FUZZ_CHECK(std::isfinite(c.distance) && c.distance <= r + 1e-6);
  }
  std::vector<scara::Vec2> pts, nrm;
  wp.sample_boundary(wp.offset_length(0) / 64.0, &pts, &nrm);
  FUZZ_CHECK(!pts.empty() && pts.size() == nrm.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    FUZZ_CHECK(finite(pts[i]) && finite(nrm[i]));
    FUZZ_CHECK(std::fabs(wp.nearest(pts[i]).distance) < 1e-6);
  }
  return 0;
}
