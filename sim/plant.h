// scara-fc plant: the planar SCARA of the seed paper as a MuJoCo 2.2 model plus its drives and
// sensors, advanced in lockstep 1 ms steps.  Used in-process by tests, by the plant bus node and
// by the in-process loopback session.  See docs/plant.md for every parameter, its default and
// its source, and for the measured figures.
//
// Lifecycle (as MuJoCo's sample/basic.cc):
//   scara::PlantConfig cfg = scara::PlantConfig::defaults();   // or load_config_file(...)
//   scara::Workpiece wp = scara::Workpiece::paper("C");         // or Workpiece::load(file)
//   scara::Plant plant(cfg, &wp);                               // loads sim/models/scara.xml
//   plant.reset(seed, q_start);                                 // SensorSample at t = 0
//   for each 1 kHz tick k:
//     scara::SensorSample s = plant.sample();                   // what the nodes report at SYNC k
//     ... controller ...
//     plant.step_1ms(cmd);                                      // advance to SYNC k+1
//
// Sign conventions (base frame 0: x forward, y left, z up; angles counter-clockwise):
//   * joint angles q1, q2 [rad]: q1 of link 1 from x0, q2 of link 2 relative to link 1;
//   * a positive duty gives a positive motor current, motor torque and joint torque;
//   * encoder counts increase with the motor angle (motor angle = gear_ratio * joint angle when
//     the transmission is unloaded and centred in its backlash);
//   * the force sensor reports the force acting ON the probe (from the workpiece), in the sensor
//     frame.  The belt keeps the sensor frame at a constant yaw `ft.yaw_deg` from frame 0, so with
//     the default 0 the sensor's x/y are frame 0's x/y.  Pushing the probe in +x against a wall
//     gives fx < 0.  The firmware negates to get the force the robot applies.
//
// Errors: every bad input throws scara::PlantError whose what() names the file, the line or
// field, the value and what was expected.  Nothing is half-applied: a Plant whose constructor
// throws does not exist, a config whose load throws is not modified.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace scara {

// MuJoCo's loader error text on one line (it contains newlines).
std::string mj_error_text(const char* err);

struct PlantError : std::runtime_error {
  explicit PlantError(const std::string& what) : std::runtime_error(what) {}
};

enum class Material { Aluminium, Iron, Wood };
const char* material_name(Material m);

// Parameters of one joint drive: PWM amplifier (current mode), DC motor, Harmonic Drive,
// encoder.  Friction values are joint-side equivalents [N·m] acting on the motor shaft (where a
// Harmonic Drive's friction mostly is: wave generator bearing and flexspline), i.e. the motor
// sees them divided by gear_ratio.
struct DriveParams {
  double gear_ratio;         // [-] joint = motor / gear_ratio
  double kt;                 // [N·m/A] motor torque constant (= back-EMF constant [V·s/rad])
  double resistance;         // [ohm] winding resistance (voltage headroom for back-EMF)
  double rotor_inertia;      // [kg·m²] motor rotor + wave generator, motor side
  double i_fullscale;        // [A] current reference at duty = 1.0
  double i_limit;            // [A] amplifier current limit (|i| never exceeds it)
  double current_tau;        // [s] current-loop first-order time constant
  int duty_bits;             // [bit] PWM duty resolution incl. sign (duty quantized to 2^-(bits-1))
  double bus_voltage;        // [V] amplifier DC bus: |R i + kt w| <= bus_voltage
  double hd_stiffness;       // [N·m/rad] torsional stiffness, joint side
  double hd_damping;         // [N·m·s/rad] structural damping of the torsion, joint side
  double backlash;           // [rad] total lost-motion width, joint side (dead band)
  double coulomb;            // [N·m] Coulomb friction, joint-side equivalent
  double static_friction;    // [N·m] breakaway (static) friction, joint-side equivalent, >= coulomb
  double stribeck_velocity;  // [rad/s] joint velocity of the Stribeck decay
  double viscous;            // [N·m·s/rad] viscous friction, joint-side equivalent
  double stick_velocity;     // [rad/s] joint velocity band of the Karnopp stick model
  int64_t enc_offset;        // [count] encoder count at motor angle 0 (as after homing)
};

struct PlantConfig {
  // simulation
  int substeps;              // physics substeps per 1 ms (substep = 1 ms / substeps)
  double cmd_delay_us;       // [µs] a command takes effect this long after the SYNC
  std::string model_file;    // SCARA MJCF
  DriveParams drive[2];
  int enc_counts_per_rev;    // [count/rev] 2000 ppr x4 quadrature
  // force sensor and DSP
  double ft_range;           // [N] full scale of int16 (+-range)
  double ft_noise_std;       // [N] Gaussian noise per ADC sample, each axis
  double ft_bias[2];         // [N] sensor offset, sensor frame
  double ft_yaw_deg;         // [deg] sensor frame yaw from frame 0 (held by the belt)
  double ft_tool_mass;       // [kg] mass beyond the sensor (probe, ball): its inertia is measured too
  double dsp_rate_hz;        // [Hz] DSP sampling rate
  double dsp_cutoff_hz;      // [Hz] 2nd-order Butterworth low-pass in the DSP
  int dsp_decimation;        // [-] DSP output register updated every N filtered samples
  // contact
  double ball_radius;        // [m] probe ball (8 mm diameter)
  double k_contact[3];       // [N/m] per Material (aluminium, iron, wood)
  double contact_damping;    // [N·s/m]
  double contact_friction;   // [-] tangential friction coefficient of the ball bearing
  // workspace
  double q2_margin_deg;      // [deg] |q2| below this is treated as unreachable (singular)
  // physical faults (docs/plant.md "Physical faults"; a time < 0 = the fault is off).  Times are
  // plant time [s] (tick / 1000).
  double fault_bias_at_s;        // [s] sensor bias step (and drift) from this time
  double fault_bias_step[2];     // [N] bias step, sensor frame x, y
  double fault_bias_drift[2];    // [N/s] bias drift from fault_bias_at_s, sensor frame x, y
  double fault_sat_at_s;         // [s] sensor output stuck at +full scale (x axis) from this time
  double fault_sat_for_s;        // [s] ... for this long (0: until the end)
  double fault_enc_at_s;         // [s] encoder glitch: counts added to the reported encoder
  int fault_enc_joint;           // [-] joint 1 or 2
  int fault_enc_counts;          // [count] counts added (signed)
  int fault_enc_ticks;           // [tick] samples affected (1: one wrong sample)
  double fault_obstacle_r;       // [m] hidden obstacle: a disc of this radius (0: none) centred on
  double fault_obstacle_deg;     // [deg] the surface point in this direction from the workpiece centre
  double fault_drive_at_s;       // [s] drive fault: from this time the drive reports Fault and its
  int fault_drive_joint;         // [-] bridge is off (no torque) on joint 1 or 2, whatever is commanded
  double fault_move_at_s;        // [s] workpiece moved: from this time the workpiece (and the
  double fault_move[2];          // [m] obstacle) lie displaced by this much, frame 0 x, y

  static PlantConfig defaults();
};

// Parameter table (one entry per parameter; the loader, the range checks and docs/plant.md come
// from it).
struct ParamInfo {
  const char* name;
  const char* unit;
  double min, max;
  const char* source;
  const char* description;
  bool integer;
  bool is_string;
};
const std::vector<ParamInfo>& param_table();
// Value of a parameter as text (for the docs/dump); throws on an unknown name.
std::string param_value(const PlantConfig& cfg, const std::string& name);
// Set one parameter from text; throws PlantError("<where>: key 'name' = 'value': reason").
// true when t is a plain decimal number: [+-] digits [. digits] [e [+-] digits] (no hexadecimal,
// inf or nan, which strtod alone would read): the plant's files accept only these
bool is_decimal(const std::string& t);

void param_set(PlantConfig& cfg, const std::string& name, const std::string& value,
               const std::string& where);
// Every value within its table range, static friction >= Coulomb; throws naming the field.
void validate_config(const PlantConfig& cfg, const std::string& where);
// Load a key = value file ('#' comments, blank lines) on top of `base`; all or nothing.
PlantConfig load_config_file(const std::string& path, const PlantConfig& base);
// Markdown table of every parameter with its default, unit, range and source.
std::string param_table_markdown();
// The same as a key = value parameter file (sim/models/plant.cfg is this text).
std::string param_file_text();

struct Vec2 {
  double x, y;
};

// A workpiece: one or more planar shapes (polygon with fillets, circle, ellipse, or shapes read
// from an MJCF file), of one material, at a pose in frame 0.
class Workpiece {
 public:
  struct Pose {
    double x, y, yaw_deg;
  };
  // Contact query result for one contact point.
  struct Contact {
    Vec2 point;       // nearest surface point [m], frame 0
    Vec2 normal;      // outward unit normal at the point
    double distance;  // signed distance of the query point from the surface (+ outside) [m]
  };

  // Paper piece "A" .. "F" (sim/models/workpieces/<X>.wp), optionally at another pose.
  static Workpiece paper(const std::string& name);
  static Workpiece paper(const std::string& name, Pose pose);
  // Workpiece file (key = value: name, material, shape, points/fillet/radius/a/b/file, pose).
  static Workpiece load(const std::string& path);
  static Workpiece polygon(const std::string& name, Material m, const std::vector<Vec2>& pts,
                           double fillet, Pose pose);
  static Workpiece circle(const std::string& name, Material m, double radius, Pose pose);
  static Workpiece ellipse(const std::string& name, Material m, double a, double b, Pose pose);
  // Box, cylinder, sphere and ellipsoid geoms of an MJCF file, projected on the plane.
  static Workpiece mjcf(const std::string& name, Material m, const std::string& file, Pose pose);

  const std::string& name() const { return name_; }
  Material material() const { return material_; }
  Pose pose() const { return pose_; }
  const std::string& source() const { return source_; }
  Vec2 centre() const;  // frame 0

  // A bounding circle per outline feature (segment, arc, vertex), for contacts() to pass over
  // the features far from the ball without computing their nearest point.  Made once from a
  // workpiece that does not change afterwards (the plant's copy); contacts() ignores bounds
  // made from another workpiece (a different feature count).
  struct FeatureBounds {
    std::vector<double> x, y, r;  // centre [m] (frame 0) and radius [m] per feature, in order
  };
  FeatureBounds feature_bounds() const;
  // Contacts of a ball of radius `radius` centred at p (every surface feature closer than
  // `radius`, with signed distance > -radius).  Appends to out.  With bounds: the same
  // contacts, faster on outlines of many features.
  void contacts(Vec2 p, double radius, std::vector<Contact>& out,
                const FeatureBounds* bounds = nullptr) const;
  // Signed distance of p from the workpiece (+ outside) and the nearest point.
  Contact nearest(Vec2 p) const;
  // The curve at distance `offset` outside the surface (the ball-centre path for offset =
  // ball radius): total length and a point/normal at arc length s (wraps).  Only for
  // single-shape workpieces (throws otherwise).
  double offset_length(double offset) const;
  void offset_point(double s, double offset, Vec2* p, Vec2* n) const;
  // Boundary samples at most `spacing` apart (frame 0), with outward normals.
  void sample_boundary(double spacing, std::vector<Vec2>* pts, std::vector<Vec2>* normals) const;

  struct Shape;  // implementation detail (workpiece.cc)
  Workpiece();
  ~Workpiece();
  Workpiece(const Workpiece&);
  Workpiece& operator=(const Workpiece&);
  Workpiece(Workpiece&&) noexcept;
  Workpiece& operator=(Workpiece&&) noexcept;

 private:
  std::string name_, source_;
  Material material_ = Material::Aluminium;
  Pose pose_{0, 0, 0};
  std::vector<Shape> shapes_;
};

// Arm geometry read from the MJCF (link lengths, joint limits, base radius).
struct ArmGeometry {
  double l1, l2;          // [m]
  double q_min[2], q_max[2];  // [rad]
  double base_radius;     // [m]
};
ArmGeometry load_arm_geometry(const std::string& model_file);
Vec2 fk(const ArmGeometry& g, const double q[2]);
// Inverse kinematics; elbow = +1 (q2 > 0) or -1.  Returns false if out of reach or limits.
bool ik(const ArmGeometry& g, Vec2 p, int elbow, double q[2]);
// Refuse (PlantError) a workpiece that overlaps the base or whose ball-centre path leaves the
// reachable workspace (joint limits, |q2| >= q2_margin).
void check_workpiece(const Workpiece& wp, const ArmGeometry& g, const PlantConfig& cfg);

// A viewable MJCF scene (arm + workpiece outline as thin walls at the probe's height) for
// mujoco-simulate.  Visual only: the contact uses the exact outline.  The text uses
// <compiler angle="radian"> from the arm model.
std::string scene_mjcf(const PlantConfig& cfg, const Workpiece& wp);

// A start pose beside the workpiece: the probe ball `standoff` [m] off the surface point that
// lies furthest in direction side_deg (frame 0) from the workpiece centre.
struct StartPose {
  double q[2];
  Vec2 tip;        // ball centre
  Vec2 surface;    // the surface point it faces
  Vec2 normal;     // outward normal there
};
StartPose start_pose(const Workpiece& wp, const ArmGeometry& g, double side_deg, double standoff,
                     int elbow, double ball_radius);

// One drive's command as received at SYNC (bus frame payload).
struct DriveCommand {
  int16_t duty;  // Q0.15, [-1, 1)
  bool enable;
};

// What the nodes report at SYNC.
struct SensorSample {
  uint32_t tick;            // SYNC index (1 kHz)
  uint32_t enc[2];          // motor encoder counts, wrapping
  int16_t force[2];         // Fx, Fy in the sensor frame, force ON the probe, LSB = range/32768
  uint32_t dsp_index;       // index of the DSP output sample held in `force`
};

struct GroundTruth {
  double t;                  // [s]
  double q[2], qd[2];        // link angles [rad], velocities [rad/s]
  double qdd[2];             // link accelerations [rad/s²]
  double motor_angle[2];     // [rad] motor side
  double motor_velocity[2];  // [rad/s]
  double current[2];         // [A]
  double motor_torque[2];    // [N·m] kt * i
  double transmission_torque[2];  // [N·m] joint side, through the Harmonic Drive
  double friction_torque[2]; // [N·m] joint-side equivalent acting on the motor
  Vec2 tip, tip_vel;         // ball centre [m], [m/s]
  bool in_contact;
  int n_contacts;
  // contact quantities are those of the last substep (0.1 ms before the SYNC by default)
  Vec2 contact_force;        // total contact force ON the probe, frame 0 [N]
  Vec2 contact_point;        // surface point of the deepest contact
  Vec2 contact_normal;       // outward normal there
  double penetration;        // [m] deepest ball penetration (>= 0)
  Vec2 sensor_force_true;    // [N] noiseless force the sensor sees, sensor frame (incl. tool inertia)
};

class Plant {
 public:
  // wp may be null (free motion).  Loads cfg.model_file, checks the workpiece against the arm.
  Plant(const PlantConfig& cfg, const Workpiece* wp);
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  // Start state: at rest at q_start [rad], transmissions unloaded, currents zero.  The seed
  // fixes the sensor noise and the DSP clock phase.  Throws if q_start is outside the limits or
  // puts the probe inside the workpiece.
  void reset(uint64_t seed, const double q_start[2]);
  // Advance exactly 1 ms; cmd[j] takes effect cmd_delay_us after the current SYNC.
  const SensorSample& step_1ms(const DriveCommand cmd[2]);
  const SensorSample& sample() const { return sample_; }
  const GroundTruth& truth() const { return truth_; }
  const PlantConfig& config() const { return cfg_; }
  const ArmGeometry& geometry() const { return geom_; }
  const Workpiece* workpiece() const { return wp_.get(); }
  // fault.drive_*: drive j (0, 1) is in its Fault state at the current SYNC (bridge off; the node
  // reports Fault = 1, Enabled = 0)
  bool drive_fault(int j) const;
  // Joint-space inertia matrix of the links at q (MuJoCo, without rotor inertia) [kg·m²].
  void link_inertia(const double q[2], double M[4]) const;

  struct Impl;

 private:
  void init_state(uint64_t seed, const double q_start[2]);
  PlantConfig cfg_;
  ArmGeometry geom_;
  std::unique_ptr<Workpiece> wp_;
  std::unique_ptr<Impl> impl_;
  SensorSample sample_{};
  GroundTruth truth_{};
};

// The F/T sensor's DSP stage on its own (used by Plant; public for tests): ADC with bias, noise,
// 16-bit quantization at dsp_rate_hz, 2nd-order Butterworth low-pass, decimation, 16-bit output.
class FtDsp {
 public:
  FtDsp(const PlantConfig& cfg, uint64_t seed);
  // Feed one ADC sample of the true force (sensor frame) [N].
  void adc_sample(const double f[2]);
  int16_t out(int axis) const { return out_[axis]; }
  uint32_t index() const { return index_; }
  int16_t last_raw(int axis) const { return raw_[axis]; }
  double lsb() const { return lsb_; }
  // Biquad coefficients (b0 b1 b2 a1 a2, a with MATLAB sign).
  const double* coeffs() const { return c_; }

 private:
  double next_gauss();
  double lsb_, noise_, bias_[2];
  double c_[5];
  double z_[2][2]{};
  int dec_, dec_count_ = 0;
  int16_t out_[2]{}, raw_[2]{};
  uint32_t index_ = 0;
  uint64_t rng_;
  bool have_spare_ = false;
  double spare_ = 0;
};

}  // namespace scara
