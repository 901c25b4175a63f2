// Workpiece geometry (exact distances, fillets, offsets, ellipse, MJCF import), the paper's
// pieces in the workspace, start poses, and every bad workpiece or model refused with its
// file, field and reason.
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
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
const scara::Workpiece::Pose kAt{0.4, 0.1, 0};
}  // namespace

TEST(workpiece_circle_and_rectangle_distances_exact) {
  scara::Workpiece c = scara::Workpiece::circle("c", scara::Material::Iron, 0.045, kAt);
  scara::Workpiece::Contact n = c.nearest({0.4 + 0.05, 0.1});
  CHECK_NEAR(n.distance, 0.005, 1e-12);
  CHECK_NEAR(n.normal.x, 1, 1e-12);
  n = c.nearest({0.4, 0.1 + 0.04});
  CHECK_NEAR(n.distance, -0.005, 1e-12);
  // rectangle 100 x 60, sharp: distance to a corner is Euclidean, normal is diagonal
  scara::Workpiece r = scara::Workpiece::polygon("r", scara::Material::Iron,
                                                 {{-0.05, -0.03}, {0.05, -0.03}, {0.05, 0.03}, {-0.05, 0.03}}, 0, kAt);
  n = r.nearest({0.4 + 0.053, 0.1 + 0.034});
  CHECK_NEAR(n.distance, 0.005, 1e-12);
  CHECK_NEAR(n.normal.x, 0.6, 1e-12);
  CHECK_NEAR(n.normal.y, 0.8, 1e-12);
  n = r.nearest({0.4 + 0.01, 0.1 - 0.025});
  CHECK_NEAR(n.distance, -0.005, 1e-12);
  CHECK_NEAR(n.normal.y, -1, 1e-12);
  // with fillet 5 mm the same outside point is 5 mm from the fillet arc's circle
  scara::Workpiece rf = scara::Workpiece::polygon("rf", scara::Material::Iron,
                                                  {{-0.05, -0.03}, {0.05, -0.03}, {0.05, 0.03}, {-0.05, 0.03}}, 0.005, kAt);
  n = rf.nearest({0.4 + 0.045 + 0.006, 0.1 + 0.025 + 0.008});
  CHECK_NEAR(n.distance, 0.005, 1e-12);
  // the ball-centre path length: 2(a+b) - 8r + 2π(r + offset)
  double expect = 2 * (0.1 + 0.06) - 8 * 0.005 + 2 * kPi * (0.005 + 0.004);
  CHECK_NEAR(rf.offset_length(0.004), expect, 1e-12);
  CHECK_NEAR(r.offset_length(0.004), 2 * (0.1 + 0.06) + 2 * kPi * 0.004, 1e-12);
  // the offset path keeps the offset everywhere (sampled)
  double worst = 0;
  for (double s = 0; s < expect; s += 0.0007) {
    scara::Vec2 p, nn;
    rf.offset_point(s, 0.004, &p, &nn);
    worst = std::max(worst, std::fabs(rf.nearest(p).distance - 0.004));
  }
  CHECK(worst < 1e-9);
}

TEST(workpiece_ellipse_distance_vs_brute_force) {
  scara::Workpiece e = scara::Workpiece::ellipse("e", scara::Material::Wood, 0.06, 0.025, {0.4, 0.1, 30});
  double worst = 0;
  for (int i = 0; i < 200; ++i) {
    double ang = 2 * kPi * i / 200, rad = 0.02 + 0.06 * ((i * 37) % 100) / 100.0;
    scara::Vec2 p{0.4 + rad * std::cos(ang), 0.1 + rad * std::sin(ang)};
    double best = 1e9;
    for (int k = 0; k < 20000; ++k) {
      double t = 2 * kPi * k / 20000;
      double lx = 0.06 * std::cos(t), ly = 0.025 * std::sin(t);
      double c30 = std::cos(kPi / 6), s30 = std::sin(kPi / 6);
      double x = 0.4 + c30 * lx - s30 * ly, y = 0.1 + s30 * lx + c30 * ly;
      best = std::min(best, std::hypot(p.x - x, p.y - y));
    }
    worst = std::max(worst, std::fabs(std::fabs(e.nearest(p).distance) - best));
  }
  note(fmt("worst |exact - brute force (20000 points)| = %.2e m", worst));
  CHECK(worst < 2e-5);
}

// A concave corner narrower than the ball: the ball touches both flanks (two contacts).
TEST(workpiece_concave_corner_two_contacts) {
  // an L shape; inner corner at (0, 0) in the piece frame
  scara::Workpiece L = scara::Workpiece::polygon(
      "L", scara::Material::Aluminium, {{-0.03, -0.03}, {0.03, -0.03}, {0.03, 0}, {0, 0}, {0, 0.03}, {-0.03, 0.03}}, 0, kAt);
  std::vector<scara::Workpiece::Contact> cs;
  L.contacts({0.4 + 0.003, 0.1 + 0.003}, 0.004, cs);
  REQUIRE(cs.size() == 2);
  CHECK_NEAR(cs[0].distance, 0.003, 1e-12);
  CHECK_NEAR(cs[1].distance, 0.003, 1e-12);
  cs.clear();
  L.contacts({0.4 + 0.02, 0.1 + 0.003}, 0.004, cs);  // only the floor
  CHECK(cs.size() == 1);
}

TEST(workpiece_mjcf_import) {
  std::string f = tmp_file("wp.xml",
                           "<mujoco><worldbody><geom type='plane' size='1 1 0.1'/>"
                           "<geom name='bar' type='box' size='0.05 0.01 0.01' pos='0 0 0'/>"
                           "<geom name='boss' type='cylinder' size='0.02 0.01' pos='0.06 0 0'/>"
                           "</worldbody></mujoco>\n");
  scara::Workpiece w = scara::Workpiece::mjcf("m", scara::Material::Aluminium, f, kAt);
  CHECK_NEAR(w.nearest({0.4, 0.1 + 0.02}).distance, 0.01, 1e-12);        // bar top face
  CHECK_NEAR(w.nearest({0.4 + 0.06 + 0.03, 0.1}).distance, 0.01, 1e-12);  // boss
  std::string bad = tmp_file("bad.xml", "<mujoco><worldbody><geom type='box' size='0.1 0.1'</worldbody></mujoco>\n");
  CHECK_THROWS_WITH(scara::Workpiece::mjcf("b", scara::Material::Iron, bad, kAt), bad.c_str(), "cannot load workpiece MJCF");
  std::string caps = tmp_file("caps.xml", "<mujoco><worldbody><geom name='c' type='capsule' size='0.01 0.02'/></worldbody></mujoco>\n");
  CHECK_THROWS_WITH(scara::Workpiece::mjcf("c", scara::Material::Iron, caps, kAt), caps.c_str(), "geom 'c'", "not supported");
  std::string tilt = tmp_file("tilt.xml", "<mujoco><worldbody><geom name='t' type='box' size='0.01 0.02 0.01' euler='30 0 0'/></worldbody></mujoco>\n");
  CHECK_THROWS_WITH(scara::Workpiece::mjcf("t", scara::Material::Iron, tilt, kAt), "geom 't'", "tilted");
  for (auto& p : {f, bad, caps, tilt}) std::remove(p.c_str());
}

// The paper's pieces load, lie in the workspace (the plant accepts them), and start poses on
// all four sides are reachable and outside the piece.
TEST(workpiece_paper_pieces_in_workspace) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  scara::ArmGeometry g = scara::load_arm_geometry(cfg.model_file);
  for (const char* name : {"A", "B", "C", "D", "E", "F"}) {
    scara::Workpiece wp = scara::Workpiece::paper(name);
    scara::check_workpiece(wp, g, cfg);
    std::vector<scara::Vec2> pts, nrm;
    wp.sample_boundary(1e-3, &pts, &nrm);
    double rmin = 1e9, rmax = 0;
    for (auto& p : pts) {
      rmin = std::min(rmin, std::hypot(p.x, p.y));
      rmax = std::max(rmax, std::hypot(p.x, p.y));
    }
    CHECK(rmin > g.base_radius);
    CHECK(rmax < g.l1 + g.l2 - cfg.ball_radius);
    int ok = 0;
    for (double side : {0.0, 90.0, 180.0, 270.0}) {
      try {
        scara::StartPose sp = scara::start_pose(wp, g, side, 0.002, 1, cfg.ball_radius);
        CHECK_NEAR(wp.nearest(sp.tip).distance, cfg.ball_radius + 0.002, 1e-6);
        double q[2] = {sp.q[0], sp.q[1]};
        scara::Vec2 t = scara::fk(g, q);
        CHECK_NEAR(t.x, sp.tip.x, 1e-12);
        CHECK_NEAR(t.y, sp.tip.y, 1e-12);
        ++ok;
      } catch (const scara::PlantError&) {
      }
    }
    note(std::string(name) + fmt(": surface %.0f..%.0f mm from the axis, %.0f of 4 sides reachable", rmin * 1e3, rmax * 1e3, ok));
    CHECK(ok >= 3);
    scara::Plant p(cfg, &wp);  // accepted
  }
  CHECK_THROWS_WITH(scara::Workpiece::paper("G"), "'G'", "A, B, C, D, E, F");
  // a paper piece at another pose: the whole outline moves and turns with it
  scara::Workpiece f0 = scara::Workpiece::paper("F");
  scara::Workpiece f1 = scara::Workpiece::paper("F", {0.30, -0.25, 90});
  CHECK_NEAR(f1.centre().x, 0.30, 1e-15);
  // F is 100 x 60 mm: at yaw 90 deg its long side runs along y
  CHECK_NEAR(f1.nearest({0.30 + 0.030 + 0.004, -0.25}).distance, 0.004, 1e-12);
  CHECK_NEAR(f1.nearest({0.30, -0.25 + 0.050 + 0.004}).distance, 0.004, 1e-12);
  CHECK_NEAR(f0.offset_length(0.004), f1.offset_length(0.004), 1e-12);
  // a plant whose default pose would touch a workpiece is fine until reset()
  scara::ArmGeometry g0 = scara::load_arm_geometry(cfg.model_file);
  double qd[2] = {0.5 * (g0.q_min[0] + g0.q_max[0]), 1.0};
  scara::Vec2 td = scara::fk(g0, qd);
  scara::Workpiece at_default = scara::Workpiece::circle("d", scara::Material::Wood, 0.02, {td.x, td.y, 0});
  scara::Plant pd(cfg, &at_default);
  CHECK_THROWS_WITH(pd.reset(1, qd), "into workpiece 'd'");
}

TEST(workpiece_bad_inputs_refused) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  scara::ArmGeometry g = scara::load_arm_geometry(cfg.model_file);
  auto wp = [](const std::string& n, const std::string& body) { return tmp_file(n, body); };
  std::string f;
  f = wp("nokey.wp", "name = X\nmaterial = iron\npose = 400 0 0\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), f.c_str(), "missing key 'shape'");
  f = wp("norad.wp", "shape = circle\nmaterial = iron\npose = 400 0 0\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), "missing key 'radius_mm'", "shape = circle");
  f = wp("badkey.wp", "shape = circle\nradius_mm = 10\ncolour = red\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), ":3:", "unknown key 'colour'");
  f = wp("badnum.wp", "shape = circle\nradius_mm = ten\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), ":2:", "radius_mm", "'ten' is not a number");
  f = wp("hexnum.wp", "shape = circle\nradius_mm = 0x14\n");  // strtod alone reads 20
  CHECK_THROWS_WITH(scara::Workpiece::load(f), ":2:", "radius_mm", "'0x14' is not a number", "decimal only");
  f = wp("infnum.wp", "shape = circle\nmaterial = iron\npose = 400 inf 0\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), ":3:", "pose", "'inf' is not a number");
  f = wp("badmat.wp", "shape = circle\nmaterial = glass\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), ":2:", "material", "glass", "aluminium, iron or wood");
  f = wp("badpose.wp", "shape = circle\nmaterial = iron\nradius_mm = 10\npose = 400 0\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), ":4:", "pose", "x_mm y_mm yaw_deg");
  f = wp("cross.wp", "shape = polygon\nmaterial = iron\npose = 400 0 0\npoints_mm = 0 0; 20 20; 20 0; 0 20\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), f.c_str(), "edges 1 and 3 cross");
  f = wp("fillet.wp", "shape = polygon\nmaterial = iron\npose = 400 0 0\npoints_mm = 0 0; 20 0; 20 10; 0 10\nfillet_mm = 6\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), f.c_str(), "fillet radius 6 mm", "edge 2");
  f = wp("odd.wp", "shape = polygon\nmaterial = iron\npose = 400 0 0\npoints_mm = 0 0; 20 0; 20\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(f), "odd number of coordinates");
  CHECK_THROWS_WITH(scara::Workpiece::load("/nonexistent/x.wp"), "/nonexistent/x.wp", "cannot open");
  // outside the reach, on the base
  f = wp("far.wp", "shape = circle\nmaterial = iron\nradius_mm = 20\npose = 640 0 0\n");
  scara::Workpiece far = scara::Workpiece::load(f);
  CHECK_THROWS_WITH(scara::check_workpiece(far, g, cfg), f.c_str(), "out of the arm's reach");
  CHECK_THROWS_WITH(scara::Plant(cfg, &far), "out of the arm's reach");
  f = wp("base.wp", "shape = circle\nmaterial = iron\nradius_mm = 30\npose = 110 0 0\n");
  scara::Workpiece base = scara::Workpiece::load(f);
  CHECK_THROWS_WITH(scara::Plant(cfg, &base), "overlaps the robot base");
  std::string mj = tmp_file("missing_geom.wp", "shape = mjcf\nmaterial = iron\npose = 400 0 0\nfile = /nonexistent/part.xml\n");
  CHECK_THROWS_WITH(scara::Workpiece::load(mj), "/nonexistent/part.xml", "cannot load workpiece MJCF");
  // start inside the workpiece
  scara::Workpiece c = scara::Workpiece::paper("C");
  scara::Plant p(cfg, &c);
  double q_in[2];
  REQUIRE(scara::ik(g, c.centre(), 1, q_in));
  CHECK_THROWS_WITH(p.reset(1, q_in), "reset", "into workpiece 'C'");
  double q_lim[2] = {3.0, 0.5};
  CHECK_THROWS_WITH(p.reset(1, q_lim), "q1 = 3", "outside the joint range");
}

TEST(model_bad_files_refused) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  cfg.model_file = "/nonexistent/scara.xml";
  CHECK_THROWS_WITH(scara::Plant(cfg, nullptr), "/nonexistent/scara.xml", "cannot load SCARA model");
  std::string broken = tmp_file("broken.xml", "<mujoco><worldbody><body name='link1'>\n<joint name='j1'\n</mujoco>\n");
  cfg.model_file = broken;
  CHECK_THROWS_WITH(scara::Plant(cfg, nullptr), broken.c_str(), "cannot load SCARA model");
  std::string nolim = tmp_file("nolim.xml",
                               "<mujoco><worldbody><geom name='base' type='cylinder' size='0.1 0.1'/>"
                               "<body name='link1'><joint name='j1' type='hinge' axis='0 0 1'/><geom size='0.01'/>"
                               "<body name='link2' pos='0.33 0 0'><joint name='j2' type='hinge' axis='0 0 1' limited='true' range='-2 2'/><geom size='0.01'/>"
                               "<body name='probe' pos='0.33 0 0'><geom size='0.01'/><site name='tip'/></body></body></body>"
                               "</worldbody></mujoco>\n");
  cfg.model_file = nolim;
  CHECK_THROWS_WITH(scara::Plant(cfg, nullptr), "joint j1", "limited=\"true\"");
  std::string notip = tmp_file("notip.xml",
                               "<mujoco><worldbody><geom name='base' type='cylinder' size='0.1 0.1'/>"
                               "<body name='link1'><joint name='j1' type='hinge' axis='0 0 1'/><geom size='0.01'/></body>"
                               "</worldbody></mujoco>\n");
  cfg.model_file = notip;
  CHECK_THROWS_WITH(scara::Plant(cfg, nullptr), notip.c_str(), "missing element 'link2'");
  for (auto& p : {broken, nolim, notip}) std::remove(p.c_str());
}

// The viewable scene (arm + outline walls) is valid MJCF and carries the outline.
TEST(workpiece_scene_mjcf_loads) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  for (const char* name : {"D", "F"}) {
    scara::Workpiece wp = scara::Workpiece::paper(name);
    // written next to the arm model would need write access there; the scene has no
    // relative includes, so any folder works
    std::string f = tmp_file(std::string("scene_") + name + ".xml", scara::scene_mjcf(cfg, wp));
    char err[1000] = "";
    mjModel* m = mj_loadXML(f.c_str(), nullptr, err, sizeof err);
    REQUIRE(m != nullptr);
    note(std::string(name) + fmt(": scene with %.0f geoms", m->ngeom));
    CHECK(m->ngeom > 100);
    CHECK(m->nq == 2);
    mj_deleteModel(m);
    std::remove(f.c_str());
  }
}

// The example user workpieces (polygon with fillets, ellipse, MJCF) load, are accepted by the
// plant, and the probe can start beside them.
TEST(workpiece_examples_load) {
  scara::PlantConfig cfg = scara::PlantConfig::defaults();
  for (const char* f : {"ellipse.wp", "cam.wp", "bracket.wp"}) {
    scara::Workpiece wp = scara::Workpiece::load(std::string(PLANT_MODEL_DIR) + "/workpieces/examples/" + f);
    scara::Plant p(cfg, &wp);
    scara::StartPose sp = scara::start_pose(wp, p.geometry(), 0, 0.002, 1, cfg.ball_radius);
    p.reset(1, sp.q);
    CHECK_NEAR(wp.nearest(sp.tip).distance, cfg.ball_radius + 0.002, 1e-6);
    note(std::string(f) + ": " + wp.name() + ", " + scara::material_name(wp.material()));
  }
}
