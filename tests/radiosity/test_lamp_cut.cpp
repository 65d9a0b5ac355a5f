// A lamp's light on the elements does not depend on how the lamp is cut into triangles
// (issue 16, docs/hard-cases.md "A lamp cut into many triangles"): a 1 x 1 lamp 1 m above
// a 2 x 2 floor, as one quad, as 200 slivers (100 strips of two) and as a fan of 200
// slivers from one corner, against the closed form of a parallel rectangle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>
#include <string>

#include "radiosity/radiosity.h"
#include "tests/raytrace/scene_builder.h"

namespace radray {
namespace {

constexpr double kPiD = 3.14159265358979323846;

/// Form factor from a point to a parallel a x b rectangle at height h, the point under
/// one of its corners (KNOWN-ANSWERS.md, the corner formula).
double cornerF(double a, double b, double h) {
  if (a == 0.0 || b == 0.0) return 0.0;
  const double sa = std::sqrt(a * a + h * h), sb = std::sqrt(b * b + h * h);
  return (a / sa * std::atan(b / sa) + b / sb * std::atan(a / sb)) / (2.0 * kPiD);
}
/// To the rectangle [x0, x1] x [y0, y1] at height h, from (px, py): four signed corner rectangles.
double rectF(double x0, double x1, double y0, double y1, double h, double px, double py) {
  auto part = [&](double x, double y) {
    const double s = ((x >= px) == (y >= py)) ? 1.0 : -1.0;
    return s * cornerF(std::abs(x - px), std::abs(y - py), h);
  };
  return part(x1, y1) - part(x0, y1) - part(x1, y0) + part(x0, y0);
}

/// The lamp [-0.5, 0.5]^2 at z = 1 facing down (-z), as triangles of `cut`.
TriMesh lampMesh(const std::string& cut) {
  TriMesh m;
  auto tri = [&](Vec3 a, Vec3 b, Vec3 c) {  // wound so that the normal is -z
    const uint32_t base = static_cast<uint32_t>(m.positions.size());
    m.positions.push_back(a), m.positions.push_back(c), m.positions.push_back(b);
    m.indices.push_back(UVec3(base, base + 1, base + 2));
  };
  auto at = [](double x, double y) { return Vec3(float(x - 0.5), float(y - 0.5), 1.0f); };
  if (cut == "quad") {
    tri(at(0, 0), at(1, 0), at(1, 1)), tri(at(0, 0), at(1, 1), at(0, 1));
  } else if (cut == "strips") {  // 100 strips 0.01 wide, two slivers each (aspect 100)
    for (int i = 0; i < 100; ++i) {
      const double x0 = i / 100.0, x1 = (i + 1) / 100.0;
      tri(at(x0, 0), at(x1, 0), at(x1, 1)), tri(at(x0, 0), at(x1, 1), at(x0, 1));
    }
  } else if (cut == "fan") {  // 200 slivers from the corner (0, 0) to the far edges
    for (int i = 0; i < 100; ++i) tri(at(0, 0), at(1, i / 100.0), at(1, (i + 1) / 100.0));
    for (int i = 0; i < 100; ++i) tri(at(0, 0), at(1 - i / 100.0, 1), at(1 - (i + 1) / 100.0, 1));
  }
  return m;
}

struct FloorResult {
  double centre = 0.0;  ///< B of the floor leaf at (0, 0) over the closed form there
  double worst = 0.0;   ///< largest |B / closed form - 1| over the floor leaves within 0.7 m of the centre
  size_t leaves = 0;    ///< floor leaves
};

FloorResult solveFloor(const std::string& cut, bool sampleAreaLamps) {
  SceneDesc d;
  const float rho = 0.5f;
  const int white = test::addMaterial(d, "white", Rgb(rho));
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  test::addShape(d, "floor", makeRectangle(), DMat4(1.0), white);  // [-1, 1]^2, z = 0, normal +z
  ShapeDesc& lamp = test::addShape(d, "lamp", lampMesh(cut), DMat4(1.0), black);
  lamp.emission = Rgb(1.0f);
  auto scene = prepareScene(d);
  RadiosityOptions o;
  o.threads = 2;
  o.elementBudget = 256;
  // The finest element set here, not from the budget's area: 200 slivers make the floor's
  // two triangles outliers of the face sizes (ElementMesh::budgetArea), which is another
  // dependence on the cut (docs/hard-cases.md) than the one tested.
  o.minElementArea = 4.0 / 1024.0;
  o.sampleAreaLamps = sampleAreaLamps;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  FloorResult r;
  double best = 1e30;
  for (int32_t e : sol->leaves()) {
    const ElementNode& n = sol->mesh().node(e);
    if (scene->shapes[n.shape].emissive()) continue;
    ++r.leaves;
    const Vec3 c = n.centroid();
    // The element's mean of the closed form (7 x 7 points of the triangle's barycentrics).
    double mean = 0.0, w = 0.0;
    for (int i = 0; i <= 6; ++i)
      for (int j = 0; i + j <= 6; ++j) {
        const double b1 = i / 6.0, b2 = j / 6.0, b0 = 1.0 - b1 - b2;
        const Vec3 p = float(b0) * n.p[0] + float(b1) * n.p[1] + float(b2) * n.p[2];
        mean += rectF(-0.5, 0.5, -0.5, 0.5, 1.0, p.x, p.y), w += 1.0;
      }
    const double exact = rho * kPiD * mean / w;  // B = rho pi L F, L = 1
    const double rel = sol->values(e, 0).total.x / exact;
    if (std::hypot(c.x, c.y) < 0.7) r.worst = std::max(r.worst, std::abs(rel - 1.0));
    if (std::hypot(c.x, c.y) < best) best = std::hypot(c.x, c.y), r.centre = rel;
  }
  return r;
}

TEST(LampCut, TheFloorUnderALampIsLitAsTheClosedFormHoweverTheLampIsCut) {
  // Measured: every cut 512 floor leaves, centre within 1.5e-3 and every leaf within
  // 0.7 m of the centre within 1e-2 of the closed form (the 16 jittered lamp samples per
  // element). Through the links (sampleAreaLamps off) the slivers left the floor 2 leaves,
  // its centre 17 % over the closed form (the mean of a leaf 2 m wide).
  const double centreExact = 0.5 * kPiD * rectF(-0.5, 0.5, -0.5, 0.5, 1.0, 0.0, 0.0);
  size_t quadLeaves = 0;
  for (const std::string cut : {"quad", "strips", "fan"}) {
    const FloorResult before = solveFloor(cut, false);
    const FloorResult r = solveFloor(cut, true);
    std::printf(
        "[measured] lamp as %-6s: %zu floor leaves, centre %.4f of the closed form %.4f, worst within 0.7 m "
        "%.2e (through the links: %zu leaves, centre %.4f, worst %.2e)\n",
        cut.c_str(), r.leaves, r.centre, centreExact, r.worst, before.leaves, before.centre, before.worst);
    EXPECT_NEAR(r.centre, 1.0, 0.005) << cut;
    EXPECT_LT(r.worst, 0.02) << cut;
    if (cut == "quad") quadLeaves = r.leaves;
    EXPECT_EQ(r.leaves, quadLeaves) << cut << ": the floor is meshed as under the uncut lamp";
  }
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

// A closed unit cube of six separate emitting rectangles (each a flat lamp, sampled into
// the source terms), albedo rho: the furnace B = pi L / (1 - rho) on every inside leaf.
TEST(LampCut, AFurnaceOfSixFlatLampsGivesEmissionOverOneMinusAlbedo) {
  for (const bool sampled : {false, true}) {
    SceneDesc d;
    const float rho = 0.5f;
    const int wall = test::addMaterial(d, "wall", Rgb(rho));
    // The six faces of [-1, 1]^3, normals inward: makeRectangle's +z face turned.
    const DMat4 faces[6] = {
        test::translateMatrix(0, 0, -1),
        test::translateMatrix(0, 0, 1) * glm::rotate(DMat4(1.0), kPiD, DVec3(1, 0, 0)),
        test::translateMatrix(0, -1, 0) * glm::rotate(DMat4(1.0), -kPiD / 2, DVec3(1, 0, 0)),
        test::translateMatrix(0, 1, 0) * glm::rotate(DMat4(1.0), kPiD / 2, DVec3(1, 0, 0)),
        test::translateMatrix(-1, 0, 0) * glm::rotate(DMat4(1.0), kPiD / 2, DVec3(0, 1, 0)),
        test::translateMatrix(1, 0, 0) * glm::rotate(DMat4(1.0), -kPiD / 2, DVec3(0, 1, 0))};
    for (int f = 0; f < 6; ++f) {
      ShapeDesc& s = test::addShape(d, "face" + std::to_string(f), makeRectangle(), faces[f], wall);
      s.emission = Rgb(1.0f);
    }
    auto scene = prepareScene(d);
    RadiosityOptions o;
    o.threads = 2;
    o.elementBudget = 96;
    o.tolerance = 1e-5;
    o.sampleAreaLamps = sampled;
    RunStats stats;
    const auto sol = solveRadiosity(*scene, o, nullptr, stats);
    double worst = 0.0, worstDirect = 0.0;
    for (int32_t e : sol->leaves()) {
      const ElementNode& n = sol->mesh().node(e);
      // The inside: the side the face's normal points to (towards the centre).
      const int side = glm::dot(n.n, -n.centroid()) > 0.0f ? 0 : 1;
      worst = std::max(worst, std::abs(sol->values(e, side).total.x / (kPiD / (1.0 - rho)) - 1.0));
      const double dd = std::abs(sol->values(e, side).direct.x / (rho * kPiD) - 1.0);
      worstDirect = std::max(worstDirect, dd);
    }
    std::printf("[measured] six flat lamps, sampled %d: %zu leaves, worst %.2e, direct worst %.2e\n", sampled,
                sol->leaves().size(), worst, worstDirect);
    // Measured: 1.2e-7 and 1.0e-7 (direct 1.2e-7, 1.8e-7). Before the picked lamp's light
    // was divided by its share, the faces lit by the others' light got a fifth of it.
    EXPECT_LT(worst, 2e-3) << "sampled " << sampled;
    EXPECT_LT(worstDirect, 2e-3) << "sampled " << sampled;
  }
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

double cornerF2(double a, double b, double h) {
  if (a == 0.0 || b == 0.0) return 0.0;
  const double sa = std::sqrt(a * a + h * h), sb = std::sqrt(b * b + h * h);
  return (a / sa * std::atan(b / sa) + b / sb * std::atan(a / sb)) / (2.0 * kPiD);
}
double rectF2(double x0, double x1, double y0, double y1, double h, double px, double py) {
  auto part = [&](double x, double y) {
    const double s = ((x >= px) == (y >= py)) ? 1.0 : -1.0;
    return s * cornerF2(std::abs(x - px), std::abs(y - py), h);
  };
  return part(x1, y1) - part(x0, y1) - part(x1, y0) + part(x0, y0);
}

// More flat lamps than are sampled (64): 80 lamps of 0.1 x 0.1 in a 10 x 8 grid 1 m over
// a 2 x 2 floor; the first 64 are sampled, the rest shoot through their links, and the
// floor's centre gets the light of all of them (the closed form summed over the lamps).
TEST(LampCut, MoreLampsThanAreSampledStillLightTheFloor) {
  SceneDesc d;
  const float rho = 0.5f;
  const int white = test::addMaterial(d, "white", Rgb(rho));
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  test::addShape(d, "floor", makeRectangle(), DMat4(1.0), white);
  double exact = 0.0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 8; ++j) {
      const double cx = -0.9 + 0.2 * i, cy = -0.7 + 0.2 * j;
      // makeRectangle is [-1, 1]^2 facing +z: scaled to 0.1 x 0.1, turned to face -z.
      ShapeDesc& s =
          test::addShape(d, "lamp" + std::to_string(i * 8 + j), makeRectangle(),
                         test::translateMatrix(cx, cy, 1.0) * glm::rotate(DMat4(1.0), kPiD, DVec3(1, 0, 0)) *
                             test::scaleMatrix(0.05, 0.05, 1),
                         black);
      s.emission = Rgb(1.0f);
      exact += rectF2(cx - 0.05, cx + 0.05, cy - 0.05, cy + 0.05, 1.0, 0.0, 0.0);
    }
  exact *= rho * kPiD;
  auto scene = prepareScene(d);
  RadiosityOptions o;
  o.threads = 2;
  o.elementBudget = 256;
  o.minElementArea = 4.0 / 1024.0;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  double best = 1e30, centre = 0.0;
  for (int32_t e : sol->leaves()) {
    const ElementNode& n = sol->mesh().node(e);
    if (scene->shapes[n.shape].emissive()) continue;
    const Vec3 c = n.centroid();
    if (std::hypot(c.x, c.y) < best) best = std::hypot(c.x, c.y), centre = sol->values(e, 0).total.x;
  }
  std::printf("[measured] 80 lamps: floor centre %.4f of the closed form %.4f\n", centre / exact, exact);
  // Measured 1.0058 (the centre leaf's mean against the closed form at the centre); with
  // the 16 lamps past the first 64 marked sampled but not evaluated it was 0.863.
  EXPECT_NEAR(centre / exact, 1.0, 0.02);
}

}  // namespace
}  // namespace radray
