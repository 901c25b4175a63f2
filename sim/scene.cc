// A viewable MJCF scene: the arm model with the workpiece outline as thin upright walls at the
// probe's height (for mujoco-simulate; the physics uses the exact outline, not these geoms).
#include <cmath>
#include <fstream>
#include <sstream>

#include "plant.h"

namespace scara {

std::string scene_mjcf(const PlantConfig& cfg, const Workpiece& wp) {
  std::ifstream in(cfg.model_file);
  if (!in) throw PlantError(cfg.model_file + ": cannot open SCARA model");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  size_t at = xml.rfind("</worldbody>");
  if (at == std::string::npos) throw PlantError(cfg.model_file + ": no </worldbody>");
  std::vector<Vec2> p, n;
  wp.sample_boundary(2e-3, &p, &n);
  std::ostringstream g;
  g.precision(9);
  g << "    <!-- workpiece '" << wp.name() << "' (" << material_name(wp.material()) << ", from "
    << wp.source() << "): outline as walls, visual only -->\n";
  // probe ball height in sim/models/scara.xml: 0.05 + 0.06 - 0.17 m
  const double z = -0.06, hz = 0.012, t = 0.0005;
  for (size_t i = 0; i < p.size(); ++i) {
    // wall from p[i] to the next sample of the same closed shape (the next sample, or the
    // first one when the next is far: shapes are sampled one after another)
    Vec2 a = p[i], b = p[(i + 1) % p.size()];
    double len = std::hypot(b.x - a.x, b.y - a.y);
    if (len > 5e-3 || len < 1e-9) continue;
    double yaw = std::atan2(b.y - a.y, b.x - a.x);
    // centre the wall 't' inside the material (inward = -normal)
    double cx = 0.5 * (a.x + b.x) - n[i].x * t, cy = 0.5 * (a.y + b.y) - n[i].y * t;
    g << "    <geom type=\"box\" size=\"" << 0.5 * len + t << " " << t << " " << hz << "\" pos=\"" << cx
      << " " << cy << " " << z << "\" euler=\"0 0 " << yaw << "\" rgba=\"0.8 0.55 0.3 1\"/>\n";
  }
  xml.insert(at, g.str());
  return xml;
}

}  // namespace scara
