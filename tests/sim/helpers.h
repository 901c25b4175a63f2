// Shared helpers for the plant tests: duty from a joint torque, a Cartesian spring-damper probe
// controller on ground truth (a scripted probe, not the firmware), temp files.
#pragma once
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>

#include "plant.h"

namespace simtest {

inline int16_t duty_for(const scara::PlantConfig& cfg, int j, double tau_joint) {
  const scara::DriveParams& d = cfg.drive[j];
  double duty = tau_joint / d.gear_ratio / d.kt / d.i_fullscale;
  if (duty > 32767.0 / 32768) duty = 32767.0 / 32768;
  if (duty < -1) duty = -1;
  return static_cast<int16_t>(std::lround(duty * 32768));
}

// τ = Jᵀ F for a force F at the tip (ground-truth joint angles)
inline void jt_force(const scara::ArmGeometry& g, const double q[2], double fx, double fy,
                     double tau[2]) {
  double s1 = std::sin(q[0]), c1 = std::cos(q[0]);
  double s12 = std::sin(q[0] + q[1]), c12 = std::cos(q[0] + q[1]);
  double J00 = -g.l1 * s1 - g.l2 * s12, J01 = -g.l2 * s12;
  double J10 = g.l1 * c1 + g.l2 * c12, J11 = g.l2 * c12;
  tau[0] = J00 * fx + J10 * fy;
  tau[1] = J01 * fx + J11 * fy;
}

// Cartesian spring (kp) and damper (kd) pulling the ball centre to target.
inline void spring_cmd(const scara::Plant& p, scara::Vec2 target, double kp, double kd,
                       scara::DriveCommand cmd[2]) {
  const scara::GroundTruth& g = p.truth();
  double fx = kp * (target.x - g.tip.x) - kd * g.tip_vel.x;
  double fy = kp * (target.y - g.tip.y) - kd * g.tip_vel.y;
  double tau[2];
  jt_force(p.geometry(), g.q, fx, fy, tau);
  for (int j = 0; j < 2; ++j) cmd[j] = {duty_for(p.config(), j, tau[j]), true};
}

// Scripted contour probe: spring-damper to a target on the ball-centre path, plus an explicit
// pressing force `press` [N] against the nearest surface normal, plus Coulomb friction
// compensation from the plant's own parameters (smoothed over 5 mrad/s).
inline void probe_cmd(const scara::Plant& p, scara::Vec2 target, double press, double kp, double kd,
                      scara::DriveCommand cmd[2]) {
  const scara::GroundTruth& g = p.truth();
  scara::Workpiece::Contact c = p.workpiece()->nearest(g.tip);
  double fx = kp * (target.x - g.tip.x) - kd * g.tip_vel.x - press * c.normal.x;
  double fy = kp * (target.y - g.tip.y) - kd * g.tip_vel.y - press * c.normal.y;
  double tau[2];
  jt_force(p.geometry(), g.q, fx, fy, tau);
  for (int j = 0; j < 2; ++j) {
    tau[j] += p.config().drive[j].coulomb * std::tanh(g.qd[j] / 0.005);
    cmd[j] = {duty_for(p.config(), j, tau[j]), true};
  }
}

inline std::string tmp_file(const std::string& name, const std::string& text) {
  std::string path = "/tmp/simtest_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

inline double counts_to_n(const scara::PlantConfig& c, int16_t v) { return v * c.ft_range / 32768.0; }

}  // namespace simtest
