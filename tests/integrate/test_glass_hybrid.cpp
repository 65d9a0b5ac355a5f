// The hybrid's ray pass follows glass like a mirror, through one Fresnel-chosen lobe, to
// the first diffuse hit: the slab known answer T = (1 - R)^2 / (1 - R^2) at normal
// incidence (tests/raytrace/test_glass.cpp has the path tracer's and Whitted's), and the
// radiosity display the same way.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../raytrace/scene_builder.h"
#include "integrate/hybrid.h"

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

}  // namespace
}  // namespace radray
