// Drive model: static friction breakaway, backlash dead band, encoder counts, current limit,
// current-loop lag, and the free-motion torque step response against the model's inertia.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "helpers.h"
#include "plant.h"
#include "runner.h"

using namespace simtest;

namespace {
constexpr double kPi = 3.14159265358979323846;
std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}
void no_friction(scara::DriveParams& d) {
  d.coulomb = d.static_friction = d.viscous = 0;
}
}  // namespace

// Ramp the j1 motor torque slowly from 0; the joint-side torque kt·i·N at which the motor
// starts to turn is the breakaway torque.  It must equal j1.static_friction.
TEST(drive_breakaway_torque_tracks_static_friction) {
  for (double fs : {1.5, 4.5, 9.0}) {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    cfg.drive[0].static_friction = fs;
    cfg.drive[0].coulomb = fs / 1.5;
    cfg.drive[0].duty_bits = 16;  // resolve the ramp finely
    scara::Plant p(cfg, nullptr);
    double q0[2] = {0.0, 1.2};
    p.reset(3, q0);
    const scara::DriveParams& d = cfg.drive[0];
    double th0 = p.truth().motor_angle[0];
    double breakaway = -1;
    for (int k = 0; k < 4000 && breakaway < 0; ++k) {
      double tau = 4.0 * fs * k * 1e-3 / 1.0;  // reaches 4·fs after 1 s
      scara::DriveCommand c[2] = {{duty_for(cfg, 0, tau), true}, {0, false}};
      p.step_1ms(c);
      if (std::fabs(p.truth().motor_angle[0] - th0) > 1e-6)
        breakaway = p.truth().current[0] * d.kt * d.gear_ratio;
    }
    REQUIRE(breakaway > 0);
    note(fmt("static_friction %.2f N·m -> breakaway %.3f N·m", fs, breakaway));
    // the ramp moves 0.004·fs per ms: breakaway within one ramp step + 1 %
    CHECK_NEAR(breakaway, fs, 0.01 * fs + 0.004 * fs + 1e-3);
  }
}

// After breakaway the friction falls from static to Coulomb (Stribeck): holding the torque
// just above breakaway accelerates the joint, and the friction seen while sliding fast is the
// Coulomb + viscous value.
TEST(drive_stribeck_sliding_friction_below_static) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  cfg.drive[0].duty_bits = 16;
  scara::Plant p(cfg, nullptr);
  double q0[2] = {0.0, 1.2};
  p.reset(3, q0);
  const scara::DriveParams& d = cfg.drive[0];
  double tau = d.static_friction * 1.1;
  for (int k = 0; k < 300; ++k) {
    scara::DriveCommand c[2] = {{duty_for(cfg, 0, tau), true}, {0, false}};
    p.step_1ms(c);
  }
  const scara::GroundTruth& g = p.truth();
  double wj = g.motor_velocity[0] / d.gear_ratio;
  REQUIRE(wj > 5 * d.stribeck_velocity);
  double expect = -(d.coulomb + d.viscous * wj);
  note(fmt("sliding at %.3f rad/s: friction %.3f N·m (Coulomb + viscous %.3f)", wj, g.friction_torque[0], expect));
  CHECK_NEAR(g.friction_torque[0], expect, 0.02 * std::fabs(expect));
  CHECK(std::fabs(g.friction_torque[0]) < d.static_friction);
}

// Lost-motion measurement as in the Harmonic Drive catalogue: lock the output (the probe in
// a zero-clearance slot of two walls, joint 2 held by its friction), sweep the motor torque
// slowly through zero and extrapolate the two branches of motor angle (from the encoder) vs
// torque to zero torque.  The gap between them is the backlash.
TEST(drive_backlash_dead_band_on_torque_reversal) {
  for (double arcmin : {0.0, 1.0, 3.0}) {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    no_friction(cfg.drive[0]);
    cfg.drive[0].duty_bits = 16;
    cfg.drive[0].backlash = arcmin / 60.0 * kPi / 180.0;
    cfg.drive[1].static_friction = cfg.drive[1].coulomb = 80;  // joint 2 stays stuck
    cfg.drive[1].backlash = 0;
    cfg.k_contact[0] = 2e6;
    double q0[2] = {0.0, 1.2};
    scara::ArmGeometry geo = scara::load_arm_geometry(cfg.model_file);
    scara::Vec2 tip = scara::fk(geo, q0);
    // j1 moves the tip along t = (-y, x)/|p|: walls normal to t, one each side
    double r = std::hypot(tip.x, tip.y);
    double tx = -tip.y / r, ty = tip.x / r;
    double yaw = std::atan2(ty, tx) * 180 / kPi;
    double off = cfg.ball_radius + 2e-6 + 0.005;  // 2 µm clearance, wall half-thickness 5 mm
    std::ostringstream x;
    x << "<mujoco><worldbody>"
      << "<geom name='w1' type='box' size='0.005 0.03 0.01' pos='" << tip.x + tx * off << " " << tip.y + ty * off
      << " 0' euler='0 0 " << yaw << "'/>"
      << "<geom name='w2' type='box' size='0.005 0.03 0.01' pos='" << tip.x - tx * off << " " << tip.y - ty * off
      << " 0' euler='0 0 " << yaw << "'/>"
      << "</worldbody></mujoco>\n";
    std::string f = tmp_file("slot.xml", x.str());
    scara::Workpiece wp = scara::Workpiece::mjcf("slot", scara::Material::Aluminium, f, {0, 0, 0});
    scara::Plant p(cfg, &wp);
    p.reset(5, q0);
    const scara::DriveParams& d = cfg.drive[0];
    // quasi-static sweep: 0.25 Hz, ±6 N·m, 2 periods
    std::vector<double> tp, ap, tn, an;
    for (int k = 0; k < 8000; ++k) {
      double tau = 6.0 * std::sin(2 * kPi * 0.25 * k * 1e-3);
      scara::DriveCommand c[2] = {{duty_for(cfg, 0, tau), true}, {0, false}};
      p.step_1ms(c);
      if (k < 1000) continue;
      double t_meas = p.truth().current[0] * d.kt * d.gear_ratio;
      // encoder counts -> joint-side motor angle
      double ang = static_cast<int32_t>(p.sample().enc[0]) * 2 * kPi / cfg.enc_counts_per_rev / d.gear_ratio;
      // unloading halves only: after a reversal the motor crosses the band freely and hits
      // its far edge, and the joint rattles for a while (real, but not quasi-static)
      bool unloading = std::cos(2 * kPi * 0.25 * k * 1e-3) < 0 ? std::sin(2 * kPi * 0.25 * k * 1e-3) > 0
                                                                 : std::sin(2 * kPi * 0.25 * k * 1e-3) < 0;
      if (!unloading) continue;
      if (t_meas > 0.5 && t_meas < 5.5) { tp.push_back(t_meas); ap.push_back(ang); }
      if (t_meas < -0.5 && t_meas > -5.5) { tn.push_back(t_meas); an.push_back(ang); }
    }
    std::remove(f.c_str());
    auto intercept = [](const std::vector<double>& t, const std::vector<double>& a, double* slope) {
      double n = static_cast<double>(t.size()), st = 0, sa = 0, stt = 0, sta = 0;
      for (size_t i = 0; i < t.size(); ++i) { st += t[i]; sa += a[i]; stt += t[i] * t[i]; sta += t[i] * a[i]; }
      *slope = (n * sta - st * sa) / (n * stt - st * st);
      return (sa - *slope * st) / n;
    };
    REQUIRE(tp.size() > 300 && tn.size() > 300);
    double s1, s2;
    double width = intercept(tp, ap, &s1) - intercept(tn, an, &s2);
    double w_arcmin = width * 180 / kPi * 60;
    note(fmt("backlash %.2f arcmin -> measured dead band %.3f arcmin (compliance %.3g rad/N·m)", arcmin, w_arcmin, s1));
    CHECK_NEAR(w_arcmin, arcmin, 0.05 * arcmin + 0.06);  // 0.06 arcmin ≈ 2 encoder counts
    // branches are linear (elastic) with the same compliance on both sides
    CHECK_NEAR(s1, s2, 0.05 * s1);
  }
}

// Encoder: counts = floor(motor angle · 8000 / 2π) + offset, changing by at most one count per
// step at low speed, wrapping through 2^32.
TEST(encoder_single_count_steps_and_wrap) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  no_friction(cfg.drive[1]);
  double q0[2] = {0.3, 0.8};
  // start 40 counts below the wrap
  int64_t c0 = static_cast<int64_t>(std::floor(q0[1] * cfg.drive[1].gear_ratio * cfg.enc_counts_per_rev / (2 * kPi)));
  cfg.drive[1].enc_offset = 4294967296LL - 40 - c0;
  scara::Plant p(cfg, nullptr);
  p.reset(9, q0);
  int ones = 0, bad = 0, mismatch = 0;
  bool wrapped = false;
  uint32_t prev = p.sample().enc[1];
  for (int k = 0; k < 400; ++k) {
    // short push, then coast at ≈ 0.5 count/ms
    double tau = k < 10 ? 0.12 : 0.0;
    scara::DriveCommand c[2] = {{0, false}, {duty_for(cfg, 1, tau), k < 10}};
    p.step_1ms(c);
    uint32_t e = p.sample().enc[1];
    int32_t de = static_cast<int32_t>(e - prev);
    if (de == 1) ++ones;
    if (de < 0 || de > 1) ++bad;
    if (e < prev) wrapped = true;
    double expect = std::floor(p.truth().motor_angle[1] * cfg.enc_counts_per_rev / (2 * kPi));
    if (static_cast<uint32_t>(static_cast<int64_t>(expect) + cfg.drive[1].enc_offset) != e) ++mismatch;
    prev = e;
  }
  note(fmt("%.0f one-count steps, %.0f larger jumps, wrapped through 2^32: %.0f", ones, bad, wrapped));
  CHECK(ones > 100);
  CHECK(bad == 0);
  CHECK(mismatch == 0);
  CHECK(wrapped);
}

// Full duty asks for i_fullscale = 12 A; the amplifier limits to i_limit = 10 A.  Half duty
// gives 6 A (within one duty step).  The current follows a first-order lag of current_tau.
// At speed the back-EMF eats the bus voltage: |R·i + kt·ω| <= bus_voltage.
TEST(drive_torque_saturation_and_current_lag) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  cfg.cmd_delay_us = 0;
  cfg.drive[0].current_tau = 2e-3;
  scara::Plant p(cfg, nullptr);
  double q0[2] = {-2.0, 1.0};
  p.reset(1, q0);
  const scara::DriveParams& d = cfg.drive[0];
  scara::DriveCommand full[2] = {{32767, true}, {0, false}};
  p.step_1ms(full);
  CHECK_NEAR(p.truth().current[0], d.i_limit * (1 - std::exp(-1e-3 / d.current_tau)), 1e-9);
  p.step_1ms(full);
  CHECK_NEAR(p.truth().current[0], d.i_limit * (1 - std::exp(-2e-3 / d.current_tau)), 1e-9);
  double imax = 0, vmax = 0;
  for (int k = 0; k < 18; ++k) {
    p.step_1ms(full);
    imax = std::fmax(imax, p.truth().current[0]);
  }
  CHECK_NEAR(p.truth().current[0], d.i_limit, 1e-3);
  CHECK(imax <= d.i_limit);
  CHECK_NEAR(p.truth().motor_torque[0] * d.gear_ratio, d.kt * d.i_limit * d.gear_ratio, 0.01);
  note(fmt("duty 1.0: current %.4f A (limit %.1f A, full scale %.1f A)", p.truth().current[0], d.i_limit,
           d.i_fullscale) + fmt(", joint torque %.2f N·m", p.truth().motor_torque[0] * d.gear_ratio));
  // run into the back-EMF limit
  for (int k = 0; k < 380; ++k) {
    p.step_1ms(full);
    const scara::GroundTruth& g = p.truth();
    vmax = std::fmax(vmax, d.resistance * g.current[0] + d.kt * g.motor_velocity[0]);
  }
  // the clamp uses the speed at the start of each substep: within 0.1 %
  CHECK(vmax <= d.bus_voltage * 1.001);
  CHECK(p.truth().current[0] < 0.9 * d.i_limit);
  CHECK_NEAR(p.truth().motor_velocity[0], (d.bus_voltage - d.resistance * p.truth().current[0]) / d.kt,
             1e-3 * p.truth().motor_velocity[0]);
  note(fmt("at %.1f rad/s motor speed the bus allows %.2f A (max R·i + kt·w = %.3f V)",
           p.truth().motor_velocity[0], p.truth().current[0], vmax));
  // half duty, then negative full duty
  scara::DriveCommand half[2] = {{16384, true}, {0, false}};
  scara::PlantConfig c2 = cfg;
  scara::Plant p2(c2, nullptr);
  p2.reset(1, q0);
  for (int k = 0; k < 30; ++k) p2.step_1ms(half);
  CHECK_NEAR(p2.truth().current[0], 0.5 * d.i_fullscale, d.i_fullscale / 1024);
  scara::DriveCommand neg[2] = {{-32768, true}, {0, false}};
  for (int k = 0; k < 30; ++k) p2.step_1ms(neg);
  CHECK_NEAR(p2.truth().current[0], -d.i_limit, 1e-3);
  // disabled: no current whatever the duty
  scara::DriveCommand off[2] = {{32767, false}, {0, false}};
  p2.step_1ms(off);
  CHECK(p2.truth().current[0] == 0);
}

namespace {
// Inertial parameters straight from the MJCF text, as the gain-schedule tool reads them.
struct Inertial {
  double com_x, mass, izz, pos_x;
};
Inertial read_body(const std::string& xml, const std::string& body) {
  Inertial r{0, 0, 0, 0};
  size_t b = xml.find("<body name=\"" + body + "\"");
  REQUIRE(b != std::string::npos);
  size_t pp = xml.find("pos=\"", b);
  r.pos_x = std::stod(xml.substr(pp + 5));
  size_t in = xml.find("<inertial", b);
  size_t ip = xml.find("pos=\"", in);
  r.com_x = std::stod(xml.substr(ip + 5));
  size_t m = xml.find("mass=\"", in);
  r.mass = std::stod(xml.substr(m + 6));
  size_t di = xml.find("diaginertia=\"", in);
  std::istringstream is(xml.substr(di + 13));
  double ixx, iyy;
  is >> ixx >> iyy >> r.izz;
  return r;
}
}  // namespace

// A torque step on joint 1 (friction off) in free motion: the measured joint accelerations
// must be M⁻¹ [τ, 0] with M = the links' inertia (from the MJCF numbers, computed here by
// hand) + the reflected rotor inertias (rotor_inertia · gear²).
TEST(drive_free_motion_step_matches_inertia) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  no_friction(cfg.drive[0]);
  no_friction(cfg.drive[1]);
  cfg.drive[0].backlash = cfg.drive[1].backlash = 0;  // rigid-body comparison
  std::ifstream in(cfg.model_file);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  Inertial L1 = read_body(xml, "link1"), L2 = read_body(xml, "link2"), P = read_body(xml, "probe");
  double l1 = L2.pos_x, l2 = P.pos_x;
  for (double q2 : {0.4, 1.2, 2.2}) {
    double c2 = std::cos(q2);
    double M[4];
    M[0] = L1.izz + L1.mass * L1.com_x * L1.com_x + L2.izz +
           L2.mass * (l1 * l1 + L2.com_x * L2.com_x + 2 * l1 * L2.com_x * c2) + P.izz +
           P.mass * (l1 * l1 + l2 * l2 + 2 * l1 * l2 * c2);
    M[1] = M[2] = L2.izz + L2.mass * (L2.com_x * L2.com_x + l1 * L2.com_x * c2) + P.izz +
                  P.mass * (l2 * l2 + l1 * l2 * c2);
    M[3] = L2.izz + L2.mass * L2.com_x * L2.com_x + P.izz + P.mass * l2 * l2;
    scara::Plant p(cfg, nullptr);
    double q0[2] = {-0.8, q2};
    double Mm[4];
    p.link_inertia(q0, Mm);
    for (int i = 0; i < 4; ++i) CHECK_NEAR(Mm[i], M[i], 1e-9 * (1 + std::fabs(M[i])));
    for (int j = 0; j < 2; ++j) M[3 * j] += cfg.drive[j].rotor_inertia * cfg.drive[j].gear_ratio * cfg.drive[j].gear_ratio;
    p.reset(2, q0);
    const int n = 120;
    std::vector<double> t(n), y1(n), y2(n);
    for (int k = 0; k < n; ++k) {
      scara::DriveCommand c[2] = {{duty_for(cfg, 0, 3.0), true}, {0, true}};
      p.step_1ms(c);
      t[k] = (k + 1) * 1e-3;
      y1[k] = p.truth().q[0] - q0[0];
      y2[k] = p.truth().q[1] - q0[1];
    }
    double tau = p.truth().current[0] * cfg.drive[0].kt * cfg.drive[0].gear_ratio;
    // least-squares fit y = c0 + c1 t + c2 t² (the current lag and the command delay shift t)
    auto accel = [&](const std::vector<double>& y) {
      double S[3][4] = {{0}};
      for (int k = 10; k < n; ++k) {
        double b[3] = {1, t[k], t[k] * t[k]};
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) S[r][c] += b[r] * b[c];
          S[r][3] += b[r] * y[k];
        }
      }
      for (int r = 0; r < 3; ++r)
        for (int r2 = r + 1; r2 < 3; ++r2) {
          double f = S[r2][r] / S[r][r];
          for (int c = 0; c < 4; ++c) S[r2][c] -= f * S[r][c];
        }
      double x[3];
      for (int r = 2; r >= 0; --r) {
        x[r] = S[r][3];
        for (int c = r + 1; c < 3; ++c) x[r] -= S[r][c] * x[c];
        x[r] /= S[r][r];
      }
      return 2 * x[2];
    };
    double a1 = accel(y1), a2 = accel(y2);
    double det = M[0] * M[3] - M[1] * M[2];
    double e1 = M[3] * tau / det, e2 = -M[2] * tau / det;
    note(fmt("q2 = %.1f: joint accelerations %.4f, %.4f rad/s²", q2, a1, a2) + fmt(" (model %.4f, %.4f)", e1, e2));
    CHECK_NEAR(a1, e1, 0.03 * std::fabs(e1));
    CHECK_NEAR(a2, e2, 0.03 * std::fabs(e1));
  }
}

// The command takes effect sim.cmd_delay_us after the SYNC (rounded up to a substep): the
// previous command runs until then.
TEST(drive_command_delay) {
  for (double delay_us : {0.0, 250.0, 600.0}) {
    scara::PlantConfig cfg = scara::PlantConfig::defaults();
    cfg.cmd_delay_us = delay_us;
    scara::Plant p(cfg, nullptr);
    double q0[2] = {0.0, 1.0};
    p.reset(1, q0);
    const scara::DriveParams& d = cfg.drive[0];
    scara::DriveCommand c[2] = {{16384, true}, {0, false}};
    p.step_1ms(c);
    double h_us = 1000.0 / cfg.substeps;
    double active_us = 1000.0 - std::ceil(delay_us / h_us) * h_us;
    double iref = std::nearbyint(0.5 * 1024) / 1024 * d.i_fullscale;
    double expect = iref * (1 - std::exp(-active_us * 1e-6 / d.current_tau));
    note(fmt("delay %.0f µs: current after 1 ms %.4f A (expect %.4f A)", delay_us, p.truth().current[0], expect));
    CHECK_NEAR(p.truth().current[0], expect, 1e-9);
  }
}

// fault.drive_*: from fault.drive_at_s the faulted drive carries no current whatever is
// commanded, and Plant::drive_fault says so from the SYNC at that time; the other drive and the
// time before are untouched.
TEST(drive_fault_removes_the_torque_from_its_time) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  cfg.fault_drive_at_s = 0.050;
  cfg.fault_drive_joint = 2;
  scara::Plant p(cfg, nullptr);
  double q0[2] = {0.0, 1.2};
  p.reset(3, q0);
  const int16_t duty = 8000;  // ~0.24 of full scale: well above friction
  double i_before = 0;
  for (int k = 1; k <= 100; ++k) {
    scara::DriveCommand c[2] = {{duty, true}, {duty, true}};
    p.step_1ms(c);
    if (k == 49) {
      i_before = p.truth().current[1];
      CHECK(!p.drive_fault(1));
    }
    if (k >= 50) {
      CHECK(p.drive_fault(1));
      CHECK(!p.drive_fault(0));
    }
  }
  note(fmt("joint 2 current %.3f A before the fault, %.3f A 50 ms after; joint 1 %.3f A", i_before,
           p.truth().current[1], p.truth().current[0]));
  CHECK(i_before > 0.5);
  CHECK_NEAR(p.truth().current[1], 0.0, 1e-12);
  CHECK(p.truth().current[0] > 0.5);
}
