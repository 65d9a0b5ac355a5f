// The hybrid's ray pass follows glass like a mirror, through one Fresnel-chosen lobe, to
// the first diffuse hit: the slab known answer T = (1 - R)^2 / (1 - R^2) at normal
// incidence (tests/raytrace/test_glass.cpp has the path tracer's and Whitted's), and the
// radiosity display the same way.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../raytrace/scene_builder.h"
#include "integrate/hybrid.h"
#include "radiosity/radiosity.h"
#include "raytrace/microfacet.h"
#include "raytrace/path.h"

namespace radray {
namespace {

TEST(GlassHybrid, SlabAtNormalIncidenceTransmitsTheKnownAnswer) {
  // A 0.2 m slab of n = 1.5 (a flattened box) at z = 2 over an emitter of radiance 1,
  // seen straight down. No diffuse surface: no solve, and the hybrid's chain alone makes
  // the image. Each sample is 1 or 0, so sigma = sqrt(T (1 - T) / N) = 1.04e-3 at
  // 32 x 32 x 64; measured with seed 5: 0.92485 +- 0.00106 (+1.7 sigma). Bound 4 sigma.
  SceneDesc d;
  MaterialDesc g;
  g.name = "glass";
  g.glass = GlassType::Dielectric;
  g.ior = 1.5f;
  d.materials.push_back(g);
  test::addShape(d, "slab", makeBox(), test::translateMatrix(0, 0, 2) * test::scaleMatrix(10, 10, 0.1), 0);
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  auto& lamp = test::addShape(d, "lamp", makeRectangle(), test::scaleMatrix(10, 10, 1), black);
  lamp.emission = Rgb(1.0f);
  test::lookDown(d, 5.0, 4.0, 32, 32);
  const auto scene = prepareScene(d);
  const HybridIntegrator h(*scene, nullptr, HybridOptions{});
  RunStats stats;
  const Image img = renderImage(*scene, h, test::jobFor(*scene, 64, 5), nullptr, stats);
  double s = 0.0, s2 = 0.0;
  const int n = img.width() * img.height();
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      s += img.at(x, y, 1);
      s2 += double(img.at(x, y, 1)) * img.at(x, y, 1);
    }
  const double mean = s / n, sem = std::sqrt((s2 / n - mean * mean) / (n - 1));
  const double r = 0.04, known = (1 - r) * (1 - r) / (1 - r * r);
  std::printf("slab: hybrid T = %.5f +- %.5f (known %.5f)\n", mean, sem, known);
  EXPECT_NEAR(mean, known, 4.2e-3);
  // The lamp seen through glass is the camera chain's: the reflection term.
  EXPECT_GT(img.at(3, 3, img.channelIndex("reflection.G")), 0.0f);
  EXPECT_EQ(stats.counter("rays.shadow"), 0u);
}

/// A thin pane (ior 1.5) as the next material of `d` (material 0 in the tests below).
void addPaneMaterial(SceneDesc& d) {
  MaterialDesc g;
  g.name = "pane";
  g.glass = GlassType::Thin;
  g.ior = 1.5f;
  d.materials.push_back(g);
}

TEST(GlassHybrid, PointLampLightsTheRoomThroughAThinPane) {
  // A Lambertian plane (k_d 0.5) under a thin pane (ior 1.5) at z = 2, a 10 W/sr point
  // lamp above at (0.5, 0.3, 4), seen straight down through the pane. The solve passes
  // the lamp through the pane too (its direct part), with nothing to interreflect, so the
  // solution's indirect is 0; the ray pass's shadow rays cross the pane (and the closed-form lamp
  // visibility, which would clip the lamp by the pane's triangles, is off), so the image
  // is (1 - R'(0)) k_d I cos / (pi d^2) (1 - R'(theta)). The camera's Fresnel choice at
  // the pane is the noise: over seeds 20-27 the path tracer's same image had sigma 1.8e-3
  // relative (tests/raytrace/test_glass.cpp); measured here with seed 3: 6.0e-4 (0.3
  // sigma). Bound 4 sigma = 7.2e-3.
  SceneDesc d;
  addPaneMaterial(d);
  test::addShape(d, "pane", makeRectangle(), test::translateMatrix(0, 0, 2) * test::scaleMatrix(10, 10, 1),
                 0);
  const int plane = test::addMaterial(d, "plane", Rgb(0.5f));
  test::addShape(d, "plane", makeRectangle(), test::scaleMatrix(10, 10, 1), plane);
  LightDesc lamp;
  lamp.type = LightType::Point;
  lamp.position = DVec3(0.5, 0.3, 4);
  lamp.intensity = Rgb(10.0f);
  d.lights.push_back(lamp);
  test::lookDown(d, 5.0, 4.0, 32, 32);
  const auto scene = prepareScene(d);
  RadiosityOptions o;
  o.elementBudget = 256;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  const HybridIntegrator h(*scene, sol.get(), HybridOptions{});
  const Image img = renderImage(*scene, h, test::jobFor(*scene, 64, 3), nullptr, stats);
  double sumExpected = 0.0, sum = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const Vec3 p = test::pixelOnGround(d, x, y);
      const DVec3 l = DVec3(0.5, 0.3, 4) - DVec3(p);
      const double dist = glm::length(l), cosT = l.z / dist;
      sumExpected += (1.0 - fresnelThinDielectric(1.0f, 1.5f)) * 0.5 * 10.0 * cosT / (M_PI * dist * dist) *
                     (1.0 - fresnelThinDielectric(float(cosT), 1.5f));
      sum += img.at(x, y, 1);
    }
  const double rel = sum / sumExpected - 1.0;
  std::printf("pane room: hybrid mean / closed form - 1 = %.2e\n", rel);
  EXPECT_NEAR(rel, 0.0, 7.2e-3);
}

TEST(GlassHybrid, GatherRaysSeeTheLitCeilingThroughAPane) {
  // A floor (k_d 0.5) at z = 0, a thin pane at z = 1, a ceiling (k_d 0.5) at z = 2 facing
  // down, a 10 W/sr point lamp at z = 1.6 under the ceiling; the camera at z = 0.5 looks
  // down at the floor. The floor's light comes from the ray pass, the direct through the
  // pane by shadow rays and the indirect by the vertex gather, whose rays go on through
  // glass to the lit ceiling. Measured: hybrid 0.38762 (indirect 0.15316), path tracer
  // 0.39523, ratio 0.981. With the pane opaque to the solve (before it read panes:
  // the ceiling unlit by the floor through it) 0.899; without the gather through glass
  // as well 0.593. The rest is the pane's own reflections, which the solve leaves out
  // (it passes 1 - R' and drops R'). Bound: the ratio within 0.02 of 0.98 (both means'
  // noise is under 0.5 % here).
  SceneDesc d;
  addPaneMaterial(d);
  test::addShape(d, "pane", makeRectangle(), test::translateMatrix(0, 0, 1) * test::scaleMatrix(3, 3, 1), 0);
  const int white = test::addMaterial(d, "white", Rgb(0.5f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(3, 3, 1), white);
  test::addShape(d, "ceiling", makeRectangle(),
                 test::translateMatrix(0, 0, 2) * test::scaleMatrix(3, 3, 1) *
                     glm::rotate(DMat4(1.0), M_PI, DVec3(1, 0, 0)),
                 white);
  LightDesc lamp;
  lamp.type = LightType::Point;
  lamp.position = DVec3(0.3, 0.2, 1.6);
  lamp.intensity = Rgb(10.0f);
  d.lights.push_back(lamp);
  test::lookDown(d, 0.5, 4.0, 16, 16);
  const auto scene = prepareScene(d);
  RadiosityOptions o;
  o.elementBudget = 512;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  VertexGatherOptions vg;
  vg.rays = 256;
  HybridOptions ho;
  ho.vertexGather = gatherAtVertices(*scene, *sol, vg);
  const HybridIntegrator h(*scene, sol.get(), ho);
  const Image hi = renderImage(*scene, h, test::jobFor(*scene, 16, 3), nullptr, stats);
  PathIntegrator path(*scene);
  const Image pi = renderImage(*scene, path, test::jobFor(*scene, 1024, 4), nullptr, stats);
  double sh = 0.0, sp = 0.0, si = 0.0;
  const int ind = hi.channelIndex("indirect.G");
  for (int y = 0; y < hi.height(); ++y)
    for (int x = 0; x < hi.width(); ++x) sh += hi.at(x, y, 1), sp += pi.at(x, y, 1), si += hi.at(x, y, ind);
  std::printf("pane gather: hybrid %.5f path %.5f (hybrid indirect %.5f)\n", sh / 256, sp / 256, si / 256);
  EXPECT_GT(si / 256, 0.1);
  EXPECT_NEAR(sh / sp, 0.98, 0.02);
}

TEST(GlassHybrid, TheSkyLightsARoomThroughAGlassRoofInTheSolve) {
  // Issue 18: a thin pane transmits the light at infinity into a room in the radiosity
  // solve. A 2 x 2 x 2 room (k_d 0.6, floor, four walls) under a glass roof (a thin pane,
  // ior 1.5), lit by a uniform sky of radiance 1 only; the camera inside looks down at
  // the floor. With the pane opaque to the solve (before), the solution was black.
  // Measured: radiosity 0.19950, path tracer 0.20626, ratio 0.967: the solve passes the
  // pane's 1 - R' and drops the R' it reflects back into the room. Bound: within 0.05.
  SceneDesc d;
  addPaneMaterial(d);
  test::addShape(d, "roof", makeRectangle(),
                 test::translateMatrix(0, 0, 2) * glm::rotate(DMat4(1.0), M_PI, DVec3(1, 0, 0)), 0);
  const int white = test::addMaterial(d, "white", Rgb(0.6f));
  test::addShape(d, "floor", makeRectangle(), DMat4(1.0), white);
  for (int k = 0; k < 4; ++k)
    test::addShape(d, "wall" + std::to_string(k), makeRectangle(),
                   glm::rotate(DMat4(1.0), k * M_PI / 2, DVec3(0, 0, 1)) * test::translateMatrix(1, 0, 1) *
                       glm::rotate(DMat4(1.0), -M_PI / 2, DVec3(0, 1, 0)),
                   white);
  d.render.ambient = Rgb(1.0f);
  test::lookDown(d, 1.5, 1.6, 16, 16);
  const auto scene = prepareScene(d);
  RadiosityOptions o;
  o.elementBudget = 512;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  const RadiosityDisplayIntegrator r(*scene, sol.get(), RadiosityDisplayOptions{});
  const Image ri = renderImage(*scene, r, test::jobFor(*scene, 4, 3), nullptr, stats);
  PathIntegrator path(*scene);
  const Image pi = renderImage(*scene, path, test::jobFor(*scene, 1024, 4), nullptr, stats);
  double sr = 0.0, sp = 0.0;
  for (int y = 0; y < ri.height(); ++y)
    for (int x = 0; x < ri.width(); ++x) sr += ri.at(x, y, 1), sp += pi.at(x, y, 1);
  std::printf("[measured] glass roof: radiosity %.5f path %.5f ratio %.4f\n", sr / 256, sp / 256, sr / sp);
  EXPECT_GT(sp / 256, 0.1);
  EXPECT_NEAR(sr / sp, 1.0, 0.05);
}

}  // namespace
}  // namespace radray
