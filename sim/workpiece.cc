// Workpiece geometry: outlines made of exact segments and circular arcs (fillets, circles,
// sharp vertices as zero-radius arcs), ellipses, and MJCF geoms projected on the plane.
// Contact queries are exact (no tessellation), so the contact force has no facet ripple.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "kvfile.h"
#include "plant.h"

#ifndef PLANT_MODEL_DIR
#define PLANT_MODEL_DIR "sim/models"
#endif

namespace scara {

namespace {
constexpr double kPi = 3.14159265358979323846;

Vec2 add(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
Vec2 sub(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
Vec2 mul(Vec2 a, double s) { return {a.x * s, a.y * s}; }
double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
double norm(Vec2 a) { return std::hypot(a.x, a.y); }
Vec2 unit(Vec2 a) {
  double n = norm(a);
  return n > 0 ? mul(a, 1.0 / n) : Vec2{1, 0};
}
Vec2 rot(Vec2 a, double ang) {
  double c = std::cos(ang), s = std::sin(ang);
  return {c * a.x - s * a.y, s * a.x + c * a.y};
}
std::string mm(double m) {
  std::ostringstream os;
  os.precision(6);
  os << m * 1000.0 << " mm";
  return os.str();
}
}  // namespace

// One primitive of an outline, counter-clockwise around the material.
struct Prim {
  bool arc;
  Vec2 a, b;     // segment start/end
  Vec2 n;        // segment outward normal (right of a->b)
  Vec2 c;        // arc centre
  double r;      // arc radius (0 = sharp vertex)
  double a0;     // arc start angle of (point - c)
  double sw;     // arc sweep, > 0 convex (centre inside), < 0 concave
  double len;
};

struct Workpiece::Shape {
  bool ellipse = false;
  std::vector<Prim> prims;
  // ellipse
  Vec2 ec{0, 0};
  double ea = 0, eb = 0, eyaw = 0;
  // ellipse offset-curve table (built lazily per offset value)
};

namespace {

// Nearest point on an ellipse with semi-axes e0 >= e1 > 0, query y in the first quadrant
// (Eberly, "Distance from a point to an ellipse"; bisection, deterministic).
double ellipse_root(double r0, double z0, double z1, double g) {
  double n0 = r0 * z0;
  double s0 = z1 - 1, s1 = g < 0 ? 0 : std::hypot(n0, z1) - 1, s = 0;
  for (int i = 0; i < 200; ++i) {
    s = 0.5 * (s0 + s1);
    if (s == s0 || s == s1) break;
    double ra = n0 / (s + r0), rb = z1 / (s + 1);
    g = ra * ra + rb * rb - 1;
    if (g > 0) s0 = s;
    else if (g < 0) s1 = s;
    else break;
  }
  return s;
}
Vec2 ellipse_nearest_q1(double e0, double e1, double y0, double y1) {
  if (y1 > 0) {
    if (y0 > 0) {
      double z0 = y0 / e0, z1 = y1 / e1, g = z0 * z0 + z1 * z1 - 1;
      if (g != 0) {
        double r0 = (e0 / e1) * (e0 / e1);
        double sb = ellipse_root(r0, z0, z1, g);
        return {r0 * y0 / (sb + r0), y1 / (sb + 1)};
      }
      return {y0, y1};
    }
    return {0, e1};
  }
  double numer0 = e0 * y0, denom0 = e0 * e0 - e1 * e1;
  if (numer0 < denom0) {
    double x = numer0 / denom0;
    return {e0 * x, e1 * std::sqrt(std::max(0.0, 1 - x * x))};
  }
  return {e0, 0};
}

Workpiece::Contact ellipse_nearest(const Workpiece::Shape& s, Vec2 p) {
  Vec2 l = rot(sub(p, s.ec), -s.eyaw);
  bool swap = s.ea < s.eb;
  double e0 = swap ? s.eb : s.ea, e1 = swap ? s.ea : s.eb;
  double y0 = swap ? l.y : l.x, y1 = swap ? l.x : l.y;
  Vec2 x = ellipse_nearest_q1(e0, e1, std::fabs(y0), std::fabs(y1));
  x.x = std::copysign(x.x, y0);
  x.y = std::copysign(x.y, y1);
  if (swap) std::swap(x.x, x.y);
  Vec2 nl = unit({x.x / (s.ea * s.ea), x.y / (s.eb * s.eb)});
  double inside = (l.x / s.ea) * (l.x / s.ea) + (l.y / s.eb) * (l.y / s.eb) - 1;
  double d = norm(sub(l, x));
  Workpiece::Contact c;
  c.point = add(s.ec, rot(x, s.eyaw));
  c.normal = rot(nl, s.eyaw);
  c.distance = inside < 0 ? -d : d;
  return c;
}

// Nearest point of p on primitive; interior = nearest point is in [start, end) of the primitive
// (so a feature shared by two primitives is counted once).
Workpiece::Contact prim_nearest(const Prim& q, Vec2 p, bool* interior) {
  Workpiece::Contact c;
  if (!q.arc) {
    Vec2 d = sub(q.b, q.a);
    double t = dot(sub(p, q.a), d) / dot(d, d);
    *interior = t >= 0 && t < 1;
    t = std::clamp(t, 0.0, 1.0);
    c.point = add(q.a, mul(d, t));
    c.normal = q.n;
    c.distance = dot(sub(p, c.point), q.n);
    if (!*interior) {
      // endpoint: unsigned distance, sign from the segment side (only used by nearest())
      double u = norm(sub(p, c.point));
      c.distance = c.distance < 0 ? -u : u;
    }
    return c;
  }
  Vec2 rel = sub(p, q.c);
  double ang = std::atan2(rel.y, rel.x);
  // angular position along the sweep, in [0, 1) when inside it
  double u;
  if (q.sw > 0) {
    double da = std::fmod(ang - q.a0, 2 * kPi);
    if (da < 0) da += 2 * kPi;
    u = da / q.sw;
  } else {
    double da = std::fmod(q.a0 - ang, 2 * kPi);
    if (da < 0) da += 2 * kPi;
    u = da / -q.sw;
  }
  if (std::fabs(q.sw) >= 2 * kPi - 1e-12) u = std::fmod(u, 1.0);
  *interior = u >= 0 && u < 1;
  Vec2 radial;
  if (*interior) {
    radial = unit(rel);
    if (norm(rel) == 0) radial = {std::cos(q.a0), std::sin(q.a0)};
  } else {
    Vec2 r0{std::cos(q.a0), std::sin(q.a0)}, r1{std::cos(q.a0 + q.sw), std::sin(q.a0 + q.sw)};
    double d0 = norm(sub(p, add(q.c, mul(r0, q.r)))), d1 = norm(sub(p, add(q.c, mul(r1, q.r))));
    radial = d0 <= d1 ? r0 : r1;
  }
  c.point = add(q.c, mul(radial, q.r));
  c.normal = q.sw > 0 ? radial : mul(radial, -1);
  c.distance = dot(sub(p, c.point), c.normal);
  if (!*interior) {
    double uu = norm(sub(p, c.point));
    c.distance = c.distance < 0 ? -uu : uu;
  }
  return c;
}

Prim make_seg(Vec2 a, Vec2 b) {
  Prim q{};
  q.arc = false;
  q.a = a;
  q.b = b;
  Vec2 d = unit(sub(b, a));
  q.n = {d.y, -d.x};
  q.len = norm(sub(b, a));
  return q;
}
Prim make_arc(Vec2 c, double r, double a0, double sw) {
  Prim q{};
  q.arc = true;
  q.c = c;
  q.r = r;
  q.a0 = a0;
  q.sw = sw;
  q.len = r * std::fabs(sw);
  return q;
}

bool segments_cross(Vec2 p1, Vec2 p2, Vec2 p3, Vec2 p4) {
  double d1 = cross(sub(p4, p3), sub(p1, p3)), d2 = cross(sub(p4, p3), sub(p2, p3));
  double d3 = cross(sub(p2, p1), sub(p3, p1)), d4 = cross(sub(p2, p1), sub(p4, p1));
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

// Outline of a polygon (local frame, metres) with fillet radius at every corner.
std::vector<Prim> polygon_outline(std::vector<Vec2> v, double fillet, const std::string& who) {
  size_t n = v.size();
  if (n < 3) throw PlantError(who + ": polygon needs at least 3 points, got " + std::to_string(n));
  if (!(fillet >= 0) || !std::isfinite(fillet))
    throw PlantError(who + ": fillet radius " + mm(fillet) + " must be >= 0");
  double area = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i].x) || !std::isfinite(v[i].y))
      throw PlantError(who + ": point " + std::to_string(i + 1) + " is not finite");
    area += cross(v[i], v[(i + 1) % n]);
  }
  for (size_t i = 0; i < n; ++i)
    if (norm(sub(v[(i + 1) % n], v[i])) < 1e-6)
      throw PlantError(who + ": points " + std::to_string(i + 1) + " and " +
                       std::to_string((i + 1) % n + 1) + " coincide (edge shorter than 1 µm)");
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;
      if (segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]))
        throw PlantError(who + ": polygon edges " + std::to_string(i + 1) + " and " +
                         std::to_string(j + 1) + " cross (outline must be simple)");
    }
  if (std::fabs(area) < 1e-10) throw PlantError(who + ": polygon has zero area");
  if (area < 0) std::reverse(v.begin(), v.end());  // make it counter-clockwise
  // per vertex: turn angle and tangent length
  std::vector<double> turn(n), tl(n);
  for (size_t i = 0; i < n; ++i) {
    Vec2 din = unit(sub(v[i], v[(i + n - 1) % n])), dout = unit(sub(v[(i + 1) % n], v[i]));
    turn[i] = std::atan2(cross(din, dout), dot(din, dout));
    if (std::fabs(turn[i]) > kPi - 1e-3)
      throw PlantError(who + ": corner at point " + std::to_string(i + 1) +
                       " folds back on itself (turn of ~180 deg)");
    tl[i] = fillet * std::tan(std::fabs(turn[i]) / 2);
  }
  for (size_t i = 0; i < n; ++i) {
    size_t k = (i + 1) % n;
    double len = norm(sub(v[k], v[i]));
    if (tl[i] + tl[k] > len + 1e-12)
      throw PlantError(who + ": fillet radius " + mm(fillet) + " does not fit on edge " +
                       std::to_string(i + 1) + " (points " + std::to_string(i + 1) + "-" +
                       std::to_string(k + 1) + ", length " + mm(len) + ", fillets need " +
                       mm(tl[i] + tl[k]) + ")");
  }
  std::vector<Prim> out;
  for (size_t i = 0; i < n; ++i) {
    Vec2 din = unit(sub(v[i], v[(i + n - 1) % n])), dout = unit(sub(v[(i + 1) % n], v[i]));
    Vec2 t1 = sub(v[i], mul(din, tl[i]));
    Vec2 left{-din.y, din.x};
    double sgn = turn[i] > 0 ? 1 : -1;
    Vec2 c = add(t1, mul(left, fillet * sgn));
    Vec2 r0 = fillet > 0 ? unit(sub(t1, c)) : Vec2{din.y * sgn, -din.x * sgn};
    // a sharp vertex is a zero-radius arc: the ball rolls around it
    out.push_back(make_arc(fillet > 0 ? c : v[i], fillet, std::atan2(r0.y, r0.x), turn[i]));
    size_t k = (i + 1) % n;
    Vec2 s0 = add(v[i], mul(dout, tl[i]));
    Vec2 s1 = sub(v[k], mul(dout, tl[k]));
    if (norm(sub(s1, s0)) > 1e-12) out.push_back(make_seg(s0, s1));
  }
  return out;
}

void transform(std::vector<Prim>& ps, Workpiece::Pose pose) {
  double yaw = pose.yaw_deg * kPi / 180.0;
  Vec2 t{pose.x, pose.y};
  for (Prim& q : ps) {
    if (q.arc) {
      q.c = add(rot(q.c, yaw), t);
      q.a0 += yaw;
    } else {
      q.a = add(rot(q.a, yaw), t);
      q.b = add(rot(q.b, yaw), t);
      q.n = rot(q.n, yaw);
    }
  }
}

Material parse_material(const std::string& s, const std::string& where) {
  if (s == "aluminium" || s == "aluminum") return Material::Aluminium;
  if (s == "iron" || s == "steel") return Material::Iron;
  if (s == "wood") return Material::Wood;
  throw PlantError(where + ": key 'material' = '" + s +
                   "': unknown material, expected aluminium, iron or wood");
}


std::vector<double> parse_numbers(const std::string& s, const std::string& where,
                                  const std::string& key) {
  std::string t = s;
  for (char& ch : t)
    if (ch == ',' || ch == ';') ch = ' ';
  std::istringstream is(t);
  std::vector<double> v;
  std::string tok;
  while (is >> tok) {
    char* end = nullptr;
    double x = is_decimal(tok) ? std::strtod(tok.c_str(), &end) : 0.0;
    if (!is_decimal(tok) || end == tok.c_str() || *end != '\0' || !std::isfinite(x))
      throw PlantError(where + ": key '" + key + "' = '" + s + "': '" + tok +
                       "' is not a number (decimal only: no hexadecimal, inf or nan)");
    v.push_back(x);
  }
  return v;
}

double outline_length(const std::vector<Prim>& ps, double off) {
  double L = 0;
  for (const Prim& q : ps) L += q.arc ? std::fabs(q.r + (q.sw > 0 ? off : -off)) * std::fabs(q.sw) : q.len;
  return L;
}

// A point of an outline with its outward unit normal.
struct OutlinePoint {
  Vec2 p, n;
};

// The ellipse of shape s at parameter t, in the ellipse's own frame (centre ec and yaw eyaw not
// applied).  Offset curves, lengths and samples all walk the outline through this one formula.
OutlinePoint ellipse_at(const Workpiece::Shape& s, double t) {
  const double c = std::cos(t), sn = std::sin(t);
  return {{s.ea * c, s.eb * sn}, unit({s.eb * c, s.ea * sn})};
}

// Primitive q at the fraction f (0..1) of its length, in workpiece coordinates.
OutlinePoint prim_at(const Prim& q, double f) {
  if (q.arc) {
    const double ang = q.a0 + f * q.sw;
    const Vec2 radial{std::cos(ang), std::sin(ang)};
    return {add(q.c, mul(radial, q.r)), q.sw > 0 ? radial : mul(radial, -1)};
  }
  return {add(q.a, mul(sub(q.b, q.a), f)), q.n};
}

// p moved by offset along its normal
Vec2 offset_by(const OutlinePoint& o, double offset) { return add(o.p, mul(o.n, offset)); }

}  // namespace

Workpiece::Workpiece() = default;
Workpiece::~Workpiece() = default;
Workpiece::Workpiece(const Workpiece&) = default;
Workpiece& Workpiece::operator=(const Workpiece&) = default;
Workpiece::Workpiece(Workpiece&&) noexcept = default;
Workpiece& Workpiece::operator=(Workpiece&&) noexcept = default;

Workpiece Workpiece::polygon(const std::string& name, Material m, const std::vector<Vec2>& pts,
                             double fillet, Pose pose) {
  Workpiece w;
  w.name_ = name;
  w.source_ = name;
  w.material_ = m;
  w.pose_ = pose;
  Shape s;
  s.prims = polygon_outline(pts, fillet, "workpiece '" + name + "'");
  transform(s.prims, pose);
  w.shapes_.push_back(s);
  return w;
}

Workpiece Workpiece::circle(const std::string& name, Material m, double radius, Pose pose) {
  if (!(radius > 1e-4) || !std::isfinite(radius))
    throw PlantError("workpiece '" + name + "': circle radius " + mm(radius) +
                     " must be > 0.1 mm");
  Workpiece w;
  w.name_ = name;
  w.source_ = name;
  w.material_ = m;
  w.pose_ = pose;
  Shape s;
  s.prims.push_back(make_arc({0, 0}, radius, 0, 2 * kPi));
  transform(s.prims, pose);
  w.shapes_.push_back(s);
  return w;
}

Workpiece Workpiece::ellipse(const std::string& name, Material m, double a, double b, Pose pose) {
  if (!(a > 1e-4) || !(b > 1e-4) || !std::isfinite(a) || !std::isfinite(b))
    throw PlantError("workpiece '" + name + "': ellipse semi-axes " + mm(a) + ", " + mm(b) +
                     " must be > 0.1 mm");
  Workpiece w;
  w.name_ = name;
  w.source_ = name;
  w.material_ = m;
  w.pose_ = pose;
  Shape s;
  s.ellipse = true;
  s.ec = {pose.x, pose.y};
  s.ea = a;
  s.eb = b;
  s.eyaw = pose.yaw_deg * kPi / 180.0;
  w.shapes_.push_back(s);
  return w;
}

Workpiece Workpiece::mjcf(const std::string& name, Material m, const std::string& file, Pose pose) {
  char err[1000] = "";
  mjModel* mdl = mj_loadXML(file.c_str(), nullptr, err, sizeof err);
  if (!mdl) throw PlantError(file + ": cannot load workpiece MJCF: " + mj_error_text(err));
  mjData* d = mj_makeData(mdl);
  mj_kinematics(mdl, d);
  Workpiece w;
  w.name_ = name;
  w.source_ = file;
  w.material_ = m;
  w.pose_ = pose;
  double yaw = pose.yaw_deg * kPi / 180.0;
  std::string fail;
  for (int g = 0; g < mdl->ngeom && fail.empty(); ++g) {
    const char* gn = mj_id2name(mdl, mjOBJ_GEOM, g);
    std::string gname = file + ": geom " + (gn ? std::string("'") + gn + "'" : "#" + std::to_string(g));
    int type = mdl->geom_type[g];
    if (type == mjGEOM_PLANE) continue;
    const mjtNum* R = d->geom_xmat + 9 * g;
    if (std::fabs(R[8]) < 1 - 1e-9) {
      fail = gname + ": tilted (its z axis must be vertical to project to a planar outline)";
      break;
    }
    Vec2 pos = add(rot({d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1]}, yaw), {pose.x, pose.y});
    double gyaw = std::atan2(R[3], R[0]) + yaw;
    const mjtNum* sz = mdl->geom_size + 3 * g;
    Shape s;
    if (type == mjGEOM_BOX) {
      std::vector<Vec2> pts = {{-sz[0], -sz[1]}, {sz[0], -sz[1]}, {sz[0], sz[1]}, {-sz[0], sz[1]}};
      s.prims = polygon_outline(pts, 0, gname);
      transform(s.prims, {pos.x, pos.y, gyaw * 180.0 / kPi});
    } else if (type == mjGEOM_CYLINDER || type == mjGEOM_SPHERE) {
      s.prims.push_back(make_arc({0, 0}, sz[0], 0, 2 * kPi));
      transform(s.prims, {pos.x, pos.y, 0});
    } else if (type == mjGEOM_ELLIPSOID) {
      s.ellipse = true;
      s.ec = pos;
      s.ea = sz[0];
      s.eb = sz[1];
      s.eyaw = gyaw;
    } else {
      static const char* const kTypes[] = {"plane", "hfield", "sphere", "capsule", "ellipsoid", "cylinder", "box", "mesh"};
      fail = gname + ": geom type " + (type >= 0 && type < 8 ? kTypes[type] : std::to_string(type)) +
             " not supported (box, cylinder, sphere, ellipsoid, plane)";
      break;
    }
    w.shapes_.push_back(s);
  }
  mj_deleteData(d);
  mj_deleteModel(mdl);
  if (!fail.empty()) throw PlantError(fail);
  if (w.shapes_.empty()) throw PlantError(file + ": workpiece MJCF has no box, cylinder, sphere or ellipsoid geom");
  return w;
}

Workpiece Workpiece::load(const std::string& path) {
  std::string name, shape, material, points, file;
  double fillet = 0, radius = -1, a = -1, b = -1;
  bool have_pose = false;
  Pose pose{0, 0, 0};
  auto number = [&](const std::string& key, const std::string& val, const std::string& where) {
    std::vector<double> v = parse_numbers(val, where, key);
    if (v.size() != 1) throw PlantError(where + ": key '" + key + "' = '" + val + "': expected one number");
    return v[0];
  };
  for (const KvLine& kv : read_kv_file(path, "workpiece file", false)) {
    const std::string &key = kv.key, &val = kv.value, &where = kv.where;
    if (key == "name") name = val;
    else if (key == "material") { parse_material(val, where); material = val; }
    else if (key == "shape") {
      if (val != "polygon" && val != "circle" && val != "ellipse" && val != "mjcf")
        throw PlantError(where + ": key 'shape' = '" + val + "': expected polygon, circle, ellipse or mjcf");
      shape = val;
    } else if (key == "points_mm") { parse_numbers(val, where, key); points = val; }
    else if (key == "fillet_mm") fillet = number(key, val, where) * 1e-3;
    else if (key == "radius_mm") radius = number(key, val, where) * 1e-3;
    else if (key == "a_mm") a = number(key, val, where) * 1e-3;
    else if (key == "b_mm") b = number(key, val, where) * 1e-3;
    else if (key == "file") file = val;
    else if (key == "pose") {
      std::vector<double> v = parse_numbers(val, where, key);
      if (v.size() != 3) throw PlantError(where + ": key 'pose' = '" + val + "': expected 'x_mm y_mm yaw_deg'");
      pose = {v[0] * 1e-3, v[1] * 1e-3, v[2]};
      have_pose = true;
    } else
      throw PlantError(where + ": unknown key '" + key +
                       "' (expected name, material, shape, points_mm, fillet_mm, radius_mm, a_mm, b_mm, file, pose)");
  }
  auto need = [&](bool ok, const std::string& key) {
    if (!ok) throw PlantError(path + ": missing key '" + key + "'" + (shape.empty() ? "" : " (required for shape = " + shape + ")"));
  };
  need(!shape.empty(), "shape");
  need(!material.empty(), "material");
  need(have_pose, "pose");
  if (name.empty()) name = path;
  Material m = parse_material(material, path);
  Workpiece w;
  std::string who = path;
  try {
    if (shape == "polygon") {
      need(!points.empty(), "points_mm");
      std::vector<double> v = parse_numbers(points, path, "points_mm");
      if (v.size() % 2 != 0) throw PlantError(path + ": key 'points_mm': odd number of coordinates (" + std::to_string(v.size()) + "), expected x y pairs");
      std::vector<Vec2> pts;
      for (size_t i = 0; i + 1 < v.size(); i += 2) pts.push_back({v[i] * 1e-3, v[i + 1] * 1e-3});
      w = polygon(name, m, pts, fillet, pose);
    } else if (shape == "circle") {
      need(radius > 0, "radius_mm");
      w = circle(name, m, radius, pose);
    } else if (shape == "ellipse") {
      need(a > 0, "a_mm");
      need(b > 0, "b_mm");
      w = ellipse(name, m, a, b, pose);
    } else {
      need(!file.empty(), "file");
      std::string f = file;
      if (f[0] != '/') {
        size_t slash = path.rfind('/');
        if (slash != std::string::npos) f = path.substr(0, slash + 1) + f;
      }
      w = mjcf(name, m, f, pose);
    }
  } catch (const PlantError& e) {
    std::string msg = e.what();
    if (msg.rfind(path, 0) != 0) msg = path + ": " + msg;
    throw PlantError(msg);
  }
  w.source_ = path;
  return w;
}

Workpiece Workpiece::paper(const std::string& name) {
  if (name.size() != 1 || name[0] < 'A' || name[0] > 'F')
    throw PlantError("workpiece '" + name + "': not one of the paper's pieces A, B, C, D, E, F");
  return load(std::string(PLANT_MODEL_DIR) + "/workpieces/" + name + ".wp");
}

Workpiece Workpiece::paper(const std::string& name, Pose pose) {
  Workpiece base = paper(name);
  // rebuild at the new pose: move every shape by the pose change
  Workpiece w = base;
  w.pose_ = pose;
  double dyaw = (pose.yaw_deg - base.pose_.yaw_deg) * kPi / 180.0;
  Vec2 c0{base.pose_.x, base.pose_.y}, c1{pose.x, pose.y};
  for (Shape& s : w.shapes_) {
    if (s.ellipse) {
      s.ec = add(rot(sub(s.ec, c0), dyaw), c1);
      s.eyaw += dyaw;
    } else {
      for (Prim& q : s.prims) {
        if (q.arc) {
          q.c = add(rot(sub(q.c, c0), dyaw), c1);
          q.a0 += dyaw;
        } else {
          q.a = add(rot(sub(q.a, c0), dyaw), c1);
          q.b = add(rot(sub(q.b, c0), dyaw), c1);
          q.n = rot(q.n, dyaw);
        }
      }
    }
  }
  return w;
}

Vec2 Workpiece::centre() const { return {pose_.x, pose_.y}; }

Workpiece::FeatureBounds Workpiece::feature_bounds() const {
  FeatureBounds b;
  for (const Shape& s : shapes_) {
    for (const Prim& q : s.prims) {
      // a segment inside the circle on its chord; an arc (a vertex: r = 0) inside its circle
      const Vec2 m = q.arc ? q.c : mul(add(q.a, q.b), 0.5);
      b.x.push_back(m.x);
      b.y.push_back(m.y);
      b.r.push_back(q.arc ? q.r : 0.5 * norm(sub(q.b, q.a)));
    }
  }
  return b;
}

void Workpiece::contacts(Vec2 p, double radius, std::vector<Contact>& out,
                         const FeatureBounds* bounds) const {
  size_t n_prims = 0;
  for (const Shape& s : shapes_) n_prims += s.prims.size();
  const FeatureBounds* b = bounds && bounds->r.size() == n_prims ? bounds : nullptr;
  size_t k = 0;
  for (const Shape& s : shapes_) {
    if (s.ellipse) {
      Contact c = ellipse_nearest(s, p);
      if (c.distance < radius && c.distance > -radius) out.push_back(c);
      continue;
    }
    for (const Prim& q : s.prims) {
      if (b) {
        // |signed distance| of an interior contact is p's distance from a point of the
        // feature, so at least |p - centre| - r: beyond radius + 1 nm it cannot be a contact
        // (the nanometre covers rounding by many orders of magnitude: same contacts, bit for bit)
        const double dx = p.x - b->x[k], dy = p.y - b->y[k], reach = b->r[k] + radius + 1e-9;
        ++k;
        if (dx * dx + dy * dy > reach * reach) continue;
      }
      bool interior;
      Contact c = prim_nearest(q, p, &interior);
      if (interior && c.distance < radius && c.distance > -radius) out.push_back(c);
    }
  }
}

Workpiece::Contact Workpiece::nearest(Vec2 p) const {
  Contact best{{0, 0}, {1, 0}, 1e300};
  for (const Shape& s : shapes_) {
    if (s.ellipse) {
      Contact c = ellipse_nearest(s, p);
      if (std::fabs(c.distance) < std::fabs(best.distance)) best = c;
      continue;
    }
    for (const Prim& q : s.prims) {
      bool interior;
      Contact c = prim_nearest(q, p, &interior);
      // prefer interior features on ties (their sign is exact)
      if (std::fabs(c.distance) < std::fabs(best.distance) - 1e-15 ||
          (interior && std::fabs(c.distance) <= std::fabs(best.distance) + 1e-15))
        best = c;
    }
  }
  return best;
}

double Workpiece::offset_length(double offset) const {
  if (shapes_.size() != 1) throw PlantError("workpiece '" + name_ + "': contour path needs a single-shape workpiece");
  const Shape& s = shapes_[0];
  if (!s.ellipse) return outline_length(s.prims, offset);
  const int N = 4096;
  double L = 0;
  Vec2 prev{};
  for (int i = 0; i <= N; ++i) {
    const Vec2 p = offset_by(ellipse_at(s, 2 * kPi * i / N), offset);
    if (i) L += norm(sub(p, prev));
    prev = p;
  }
  return L;
}

void Workpiece::offset_point(double s_in, double offset, Vec2* p, Vec2* n) const {
  double L = offset_length(offset);
  double s = std::fmod(s_in, L);
  if (s < 0) s += L;
  const Shape& sh = shapes_[0];
  if (sh.ellipse) {
    const int N = 4096;
    double acc = 0;
    Vec2 prev{};
    for (int i = 0; i <= N; ++i) {
      const OutlinePoint e = ellipse_at(sh, 2 * kPi * i / N);
      const Vec2 q = offset_by(e, offset);
      if (i) {
        double dl = norm(sub(q, prev));
        if (acc + dl >= s) {
          double f = dl > 0 ? (s - acc) / dl : 0;
          Vec2 loc = add(prev, mul(sub(q, prev), f));
          *p = add(sh.ec, rot(loc, sh.eyaw));
          *n = rot(e.n, sh.eyaw);
          return;
        }
        acc += dl;
      }
      prev = q;
    }
    *p = add(sh.ec, rot(prev, sh.eyaw));
    *n = rot({1, 0}, sh.eyaw);
    return;
  }
  for (const Prim& q : sh.prims) {
    double len = q.arc ? std::fabs(q.r + (q.sw > 0 ? offset : -offset)) * std::fabs(q.sw) : q.len;
    if (s <= len || &q == &sh.prims.back()) {
      const OutlinePoint o = prim_at(q, len > 0 ? std::min(1.0, s / len) : 0);
      *p = offset_by(o, offset);
      *n = o.n;
      return;
    }
    s -= len;
  }
}

void Workpiece::sample_boundary(double spacing, std::vector<Vec2>* pts, std::vector<Vec2>* normals) const {
  // The count first, in double: an outline of 1e9 mm would overflow the int counts below
  // (undefined behaviour) or ask for billions of samples (found by tests/fuzz/fuzz_workpiece).
  const double kMaxSamples = 2e6;  // 2 km of outline at 1 mm; the arm's workspace needs < 1e4
  double total = 0;
  for (const Shape& s : shapes_) {
    if (s.ellipse) total += std::max(16.0, std::ceil(2 * kPi * std::max(s.ea, s.eb) / spacing));
    else
      for (const Prim& q : s.prims)
        if (!(q.arc && q.r == 0)) total += std::max(1.0, std::ceil(q.len / spacing));
  }
  if (!(total <= kMaxSamples))
    throw PlantError("workpiece '" + name_ + "' (" + source_ + "): outline too long for the arm's " +
                     "workspace: " + std::to_string(total) + " boundary samples at " +
                     std::to_string(spacing * 1e3) + " mm spacing, at most 2000000");
  for (const Shape& s : shapes_) {
    if (s.ellipse) {
      double per = 2 * kPi * std::max(s.ea, s.eb);
      int N = std::max(16, static_cast<int>(std::ceil(per / spacing)));
      for (int i = 0; i < N; ++i) {
        const OutlinePoint e = ellipse_at(s, 2 * kPi * i / N);
        pts->push_back(add(s.ec, rot(e.p, s.eyaw)));
        normals->push_back(rot(e.n, s.eyaw));
      }
      continue;
    }
    for (const Prim& q : s.prims) {
      if (q.arc && q.r == 0) continue;
      int N = std::max(1, static_cast<int>(std::ceil(q.len / spacing)));
      for (int i = 0; i < N; ++i) {
        const OutlinePoint o = prim_at(q, static_cast<double>(i) / N);
        pts->push_back(o.p);
        normals->push_back(o.n);
      }
    }
  }
}

}  // namespace scara
