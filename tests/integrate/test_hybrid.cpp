// The hybrid pass counts every light path once: known answers, agreement with the
// classic ray tracer on the lamps' direct light, and with the path-traced reference.
#include <gtest/gtest.h>

#include <cmath>

#include "../raytrace/scene_builder.h"
#include "core/metrics.h"
#include "integrate/hybrid.h"
#include "radiosity/radiosity.h"
#include "raytrace/path.h"
#include "raytrace/reference.h"
#include "raytrace/whitted.h"

namespace radray {
namespace {

using test::jobFor;

std::unique_ptr<RadiositySolution> solve(const PreparedScene& scene, int elements) {
  RadiosityOptions o;
  o.elementBudget = elements;
  RunStats stats;
  return solveRadiosity(scene, o, nullptr, stats);
}

/// A closed box [-1,1]^3 of albedo rho whose inside emits E, the camera inside it.
SceneDesc furnaceBox(float rho, float emission) {
  SceneDesc d;
  const int m = test::addMaterial(d, "wall", Rgb(rho));
  auto& box = test::addShape(d, "box", makeBox(), DMat4(1.0), m);
  box.flipNormals = true;
  box.emission = Rgb(emission);
  d.camera.toWorld = lookAtMatrix(DVec3(0.1, -0.2, 0.05), DVec3(0.4, 0.3, 1.0), DVec3(0, 1, 0));
  d.camera.fovDeg = 90.0;
  d.film.width = d.film.height = 16;
  return d;
}

TEST(Hybrid, FurnaceBoxIsEOverOneMinusRho) {
  // L = L_e / (1 - rho) everywhere: emission seen directly + the lamps' direct light
  // (the walls are the lamp) + the solution's interreflection, each counted once.
  for (float rho : {0.5f, 0.9f}) {
    const auto scene = prepareScene(furnaceBox(rho, 1.0f));
    const auto sol = solve(*scene, 600);
    HybridIntegrator h(*scene, sol.get(), HybridOptions{});
    RunStats stats;
    const Image img = renderImage(*scene, h, jobFor(*scene, 64, 3), nullptr, stats);
    const double expected = 1.0 / (1.0 - rho);
    double mean = 0.0;
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x) mean += img.at(x, y, 1);
    mean /= img.width() * img.height();

    // Noise of the lamp samples only (the solution is exact to 1e-3 here): measured
    // |mean - expected| / expected < 0.2% at 64 spp.
    EXPECT_NEAR(mean, expected, 0.005 * expected) << "rho " << rho;
    const int ind = img.channelIndex("indirect.G");
    const int dir = img.channelIndex("direct.G");
    const int emi = img.channelIndex("emission.G");
    EXPECT_NEAR(img.at(8, 8, emi), 1.0, 1e-6);
    // Direct light: rho L_e (the box sees only itself); indirect: the rest.
    EXPECT_NEAR(img.at(8, 8, ind), expected - 1.0 - rho, 0.01 * expected);
    EXPECT_NEAR(img.at(8, 8, dir), rho, 0.1 * rho);
  }
}

TEST(Hybrid, VertexGatherKeepsTheFurnaceAtEOverOneMinusRho) {
  // The gather at the vertices sees only the box: its rays' exact direct light (rho L_e,
  // the walls are the lamp) plus the solution's interreflected rest, so the indirect
  // term stays (1 / (1 - rho) - 1 - rho) L_e: the first bounce not counted twice, the
  // later ones not dropped.
  for (float rho : {0.5f, 0.9f}) {
    const auto scene = prepareScene(furnaceBox(rho, 1.0f));
    const auto sol = solve(*scene, 600);
    VertexGatherOptions vg;
    vg.rays = 64;
    HybridOptions ho;
    ho.vertexGather = gatherAtVertices(*scene, *sol, vg);
    const VertexGatherStats& st = ho.vertexGather->stats();
    EXPECT_EQ(st.points, sol->fans().size());  // one side each: the box's inside
    EXPECT_EQ(st.leafSides, sol->leaves().size());
    EXPECT_GE(st.leafRays, 4u * st.leafSides);
    EXPECT_EQ(st.rays, st.points * 64u + st.leafRays + st.repeatRays);  // and every 16th point again
    EXPECT_GT(st.repeatRays, 0u);
    HybridIntegrator h(*scene, sol.get(), ho);
    RunStats stats;
    const Image img = renderImage(*scene, h, jobFor(*scene, 16, 3), nullptr, stats);
    const double expected = 1.0 / (1.0 - rho);
    const int ind = img.channelIndex("indirect.G");
    double mean = 0.0;
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x) mean += img.at(x, y, ind);
    mean /= img.width() * img.height();
    // Measured within 0.1% of the expected (the direct samples' noise at the vertices).
    EXPECT_NEAR(mean, expected - 1.0 - rho, 0.005 * expected) << "rho " << rho;
  }
}

TEST(Hybrid, VertexGatherIsTheSameOnAnyThreadCount) {
  SceneDesc d = loadScene(std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml");
  PrepareOptions po;
  po.width = po.height = 16;
  const auto scene = prepareScene(d, po);
  auto render = [&](int threads) {
    const auto sol = solve(*scene, 200);
    VertexGatherOptions vg;
    vg.rays = 16;
    vg.seed = 7;
    HybridOptions ho;
    ho.vertexGather = gatherAtVertices(*scene, *sol, vg, RenderContext{ThreadArena(threads)});
    HybridIntegrator h(*scene, sol.get(), ho);
    RunStats stats;
    return renderImage(*scene, h, jobFor(*scene, 2, 1), nullptr, stats);
  };
  const Image a = render(1), b = render(2);
  ASSERT_EQ(a.data().size(), b.data().size());
  for (size_t i = 0; i < a.data().size(); ++i) ASSERT_EQ(a.data()[i], b.data()[i]) << i;
}

TEST(Hybrid, SolveReportsItsResidualPerIteration) {
  const auto scene = prepareScene(furnaceBox(0.9f, 1.0f));
  RadiosityOptions o;
  o.elementBudget = 200;
  o.tolerance = 1e-4;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  ASSERT_EQ(stats.series.size(), 1u);
  EXPECT_EQ(stats.series[0].first, "radiosity.residual");
  const auto& r = stats.series[0].second;
  ASSERT_EQ(r.size(), stats.counter("radiosity.iterations"));
  ASSERT_GE(r.size(), 2u);
  // Hierarchical: gathers until the change falls below the tolerance, in each of its
  // refine-solve rounds (a new round starts a little higher: measured 2.0e-4, then
  // 2.9e-3 after refining, ending at 3.3e-4).
  EXPECT_LT(r.back(), 1e-3);
  EXPECT_LT(r.back(), r.front());
  EXPECT_NE(stats.toJson().find("\"radiosity.residual\": ["), std::string::npos);
}

TEST(Hybrid, AmbientLightIsCountedOnceThroughTheSolution) {
  // An open floor of albedo rho under uniform ambient radiance L_a: L = rho L_a, which
  // the ray pass leaves to the solution (its direct part holds only lamps).
  SceneDesc d;
  const int m = test::addMaterial(d, "floor", Rgb(0.5f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(5, 5, 1), m);
  d.render.ambient = Rgb(0.2f, 0.4f, 0.6f);
  test::lookDown(d, 3.0, 2.0, 8, 8);
  const auto scene = prepareScene(d);
  const auto sol = solve(*scene, 100);
  HybridIntegrator h(*scene, sol.get(), HybridOptions{});
  RunStats stats;
  const Image img = renderImage(*scene, h, jobFor(*scene, 1, 1), nullptr, stats);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.at(x, y, c), 0.5f * d.render.ambient[c], 1e-5);
}

TEST(Hybrid, LampsDirectLightIsTheClassicRayTracersExactly) {
  // The same lamp samples: the hybrid's direct term equals Whitted's bit for bit (with
  // the lamp sampled everywhere; the closed form where an element sees it is
  // tests/integrate/test_lamp_visibility.cpp's).
  SceneDesc d = loadScene(std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml");
  PrepareOptions po;
  po.width = po.height = 24;
  const auto scene = prepareScene(d, po);
  const auto sol = solve(*scene, 300);
  HybridOptions ho;
  ho.closedFormLamps = false;
  HybridIntegrator h(*scene, sol.get(), ho);
  WhittedIntegrator w(*scene);
  RunStats stats;
  const Image a = renderImage(*scene, h, jobFor(*scene, 4, 9), nullptr, stats);
  const Image b = renderImage(*scene, w, jobFor(*scene, 4, 9), nullptr, stats);
  const int da = a.channelIndex("direct.R"), db = b.channelIndex("direct.R");
  const int ea = a.channelIndex("emission.R"), eb = b.channelIndex("emission.R");
  int lit = 0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x)
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(a.at(x, y, da + c), b.at(x, y, db + c)) << x << "," << y;
        ASSERT_EQ(a.at(x, y, ea + c), b.at(x, y, eb + c)) << x << "," << y;
        lit += b.at(x, y, db + c) > 0.0f;
      }
  EXPECT_GT(lit, 600);
}

TEST(Hybrid, CornellBoxAgreesWithThePathTracedReference) {
  SceneDesc d = loadScene(std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml");
  PrepareOptions po;
  po.width = po.height = 32;
  const auto scene = prepareScene(d, po);
  PathOptions popt;
  popt.maxDepth = 64;
  PathIntegrator path(*scene, popt);
  ReferenceOptions ro;
  ro.targetRelMse = 2e-4;
  ro.startSpp = 256;
  RunStats stats;
  const Image ref = renderReference(*scene, path, jobFor(*scene, 1, 11), ro, nullptr, stats);
  const auto sol = solve(*scene, 2000);
  double elements = 0.0;
  for (int gather : {0, 16}) {
    HybridOptions ho;
    ho.gather = gather;
    HybridIntegrator h(*scene, sol.get(), ho);
    const Image img = renderImage(*scene, h, jobFor(*scene, 256, 5), nullptr, stats);
    const double e = relMse(img, ref);
    std::printf("hybrid gather %d: relMSE %.3g against the reference (noise %s)\n", gather, e,
                ref.metadata().at("noise_relmse").c_str());
    EXPECT_LT(e, 5e-3) << "gather " << gather;
    if (gather == 0) elements = e;
  }
  // The gather at the vertices (the pipeline's default) against reading the elements.
  VertexGatherOptions vg;
  vg.seed = 3;
  HybridOptions ho;
  ho.vertexGather = gatherAtVertices(*scene, *sol, vg);
  HybridIntegrator h(*scene, sol.get(), ho);
  const Image img = renderImage(*scene, h, jobFor(*scene, 256, 5), nullptr, stats);
  const double e = relMse(img, ref);
  std::printf("hybrid vertex gather: relMSE %.3g (elements %.3g)\n", e, elements);
  // Measured 4.63e-4 against 5.42e-4 (the reference's noise, 1.3e-4, is in both);
  // deterministic seeds. Since the solve samples flat area lamps into its source terms
  // (elements read directly 4.14e-4) and the vertex gather keeps each leaf's mean:
  // 3.75e-4, 0.906 of the elements'. The 256 x 256 image gains more (docs/hybrid.md).
  EXPECT_LT(e, 0.95 * elements);
}

/// A 4 x 4 floor (z = 0) with a 1 m cube on it under a sky gradient (up +z), or a
/// lat-long map with a bright patch, seen at an angle: diffuse surfaces lit only by the
/// light at infinity, with occlusion (the cube's shadow, the floor-cube corner).
SceneDesc skyScene(bool map) {
  SceneDesc d;
  const int floor = test::addMaterial(d, "floor", Rgb(0.6f, 0.5f, 0.4f));
  const int cube = test::addMaterial(d, "cube", Rgb(0.3f, 0.6f, 0.7f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(2, 2, 1), floor);
  test::addShape(d, "cube", makeBox(), test::translateMatrix(0, 0, 0.5) * test::scaleMatrix(0.5, 0.5, 0.5),
                 cube);
  if (map) {
    auto img = std::make_shared<EnvironmentImage>();
    img->width = 32;
    img->height = 16;
    img->rgb.assign(32 * 16 * 3, 0.3f);
    for (int y = 3; y < 6; ++y)
      for (int x = 4; x < 10; ++x)
        for (int c = 0; c < 3; ++c) img->rgb[(y * 32 + x) * 3 + c] = c == 2 ? 2.0f : 4.0f;
    d.environment.type = EnvironmentType::Map;
    d.environment.image = img;
    d.environment.toWorld = glm::rotate(DMat4(1.0), 3.14159265358979 / 2, DVec3(1, 0, 0));  // zenith +z
  } else {
    d.environment.type = EnvironmentType::Gradient;
    d.environment.sky = Rgb(0.6f, 0.7f, 1.0f);
    d.environment.ground = Rgb(0.2f);
    d.environment.up = DVec3(0, 0, 1);
  }
  d.camera.toWorld = lookAtMatrix(DVec3(2.2, -2.6, 2.0), DVec3(0, 0, 0.3), DVec3(0, 0, 1));
  d.camera.fovDeg = 50.0;
  d.film.width = d.film.height = 24;
  return d;
}

TEST(Hybrid, EnvironmentLitSceneAgreesWithThePathTracerCountingTheSkyOnce) {
  // The light at infinity's first diffuse bounce has one owner, the solution: the ray
  // pass adds none of it at a diffuse hit (no environment next-event estimate there),
  // and escaping camera rays see the sky itself. Counted twice, the floor would be
  // twice as bright; not at all, black (as before the solve gathered the sky).
  for (bool map : {false, true}) {
    const auto scene = prepareScene(skyScene(map));
    PathOptions popt;
    popt.maxDepth = 32;
    PathIntegrator path(*scene, popt);
    ReferenceOptions ro;
    ro.targetRelMse = 2e-4;
    ro.startSpp = 128;
    ro.timeBudgetSeconds = 10.0;
    RunStats stats;
    ReferenceReport rep;
    const Image ref = renderReference(*scene, path, jobFor(*scene, 1, 11), ro, nullptr, stats, &rep);
    const auto sol = solve(*scene, 600);
    for (int gather : {0, 16}) {
      HybridOptions ho;
      ho.gather = gather;
      HybridIntegrator h(*scene, sol.get(), ho);
      const Image img = renderImage(*scene, h, jobFor(*scene, 16, 5), nullptr, stats);
      const double e = relMse(img, ref);
      double sumH = 0.0, sumR = 0.0;
      for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) sumH += img.at(x, y, 1), sumR += ref.at(x, y, 1);
      std::printf("%s, gather %d: relMSE %.3g, mean ratio %.4f (reference %d spp, noise %.2g)\n",
                  map ? "map" : "gradient", gather, e, sumH / sumR, rep.spp, rep.noiseRelMse);
      // Measured: gradient 1.1e-4 / 1.4e-4 (gather 16), map 2.4e-3 / 2.2e-3; mean ratio
      // within 0.6%.
      EXPECT_LT(e, map ? 8e-3 : 1e-3) << "gather " << gather;
      EXPECT_NEAR(sumH / sumR, 1.0, 0.02) << "gather " << gather;
    }
  }
}

}  // namespace
}  // namespace radray
