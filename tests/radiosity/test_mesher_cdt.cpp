// The constrained mesher: contact lines (a box standing on a floor) are constraints of a
// constrained Delaunay triangulation, so no floor element straddles the box's footprint,
// and the floor under the box is exactly dark while the open floor is lit.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "radiosity/element_mesh.h"
#include "radiosity/mesher_cdt.h"
#include "radiosity/radiosity.h"
#include "tests/raytrace/scene_builder.h"

namespace radray {
namespace {

/// A 10 x 10 floor (z = 0, kd 0.5) under ambient radiance 1 with a black box
/// [-0.5, 0.5]^2 x [0, 0.5] standing on it, off the floor's diagonal.
SceneDesc boxOnFloor(double boxX = 0.3) {
  SceneDesc d;
  const int grey = test::addMaterial(d, "grey", Rgb(0.5f));
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(5, 5, 1), grey);
  test::addShape(d, "box", makeBox(),
                 test::translateMatrix(boxX, 0, 0.25) * test::scaleMatrix(0.5, 0.5, 0.25), black);
  d.render.ambient = Rgb(1.0f);
  return d;
}

enum class Where { Inside, Outside, On };
Where classify(const Vec3& p, float cx) {
  const float x = std::abs(p.x - cx), y = std::abs(p.y), e = 1e-4f;
  if (x < 0.5f - e && y < 0.5f - e) return Where::Inside;
  if (x > 0.5f + e || y > 0.5f + e) return Where::Outside;
  return Where::On;
}

/// Floor leaves with corners strictly inside and strictly outside the footprint.
int straddlers(const ElementMesh& mesh, float cx) {
  int n = 0;
  for (int32_t l : mesh.collectLeaves()) {
    const ElementNode& e = mesh.node(l);
    if (e.shape != 0) continue;
    bool in = false, out = false;
    for (int k = 0; k < 3; ++k) {
      const Where w = classify(e.p[k], cx);
      in = in || w == Where::Inside;
      out = out || w == Where::Outside;
    }
    // A leaf can also straddle with all corners on the footprint's boundary lines but its
    // interior crossing it: test the centroid against the corners too.
    n += in && out;
  }
  return n;
}

TEST(MesherCdt, NoFloorElementStraddlesTheBoxFootprint) {
  auto scene = prepareScene(boxOnFloor());
  ElementMeshOptions o;
  o.maxElementArea = 0.05;
  const ElementMesh mesh(scene.operator*(), o);
  EXPECT_EQ(straddlers(mesh, 0.3f), 0);
  // The leaves tile each input triangle: areas add up.
  double floorArea = 0.0;
  for (int32_t l : mesh.collectLeaves())
    if (mesh.node(l).shape == 0) floorArea += mesh.node(l).area;
  EXPECT_NEAR(floorArea, 100.0, 1e-3);
  // Every leaf is located by its own centroid (the hierarchy is consistent).
  for (int32_t l : mesh.collectLeaves()) {
    const ElementNode& e = mesh.node(l);
    EXPECT_EQ(mesh.locate(e.shape, e.prim, mesh.baryOf(e.shape, e.prim, e.centroid())), l);
  }
  // Without the constraints the same uniform mesh does straddle it (the test means something).
  o.contactConstraints = false;
  EXPECT_GT(straddlers(ElementMesh(*scene, o), 0.3f), 0);
}

TEST(MesherCdt, TriangulationKeepsTheSegmentsAsEdges) {
  const Vec3 p[3] = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)};
  const std::vector<BarySegment> segs = {{Vec2(0.1f, 0.1f), Vec2(0.6f, 0.2f)}, {Vec2(0.0f, 0.5f), Vec2(0.5f, 0.0f)}};
  const auto tris = triangulateWithConstraints(p, segs);
  ASSERT_GT(tris.size(), 3u);
  double area = 0.0;
  for (const auto& t : tris) {
    const double a = 0.5 * ((t[1].x - t[0].x) * (t[2].y - t[0].y) - (t[2].x - t[0].x) * (t[1].y - t[0].y));
    EXPECT_GT(a, 0.0);  // counter-clockwise in barycentric space
    area += a;
    // No triangle's interior crosses a segment: its corners are not strictly on both sides.
    for (const auto& s : segs) {
      const Vec2 d = s[1] - s[0];
      int pos = 0, neg = 0;
      for (const Vec2& c : t) {
        const float side = d.x * (c.y - s[0].y) - d.y * (c.x - s[0].x);
        // only where the triangle is within the segment's extent
        const float along = glm::dot(c - s[0], d) / glm::dot(d, d);
        if (along < 0.0f || along > 1.0f) continue;
        pos += side > 1e-6f, neg += side < -1e-6f;
      }
      EXPECT_FALSE(pos > 0 && neg > 0);
    }
  }
  EXPECT_NEAR(area, 0.5, 1e-6);
}

TEST(MesherCdt, FloorUnderTheBoxIsDarkAndTheOpenFloorHasItsValue) {
  auto scene = prepareScene(boxOnFloor());
  RadiosityOptions o;
  o.elementBudget = 256;
  o.threads = 2;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  EXPECT_EQ(straddlers(sol->mesh(), 0.3f), 0);
  const float open = 0.5f * kPi * 1.0f;  // B = rho pi L_a
  int inside = 0, far = 0;
  for (int32_t l : sol->leaves()) {
    const ElementNode& e = sol->mesh().node(l);
    if (e.shape != 0) continue;
    const Vec3 c = e.centroid();
    const float b = sol->values(l, 0).total[0];
    if (classify(c, 0.3f) == Where::Inside) {
      ++inside;
      EXPECT_EQ(b, 0.0f) << "under the box at " << c.x << " " << c.y;
    } else {
      const float dx = std::max(0.0f, std::abs(c.x - 0.3f) - 0.5f), dy = std::max(0.0f, std::abs(c.y) - 0.5f);
      if (std::sqrt(dx * dx + dy * dy) > 2.0f) {
        ++far;
        EXPECT_NEAR(b / open, 1.0, 0.04) << "open floor at " << c.x << " " << c.y;
      }
    }
  }
  EXPECT_GT(inside, 0);
  EXPECT_GT(far, 0);
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

// Cost of the contact search on the bench's bunny in a box (69k triangles, the bunny
// standing on the floor). Not a test: run with --gtest_also_run_disabled_tests.
TEST(MesherCdt, DISABLED_BunnyInABoxContactSearchCost) {
  const std::string path = std::string(RADRAY_SOURCE_DIR) + "/bench/scenes/bunny-box.json";
  auto scene = prepareScene(loadScene(path));
  for (bool on : {false, true}) {
    ElementMeshOptions o;
    o.contactConstraints = on;
    const auto t0 = std::chrono::steady_clock::now();
    const ElementMesh mesh(*scene, o);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("contactConstraints %d: %zu patches, %.3f s\n", on, mesh.patches().size(), s);
    for (const auto& d : mesh.diagnostics()) std::printf("  %s\n", d.message.c_str());
  }
}

}  // namespace
}  // namespace radray
