// Extended form factors (perfect mirrors in the solve, SpecularImages) and the light at
// infinity in the solve, against closed forms: a point lamp seen in a planar mirror
// (k_r I cos / d_virtual^2), an area emitter seen in a mirror (the corner formula for a
// parallel rectangle, KNOWN-ANSWERS.md), a lamp in a corner reflector (three images, one
// of them k_r^2), occlusion of the reflected path, and a floor under a sky gradient, a
// lat-long map and a perfect mirror under uniform ambient light.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "radiosity/form_factor.h"
#include "radiosity/radiosity.h"
#include "radiosity/specular_images.h"
#include "tests/raytrace/scene_builder.h"

namespace radray {
namespace {

constexpr double kPiD = 3.14159265358979323846;

/// A rectangle [-sx, sx] x [-sy, sy] in its local z = 0 (normal +z), then `m`.
ShapeDesc& addRect(SceneDesc& d, const std::string& id, double sx, double sy, const DMat4& m, int mat) {
  return test::addShape(d, id, makeRectangle(), m * test::scaleMatrix(sx, sy, 1.0), mat);
}

RadiosityOptions denseOptions(int budget) {
  RadiosityOptions o;
  o.method = RadiosityMethod::Dense;
  o.elementBudget = budget;
  o.tolerance = 1e-6;
  o.threads = 2;
  o.mirrorPasses = 0;  // L S D only: nothing diffuse to see in the mirror here
  return o;
}

/// Area average over element `n` of f(x) (7-point rule on 4^3 sub-triangles).
template <class F>
Rgb elementAverage(const ElementNode& n, F f) {
  Rgb sum(0.0f);
  std::vector<std::array<DVec3, 3>> tris{{DVec3(n.p[0]), DVec3(n.p[1]), DVec3(n.p[2])}};
  for (int s = 0; s < 3; ++s) {
    std::vector<std::array<DVec3, 3>> next;
    for (const auto& t : tris) {
      const DVec3 a = 0.5 * (t[0] + t[1]), b = 0.5 * (t[1] + t[2]), c = 0.5 * (t[2] + t[0]);
      next.push_back({t[0], a, c});
      next.push_back({a, t[1], b});
      next.push_back({c, b, t[2]});
      next.push_back({a, b, c});
    }
    tris.swap(next);
  }
  const TriangleRule& rule = triangleRule(7);
  for (const auto& t : tris)
    for (size_t q = 0; q < rule.points.size(); ++q) {
      const glm::dvec3& l = rule.points[q];
      sum += static_cast<float>(rule.weights[q]) * f(l.x * t[0] + l.y * t[1] + l.z * t[2]);
    }
  return sum / static_cast<float>(tris.size());
}

/// Leaves of shape `shape`, front side.
std::vector<int32_t> leavesOf(const RadiositySolution& sol, uint32_t shape) {
  std::vector<int32_t> out;
  for (int32_t e : sol.leaves())
    if (sol.mesh().node(e).shape == shape) out.push_back(e);
  return out;
}

const Rgb kKr(0.9f, 0.6f, 0.3f);  // per channel, so attenuation and k_r^2 are visible

TEST(SpecularTransfer, PointLampInAPlanarMirrorGivesKrICosOverVirtualDistanceSquared) {
  // Mirror z = 0 (facing +z), lamp at (0, 0, 1), receiver at z = 2 facing down, beside
  // the lamp. Virtual lamp (0, 0, -1): E = k_r I * 3 / d^3, d = |x - (0, 0, -1)|.
  SceneDesc d;
  const int mirror = test::addMaterial(d, "mirror", Rgb(0.0f), Rgb(0.0f), 0.0f, kKr);
  const int white = test::addMaterial(d, "white", Rgb(0.5f));
  addRect(d, "mirror", 3, 3, DMat4(1.0), mirror);
  addRect(d, "receiver", 0.5, 0.5,
          test::translateMatrix(1.5, 0, 2) * glm::rotate(DMat4(1.0), kPiD, DVec3(1, 0, 0)), white);
  LightDesc lamp;
  lamp.position = DVec3(0, 0, 1);
  lamp.intensity = Rgb(10.0f);
  d.lights.push_back(lamp);
  const auto scene = prepareScene(d);
  RunStats stats;
  const auto sol = solveRadiosity(*scene, denseOptions(64), nullptr, stats);
  const auto leaves = leavesOf(*sol, 1);
  ASSERT_GE(leaves.size(), 8u);
  double worst = 0.0, worstDirect = 0.0;
  for (int32_t e : leaves) {
    const ElementNode& n = sol->mesh().node(e);
    ASSERT_LT(n.n.z, -0.99f);  // the front faces the mirror
    const SideValues& v = sol->values(e, 0);
    const Rgb mirrorPart = (v.total - v.direct - v.emitted) / 0.5f;
    const Rgb expected = elementAverage(n, [&](const DVec3& x) {
      const DVec3 dv = x - DVec3(0, 0, -1);
      const double dist = glm::length(dv);
      return kKr * static_cast<float>(10.0 * 3.0 / (dist * dist * dist));
    });
    const Rgb expectedDirect = elementAverage(n, [&](const DVec3& x) {
      const double dist = glm::length(x - DVec3(0, 0, 1));
      return Rgb(static_cast<float>(10.0 * 1.0 / (dist * dist * dist)));
    });
    for (int c = 0; c < 3; ++c) {
      worst = std::max(worst, std::abs(mirrorPart[c] / expected[c] - 1.0));
      worstDirect = std::max(worstDirect, std::abs(v.direct[c] / 0.5 / expectedDirect[c] - 1.0));
    }
  }
  std::printf("point lamp: worst element %.3g through the mirror, %.3g direct\n", worst, worstDirect);
  // Measured: 2.6e-3 through the mirror and 7.8e-3 direct (the element averages of 16
  // jittered points of smooth functions; the direct one varies 8x over the receiver).
  EXPECT_LT(worst, 1e-2);
  EXPECT_LT(worstDirect, 2e-2);
}

TEST(SpecularTransfer, AreaEmitterInAPlanarMirrorMatchesTheParallelRectangleFormula) {
  // Mirror z = 0; emitter [-0.25, 0.25]^2 at z = 1 facing down; receiver x in [1, 1.5],
  // |y| <= 0.25 at z = 0.5 facing down (its front sees no emitter, only the mirror). The
  // emitter's image at z = -1 is parallel to the receiver, 1.5 below it:
  // E = k_r pi L_e F, F by the corner formula with signed corner rectangles.
  SceneDesc d;
  const int mirror = test::addMaterial(d, "mirror", Rgb(0.0f), Rgb(0.0f), 0.0f, kKr);
  const int white = test::addMaterial(d, "white", Rgb(0.5f));
  const int black = test::addMaterial(d, "lamp", Rgb(0.0f));
  const DMat4 down = glm::rotate(DMat4(1.0), kPiD, DVec3(1, 0, 0));
  addRect(d, "mirror", 3, 3, DMat4(1.0), mirror);
  addRect(d, "emitter", 0.25, 0.25, test::translateMatrix(0, 0, 1) * down, black).emission = Rgb(2.0f);
  addRect(d, "receiver", 0.25, 0.25, test::translateMatrix(1.25, 0, 0.5) * down, white);
  const auto scene = prepareScene(d);
  RunStats stats;
  const auto sol = solveRadiosity(*scene, denseOptions(96), nullptr, stats);
  auto corner = [](double a, double b, double c) {  // KNOWN-ANSWERS.md, signed extents
    const double A = std::abs(a) / c, B = std::abs(b) / c;
    const double f = (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
                      B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B))) /
                     (2 * kPiD);
    return (a < 0 ? -1.0 : 1.0) * (b < 0 ? -1.0 : 1.0) * f;
  };
  const auto leaves = leavesOf(*sol, 2);
  ASSERT_GE(leaves.size(), 4u);
  double worst = 0.0;
  for (int32_t e : leaves) {
    const ElementNode& n = sol->mesh().node(e);
    const SideValues& v = sol->values(e, 0);
    EXPECT_EQ(v.direct, Rgb(0.0f));
    const Rgb expected = elementAverage(n, [&](const DVec3& x) {
      const double x0 = -0.25 - x.x, x1 = 0.25 - x.x, y0 = -0.25 - x.y, y1 = 0.25 - x.y, c = 1.5;
      const double f = corner(x1, y1, c) - corner(x0, y1, c) - corner(x1, y0, c) + corner(x0, y0, c);
      return kKr * static_cast<float>(kPiD * 2.0 * f);
    });
    const Rgb got = v.total / 0.5f;
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(got[c] / expected[c] - 1.0));
  }
  std::printf("area emitter: worst element %.3g\n", worst);
  // Measured: 3.8e-3 (the element average from 16 jittered points).
  EXPECT_LT(worst, 1e-2);
}

/// The corner reflector of the next tests: mirrors z = 0 (x in [0, 4]) and x = 0
/// (z in [0, 4]), a point lamp at (1, 0, 1), a receiver square around (2.25, 0, 3)
/// facing the corner.
SceneDesc cornerReflector(bool blocker) {
  SceneDesc d;
  const int mirror = test::addMaterial(d, "mirror", Rgb(0.0f), Rgb(0.0f), 0.0f, kKr);
  const int white = test::addMaterial(d, "white", Rgb(0.5f));
  addRect(d, "floor mirror", 2, 2, test::translateMatrix(2, 0, 0), mirror);
  addRect(d, "wall mirror", 2, 2,
          test::translateMatrix(0, 0, 2) * glm::rotate(DMat4(1.0), kPiD / 2, DVec3(0, 1, 0)), mirror);
  addRect(d, "receiver", 0.25, 0.25,
          test::translateMatrix(2.25, 0, 3) * glm::rotate(DMat4(1.0), -0.75 * kPiD, DVec3(0, 1, 0)), white);
  if (blocker)  // a plate just above the floor mirror, under everything else
    addRect(d, "plate", 2, 2, test::translateMatrix(2.05, 0, 0.05), test::addMaterial(d, "black", Rgb(0.0f)));
  LightDesc lamp;
  lamp.position = DVec3(1, 0, 1);
  lamp.intensity = Rgb(10.0f);
  d.lights.push_back(lamp);
  return d;
}

TEST(SpecularTransfer, CornerReflectorShowsThreeImagesOneOfThemTwiceAttenuated) {
  const auto scene = prepareScene(cornerReflector(false));
  const SpecularImages images(*scene, 2);
  EXPECT_EQ(images.facetCount(), 8u);  // 2 rectangles x 2 triangles x 2 sides
  Pcg32 rng(7);
  const Vec3 n = glm::normalize(Vec3(-1, 0, -1));
  // Images: (1, 0, -1) and (-1, 0, 1) through one mirror, (-1, 0, -1) through both.
  struct Image {
    DVec3 p;
    int bounces;
  };
  const Image imgs[3] = {{{1, 0, -1}, 1}, {{-1, 0, 1}, 1}, {{-1, 0, -1}, 2}};
  double worst = 0.0;
  for (int k = 0; k < 20; ++k) {
    Hit h = test::randomHit(*scene, 2, rng);
    const SurfacePoint sp = scene->surfacePoint(h);
    ASSERT_GT(glm::dot(sp.ng, n), 0.99f);
    uint64_t rays = 0;
    const Rgb got = images.irradiance(sp, sp.ng, rng, 4, rays);
    Rgb expected(0.0f);
    for (const Image& im : imgs) {
      const DVec3 dv = im.p - DVec3(sp.p);
      const double dist = glm::length(dv);
      const double c = glm::dot(DVec3(n), dv) / dist;
      expected += (im.bounces == 2 ? kKr * kKr : kKr) * static_cast<float>(10.0 * c / (dist * dist));
    }
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(got[c] / expected[c] - 1.0));
    EXPECT_GT(rays, 0u);
  }
  EXPECT_LT(worst, 1e-4);  // exact up to float rounding
  // One bounce only: the k_r^2 image is gone.
  const SpecularImages single(*scene, 1);
  Hit h = test::randomHit(*scene, 2, rng);
  const SurfacePoint sp = scene->surfacePoint(h);
  uint64_t rays = 0;
  const Rgb got = single.irradiance(sp, sp.ng, rng, 4, rays);
  Rgb expected(0.0f);
  for (int i = 0; i < 2; ++i) {
    const DVec3 dv = imgs[i].p - DVec3(sp.p);
    const double dist = glm::length(dv);
    expected += kKr * static_cast<float>(10.0 * glm::dot(DVec3(n), dv) / dist / (dist * dist));
  }
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], expected[c], 1e-4 * expected[c]);
}

TEST(SpecularTransfer, BlockedReflectedPathsSendNothing) {
  // A plate over the floor mirror: the images through it (and the double image, whose
  // path touches it) are shadowed; the wall mirror's image (-1, 0, 1) alone remains.
  const auto scene = prepareScene(cornerReflector(true));
  const SpecularImages images(*scene, 2);
  Pcg32 rng(3);
  for (int k = 0; k < 10; ++k) {
    const SurfacePoint sp = scene->surfacePoint(test::randomHit(*scene, 2, rng));
    uint64_t rays = 0;
    const Rgb got = images.irradiance(sp, sp.ng, rng, 4, rays);
    const DVec3 dv = DVec3(-1, 0, 1) - DVec3(sp.p);
    const double dist = glm::length(dv);
    const Rgb expected = kKr * static_cast<float>(10.0 * glm::dot(glm::normalize(DVec3(-1, 0, -1)), dv) /
                                                  dist / (dist * dist));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], expected[c], 1e-4 * expected[c]);
  }
}

TEST(SpecularTransfer, NoMirrorBouncesLeavesTheMirrorBlack) {
  const auto scene = prepareScene(cornerReflector(false));
  RadiosityOptions o = denseOptions(64);
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  o.mirrorBounces = 0;
  RunStats stats0;
  const auto sol0 = solveRadiosity(*scene, o, nullptr, stats0);
  for (int32_t e : leavesOf(*sol0, 2)) {
    const SideValues& v = sol0->values(e, 0);
    EXPECT_EQ(v.total, v.direct);  // only the lamp's direct light
  }
  for (int32_t e : leavesOf(*sol, 2)) {
    const SideValues& v = sol->values(e, 0);
    EXPECT_GT(v.total.x, 1.5f * v.direct.x);  // the three images add more than half again
  }
}

/// A 2 x 2 floor (normal +z, albedo 0.5) under the light at infinity `env` (and uniform
/// ambient `ambient`), alone.
SceneDesc openFloor(const EnvironmentDesc& env, Rgb ambient) {
  SceneDesc d;
  addRect(d, "floor", 1, 1, DMat4(1.0), test::addMaterial(d, "white", Rgb(0.5f)));
  d.environment = env;
  d.render.ambient = ambient;
  return d;
}

TEST(SpecularTransfer, SkyGradientLightsAnOpenFloorByItsCosineWeightedMean) {
  // B = rho * pi * (1/pi) integral L cos = rho * (ground + (sky - ground)(1 + 2/3)/2) * pi
  // for an up-facing floor that sees the whole upper hemisphere.
  EnvironmentDesc env;
  env.type = EnvironmentType::Gradient;
  env.sky = Rgb(0.6f, 0.5f, 0.4f);
  env.ground = Rgb(0.1f);
  env.up = DVec3(0, 0, 1);
  const auto scene = prepareScene(openFloor(env, Rgb(0.0f)));
  RunStats stats;
  for (RadiosityMethod m : {RadiosityMethod::Dense, RadiosityMethod::Hierarchical}) {
    RadiosityOptions o = denseOptions(16);
    o.method = m;
    const auto sol = solveRadiosity(*scene, o, nullptr, stats);
    const Rgb expected = 0.5f * float(kPiD) * (env.ground + (env.sky - env.ground) * (5.0f / 6.0f));
    double worst = 0.0;
    for (int32_t e : leavesOf(*sol, 0))
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(double(sol->values(e, 0).total[c]) / expected[c] - 1));
    std::printf("gradient, %s: worst element %.3g\n", m == RadiosityMethod::Dense ? "dense" : "hierarchical",
                worst);
    for (int32_t e : leavesOf(*sol, 0)) {
      const SideValues& v = sol->values(e, 0);
      // Measured: worst element 5.0e-3 (dense), 5.8e-3 (hierarchical): 64 stratified
      // cosine rays of a smooth gradient.
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(v.total[c], expected[c], 1.5e-2 * expected[c]);
      EXPECT_EQ(v.direct, Rgb(0.0f));  // the light at infinity's first bounce is the solution's
    }
  }
}

TEST(SpecularTransfer, LatLongMapLightsAnOpenFloorByItsIntegral) {
  // A map with a bright spot: importance sampling and the cosine rays, combined.
  auto img = std::make_shared<EnvironmentImage>();
  img->width = 64;
  img->height = 32;
  img->rgb.assign(64 * 32 * 3, 0.2f);
  for (int y = 6; y < 9; ++y)
    for (int x = 20; x < 24; ++x)
      for (int c = 0; c < 3; ++c) img->rgb[(y * 64 + x) * 3 + c] = c == 0 ? 40.0f : 20.0f;
  EnvironmentDesc env;
  env.type = EnvironmentType::Map;
  env.image = img;
  // The map's zenith (+y) to the world's +z.
  env.toWorld = glm::rotate(DMat4(1.0), kPiD / 2, DVec3(1, 0, 0));
  const auto scene = prepareScene(openFloor(env, Rgb(0.0f)));
  // Reference: integral L(w) cos over the upper hemisphere by a fine midpoint rule.
  Rgb e(0.0f);
  const int nt = 400, np = 800;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const double th = (i + 0.5) / nt * kPiD / 2, ph = (j + 0.5) / np * 2 * kPiD;
      const Vec3 w(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)),
                   float(std::cos(th)));
      e += scene->environment.radiance(w) *
           float(std::cos(th) * std::sin(th) * (kPiD / 2 / nt) * (2 * kPiD / np));
    }
  RadiosityOptions o = denseOptions(16);
  o.ambientRays = 1024;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  double mean[3] = {0, 0, 0}, area = 0.0;
  double worst = 0.0;
  for (int32_t e2 : leavesOf(*sol, 0)) {
    const double a = sol->mesh().node(e2).area;
    const Rgb v = sol->values(e2, 0).total / 0.5f;
    for (int c = 0; c < 3; ++c) {
      mean[c] += a * v[c];
      worst = std::max(worst, std::abs(v[c] / e[c] - 1.0));
    }
    area += a;
  }
  std::printf("map: floor mean %.4f %.4f %.4f, reference %.4f %.4f %.4f, worst element %.3g\n",
              mean[0] / area, mean[1] / area, mean[2] / area, e.x, e.y, e.z, worst);
  // Measured: floor mean 1.1e-2 high, worst element 6.7e-2 (1024 cosine + 1024
  // map-sampled rays each; the bilinear map leaks the spot into neighbouring pixels that
  // the piecewise-constant sampler draws rarely, so cosine rays carry them at high
  // variance); with 4096 rays the mean is 6e-3 high, worst element 3.5e-2.
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c] / area, e[c], 0.025 * e[c]);
  EXPECT_LT(worst, 0.15);
}

/// The open floor under a uniform sky of 0.3 with a k_r = 1 mirror wall standing across
/// it at x = 0 (half sizes hw along z, hh along y).
SceneDesc floorWithMirrorWall(double hw, double hh) {
  SceneDesc d = openFloor(EnvironmentDesc{}, Rgb(0.3f));
  addRect(d, "mirror", hw, hh,
          test::translateMatrix(0, 0, 0.5) * glm::rotate(DMat4(1.0), kPiD / 2, DVec3(0, 1, 0)),
          test::addMaterial(d, "mirror", Rgb(0.0f), Rgb(0.0f), 0.0f, Rgb(1.0f)));
  return d;
}

TEST(SpecularTransfer, AMapsSunIsDirectLightForTheRayPassAndTheRestOfTheSkyIndirect) {
  // A map with a sun (one 400 texel in a 0.2 sky: Environment::hasSun): the floor's
  // straight sunlight goes to the solution's "direct" (the hybrid computes it per pixel,
  // with sharp shadows), the rest of the sky stays indirect. Against a midpoint rule of
  // sunRadiance and skyRadiance times cos over the upper hemisphere. The solve lights
  // with the sun's moment (Environment::sunIrradiance) times the visibility of a drawn
  // direction: on the open floor no noise, measured 1.9120 against 1.9122 (a draw of
  // sunRadiance cos / pdf per point was 1.9690 at 16 points an element, 1.9052 at 256).
  EnvironmentDesc env;
  env.type = EnvironmentType::Map;
  env.image = test::skyWithSun();
  env.toWorld = glm::rotate(DMat4(1.0), kPiD / 2, DVec3(1, 0, 0));  // the map's zenith (+y) to +z
  const auto scene = prepareScene(openFloor(env, Rgb(0.0f)));
  ASSERT_TRUE(scene->environment.hasSun());
  double eSun = 0.0, eSky = 0.0;
  const int nt = 800, np = 1600;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const double th = (i + 0.5) / nt * kPiD / 2, ph = (j + 0.5) / np * 2 * kPiD;
      const Vec3 w(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)),
                   float(std::cos(th)));
      const double dw = std::cos(th) * std::sin(th) * (kPiD / 2 / nt) * (2 * kPiD / np);
      eSun += scene->environment.sunRadiance(w).x * dw;
      eSky += scene->environment.skyRadiance(w).x * dw;
    }
  RadiosityOptions o = denseOptions(16);
  o.ambientRays = 1024;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  double direct = 0.0, indirect = 0.0, area = 0.0;
  for (int32_t e : leavesOf(*sol, 0)) {
    const double a = sol->mesh().node(e).area;
    const SideValues& v = sol->values(e, 0);
    direct += a * v.direct.x / 0.5;
    indirect += a * (v.total.x - v.direct.x) / 0.5;
    area += a;
  }
  direct /= area, indirect /= area;
  std::printf("[measured] sun %.4f (quadrature %.4f), sky %.4f (quadrature %.4f)\n", direct, eSun, indirect,
              eSky);
  ASSERT_GT(eSun, 2.0 * eSky);  // the sun holds most of the light here
  EXPECT_NEAR(direct, eSun, 2e-3 * eSun);
  EXPECT_NEAR(indirect, eSky, 0.03 * eSky);
}

TEST(SpecularTransfer, PerfectMirrorUnderUniformAmbientIsInvisibleToTheFloor) {
  // A white furnace in the open: a k_r = 1 mirror wall standing across the floor reflects
  // the uniform sky (every reflected ray still rises and escapes), so the floor receives
  // pi L_a everywhere, as if the wall were not there, with the D S D pass too (it must
  // add nothing: the floor never sees itself in the wall). Without extended transfer
  // the wall shadows the sky.
  const auto scene = prepareScene(floorWithMirrorWall(0.5, 1.0));
  RadiosityOptions o = denseOptions(32);
  o.mirrorPasses = 1;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  EXPECT_EQ(stats.counter("radiosity.mirror_passes"), 1u);
  const float expected = 0.5f * float(kPiD) * 0.3f;
  for (int32_t e : leavesOf(*sol, 0)) EXPECT_NEAR(sol->values(e, 0).total.x, expected, 1e-5f * expected);
  o.mirrorBounces = 0;
  const auto black = solveRadiosity(*scene, o, nullptr, stats);
  float darkest = expected;
  for (int32_t e : leavesOf(*black, 0)) darkest = std::min(darkest, black->values(e, 0).total.x);
  EXPECT_LT(darkest, 0.8f * expected);  // next to the wall, a black wall hides a quarter of the sky or more
}

TEST(SpecularTransfer, AGroundPlaneFarBeyondTheSceneDoesNotDiluteTheMirrorsShare) {
  // Issue 17: the pre-pass decision weighed the mirrors' and lobes' area against the
  // whole scene's, and the classroom's 48,800 m^2 ground made its chairs' lobes and
  // metal frames 0.11 % of the light: their interreflection was left out and the room
  // rendered 13 % dark. The shares now count areas as the element budget does (a face
  // far larger than the rest only near them; ElementMesh::budgetArea). Here: the floor
  // with a 0.4 x 0.5 m mirror and 18 small boxes (220 faces: the ground's two are
  // outliers above the 99th percentile), alone and on a 400 m ground plane.
  double shares[2] = {0.0, 0.0};
  uint64_t passes[2] = {0, 0};
  for (int ground = 0; ground < 2; ++ground) {
    SceneDesc d = floorWithMirrorWall(0.2, 0.25);
    const int grey = test::addMaterial(d, "grey", Rgb(0.5f));
    for (int i = 0; i < 18; ++i)
      test::addShape(d, "box" + std::to_string(i), makeBox(),
                     test::translateMatrix(-0.6 + 0.3 * (i % 3), -0.8 + 0.3 * (i / 3), 0.05) *
                         test::scaleMatrix(0.05, 0.05, 0.05),
                     grey);
    if (ground) addRect(d, "ground", 200, 200, test::translateMatrix(0, 0, -0.01), grey);
    const auto scene = prepareScene(d);
    RadiosityOptions o;  // hierarchical: the boxes' contact lines make too many patches for dense
    o.elementBudget = 64;
    o.threads = 2;
    o.mirrorPasses = 1;
    RunStats stats;
    solveRadiosity(*scene, o, nullptr, stats);
    shares[ground] = stats.counter("radiosity.specular_share_ppm") * 1e-6;
    passes[ground] = stats.counter("radiosity.mirror_passes");
  }
  std::printf("[measured] mirror share without the ground %.4f, on a 400 m ground %.4f\n", shares[0],
              shares[1]);
  // Weighed by the whole area the ground made it 0.2 / 80,000: 2.5e-6.
  EXPECT_GT(shares[1], 0.3 * shares[0]);  // the ground counts near the floor only
  EXPECT_LT(shares[1], shares[0]);
  EXPECT_GT(shares[1], 0.02);
  EXPECT_EQ(passes[0], 1u);
  EXPECT_EQ(passes[1], 1u);
}

TEST(SpecularTransfer, MirrorPrePassRunsWhereMirrorsReflectAShareOfTheLight) {
  // The D S+ D pre-pass serves the diffuse light mirrors pass on; it runs when they
  // reflect at least RadiosityOptions::minSpecularShare (2 %) of what the surfaces
  // reflect (area times albedo), and the decision says so either way. Floor 2 x 2 m,
  // kd 0.5; a k_r = 1 wall of 1 x 2 m: 2 / (2 + 2) = 50 %; of 0.05 x 0.1 m: 0.25 %.
  for (const double side : {1.0, 0.05}) {
    const auto scene = prepareScene(floorWithMirrorWall(0.5 * side, side));
    RadiosityOptions o = denseOptions(32);
    o.mirrorPasses = 1;
    RunStats stats;
    solveRadiosity(*scene, o, nullptr, stats);
    const double mirrorArea = 4.0 * (0.5 * side) * side, expected = mirrorArea / (mirrorArea + 4.0 * 0.5);
    EXPECT_NEAR(stats.counter("radiosity.specular_share_ppm") * 1e-6, expected, 1e-5) << side;
    std::string decision;
    for (const auto& [name, text] : stats.decisions)
      if (name == "mirror pre-pass") decision = text;
    if (expected >= 0.02) {
      EXPECT_EQ(stats.counter("radiosity.mirror_passes"), 1u);
      EXPECT_EQ(decision.rfind("modelled: mirrors and glossy lobes reflect 50 % of the light", 0), 0u)
          << decision;
    } else {
      EXPECT_EQ(stats.counter("radiosity.mirror_passes"), 0u);
      EXPECT_EQ(decision.rfind("skipped: mirrors and glossy lobes reflect 0.25 % of the light", 0), 0u)
          << decision;
    }
  }
  // A glossy lobe counts by its directional albedo over cosine-weighted incidence,
  // here against a quadrature of the lobe (an energy-normalised Blinn-Phong, k_s 0.5,
  // n_s 20) on a 512 x 2048 (theta, phi) grid at each of the 8 incidence angles.
  SceneDesc d = openFloor(EnvironmentDesc{}, Rgb(0.3f));
  const int glossy = test::addMaterial(d, "glossy", Rgb(0.0f), Rgb(0.5f), 20.0f);
  d.materials[static_cast<size_t>(glossy)].phongNorm = PhongNorm::Energy;
  addRect(d, "glossy", 1, 1, test::translateMatrix(0, 0, 1) * glm::rotate(DMat4(1.0), kPiD, DVec3(1, 0, 0)),
          glossy);
  const auto scene = prepareScene(d);
  RadiosityOptions o = denseOptions(32);
  o.mirrorPasses = 1;
  RunStats stats;
  solveRadiosity(*scene, o, nullptr, stats);
  const double share = stats.counter("radiosity.specular_share_ppm") * 1e-6;
  const Material& m = scene->materials[scene->shapes[1].material];
  double albedo = 0.0;
  const Vec3 n(0.0f, 0.0f, 1.0f);
  for (int a = 0; a < 8; ++a) {
    const double c = std::sqrt((a + 0.5) / 8.0), sn = std::sqrt(1.0 - c * c);
    const Vec3 wo(float(sn), 0.0f, float(c));
    double sum = 0.0;
    constexpr int nt = 512, np = 2048;
    for (int t = 0; t < nt; ++t) {
      const double th = (t + 0.5) / nt * 0.5 * kPiD;
      for (int p = 0; p < np; ++p) {
        const double ph = (p + 0.5) / np * 2.0 * kPiD;
        const Vec3 wi(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)),
                      float(std::cos(th)));
        sum += m.specularCos(n, wo, wi).x * std::sin(th);  // f cos dw, dw = sin dtheta dphi
      }
    }
    albedo += sum * (0.5 * kPiD / nt) * (2.0 * kPiD / np) / 8.0;
  }
  const double expected = 4.0 * albedo / (4.0 * albedo + 2.0);
  std::printf("[specular share] glossy k_s 0.5, n_s 20: albedo %.4f, share %.4f (quadrature %.4f)\n", albedo,
              share, expected);
  EXPECT_NEAR(share, expected, 0.01 * expected);
}

}  // namespace
}  // namespace radray
