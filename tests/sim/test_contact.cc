// Contact: measured stiffness per material (sensor force vs tip displacement), stability at
// stiff settings, every paper workpiece traced once around by a scripted probe, determinism.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "helpers.h"
#include "plant.h"
#include "runner.h"

using namespace simtest;

namespace {
constexpr double kPi = 3.14159265358979323846;
std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

// Press the probe against a flat wall (normal -x) with a Cartesian spring whose target is
// depth1 then depth2 behind the contact point; stiffness = Δ(sensor force) / Δ(tip position).
double measure_stiffness(scara::PlantConfig cfg, scara::Material mat, double* f2_out) {
  double q0[2] = {-0.6, 1.4};
  scara::ArmGeometry geo = scara::load_arm_geometry(cfg.model_file);
  scara::Vec2 tip = scara::fk(geo, q0);
  double wall_x = tip.x + cfg.ball_radius + 0.0005;
  scara::Workpiece wall = scara::Workpiece::polygon(
      "wall", mat, {{0, -0.04}, {0.02, -0.04}, {0.02, 0.04}, {0, 0.04}}, 0, {wall_x, tip.y, 0});
  scara::Plant p(cfg, &wall);
  p.reset(21, q0);
  scara::DriveCommand c[2];
  // sensor zero before contact (the firmware's tare)
  double bias = 0;
  for (int k = 0; k < 100; ++k) {
    spring_cmd(p, tip, 1e4, 200, c);
    p.step_1ms(c);
    bias += counts_to_n(cfg, p.sample().force[0]) / 100;
  }
  double F[2], X[2];
  for (int level = 0; level < 2; ++level) {
    double target = wall_x - cfg.ball_radius + (level == 0 ? 0.0025 : 0.0050);
    double fsum = 0, xsum = 0;
    for (int k = 0; k < 700; ++k) {
      spring_cmd(p, {target, tip.y}, 1e4, 200, c);
      p.step_1ms(c);
      if (k >= 500) {
        fsum += counts_to_n(cfg, p.sample().force[0]) - bias;
        xsum += p.truth().tip.x;
      }
    }
    REQUIRE(p.truth().in_contact);
    F[level] = -fsum / 200;  // force on the probe is -x: the push is +x
    X[level] = xsum / 200;
  }
  *f2_out = F[1];
  return (F[1] - F[0]) / (X[1] - X[0]);
}
}  // namespace

TEST(contact_stiffness_within_10pct_per_material) {
  const char* names[3] = {"aluminium", "iron", "wood"};
  for (int m = 0; m < 3; ++m) {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    double f2;
    double k = measure_stiffness(cfg, static_cast<scara::Material>(m), &f2);
    note(std::string(names[m]) + fmt(": configured %.3g N/m, measured %.4g N/m (%.1f %%), at up to %.1f N", cfg.k_contact[m], k,
                                     100 * (k / cfg.k_contact[m] - 1), f2));
    CHECK_NEAR(k, cfg.k_contact[m], 0.10 * cfg.k_contact[m]);
    CHECK(f2 > 10);
  }
}

// Stiff settings stay stable at the default substep: 1e7 N/m measured within 10 %, and the
// force settles (no chatter).
TEST(contact_stable_when_stiff) {
  for (double kc : {2e6, 1e7}) {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    cfg.k_contact[1] = kc;
    cfg.ft_noise_std = 0;
    double f2;
    double k = measure_stiffness(cfg, scara::Material::Iron, &f2);
    note(fmt("configured %.3g N/m: measured %.4g N/m at %.1f N", kc, k, f2));
    CHECK_NEAR(k, kc, 0.10 * kc);
    CHECK(f2 > 10 && f2 < 65);
  }
}

namespace {
struct TraceStats {
  double contact_frac, fmax, fmean, fmin, pen_max, sens_rms, lap_s;
  double gap_max;     // [m] largest distance of the ball from the surface while tracing
  int longest_loss;   // [ms] longest contact loss
  std::vector<scara::SensorSample> samples;
  std::vector<scara::GroundTruth> truth;
};

// Scripted probe (probe_cmd): 20 N pressed along the surface normal, a spring-damper
// (3000 N/m, 100 N·s/m) to a target running along the ball-centre path at `speed`, Coulomb
// friction compensation; once around after a 0.4 s approach.
TraceStats trace(const scara::Workpiece& wp, double speed, uint64_t seed, double max_s = 1e9,
                 bool keep = false) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  scara::Plant p(cfg, &wp);
  scara::Vec2 c = wp.centre();
  double side = std::atan2(-c.y, -c.x) * 180 / kPi;  // the side facing the robot
  scara::StartPose sp = scara::start_pose(wp, p.geometry(), side, 0.001, 1, cfg.ball_radius);
  p.reset(seed, sp.q);
  const double rb = cfg.ball_radius, depth = 0.0;
  double L = wp.offset_length(rb - depth);
  double s0 = 0, best = 1e9;
  for (double s = 0; s < L; s += 1e-4) {
    scara::Vec2 q, n;
    wp.offset_point(s, rb - depth, &q, &n);
    double d = std::hypot(q.x - sp.tip.x, q.y - sp.tip.y);
    if (d < best) {
      best = d;
      s0 = s;
    }
  }
  TraceStats st{0, 0, 0, 1e9, 0, 0, L / speed, 0, 0, {}, {}};
  int loss = 0;
  int lap = static_cast<int>(std::min(L / speed, max_s) * 1000);
  int in = 0, approach = -1;
  double bias[2] = {0, 0}, se = 0;
  scara::DriveCommand cmd[2];
  // hold 100 ms (sensor tare), press until contact (at most 2 s), settle 200 ms, one lap
  for (int k = 0; approach < 0 || k < approach + lap; ++k) {
    if (approach < 0 && k > 100 && p.truth().in_contact) approach = k + 200;
    if (approach < 0 && k > 2000) break;
    double s = s0 + (approach < 0 || k < approach ? 0 : (k - approach) * 1e-3 * speed);
    scara::Vec2 tgt, n;
    wp.offset_point(s, rb - depth, &tgt, &n);
    if (k < 100) tgt = sp.tip;  // hold, tare the sensor
    if (k < 100) spring_cmd(p, tgt, 1e4, 150, cmd);
    // press 20 N; during the approach ramp it up (+50 N/s) until static friction gives way
    else probe_cmd(p, tgt, approach < 0 ? std::min(60.0, 20.0 + 0.05 * (k - 100)) : 20.0, 3000, 100, cmd);
    p.step_1ms(cmd);
    const scara::GroundTruth& g = p.truth();
    if (keep) {
      st.samples.push_back(p.sample());
      st.truth.push_back(g);
    }
    if (k < 100) {
      bias[0] += counts_to_n(cfg, p.sample().force[0]) / 100;
      bias[1] += counts_to_n(cfg, p.sample().force[1]) / 100;
    }
    if (approach < 0 || k < approach) continue;
    double f = std::hypot(g.contact_force.x, g.contact_force.y);
    if (g.in_contact) {
      ++in;
      loss = 0;
    } else {
      st.longest_loss = std::max(st.longest_loss, ++loss);
    }
    st.gap_max = std::max(st.gap_max, wp.nearest(g.tip).distance - rb);
    st.fmax = std::max(st.fmax, f);
    st.fmin = std::min(st.fmin, f);
    st.fmean += f / lap;
    st.pen_max = std::max(st.pen_max, g.penetration);
    double ex = counts_to_n(cfg, p.sample().force[0]) - bias[0] - g.sensor_force_true.x;
    double ey = counts_to_n(cfg, p.sample().force[1]) - bias[1] - g.sensor_force_true.y;
    se += (ex * ex + ey * ey) / lap;
  }
  REQUIRE(approach > 0);  // the probe reached the surface
  st.contact_frac = static_cast<double>(in) / lap;
  st.sens_rms = std::sqrt(se);
  return st;
}
}  // namespace

// Every paper piece loads, is accepted inside the workspace, and a scripted probe goes once
// around it at 50 mm/s (faster than the paper's 10-30 mm/s, to keep the test short) in
// contact all the way, with bounded force and penetration and a sensor that agrees with the
// true force.
TEST(workpieces_A_to_F_traced_in_contact) {
  for (const char* name : {"A", "B", "C", "D", "E", "F"}) {
    scara::Workpiece wp = scara::Workpiece::paper(name);
    TraceStats s = trace(wp, 0.05, 1);
    note(std::string(name) + fmt(": lap %.1f s, contact %.1f %%, |F| %.1f..%.1f N", s.lap_s, 100 * s.contact_frac, s.fmin, s.fmax) +
         fmt(" (mean %.1f), penetration max %.3f mm, sensor-truth RMS %.2f N", s.fmean, s.pen_max * 1e3, s.sens_rms) +
         fmt("; longest loss %.0f ms, largest gap %.3f mm", s.longest_loss, s.gap_max * 1e3));
    // brief lift-offs at sharp corners are real (the arm's momentum); flying off is not
    CHECK(s.contact_frac >= 0.95);
    CHECK(s.longest_loss <= 100);
    CHECK(s.gap_max < 0.5e-3);
    CHECK(s.fmax < 65);
    CHECK(s.fmean > 5);
    CHECK(s.pen_max < 1e-3);
    CHECK(s.sens_rms < 2.0);
  }
}

// Same seed and commands: bit-identical samples and ground truth; another seed: different
// sensor noise (the scripted probe uses ground truth, so the motion itself stays the same).
TEST(determinism_same_seed_bit_identical) {
  scara::Workpiece wp = scara::Workpiece::paper("C");
  TraceStats a = trace(wp, 0.05, 42, 1.5, true);
  TraceStats b = trace(wp, 0.05, 42, 1.5, true);
  TraceStats c = trace(wp, 0.05, 43, 1.5, true);
  REQUIRE(a.samples.size() == b.samples.size() && a.samples.size() == c.samples.size());
  size_t diff_ab = 0, diff_ac_force = 0, diff_ac_enc = 0;
  for (size_t i = 0; i < a.samples.size(); ++i) {
    if (std::memcmp(&a.samples[i], &b.samples[i], sizeof(scara::SensorSample)) != 0) ++diff_ab;
    if (a.truth[i].q[0] != b.truth[i].q[0] || a.truth[i].q[1] != b.truth[i].q[1] ||
        a.truth[i].contact_force.x != b.truth[i].contact_force.x || a.truth[i].current[0] != b.truth[i].current[0])
      ++diff_ab;
    if (a.samples[i].force[0] != c.samples[i].force[0] || a.samples[i].force[1] != c.samples[i].force[1]) ++diff_ac_force;
    if (a.samples[i].enc[0] != c.samples[i].enc[0]) ++diff_ac_enc;
  }
  note(fmt("%.0f samples: same seed %.0f differ; seed 42 vs 43: force differs in %.0f, encoders in %.0f",
           static_cast<double>(a.samples.size()), static_cast<double>(diff_ab), static_cast<double>(diff_ac_force),
           static_cast<double>(diff_ac_enc)));
  CHECK(diff_ab == 0);
  CHECK(diff_ac_force > a.samples.size() / 2);
  CHECK(diff_ac_enc == 0);
}
