// Arm geometry from the MJCF, forward/inverse kinematics, workspace checks, start poses.
#include <mujoco/mujoco.h>

#include <cmath>
#include <sstream>

#include "plant.h"

namespace scara {

namespace {
constexpr double kPi = 3.14159265358979323846;
std::string num(double v, int prec = 4) {
  std::ostringstream os;
  os.precision(prec);
  os << std::fixed << v;
  return os.str();
}
}  // namespace

ArmGeometry load_arm_geometry(const std::string& file) {
  char err[1000] = "";
  mjModel* m = mj_loadXML(file.c_str(), nullptr, err, sizeof err);
  if (!m) throw PlantError(file + ": cannot load SCARA model: " + mj_error_text(err));
  std::string fail;
  ArmGeometry g{};
  auto id = [&](int type, const char* name) {
    int i = mj_name2id(m, type, name);
    if (i < 0 && fail.empty()) fail = file + ": missing element '" + name + "'";
    return i;
  };
  int b2 = id(mjOBJ_BODY, "link2"), bp = id(mjOBJ_BODY, "probe"), st = id(mjOBJ_SITE, "tip");
  int j1 = id(mjOBJ_JOINT, "j1"), j2 = id(mjOBJ_JOINT, "j2"), base = id(mjOBJ_GEOM, "base");
  if (fail.empty()) {
    g.l1 = m->body_pos[3 * b2];
    double tx = m->body_pos[3 * bp] + m->site_pos[3 * st];
    double ty = m->body_pos[3 * bp + 1] + m->site_pos[3 * st + 1];
    g.l2 = tx;
    if (std::fabs(m->body_pos[3 * b2 + 1]) > 1e-12 || std::fabs(ty) > 1e-12 || g.l1 <= 0 || g.l2 <= 0)
      fail = file + ": link2 and the tip site must lie on the previous link's +x axis";
    int js[2] = {j1, j2};
    for (int k = 0; k < 2 && fail.empty(); ++k) {
      int j = js[k];
      if (m->jnt_type[j] != mjJNT_HINGE || std::fabs(m->jnt_axis[3 * j + 2] - 1) > 1e-12)
        fail = file + ": joint j" + std::to_string(k + 1) + " must be a hinge about +z";
      else if (!m->jnt_limited[j])
        fail = file + ": joint j" + std::to_string(k + 1) +
               " must have limited=\"true\" and a range (MuJoCo 2.2: autolimits is off)";
      g.q_min[k] = m->jnt_range[2 * j];
      g.q_max[k] = m->jnt_range[2 * j + 1];
    }
    if (fail.empty() && m->geom_type[base] != mjGEOM_CYLINDER)
      fail = file + ": geom 'base' must be a cylinder (its radius is the keep-out zone)";
    if (fail.empty()) g.base_radius = m->geom_size[3 * base];
  }
  mj_deleteModel(m);
  if (!fail.empty()) throw PlantError(fail);
  return g;
}

Vec2 fk(const ArmGeometry& g, const double q[2]) {
  return {g.l1 * std::cos(q[0]) + g.l2 * std::cos(q[0] + q[1]),
          g.l1 * std::sin(q[0]) + g.l2 * std::sin(q[0] + q[1])};
}

bool ik(const ArmGeometry& g, Vec2 p, int elbow, double q[2]) {
  double r2 = p.x * p.x + p.y * p.y;
  double c2 = (r2 - g.l1 * g.l1 - g.l2 * g.l2) / (2 * g.l1 * g.l2);
  if (c2 > 1 || c2 < -1) return false;
  double s2 = (elbow >= 0 ? 1 : -1) * std::sqrt(1 - c2 * c2);
  q[1] = std::atan2(s2, c2);
  q[0] = std::atan2(p.y, p.x) - std::atan2(g.l2 * s2, g.l1 + g.l2 * c2);
  // bring q1 into the range when a 2π shift does
  while (q[0] > g.q_max[0] && q[0] - 2 * kPi >= g.q_min[0]) q[0] -= 2 * kPi;
  while (q[0] < g.q_min[0] && q[0] + 2 * kPi <= g.q_max[0]) q[0] += 2 * kPi;
  return q[0] >= g.q_min[0] && q[0] <= g.q_max[0] && q[1] >= g.q_min[1] && q[1] <= g.q_max[1];
}

void check_workpiece(const Workpiece& wp, const ArmGeometry& g, const PlantConfig& cfg) {
  std::vector<Vec2> pts, nrm;
  wp.sample_boundary(1e-3, &pts, &nrm);
  const std::string who = "workpiece '" + wp.name() + "' (" + wp.source() + ")";
  Workpiece::Contact o = wp.nearest({0, 0});
  if (o.distance < g.base_radius)
    throw PlantError(who + ": overlaps the robot base (surface " + num(o.distance * 1000, 1) +
                     " mm from the axis, base radius " + num(g.base_radius * 1000, 1) + " mm)");
  double margin = cfg.q2_margin_deg * kPi / 180.0;
  for (size_t i = 0; i < pts.size(); ++i) {
    Vec2 c{pts[i].x + nrm[i].x * cfg.ball_radius, pts[i].y + nrm[i].y * cfg.ball_radius};
    double q[2];
    bool ok = false;
    for (int e = -1; e <= 1 && !ok; e += 2)
      ok = ik(g, c, e, q) && std::fabs(q[1]) >= margin;
    if (!ok)
      throw PlantError(who + ": contour point (" + num(pts[i].x * 1000, 1) + ", " +
                       num(pts[i].y * 1000, 1) + ") mm is out of the arm's reach (ball centre at " +
                       num(std::hypot(c.x, c.y) * 1000, 1) +
                       " mm from the axis; reachable with the joint limits and |q2| >= " +
                       num(cfg.q2_margin_deg, 1) + " deg: radius " +
                       num(std::sqrt(g.l1 * g.l1 + g.l2 * g.l2 + 2 * g.l1 * g.l2 * std::cos(g.q_max[1])) * 1000, 1) +
                       " to " + num(std::sqrt(g.l1 * g.l1 + g.l2 * g.l2 + 2 * g.l1 * g.l2 * std::cos(margin)) * 1000, 1) +
                       " mm)");
  }
}

StartPose start_pose(const Workpiece& wp, const ArmGeometry& g, double side_deg, double standoff,
                     int elbow, double ball_radius) {
  std::vector<Vec2> pts, nrm;
  wp.sample_boundary(2e-4, &pts, &nrm);
  Vec2 dir{std::cos(side_deg * kPi / 180.0), std::sin(side_deg * kPi / 180.0)};
  Vec2 c = wp.centre();
  size_t best = 0;
  double bd = -1e300;
  for (size_t i = 0; i < pts.size(); ++i) {
    double d = (pts[i].x - c.x) * dir.x + (pts[i].y - c.y) * dir.y;
    if (d > bd) {
      bd = d;
      best = i;
    }
  }
  StartPose s{};
  s.surface = pts[best];
  s.normal = nrm[best];
  double off = ball_radius + standoff;
  s.tip = {s.surface.x + s.normal.x * off, s.surface.y + s.normal.y * off};
  if (!ik(g, s.tip, elbow, s.q))
    throw PlantError("workpiece '" + wp.name() + "': start pose at (" + num(s.tip.x * 1000, 1) +
                     ", " + num(s.tip.y * 1000, 1) + ") mm on side " + num(side_deg, 1) +
                     " deg is out of reach with elbow " + (elbow >= 0 ? "+1" : "-1"));
  return s;
}

}  // namespace scara
