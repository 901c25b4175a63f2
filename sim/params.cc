// Plant parameter table: defaults, ranges, sources, the key = value loader and the docs table.
// One table (kParams) defines every parameter once; see docs/plant.md for the reasoning.
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "kvfile.h"
#include "plant.h"

#ifndef PLANT_MODEL_DIR
#define PLANT_MODEL_DIR "sim/models"
#endif

namespace scara {

std::string mj_error_text(const char* err) {
  std::string s;
  for (const char* c = err; *c; ++c) s += (*c == '\n' || *c == '\r') ? ' ' : *c;
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

const char* material_name(Material m) {
  switch (m) {
    case Material::Aluminium: return "aluminium";
    case Material::Iron: return "iron";
    case Material::Wood: return "wood";
  }
  return "?";
}

namespace {

struct Entry {
  ParamInfo info;
  double def_num;
  const char* def_str;
  std::function<double*(PlantConfig&)> num;        // numeric parameters
  std::function<int64_t*(PlantConfig&)> i64;       // 64-bit integers (encoder offsets)
  std::function<int*(PlantConfig&)> i32;           // ints
  std::function<std::string*(PlantConfig&)> str;   // strings
};

#define NUM(name, unit, lo, hi, def, src, desc, expr) \
  Entry{{name, unit, lo, hi, src, desc, false, false}, def, nullptr, \
        [](PlantConfig& c) { return &(expr); }, nullptr, nullptr, nullptr}
#define INT(name, unit, lo, hi, def, src, desc, expr) \
  Entry{{name, unit, lo, hi, src, desc, true, false}, def, nullptr, nullptr, nullptr, \
        [](PlantConfig& c) { return &(expr); }, nullptr}
#define I64(name, unit, lo, hi, def, src, desc, expr) \
  Entry{{name, unit, lo, hi, src, desc, true, false}, def, nullptr, nullptr, \
        [](PlantConfig& c) { return &(expr); }, nullptr, nullptr}
#define STR(name, def, src, desc, expr) \
  Entry{{name, "", 0, 0, src, desc, false, true}, 0, def, nullptr, nullptr, nullptr, \
        [](PlantConfig& c) { return &(expr); }}

#define DRIVE(J, P, gear, kt_, res, jr, ifs, ilim, hdk, hdc, fc, fs, fv) \
  NUM(P "gear_ratio", "-", 10, 500, gear, "paper §II (Harmonic Drive 1/100)", "gear ratio", c.drive[J].gear_ratio), \
  NUM(P "kt", "N·m/A", 1e-3, 2, kt_, "[R] 200 W (j1) / 150 W (j2) brushed DC servo class, e.g. maxon RE 50 / RE 40", "motor torque constant = back-EMF constant", c.drive[J].kt), \
  NUM(P "resistance", "ohm", 0.01, 100, res, "[R] same motor class, 48 V winding", "winding resistance (voltage headroom)", c.drive[J].resistance), \
  NUM(P "rotor_inertia", "kg·m²", 1e-7, 1e-2, jr, "[R] rotor + Harmonic Drive wave generator (CSF-25 / CSF-20 class catalogue order)", "motor-side inertia; reflected = this × gear²", c.drive[J].rotor_inertia), \
  NUM(P "i_fullscale", "A", 0.1, 100, ifs, "[E] amplifier scaling: duty 1.0 = this current", "current reference at duty 1.0", c.drive[J].i_fullscale), \
  NUM(P "i_limit", "A", 0.1, 100, ilim, "[E] amplifier peak-current setting", "amplifier current limit", c.drive[J].i_limit), \
  NUM(P "current_tau", "s", 1e-5, 0.01, 3e-4, "[E] current loop ≈ 500 Hz bandwidth, typical for PWM servo amplifiers", "current-loop first-order lag", c.drive[J].current_tau), \
  INT(P "duty_bits", "bit", 6, 16, 11, "[E] 20 kHz PWM from a 40 MHz timer: 2000 counts ≈ 11 bits", "duty resolution incl. sign", c.drive[J].duty_bits), \
  NUM(P "bus_voltage", "V", 5, 400, 48, "[E] 48 V DC bus", "amplifier DC bus voltage", c.drive[J].bus_voltage), \
  NUM(P "hd_stiffness", "N·m/rad", 100, 1e7, hdk, "[R] Harmonic Drive CSF catalogue K1 (low-torque) stiffness, sizes 25 / 20", "torsional stiffness, joint side", c.drive[J].hd_stiffness), \
  NUM(P "hd_damping", "N·m·s/rad", 0, 1e4, hdc, "[E] ≈ 5 % damping of the joint's torsional mode", "torsional damping, joint side", c.drive[J].hd_damping), \
  NUM(P "backlash", "rad", 0, 0.02, 2.9e-4, "[R] Harmonic Drive lost motion ≈ 1 arcmin", "total dead-band width, joint side", c.drive[J].backlash), \
  NUM(P "coulomb", "N·m", 0, 100, fc, "[E] HD catalogue no-load running torque × ratio; SCARA identification literature order", "Coulomb friction (joint-side equivalent)", c.drive[J].coulomb), \
  NUM(P "static_friction", "N·m", 0, 100, fs, "[E] 1.5 × Coulomb (HD starting torque)", "breakaway friction (joint-side equivalent), >= coulomb", c.drive[J].static_friction), \
  NUM(P "stribeck_velocity", "rad/s", 1e-4, 10, 0.02, "[E] typical Stribeck decay velocity", "Stribeck velocity (joint side)", c.drive[J].stribeck_velocity), \
  NUM(P "viscous", "N·m·s/rad", 0, 1000, fv, "[E] SCARA identification literature order", "viscous friction (joint-side equivalent)", c.drive[J].viscous), \
  NUM(P "stick_velocity", "rad/s", 1e-6, 0.1, 1e-3, "[E] Karnopp band; must exceed the velocity change per substep", "stick band of the Karnopp friction model (joint side)", c.drive[J].stick_velocity), \
  I64(P "enc_offset", "count", -4294967296.0, 4294967296.0, 0, "homing: count 0 at joint angle 0", "encoder count at motor angle 0", c.drive[J].enc_offset)

const std::vector<Entry>& entries() {
  static const std::vector<Entry> t = {
      INT("sim.substeps", "-", 2, 100, 10, "[E] 0.1 ms substep: stiff contact and transmission stable (docs/plant.md)", "physics substeps per 1 ms", c.substeps),
      NUM("sim.cmd_delay_us", "µs", 0, 999, 250, "[E] controller computation + CAN frame after SYNC", "delay from SYNC to the command taking effect (rounded up to a substep)", c.cmd_delay_us),
      STR("model.scara", PLANT_MODEL_DIR "/scara.xml", "sim/models/scara.xml", "SCARA MJCF (links, inertias, limits)", c.model_file),
      DRIVE(0, "j1.", 100, 0.09, 0.6, 9.5e-5, 12, 10, 3.1e4, 20, 3.0, 4.5, 6.0),
      DRIVE(1, "j2.", 100, 0.06, 1.2, 3.3e-5, 8, 6, 1.3e4, 8, 1.5, 2.25, 3.0),
      INT("enc.counts_per_rev", "count/rev", 4, 1 << 24, 8000, "paper §II: 2000 pulses/rev, ×4 quadrature", "encoder counts per motor revolution", c.enc_counts_per_rev),
      NUM("ft.range", "N", 1, 10000, 65, "[R] ATI Gamma SI-65-5: Fx, Fy ±65 N", "int16 full scale (±)", c.ft_range),
      NUM("ft.noise_std", "N", 0, 10, 0.03, "[E] ATI Gamma resolution 1/80 N order, per 7.8 kHz sample", "Gaussian noise per ADC sample, each axis", c.ft_noise_std),
      NUM("ft.bias_x", "N", -65, 65, 0.8, "[E] strain-gauge offset (tare before contact)", "sensor offset x, sensor frame", c.ft_bias[0]),
      NUM("ft.bias_y", "N", -65, 65, -0.5, "[E] strain-gauge offset", "sensor offset y, sensor frame", c.ft_bias[1]),
      NUM("ft.yaw_deg", "deg", -180, 180, 0, "paper §II: belt keeps the sensor parallel to frame 0", "sensor frame yaw from frame 0", c.ft_yaw_deg),
      NUM("ft.tool_mass", "kg", 0, 5, 0.1, "[E] probe shaft + ball bearing beyond the sensor", "mass whose inertia force the sensor also measures", c.ft_tool_mass),
      NUM("dsp.rate_hz", "Hz", 1000, 100000, 7800, "paper §II: DSP board at 7.8 kHz", "DSP sampling rate", c.dsp_rate_hz),
      NUM("dsp.cutoff_hz", "Hz", 1, 3000, 200, "[E] anti-alias for the 1 kHz read-out, well above the force-loop bandwidth", "2nd-order Butterworth cut-off", c.dsp_cutoff_hz),
      INT("dsp.decimation", "-", 1, 64, 1, "[E] output register updated every filtered sample", "DSP output update every N samples", c.dsp_decimation),
      NUM("contact.ball_radius", "m", 1e-4, 0.05, 0.004, "paper §II: 8 mm ball bearing", "probe ball radius", c.ball_radius),
      NUM("contact.k_aluminium", "N/m", 100, 1e8, 1.5e5, "[E] series stiffness probe + sensor + Hertz contact (docs/plant.md)", "contact stiffness, aluminium", c.k_contact[0]),
      NUM("contact.k_iron", "N/m", 100, 1e8, 2.5e5, "[E] as aluminium, stiffer surface", "contact stiffness, iron", c.k_contact[1]),
      NUM("contact.k_wood", "N/m", 100, 1e8, 4e4, "[E] wood surface indentation dominates", "contact stiffness, wood", c.k_contact[2]),
      NUM("contact.damping", "N·s/m", 0, 1e5, 150, "[E] ≈ 0.05–0.1 damping ratio of the contact mode", "contact normal damping", c.contact_damping),
      NUM("contact.friction", "-", 0, 1, 0.005, "[E] ball bearing: rolling resistance only (paper §II)", "tangential friction coefficient", c.contact_friction),
      NUM("workspace.q2_margin_deg", "deg", 0, 90, 5, "[E] stay away from the stretched-arm singularity", "|q2| below this counts as unreachable", c.q2_margin_deg),
      NUM("fault.bias_at_s", "s", -1, 1e5, -1, "fault injection (docs/plant.md)", "sensor bias step and drift from this plant time (< 0: off)", c.fault_bias_at_s),
      NUM("fault.bias_step_x", "N", -65, 65, 0, "fault injection", "bias step, sensor x", c.fault_bias_step[0]),
      NUM("fault.bias_step_y", "N", -65, 65, 0, "fault injection", "bias step, sensor y", c.fault_bias_step[1]),
      NUM("fault.bias_drift_x", "N/s", -100, 100, 0, "fault injection", "bias drift from fault.bias_at_s, sensor x", c.fault_bias_drift[0]),
      NUM("fault.bias_drift_y", "N/s", -100, 100, 0, "fault injection", "bias drift from fault.bias_at_s, sensor y", c.fault_bias_drift[1]),
      NUM("fault.sat_at_s", "s", -1, 1e5, -1, "fault injection", "sensor output stuck at +full scale (x) from this plant time (< 0: off)", c.fault_sat_at_s),
      NUM("fault.sat_for_s", "s", 0, 1e5, 0, "fault injection", "duration of the saturation (0: to the end)", c.fault_sat_for_s),
      NUM("fault.enc_at_s", "s", -1, 1e5, -1, "fault injection", "encoder glitch from this plant time (< 0: off)", c.fault_enc_at_s),
      INT("fault.enc_joint", "-", 1, 2, 1, "fault injection", "joint of the encoder glitch", c.fault_enc_joint),
      INT("fault.enc_counts", "count", -1000000, 1000000, 0, "fault injection", "counts added to the reported encoder during the glitch", c.fault_enc_counts),
      INT("fault.enc_ticks", "tick", 1, 1000000, 1, "fault injection", "samples the glitch lasts (1: one wrong sample)", c.fault_enc_ticks),
      NUM("fault.obstacle_r", "m", 0, 0.05, 0, "fault injection", "hidden obstacle: disc of this radius centred on the workpiece surface (0: none; the workpiece's material)", c.fault_obstacle_r),
      NUM("fault.obstacle_deg", "deg", -360, 360, 0, "fault injection", "the obstacle's surface point: the nearest to the ray from the workpiece centre in this direction (frame 0)", c.fault_obstacle_deg),
      NUM("fault.drive_at_s", "s", -1, 1e5, -1, "fault injection", "drive fault from this plant time (< 0: off): the drive reports Fault and applies no torque", c.fault_drive_at_s),
      INT("fault.drive_joint", "-", 1, 2, 1, "fault injection", "joint of the drive fault", c.fault_drive_joint),
      NUM("fault.move_at_s", "s", -1, 1e5, -1, "fault injection", "workpiece moved from this plant time (< 0: off), e.g. between two repetitions", c.fault_move_at_s),
      NUM("fault.move_x", "m", -0.02, 0.02, 0, "fault injection", "workpiece displacement, frame 0 x (the obstacle moves with it)", c.fault_move[0]),
      NUM("fault.move_y", "m", -0.02, 0.02, 0, "fault injection", "workpiece displacement, frame 0 y", c.fault_move[1]),
  };
  return t;
}

const Entry* find_entry(const std::string& name) {
  for (const Entry& e : entries())
    if (name == e.info.name) return &e;
  return nullptr;
}

std::string fmt_num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}


}  // namespace

const std::vector<ParamInfo>& param_table() {
  static const std::vector<ParamInfo> t = [] {
    std::vector<ParamInfo> v;
    for (const Entry& e : entries()) v.push_back(e.info);
    return v;
  }();
  return t;
}

PlantConfig PlantConfig::defaults() {
  PlantConfig c{};
  for (const Entry& e : entries()) {
    if (e.str) *e.str(c) = e.def_str;
    else if (e.i32) *e.i32(c) = static_cast<int>(e.def_num);
    else if (e.i64) *e.i64(c) = static_cast<int64_t>(e.def_num);
    else *e.num(c) = e.def_num;
  }
  return c;
}

std::string param_value(const PlantConfig& cfg, const std::string& name) {
  const Entry* e = find_entry(name);
  if (!e) throw PlantError("unknown parameter '" + name + "'");
  PlantConfig& c = const_cast<PlantConfig&>(cfg);
  if (e->str) return *e->str(c);
  if (e->i32) return std::to_string(*e->i32(c));
  if (e->i64) return std::to_string(*e->i64(c));
  return fmt_num(*e->num(c));
}

// [+-] digits [. digits] [e [+-] digits]: strtod alone also reads hexadecimal ("0x14" = 20)
bool is_decimal(const std::string& t) {
  size_t i = 0, digits = 0;
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i, ++digits;
  if (i < t.size() && t[i] == '.') {
    ++i;
    while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    if (i >= t.size() || !std::isdigit(static_cast<unsigned char>(t[i]))) return false;
    while (i < t.size() && std::isdigit(static_cast<unsigned char>(t[i]))) ++i;
  }
  return i == t.size();
}

void param_set(PlantConfig& cfg, const std::string& name, const std::string& value,
               const std::string& where) {
  const std::string head = where + ": key '" + name + "' = '" + value + "': ";
  const Entry* e = find_entry(name);
  if (!e) throw PlantError(head + "unknown parameter (see docs/plant.md for the list)");
  if (e->str) {
    if (value.empty()) throw PlantError(head + "expected a non-empty path");
    *e->str(cfg) = value;
    return;
  }
  if (!is_decimal(value))
    throw PlantError(head + "not a number (decimal only: digits, an optional point and exponent; "
                            "no hexadecimal, inf or nan)");
  errno = 0;
  char* end = nullptr;
  double v = std::strtod(value.c_str(), &end);
  if (value.empty() || end == value.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw PlantError(head + "not a number");
  if (e->info.integer && v != std::floor(v)) throw PlantError(head + "expected an integer");
  if (v < e->info.min || v > e->info.max)
    throw PlantError(head + "out of range, allowed [" + fmt_num(e->info.min) + ", " +
                     fmt_num(e->info.max) + "] " + e->info.unit);
  if (e->i32) *e->i32(cfg) = static_cast<int>(v);
  else if (e->i64) *e->i64(cfg) = static_cast<int64_t>(v);
  else *e->num(cfg) = v;
}

PlantConfig load_config_file(const std::string& path, const PlantConfig& base) {
  PlantConfig c = base;  // work on a copy: all or nothing
  // a key given twice is refused, naming both lines
  for (const KvLine& kv : read_kv_file(path, "parameter file", true)) {
    const std::string& key = kv.key;
    const std::string& where = kv.where;
    std::string val = kv.value;
    const Entry* e = find_entry(key);
    // a relative path in a parameter file is relative to that file
    if (e && e->str && !val.empty() && val[0] != '/') {
      size_t slash = path.rfind('/');
      if (slash != std::string::npos) val = path.substr(0, slash + 1) + val;
    }
    param_set(c, key, val, where);
  }
  validate_config(c, path);
  return c;
}

void validate_config(const PlantConfig& cfg, const std::string& where) {
  PlantConfig c = cfg;
  for (const Entry& e : entries()) {
    if (e.str) {
      if (e.str(c)->empty()) throw PlantError(where + ": key '" + e.info.name + "' is empty");
      continue;
    }
    double v = e.i32 ? *e.i32(c) : e.i64 ? static_cast<double>(*e.i64(c)) : *e.num(c);
    if (!std::isfinite(v) || v < e.info.min || v > e.info.max)
      throw PlantError(where + ": key '" + e.info.name + "' = '" + fmt_num(v) +
                       "': out of range, allowed [" + fmt_num(e.info.min) + ", " +
                       fmt_num(e.info.max) + "] " + e.info.unit);
  }
  for (int j = 0; j < 2; ++j)
    if (c.drive[j].static_friction < c.drive[j].coulomb)
      throw PlantError(where + ": key 'j" + std::to_string(j + 1) + ".static_friction' = '" +
                       fmt_num(c.drive[j].static_friction) + "': must be >= j" +
                       std::to_string(j + 1) + ".coulomb (" + fmt_num(c.drive[j].coulomb) + ")");
}

std::string param_file_text() {
  PlantConfig d = PlantConfig::defaults();
  std::ostringstream os;
  os << "# scara-fc plant parameters, every one at its default (generated by\n"
        "# `plant_info --params-cfg`; docs/plant.md explains each).  Copy, edit, and pass the copy\n"
        "# to the plant; relative paths are relative to this file.\n";
  for (const Entry& e : entries()) {
    std::string v = param_value(d, e.info.name);
    if (e.str) {
      size_t slash = v.rfind('/');
      if (slash != std::string::npos) v = v.substr(slash + 1);
    }
    os << e.info.name << " = " << v;
    if (*e.info.unit && std::string(e.info.unit) != "-") os << "  # " << e.info.unit;
    os << "\n";
  }
  return os.str();
}

std::string param_table_markdown() {
  PlantConfig d = PlantConfig::defaults();
  std::ostringstream os;
  os << "| parameter | default | unit | range | meaning | source |\n|---|---|---|---|---|---|\n";
  for (const Entry& e : entries()) {
    os << "| `" << e.info.name << "` | " << param_value(d, e.info.name) << " | " << e.info.unit
       << " | ";
    if (e.info.is_string) os << "path";
    else os << fmt_num(e.info.min) << " … " << fmt_num(e.info.max);
    os << " | " << e.info.description << " | " << e.info.source << " |\n";
  }
  return os.str();
}

}  // namespace scara
