// The plant: MuJoCo 2.2 link dynamics + per-joint drive (amplifier, DC motor, Harmonic Drive
// with friction, backlash and torsion) + encoders + explicit penalty contact + F/T sensor/DSP.
//
// One substep (h = 1 ms / sim.substeps), in this order:
//   1. mj_step1: link kinematics and velocities at the current state;
//   2. contact: penalty force from the exact workpiece geometry at the ball centre;
//   3. drives: current loop, motor torque, transmission torque from the motor/link deflection;
//      the transmission torque and Jᵀ F_contact go to qfrc_applied;
//   4. mj_step2: MuJoCo integrates the links (semi-implicit Euler);
//   5. motor shafts: Karnopp/Stribeck friction, semi-implicit Euler;
//   6. F/T: every DSP sample instant inside the substep takes the (linearly interpolated) force.
// The motor side is its own state, coupled to the MuJoCo joint through the elastic backlash
// transmission: it is as stiff as the Harmonic Drive, which the substep resolves easily
// (docs/plant.md, "Stability").
#include <mujoco/mujoco.h>

#include <cmath>
#include <sstream>

#include "plant.h"

namespace scara {

namespace {
constexpr double kPi = 3.14159265358979323846;

uint64_t splitmix64(uint64_t& s) {
  uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

struct DriveState {
  double th = 0, w = 0, i = 0;  // motor angle [rad], velocity [rad/s], current [A]
  double tau_t = 0, tau_f = 0;  // last transmission torque (joint side), friction (joint-equivalent)
};

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}
}  // namespace

struct Plant::Impl {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  mjData* scratch = nullptr;
  int tip_site = -1, probe_body = -1;
  int qadr[2] = {0, 0}, dadr[2] = {0, 0};
  DriveState drv[2];
  DriveCommand prev_cmd[2] = {{0, false}, {0, false}};
  std::unique_ptr<FtDsp> dsp;
  double t = 0;               // [s] plant time
  uint64_t substep_count = 0;
  double h = 1e-4;
  double dsp_period = 1.0 / 7800.0;
  double dsp_next = 0;        // time of the next DSP sample = dsp_phase + dsp_count · period
  double dsp_phase = 0;
  uint64_t dsp_count = 0;
  double f_prev[2] = {0, 0};  // sensor-frame true force at the previous substep start
  double v_prev[2] = {0, 0};  // tip velocity at the previous substep start
  double jac[3 * 2] = {0};
  std::vector<Workpiece::Contact> contacts;
  Workpiece::FeatureBounds wp_bounds;  // of *wp_, which never changes after the constructor
  // per drive, from the configuration (fixed after the constructor): the duty resolution and
  // the current loop's first-order step factor 1 - exp(-h / tau)
  double duty_step[2] = {0, 0}, current_step[2] = {0, 0};
  // the hidden obstacle (fault.obstacle_r > 0): disc centre [m], frame 0
  bool obstacle = false;
  Vec2 obstacle_c{0, 0};
  ~Impl() {
    if (scratch) mj_deleteData(scratch);
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
};

Plant::Plant(const PlantConfig& cfg, const Workpiece* wp) : cfg_(cfg) {
  validate_config(cfg_, "plant config");
  geom_ = load_arm_geometry(cfg_.model_file);
  if (wp) {
    check_workpiece(*wp, geom_, cfg_);
    wp_ = std::make_unique<Workpiece>(*wp);
  }
  impl_ = std::make_unique<Impl>();
  char err[1000] = "";
  impl_->m = mj_loadXML(cfg_.model_file.c_str(), nullptr, err, sizeof err);
  if (!impl_->m) throw PlantError(cfg_.model_file + ": cannot load SCARA model: " + mj_error_text(err));
  mjModel* m = impl_->m;
  if (m->nv != 2 || m->nq != 2)
    throw PlantError(cfg_.model_file + ": expected exactly 2 hinge joints (j1, j2), found nq = " +
                     std::to_string(m->nq));
  impl_->h = 1e-3 / cfg_.substeps;
  m->opt.timestep = impl_->h;
  impl_->tip_site = mj_name2id(m, mjOBJ_SITE, "tip");
  impl_->probe_body = mj_name2id(m, mjOBJ_BODY, "probe");
  for (int j = 0; j < 2; ++j) {
    int id = mj_name2id(m, mjOBJ_JOINT, j == 0 ? "j1" : "j2");
    impl_->qadr[j] = m->jnt_qposadr[id];
    impl_->dadr[j] = m->jnt_dofadr[id];
  }
  impl_->d = mj_makeData(m);
  impl_->scratch = mj_makeData(m);
  if (wp_) impl_->wp_bounds = wp_->feature_bounds();
  if (cfg_.fault_obstacle_r > 0) {
    if (!wp_) throw PlantError("plant config: fault.obstacle_r = " + fmt(cfg_.fault_obstacle_r) + " m: an obstacle needs a workpiece");
    const double a = cfg_.fault_obstacle_deg * kPi / 180.0;
    const Vec2 c = wp_->centre();
    impl_->obstacle_c = wp_->nearest({c.x + std::cos(a), c.y + std::sin(a)}).point;
    impl_->obstacle = true;
  }
  for (int j = 0; j < 2; ++j) {
    impl_->duty_step[j] = std::ldexp(1.0, -(cfg_.drive[j].duty_bits - 1));
    impl_->current_step[j] = 1.0 - std::exp(-impl_->h / cfg_.drive[j].current_tau);
  }
  impl_->dsp_period = 1.0 / cfg_.dsp_rate_hz;
  // a defined state until the caller's reset(); no workpiece check (the caller's start
  // pose decides where the probe begins)
  double q0[2] = {0.5 * (geom_.q_min[0] + geom_.q_max[0]), 1.0};
  init_state(0, q0);
}

Plant::~Plant() = default;

void Plant::link_inertia(const double q[2], double M[4]) const {
  mjData* s = impl_->scratch;
  for (int j = 0; j < 2; ++j) {
    s->qpos[impl_->qadr[j]] = q[j];
    s->qvel[impl_->dadr[j]] = 0;
  }
  mj_forward(impl_->m, s);
  mjtNum full[4];
  mj_fullM(impl_->m, full, s->qM);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) M[2 * r + c] = full[2 * impl_->dadr[r] + impl_->dadr[c]];
}

bool Plant::drive_fault(int j) const {
  return cfg_.fault_drive_at_s >= 0 && cfg_.fault_drive_joint == j + 1 &&
         static_cast<double>(sample_.tick) * 1e-3 + 1e-12 >= cfg_.fault_drive_at_s;
}

void Plant::reset(uint64_t seed, const double q_start[2]) {
  for (int j = 0; j < 2; ++j)
    if (!(q_start[j] >= geom_.q_min[j] && q_start[j] <= geom_.q_max[j]))
      throw PlantError("reset: q" + std::to_string(j + 1) + " = " + fmt(q_start[j]) +
                       " rad is outside the joint range [" + fmt(geom_.q_min[j]) + ", " +
                       fmt(geom_.q_max[j]) + "] rad");
  if (wp_) {
    Vec2 tip = fk(geom_, q_start);
    Workpiece::Contact c = wp_->nearest(tip);
    if (c.distance < cfg_.ball_radius)
      throw PlantError("reset: start pose puts the probe ball " +
                       fmt((cfg_.ball_radius - c.distance) * 1000) + " mm into workpiece '" +
                       wp_->name() + "' (start outside the workpiece, e.g. with start_pose())");
  }
  init_state(seed, q_start);
}

void Plant::init_state(uint64_t seed, const double q_start[2]) {
  Impl& I = *impl_;
  mj_resetData(I.m, I.d);
  for (int j = 0; j < 2; ++j) {
    I.d->qpos[I.qadr[j]] = q_start[j];
    I.d->qvel[I.dadr[j]] = 0;
    I.drv[j] = DriveState{};
    I.drv[j].th = q_start[j] * cfg_.drive[j].gear_ratio;
    I.prev_cmd[j] = {0, false};
  }
  uint64_t s = seed;
  uint64_t dsp_seed = splitmix64(s);
  // DSP clock phase relative to the 1 kHz SYNC: seeded, in [0, 1 DSP period)
  I.dsp_phase = static_cast<double>(splitmix64(s) >> 11) * (1.0 / 9007199254740992.0) * I.dsp_period;
  I.dsp_count = 0;
  I.dsp_next = I.dsp_phase;
  I.dsp = std::make_unique<FtDsp>(cfg_, dsp_seed);
  I.t = 0;
  I.substep_count = 0;
  I.f_prev[0] = I.f_prev[1] = 0;
  I.v_prev[0] = I.v_prev[1] = 0;
  mj_forward(I.m, I.d);
  sample_ = SensorSample{};
  truth_ = GroundTruth{};
  // encoders and sensor at t = 0
  for (int j = 0; j < 2; ++j) {
    double c = std::floor(I.drv[j].th * cfg_.enc_counts_per_rev / (2 * kPi));
    sample_.enc[j] = static_cast<uint32_t>(static_cast<uint64_t>(static_cast<int64_t>(c) + cfg_.drive[j].enc_offset));
  }
  sample_.force[0] = I.dsp->out(0);
  sample_.force[1] = I.dsp->out(1);
  sample_.dsp_index = I.dsp->index();
  truth_.q[0] = q_start[0];
  truth_.q[1] = q_start[1];
  for (int j = 0; j < 2; ++j) {
    truth_.motor_angle[j] = I.drv[j].th;
  }
  truth_.tip = fk(geom_, q_start);
}

const SensorSample& Plant::step_1ms(const DriveCommand cmd[2]) {
  Impl& I = *impl_;
  mjModel* m = I.m;
  mjData* d = I.d;
  const double h = I.h;
  const double yaw = cfg_.ft_yaw_deg * kPi / 180.0;
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const double rb = cfg_.ball_radius;
  const double k_c = wp_ ? cfg_.k_contact[static_cast<int>(wp_->material())] : 0;
  Vec2 F{0, 0}, tip{0, 0}, tipv{0, 0};
  double pen_max = 0;
  Workpiece::Contact deepest{{0, 0}, {0, 0}, 0};
  double fs_true[2] = {0, 0};
  for (int k = 0; k < cfg_.substeps; ++k) {
    const DriveCommand* c = (k * 1000.0 / cfg_.substeps >= cfg_.cmd_delay_us) ? cmd : I.prev_cmd;
    mj_step1(m, d);
    // --- contact at the ball centre
    const mjtNum* sp = d->site_xpos + 3 * I.tip_site;
    tip = {sp[0], sp[1]};
    mjtNum jacp[3 * 2];
    mj_jacSite(m, d, jacp, nullptr, I.tip_site);
    tipv = {jacp[0] * d->qvel[0] + jacp[1] * d->qvel[1], jacp[2] * d->qvel[0] + jacp[3] * d->qvel[1]};
    F = {0, 0};
    pen_max = 0;
    I.contacts.clear();
    // the workpiece moved (fault.move_*): its contacts at the tip are those of the unmoved one at
    // the tip less the displacement, shifted back
    const bool moved = cfg_.fault_move_at_s >= 0 && I.t + 1e-12 >= cfg_.fault_move_at_s;
    const Vec2 mv{moved ? cfg_.fault_move[0] : 0.0, moved ? cfg_.fault_move[1] : 0.0};
    const Vec2 tip_wp{tip.x - mv.x, tip.y - mv.y};
    if (wp_) wp_->contacts(tip_wp, rb, I.contacts, &I.wp_bounds);
    if (I.obstacle) {
      const double ox = tip_wp.x - I.obstacle_c.x, oy = tip_wp.y - I.obstacle_c.y;
      const double od = std::sqrt(ox * ox + oy * oy);
      const double dist = od - cfg_.fault_obstacle_r;
      if (dist < rb && od > 1e-9)
        I.contacts.push_back({{I.obstacle_c.x + ox / od * cfg_.fault_obstacle_r, I.obstacle_c.y + oy / od * cfg_.fault_obstacle_r},
                              {ox / od, oy / od}, dist});
    }
    if (moved)
      for (Workpiece::Contact& ct : I.contacts) {
        ct.point.x += mv.x;
        ct.point.y += mv.y;
      }
    for (const Workpiece::Contact& ct : I.contacts) {
      double pen = rb - ct.distance;
      double pen_rate = -(tipv.x * ct.normal.x + tipv.y * ct.normal.y);
      double fn = k_c * pen + cfg_.contact_damping * pen_rate;
      if (fn < 0) fn = 0;
      double vn = tipv.x * ct.normal.x + tipv.y * ct.normal.y;
      Vec2 vt{tipv.x - vn * ct.normal.x, tipv.y - vn * ct.normal.y};
      double vtn = std::sqrt(vt.x * vt.x + vt.y * vt.y + 1e-8);  // regularized Coulomb, 0.1 mm/s
      double mu = cfg_.contact_friction * fn / vtn;
      F.x += fn * ct.normal.x - mu * vt.x;
      F.y += fn * ct.normal.y - mu * vt.y;
      if (pen > pen_max) {
        pen_max = pen;
        deepest = ct;
      }
    }
    for (int j = 0; j < 2; ++j) d->qfrc_applied[j] = 0;
    // Jᵀ F at the ball centre (the ball bearing takes the friction moment)
    for (int j = 0; j < 2; ++j) d->qfrc_applied[j] += jacp[j] * F.x + jacp[2 + j] * F.y;
    // --- sensor-frame force incl. the inertia of the tool beyond the sensor
    double ax = (tipv.x - I.v_prev[0]) / h, ay = (tipv.y - I.v_prev[1]) / h;
    if (I.substep_count == 0) ax = ay = 0;
    I.v_prev[0] = tipv.x;
    I.v_prev[1] = tipv.y;
    double f0x = F.x - cfg_.ft_tool_mass * ax, f0y = F.y - cfg_.ft_tool_mass * ay;
    double fs[2] = {cy * f0x + sy * f0y, -sy * f0x + cy * f0y};
    // DSP samples in (t - h, t]: linear interpolation between the substep starts
    if (I.substep_count == 0) {
      I.f_prev[0] = fs[0];
      I.f_prev[1] = fs[1];
    }
    while (I.dsp_next <= I.t + 1e-15) {
      double a = I.substep_count == 0 ? 1.0 : 1.0 - (I.t - I.dsp_next) / h;
      double fi[2] = {I.f_prev[0] + a * (fs[0] - I.f_prev[0]), I.f_prev[1] + a * (fs[1] - I.f_prev[1])};
      // a bias step and drift (fault.bias_*): the strain gauges' offset, before the DSP filter
      if (cfg_.fault_bias_at_s >= 0 && I.dsp_next >= cfg_.fault_bias_at_s) {
        for (int k2 = 0; k2 < 2; ++k2)
          fi[k2] += cfg_.fault_bias_step[k2] + cfg_.fault_bias_drift[k2] * (I.dsp_next - cfg_.fault_bias_at_s);
      }
      I.dsp->adc_sample(fi);
      ++I.dsp_count;
      I.dsp_next = I.dsp_phase + static_cast<double>(I.dsp_count) * I.dsp_period;
    }
    I.f_prev[0] = fs[0];
    I.f_prev[1] = fs[1];
    fs_true[0] = fs[0];
    fs_true[1] = fs[1];
    // --- drives
    for (int j = 0; j < 2; ++j) {
      const DriveParams& p = cfg_.drive[j];
      DriveState& s = I.drv[j];
      const double N = p.gear_ratio;
      // a drive fault (fault.drive_*): the drive's bridge is off, whatever is commanded
      const bool drive_fault = cfg_.fault_drive_at_s >= 0 && cfg_.fault_drive_joint == j + 1 &&
                               I.t + 1e-12 >= cfg_.fault_drive_at_s;
      if (!c[j].enable || drive_fault) {
        s.i = 0;  // bridge off
      } else {
        const double step = I.duty_step[j];
        double duty = std::nearbyint((c[j].duty / 32768.0) / step) * step;
        double iref = duty * p.i_fullscale;
        if (iref > p.i_limit) iref = p.i_limit;
        if (iref < -p.i_limit) iref = -p.i_limit;
        s.i += (iref - s.i) * I.current_step[j];
        // the bridge cannot drive more than the bus voltage across R and the back-EMF
        double vmax = (p.bus_voltage - p.kt * s.w) / p.resistance;
        double vmin = (-p.bus_voltage - p.kt * s.w) / p.resistance;
        if (s.i > vmax) s.i = vmax;
        if (s.i < vmin) s.i = vmin;
        if (s.i > p.i_limit) s.i = p.i_limit;
        if (s.i < -p.i_limit) s.i = -p.i_limit;
      }
      const double q = d->qpos[I.qadr[j]], qd = d->qvel[I.dadr[j]];
      const double dl = s.th / N - q, dld = s.w / N - qd, half = 0.5 * p.backlash;
      double tt = 0;
      if (dl > half) {
        tt = p.hd_stiffness * (dl - half) + p.hd_damping * dld;
        if (tt < 0) tt = 0;
      } else if (dl < -half) {
        tt = p.hd_stiffness * (dl + half) + p.hd_damping * dld;
        if (tt > 0) tt = 0;
      }
      s.tau_t = tt;
      d->qfrc_applied[I.dadr[j]] += tt;
    }
    mj_step2(m, d);
    // --- motor shafts (joint-side friction values act on the motor divided by N)
    for (int j = 0; j < 2; ++j) {
      const DriveParams& p = cfg_.drive[j];
      DriveState& s = I.drv[j];
      const double N = p.gear_ratio;
      const double drive = p.kt * s.i - s.tau_t / N;  // motor side
      const double wj = s.w / N;
      const double fs_m = p.static_friction / N;
      double tf;
      bool stuck = false;
      if (std::fabs(wj) < p.stick_velocity) {
        if (std::fabs(drive) <= fs_m) {
          tf = -drive;
          stuck = true;
        } else {
          tf = -std::copysign(fs_m, drive);
        }
      } else {
        double st = p.coulomb + (p.static_friction - p.coulomb) * std::exp(-(wj / p.stribeck_velocity) * (wj / p.stribeck_velocity));
        tf = -std::copysign(st, wj) / N - p.viscous * wj / N;
      }
      double wn = stuck ? 0.0 : s.w + h * (drive + tf) / p.rotor_inertia;
      // friction cannot reverse the motion by itself
      if (!stuck && s.w != 0 && (wn > 0) != (s.w > 0) && std::fabs(drive) <= fs_m) wn = 0;
      s.tau_f = tf * N;
      s.w = wn;
      s.th += h * s.w;
      if (!std::isfinite(s.th) || !std::isfinite(s.w))
        throw PlantError("plant: drive j" + std::to_string(j + 1) + " state not finite at t = " + fmt(I.t) + " s");
    }
    if (d->warning[mjWARN_BADQACC].number > 0 || !std::isfinite(d->qpos[0]) || !std::isfinite(d->qpos[1]))
      throw PlantError("plant: MuJoCo reports an unstable simulation at t = " + fmt(I.t) +
                       " s (bad qacc); check the stiffness parameters against sim.substeps");
    ++I.substep_count;
    I.t = static_cast<double>(I.substep_count) * h;
  }
  for (int j = 0; j < 2; ++j) I.prev_cmd[j] = cmd[j];
  // --- SYNC: what the nodes report
  ++sample_.tick;
  for (int j = 0; j < 2; ++j) {
    double c = std::floor(I.drv[j].th * cfg_.enc_counts_per_rev / (2 * kPi));
    sample_.enc[j] = static_cast<uint32_t>(static_cast<uint64_t>(static_cast<int64_t>(c) + cfg_.drive[j].enc_offset));
  }
  sample_.force[0] = I.dsp->out(0);
  sample_.force[1] = I.dsp->out(1);
  sample_.dsp_index = I.dsp->index();
  // --- physical faults on what the nodes report (fault.*; plant time = tick / 1000)
  {
    const double ts = static_cast<double>(sample_.tick) * 1e-3;
    if (cfg_.fault_sat_at_s >= 0 && ts >= cfg_.fault_sat_at_s &&
        (cfg_.fault_sat_for_s <= 0 || ts < cfg_.fault_sat_at_s + cfg_.fault_sat_for_s))
      sample_.force[0] = INT16_MAX;
    if (cfg_.fault_enc_at_s >= 0 && ts >= cfg_.fault_enc_at_s &&
        ts < cfg_.fault_enc_at_s + cfg_.fault_enc_ticks * 1e-3 - 1e-9) {
      uint32_t& e = sample_.enc[cfg_.fault_enc_joint - 1];
      e = static_cast<uint32_t>(static_cast<int64_t>(e) + cfg_.fault_enc_counts);
    }
  }
  // --- ground truth at the SYNC (contact quantities from the last substep)
  GroundTruth& g = truth_;
  g.t = I.t;
  for (int j = 0; j < 2; ++j) {
    const DriveParams& p = cfg_.drive[j];
    g.q[j] = d->qpos[I.qadr[j]];
    g.qd[j] = d->qvel[I.dadr[j]];
    g.qdd[j] = d->qacc[I.dadr[j]];
    g.motor_angle[j] = I.drv[j].th;
    g.motor_velocity[j] = I.drv[j].w;
    g.current[j] = I.drv[j].i;
    g.motor_torque[j] = p.kt * I.drv[j].i;
    g.transmission_torque[j] = I.drv[j].tau_t;
    g.friction_torque[j] = I.drv[j].tau_f;
  }
  g.tip = fk(geom_, g.q);
  double s1 = std::sin(g.q[0]), c1 = std::cos(g.q[0]);
  double s12 = std::sin(g.q[0] + g.q[1]), c12 = std::cos(g.q[0] + g.q[1]);
  g.tip_vel = {-(geom_.l1 * s1 + geom_.l2 * s12) * g.qd[0] - geom_.l2 * s12 * g.qd[1],
               (geom_.l1 * c1 + geom_.l2 * c12) * g.qd[0] + geom_.l2 * c12 * g.qd[1]};
  g.n_contacts = static_cast<int>(I.contacts.size());
  g.in_contact = F.x != 0 || F.y != 0;
  g.contact_force = F;
  g.contact_point = deepest.point;
  g.contact_normal = deepest.normal;
  g.penetration = pen_max;
  g.sensor_force_true = {fs_true[0], fs_true[1]};
  return sample_;
}

}  // namespace scara
