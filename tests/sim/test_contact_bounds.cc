// The contact broadphase (Workpiece::feature_bounds, docs/plant.md "Speed"): contacts() with the
// bounding circles gives exactly the contacts without them, for the paper's pieces and the
// example workpieces, at points all around and across their outlines (ball radius 4 mm, and a
// large ball that touches many features at once); bounds of another workpiece are ignored.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "plant.h"
#include "runner.h"

namespace {

bool same(const std::vector<scara::Workpiece::Contact>& a,
          const std::vector<scara::Workpiece::Contact>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof a[i]) != 0) return false;
  return true;
}

std::vector<scara::Workpiece> pieces() {
  std::vector<scara::Workpiece> w;
  for (const char* n : {"A", "B", "C", "D", "E", "F"}) w.push_back(scara::Workpiece::paper(n));
  for (const char* f : {"ellipse.wp", "cam.wp", "bracket.wp"})
    w.push_back(scara::Workpiece::load(std::string(PLANT_MODEL_DIR) + "/workpieces/examples/" + f));
  return w;
}

}  // namespace

TEST(contact_bounds_give_the_same_contacts_bit_for_bit) {
  uint64_t rng = 12345;
  auto uniform = [&rng]() {  // [-1, 1)
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(rng >> 11) / 4503599627370496.0 - 1.0;
  };
  long queries = 0, touching = 0;
  for (const scara::Workpiece& w : pieces()) {
    const scara::Workpiece::FeatureBounds b = w.feature_bounds();
    std::vector<scara::Vec2> pts, nrm;
    w.sample_boundary(2.5e-4, &pts, &nrm);
    CHECK(!pts.empty());
    for (size_t i = 0; i < pts.size(); ++i) {
      for (double radius : {0.004, 0.03}) {
        // on, inside and outside the surface, and off to the side
        const double along = radius * 2.5 * uniform(), across = radius * 1.5 * uniform();
        const scara::Vec2 p{pts[i].x + across * nrm[i].x - along * nrm[i].y,
                            pts[i].y + across * nrm[i].y + along * nrm[i].x};
        std::vector<scara::Workpiece::Contact> plain, fast;
        w.contacts(p, radius, plain);
        w.contacts(p, radius, fast, &b);
        ++queries;
        touching += plain.empty() ? 0 : 1;
        if (!same(plain, fast)) {
          CHECK(same(plain, fast));
          return;
        }
      }
    }
  }
  CHECK(queries > 20000);
  CHECK(touching > queries / 2);  // most queries are contacts, the case that matters
}

TEST(contact_bounds_of_another_workpiece_ignored) {
  const scara::Workpiece d = scara::Workpiece::paper("D"), c = scara::Workpiece::paper("C");
  const scara::Workpiece::FeatureBounds wrong = c.feature_bounds();
  CHECK(wrong.r.size() != d.feature_bounds().r.size());
  std::vector<scara::Vec2> pts, nrm;
  d.sample_boundary(2e-3, &pts, &nrm);
  long n = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    std::vector<scara::Workpiece::Contact> plain, with_wrong;
    d.contacts(pts[i], 0.004, plain);
    d.contacts(pts[i], 0.004, with_wrong, &wrong);
    CHECK(same(plain, with_wrong));
    n += static_cast<long>(plain.size());
  }
  CHECK(n > 0);
}
