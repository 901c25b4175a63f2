// plant_info: print the plant's parameter table, check parameter and workpiece files, and
// describe the paper's workpieces (pose, material, path length, q2 range along the path).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "plant.h"

static void usage(FILE* f) {
  std::fprintf(f,
               "usage: plant_info --params-md            parameter table (markdown)\n"
               "       plant_info --params-cfg           all defaults as a parameter file\n"
               "       plant_info --check-config FILE    load a key = value parameter file\n"
               "       plant_info --check-workpiece FILE|A..F [--pose X_MM,Y_MM,YAW_DEG] [--plant-config CFG]\n"
               "                                         check a workpiece (a file, or a paper piece at\n"
               "                                         its pose) against the arm as the plant does, with\n"
               "                                         CFG's geometry and ball\n"
               "       plant_info --paper                the paper's pieces A-F\n"
               "       plant_info --scene A..F|FILE [--pose X_MM,Y_MM,YAW_DEG] [--plant-config CFG]\n"
               "                                         MJCF scene (arm + workpiece) for mujoco-simulate\n"
               "                                         and the session video (docs/live-view.md)\n");
}

static void describe(const scara::Workpiece& wp, const scara::ArmGeometry& g,
                     const scara::PlantConfig& cfg) {
  scara::check_workpiece(wp, g, cfg);
  std::vector<scara::Vec2> p, n;
  wp.sample_boundary(1e-3, &p, &n);
  double q2lo = 1e9, q2hi = -1e9;
  for (size_t i = 0; i < p.size(); ++i) {
    scara::Vec2 c{p[i].x + n[i].x * cfg.ball_radius, p[i].y + n[i].y * cfg.ball_radius};
    double q[2];
    if (scara::ik(g, c, 1, q)) {
      q2lo = std::fmin(q2lo, q[1]);
      q2hi = std::fmax(q2hi, q[1]);
    }
  }
  double len = 0;
  try {
    len = wp.offset_length(cfg.ball_radius);
  } catch (const scara::PlantError&) {
  }
  scara::Workpiece::Pose ps = wp.pose();
  std::printf("| %s | %s | (%.0f, %.0f) mm, %.0f deg | %.1f mm | %.1f … %.1f deg |\n",
              wp.name().c_str(), scara::material_name(wp.material()), ps.x * 1e3, ps.y * 1e3,
              ps.yaw_deg, len * 1e3, q2lo * 180 / M_PI, q2hi * 180 / M_PI);
}

// [--plant-config CFG] [--pose X,Y,YAW] after `plant_info --check-workpiece|--scene W`
static bool workpiece_options(int argc, char** argv, scara::PlantConfig* cfg, const char** pose) {
  for (int i = 3; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--plant-config") == 0) {
      *cfg = scara::load_config_file(argv[i + 1], *cfg);
    } else if (std::strcmp(argv[i], "--pose") == 0) {
      *pose = argv[i + 1];
    } else {
      return false;
    }
  }
  return true;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return 2;
  }
  std::string cmd = argv[1];
  try {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    if (cmd == "--help") {
      usage(stdout);
      return 0;
    } else if (cmd == "--params-md") {
      std::fputs(scara::param_table_markdown().c_str(), stdout);
    } else if (cmd == "--params-cfg") {
      std::fputs(scara::param_file_text().c_str(), stdout);
    } else if (cmd == "--check-config" && argc == 3) {
      scara::load_config_file(argv[2], cfg);
      std::printf("%s: ok\n", argv[2]);
    } else if (cmd == "--check-workpiece" && argc >= 3 && argc % 2 == 1) {
      const char* pose = nullptr;
      if (!workpiece_options(argc, argv, &cfg, &pose)) {
        usage(stderr);
        return 2;
      }
      scara::ArmGeometry g = scara::load_arm_geometry(cfg.model_file);
      const std::string w = argv[2];
      if (w.size() == 1 && w[0] >= 'A' && w[0] <= 'F') {  // a paper piece, as the plant places it
        double p[3];
        char tail = 0;
        if (pose && std::sscanf(pose, "%lf,%lf,%lf%c", &p[0], &p[1], &p[2], &tail) != 3) {
          std::fprintf(stderr, "plant_info: --pose '%s': expected X_MM,Y_MM,YAW_DEG\n", pose);
          return 2;
        }
        describe(pose ? scara::Workpiece::paper(w, scara::Workpiece::Pose{p[0] / 1000.0, p[1] / 1000.0, p[2]})
                      : scara::Workpiece::paper(w),
                 g, cfg);
      } else {
        if (pose) {
          std::fprintf(stderr, "plant_info: --pose applies to the paper pieces A..F\n");
          return 2;
        }
        describe(scara::Workpiece::load(w), g, cfg);
      }
    } else if (cmd == "--scene" && argc >= 3 && argc % 2 == 1) {
      const char* pose = nullptr;
      if (!workpiece_options(argc, argv, &cfg, &pose)) {
        usage(stderr);
        return 2;
      }
      std::string w = argv[2];
      double p[3];
      char tail = 0;
      if (pose && (w.size() != 1 || std::sscanf(pose, "%lf,%lf,%lf%c", &p[0], &p[1], &p[2], &tail) != 3)) {
        std::fprintf(stderr, "plant_info: --scene %s --pose '%s': expected a paper piece A..F and "
                     "X_MM,Y_MM,YAW_DEG\n", w.c_str(), pose);
        return 2;
      }
      scara::Workpiece wp = w.size() != 1 ? scara::Workpiece::load(w)
                            : pose ? scara::Workpiece::paper(w, scara::Workpiece::Pose{p[0] / 1000.0, p[1] / 1000.0, p[2]})
                                   : scara::Workpiece::paper(w);
      std::fputs(scara::scene_mjcf(cfg, wp).c_str(), stdout);
    } else if (cmd == "--paper") {
      scara::ArmGeometry g = scara::load_arm_geometry(cfg.model_file);
      std::printf("| piece | material | pose | ball-centre path | q2 along it (elbow +) |\n|---|---|---|---|---|\n");
      for (const char* nm : {"A", "B", "C", "D", "E", "F"}) describe(scara::Workpiece::paper(nm), g, cfg);
    } else {
      usage(stderr);
      return 2;
    }
  } catch (const scara::PlantError& e) {
    std::fprintf(stderr, "plant_info: %s\n", e.what());
    return 1;  // a refused file (hil/campaign and hil/run --check tell it from a usage error, 2)
  }
  return 0;
}
