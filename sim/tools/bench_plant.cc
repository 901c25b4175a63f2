// bench_plant: simulated seconds per wall-clock second, free motion and contact tracking.
// Prints the figures (recorded in docs/plant.md); not a test.
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>

#include "plant.h"

namespace {
constexpr double kPi = 3.14159265358979323846;

// Joint-space PD to a sinusoid (free motion).
struct Rate {
  double wall, cpu;  // simulated s per wall s, per CPU s
};
struct Clock {
  std::chrono::steady_clock::time_point w = std::chrono::steady_clock::now();
  std::clock_t c = std::clock();
  Rate rate(double sim_s) const {
    double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w).count();
    double cpu = static_cast<double>(std::clock() - c) / CLOCKS_PER_SEC;
    return {sim_s / wall, sim_s / cpu};
  }
};

Rate bench_free(double sim_s) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  scara::Plant p(cfg, nullptr);
  double q0[2] = {0.2, 1.2};
  p.reset(1, q0);
  int n = static_cast<int>(sim_s * 1000);
  Clock clk;
  for (int k = 0; k < n; ++k) {
    const scara::GroundTruth& g = p.truth();
    double t = k * 1e-3;
    scara::DriveCommand c[2];
    for (int j = 0; j < 2; ++j) {
      double ref = q0[j] + 0.3 * std::sin(2 * kPi * 0.5 * t + j);
      double tau = 400 * (ref - g.q[j]) - 40 * g.qd[j];
      const scara::DriveParams& d = cfg.drive[j];
      double duty = tau / d.gear_ratio / d.kt / d.i_fullscale;
      duty = std::fmax(-1, std::fmin(32767.0 / 32768, duty));
      c[j] = {static_cast<int16_t>(std::lround(duty * 32768)), true};
    }
    p.step_1ms(c);
  }
  return clk.rate(sim_s);
}

// Cartesian spring pulling the probe along workpiece C's contour (contact tracking).
Rate bench_contact(double sim_s, double* mean_force) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  scara::Workpiece wp = scara::Workpiece::paper("C");
  scara::Plant p(cfg, &wp);
  const scara::ArmGeometry& geo = p.geometry();
  scara::StartPose sp = scara::start_pose(wp, geo, 0, 0.0005, 1, cfg.ball_radius);
  p.reset(1, sp.q);
  double L = wp.offset_length(cfg.ball_radius);
  (void)L;
  // arc-length position of the start point on the ball-centre path
  double s0 = 0, best = 1e9;
  for (double s = 0; s < L; s += 1e-4) {
    scara::Vec2 q, nn;
    wp.offset_point(s, cfg.ball_radius, &q, &nn);
    double d = std::hypot(q.x - sp.tip.x, q.y - sp.tip.y);
    if (d < best) {
      best = d;
      s0 = s;
    }
  }
  int n = static_cast<int>(sim_s * 1000);
  double fsum = 0;
  Clock clk;
  for (int k = 0; k < n; ++k) {
    const scara::GroundTruth& g = p.truth();
    scara::Vec2 tgt, nn;
    wp.offset_point(s0 + 0.03 * k * 1e-3, cfg.ball_radius - 0.002, &tgt, &nn);
    double fx = 1e4 * (tgt.x - g.tip.x) - 150 * g.tip_vel.x;
    double fy = 1e4 * (tgt.y - g.tip.y) - 150 * g.tip_vel.y;
    double s1 = std::sin(g.q[0]), c1 = std::cos(g.q[0]);
    double s12 = std::sin(g.q[0] + g.q[1]), c12 = std::cos(g.q[0] + g.q[1]);
    double J[2][2] = {{-geo.l1 * s1 - geo.l2 * s12, -geo.l2 * s12}, {geo.l1 * c1 + geo.l2 * c12, geo.l2 * c12}};
    double tau[2] = {J[0][0] * fx + J[1][0] * fy, J[0][1] * fx + J[1][1] * fy};
    scara::DriveCommand c[2];
    for (int j = 0; j < 2; ++j) {
      const scara::DriveParams& d = cfg.drive[j];
      double duty = tau[j] / d.gear_ratio / d.kt / d.i_fullscale;
      duty = std::fmax(-1, std::fmin(32767.0 / 32768, duty));
      c[j] = {static_cast<int16_t>(std::lround(duty * 32768)), true};
    }
    p.step_1ms(c);
    fsum += std::hypot(p.truth().contact_force.x, p.truth().contact_force.y);
  }
  *mean_force = fsum / n;
  return clk.rate(sim_s);
}
// Press a wall (normal -x) with 30 N through a Cartesian spring; report whether the contact
// settles (force ripple over the last 100 ms < 2 % of the mean) at stiffness k.
bool stiff_contact_settles(double k, double* ripple) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  cfg.k_contact[1] = k;
  cfg.ft_noise_std = 0;
  double q0[2] = {-0.6, 1.4};
  scara::ArmGeometry geo = scara::load_arm_geometry(cfg.model_file);
  scara::Vec2 tip = scara::fk(geo, q0);
  double wall_x = tip.x + cfg.ball_radius + 0.0002;
  scara::Workpiece wall = scara::Workpiece::polygon("wall", scara::Material::Iron,
      {{0, -0.04}, {0.02, -0.04}, {0.02, 0.04}, {0, 0.04}}, 0, {wall_x, tip.y, 0});
  try {
    scara::Plant p(cfg, &wall);
    p.reset(1, q0);
    double s1 = 0, s2 = 0;
    for (int k2 = 0; k2 < 600; ++k2) {
      const scara::GroundTruth& g = p.truth();
      double fx = 1e4 * (wall_x + 0.003 - g.tip.x) - 200 * g.tip_vel.x, fy = 1e4 * (tip.y - g.tip.y) - 200 * g.tip_vel.y;
      double s12 = std::sin(g.q[0] + g.q[1]), c12 = std::cos(g.q[0] + g.q[1]);
      double tau[2] = {(-geo.l1 * std::sin(g.q[0]) - geo.l2 * s12) * fx + (geo.l1 * std::cos(g.q[0]) + geo.l2 * c12) * fy,
                       -geo.l2 * s12 * fx + geo.l2 * c12 * fy};
      scara::DriveCommand c[2];
      for (int j = 0; j < 2; ++j) {
        const scara::DriveParams& d = cfg.drive[j];
        double duty = std::fmax(-1, std::fmin(32767.0 / 32768, tau[j] / d.gear_ratio / d.kt / d.i_fullscale));
        c[j] = {static_cast<int16_t>(std::lround(duty * 32768)), true};
      }
      p.step_1ms(c);
      if (k2 >= 500) {
        double f = p.truth().contact_force.x;
        s1 += f / 100;
        s2 += f * f / 100;
      }
    }
    *ripple = std::sqrt(std::fmax(0, s2 - s1 * s1)) / std::fabs(s1);
    return *ripple < 0.02 && std::fabs(s1) > 5;
  } catch (const scara::PlantError&) {
    *ripple = -1;
    return false;
  }
}
}  // namespace

int main(int argc, char** argv) {
  double sim_s = argc > 1 ? std::atof(argv[1]) : 10.0;
  try {
    double f = 0;
    Rate rf = bench_free(sim_s);
    Rate rc = bench_contact(sim_s, &f);
    std::printf("bench-sim: substep %.3f ms (sim.substeps = %d), %.0f s simulated per case\n",
                1.0 / scara::PlantConfig::defaults().substeps, scara::PlantConfig::defaults().substeps, sim_s);
    std::printf("bench-sim: free motion       %7.1f simulated s per wall s (%.1f per CPU s)\n", rf.wall, rf.cpu);
    std::printf("bench-sim: contact tracking  %7.1f simulated s per wall s (%.1f per CPU s; piece C, mean |F| %.1f N)\n",
                rc.wall, rc.cpu, f);
    for (double k : {1e6, 1e7, 3e7, 1e8, 3e8, 1e9}) {
      double r;
      bool ok = stiff_contact_settles(k, &r);
      std::printf("bench-sim: contact stiffness %.0e N/m at the default substep: %s", k, ok ? "settles" : "does not settle");
      if (r >= 0) std::printf(" (force ripple %.2g %%)\n", 100 * r);
      else std::printf(" (simulation unstable)\n");
    }
  } catch (const scara::PlantError& e) {
    std::fprintf(stderr, "bench_plant: %s\n", e.what());
    return 1;
  }
  return 0;
}
