// Shadow-edge constraints (issue 3): the sharp shadow of a point lamp goes into the
// constrained Delaunay triangulation, so floor element edges follow the analytic shadow
// boundary and the flat display's error near it drops.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/scene_desc.h"
#include "radiosity/element_mesh.h"
#include "radiosity/mesher_cdt.h"
#include "radiosity/radiosity.h"
#include "tests/raytrace/scene_builder.h"

namespace radray {
namespace {

constexpr double kLampX = 0.1, kLampY = 0.2, kLampZ = 3.0, kIntensity = 10.0, kRho = 0.5;

/// A 4 x 4 floor (z = 0, kd 0.5), a black 1 x 1 square at z = 1 (occludes, not solved),
/// a point lamp above. The shadow is the square scaled by 3 / (3 - 1) = 1.5 from the lamp.
SceneDesc squareOverFloor() {
  SceneDesc d;
  const int grey = test::addMaterial(d, "grey", Rgb(float(kRho)));
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(2, 2, 1), grey);
  test::addShape(d, "square", makeRectangle(),
                 test::translateMatrix(0, 0, 1) * test::scaleMatrix(0.5, 0.5, 1), black);
  LightDesc l;
  l.position = DVec3(kLampX, kLampY, kLampZ);
  l.intensity = Rgb(float(kIntensity));
  d.lights.push_back(l);
  return d;
}

/// The analytic shadow: corners of the square projected from the lamp onto z = 0.
glm::dvec2 shadowCorner(double sx, double sy) {
  const double s = kLampZ / (kLampZ - 1.0);
  return {kLampX + s * (sx - kLampX), kLampY + s * (sy - kLampY)};
}

bool inShadow(double x, double y) {
  const glm::dvec2 lo = shadowCorner(-0.5, -0.5), hi = shadowCorner(0.5, 0.5);
  return x > lo.x && x < hi.x && y > lo.y && y < hi.y;
}

/// B = rho E, E = I h / r^3 outside the shadow, 0 inside (the square is black: no bounce).
double analyticB(double x, double y) {
  if (inShadow(x, y)) return 0.0;
  const double dx = x - kLampX, dy = y - kLampY, r2 = dx * dx + dy * dy + kLampZ * kLampZ;
  return kRho * kIntensity * kLampZ / (r2 * std::sqrt(r2));
}

TEST(ShadowConstraints, FloorEdgesFollowTheAnalyticShadowBoundary) {
  auto scene = prepareScene(squareOverFloor());
  ElementMeshOptions o;
  o.maxElementArea = 0.05;
  o.shadowConstraints = true;
  const ElementMesh mesh(*scene, o);
  // The four sides of the shadow: the length of floor leaf edges lying on each (both ends
  // within 1e-6 relative of the line and inside the side), counted once per pair of leaves.
  const glm::dvec2 c[4] = {shadowCorner(-0.5, -0.5), shadowCorner(0.5, -0.5), shadowCorner(0.5, 0.5),
                           shadowCorner(-0.5, 0.5)};
  for (int side = 0; side < 4; ++side) {
    const glm::dvec2 a = c[side], b = c[(side + 1) % 4], d = b - a;
    const double len = glm::length(d);
    double covered = 0.0;
    for (int32_t l : mesh.collectLeaves()) {
      const ElementNode& e = mesh.node(l);
      if (e.shape != 0) continue;
      for (int k = 0; k < 3; ++k) {
        const glm::dvec2 p(e.p[k].x, e.p[k].y), q(e.p[(k + 1) % 3].x, e.p[(k + 1) % 3].y);
        auto onSide = [&](const glm::dvec2& x) {
          const double cross = (d.x * (x.y - a.y) - d.y * (x.x - a.x)) / len;
          const double along = glm::dot(x - a, d) / (len * len);
          return std::abs(cross) <= 1e-6 * len && along > -1e-6 && along < 1.0 + 1e-6;
        };
        if (onSide(p) && onSide(q))
          covered += 0.5 * glm::length(q - p);  // each edge has a leaf on either side
      }
    }
    std::printf("[measured] shadow side %d: length %.6f, covered by element edges %.6f\n", side, len,
                covered);
    EXPECT_NEAR(covered, len, 1e-5 * len) << "side " << side;
  }
  // Without the constraints the element edges do not follow it.
  o.shadowConstraints = false;
  const ElementMesh plain(*scene, o);
  int onFirstSide = 0;
  for (int32_t l : plain.collectLeaves()) {
    const ElementNode& e = plain.node(l);
    for (int k = 0; k < 3; ++k) {
      const glm::dvec2 a = c[0], d = c[1] - c[0];
      const glm::dvec2 p(e.p[k].x, e.p[k].y);
      onFirstSide += std::abs(d.x * (p.y - a.y) - d.y * (p.x - a.x)) <= 1e-6 * glm::dot(d, d);
    }
  }
  EXPECT_EQ(onFirstSide, 0);
}

TEST(ShadowConstraints, FlatDisplayErrorNearTheShadowEdgeDrops) {
  auto scene = prepareScene(squareOverFloor());
  // Off at 512 and at 2048 elements (more than the constrained mesh has), on at 512.
  double rms[3];
  size_t elements[3];
  for (int run = 0; run < 3; ++run) {
    const int on = run == 1;
    RadiosityOptions o;
    o.method = RadiosityMethod::Progressive;
    o.elementBudget = run == 2 ? 2048 : 512;
    o.lampSamples = 64;
    o.threads = 2;
    o.shadowConstraints = on != 0;
    RunStats stats;
    const auto sol = solveRadiosity(*scene, o, nullptr, stats);
    elements[run] = sol->elementCount();
    // Points within 0.15 m of the shadow boundary (a 200 x 200 grid over the floor).
    double se = 0.0;
    int n = 0;
    const glm::dvec2 lo = shadowCorner(-0.5, -0.5), hi = shadowCorner(0.5, 0.5);
    for (int iy = 0; iy < 200; ++iy)
      for (int ix = 0; ix < 200; ++ix) {
        const double x = -2.0 + 4.0 * (ix + 0.5) / 200, y = -2.0 + 4.0 * (iy + 0.5) / 200;
        const double dOut = std::max({lo.x - x, x - hi.x, lo.y - y, y - hi.y});
        const double dIn = std::min({x - lo.x, hi.x - x, y - lo.y, hi.y - y});
        const double dist = inShadow(x, y) ? dIn : dOut;
        if (std::abs(dist) > 0.15) continue;
        SurfacePoint sp;
        Hit h;
        h.shape = 0;
        for (uint32_t prim = 0; prim < 2; ++prim) {
          const Vec2 b = sol->mesh().baryOf(0, prim, Vec3(float(x), float(y), 0.0f));
          if (b.x < 0 || b.y < 0 || b.x + b.y > 1) continue;
          h.prim = prim, h.b1 = b.x, h.b2 = b.y, h.t = 1.0f;
        }
        const double v = sol->radiosity(scene->surfacePoint(h), true, Shading::Flat)[0];
        se += (v - analyticB(x, y)) * (v - analyticB(x, y));
        ++n;
      }
    rms[run] = std::sqrt(se / n);
    std::printf(
        "[measured] shadowConstraints %d: %zu elements, RMS error near the shadow edge %.4f (lit %.3f)\n", on,
        elements[run], rms[run], analyticB(1.9, 1.9));
  }
  // Measured RMS error (lit floor ~0.25): off 0.175 at 512 elements and 0.128 at 2048,
  // on 0.080 at 1421 elements (the CDT's triangles along the shadow are patches of their
  // own). Asserted: on < half of off at the same budget, and below off with more elements.
  EXPECT_LT(rms[1], 0.5 * rms[0]);
  EXPECT_LT(rms[1], rms[2]);
  EXPECT_LT(elements[1], elements[2]);
}

/// Largest B (any channel, either side) of the leaves at y = 0 inside the footprint of the
/// box of scenes/hard/box_on_floor.json: the floor under it and its bottom, in full contact.
double maxUnderTheBox(const RadiositySolution& sol) {
  double mx = 0.0;
  for (int32_t l : sol.leaves()) {
    const Vec3 c = sol.mesh().node(l).centroid();
    if (std::abs(c.y) > 1e-4f || std::abs(c.x) >= 0.5f || std::abs(c.z) >= 0.5f) continue;
    for (int side = 0; side < 2; ++side)
      for (int k = 0; k < 3; ++k) mx = std::max(mx, double(sol.values(l, side).total[k]));
  }
  return mx;
}

TEST(ShadowConstraints, NoLightUnderABoxStandingOnTheFloorWithEverySolver) {
  // The point lamp's shadow edges of the box fall on the floor and the room's walls; the
  // floor under the box (in contact with its bottom) must stay exactly dark, as it does
  // with the constraints off. Measured before the fix: hierarchical (clustered) 0.0069 at
  // budget 128 and 0.0071 at 1024 (one visible fraction per cluster pair lit the inside
  // of the two-sided box, which the floor under it sees); unclustered, dense and
  // progressive 0. With partly visible cluster links split (and cluster shadow rays
  // reaching their targets): 0 in every case. Asserted <= 1e-6 like
  // HardContact.RadiosityNoLightUnderABoxStandingOnTheFloor.
  const auto scene = prepareScene(loadScene(RADRAY_SOURCE_DIR "/scenes/hard/box_on_floor.json"));
  struct Case {
    RadiosityMethod method;
    int budget;
    bool clustering;
  };
  for (const Case& c :
       {Case{RadiosityMethod::Hierarchical, 128, true}, Case{RadiosityMethod::Hierarchical, 1024, true},
        Case{RadiosityMethod::Hierarchical, 128, false}, Case{RadiosityMethod::Dense, 128, true},
        Case{RadiosityMethod::Progressive, 128, true}}) {
    RadiosityOptions o;
    o.method = c.method;
    o.elementBudget = c.budget;
    o.clustering = c.clustering;
    o.shadowConstraints = true;
    o.threads = 2;
    RunStats stats;
    const auto sol = solveRadiosity(*scene, o, nullptr, stats);
    const double mx = maxUnderTheBox(*sol);
    std::printf(
        "[measured] box_on_floor shadowConstraints method %d budget %d clustering %d: %zu elements, "
        "%llu links, max B under the box %.3g\n",
        static_cast<int>(c.method), c.budget, int(c.clustering), sol->elementCount(),
        static_cast<unsigned long long>(sol->linkCount()), mx);
    EXPECT_LE(mx, 1e-6) << static_cast<int>(c.method) << " " << c.budget << " " << c.clustering;
  }
}

}  // namespace
}  // namespace radray
