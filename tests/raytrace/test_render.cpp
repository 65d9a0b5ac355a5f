// The tiled renderer: determinism, scale invariance, filters, samplers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "core/metrics.h"
#include "raytrace/integrator.h"
#include "raytrace/whitted.h"
#include "scene_builder.h"

namespace radray {
namespace {

/// A floor, a box standing on it and a square area lamp above, at `scale` units.
SceneDesc boxScene(double scale) {
  SceneDesc d;
  const int white = test::addMaterial(d, "white", Rgb(0.7f));
  const int red = test::addMaterial(d, "red", Rgb(0.7f, 0.1f, 0.1f));
  const DMat4 s = test::scaleMatrix(scale, scale, scale);
  test::addShape(d, "floor", makeRectangle(), s * test::scaleMatrix(2, 2, 1), white);
  test::addShape(d, "box", makeBox(),
                 s * test::translateMatrix(0.2, -0.1, 0.3) * test::scaleMatrix(0.3, 0.3, 0.3), red);
  auto& lamp = test::addShape(d, "lamp", makeRectangle(),
                              s * test::translateMatrix(-0.3, 0.2, 1.5) * test::scaleMatrix(0.4, 0.4, 1) *
                                  glm::rotate(DMat4(1.0), M_PI, DVec3(1, 0, 0)),
                              test::addMaterial(d, "black", Rgb(0.0f)));
  lamp.emission = Rgb(5.0f);
  d.camera.type = CameraType::Perspective;
  d.camera.fovDeg = 50;
  d.camera.toWorld = lookAtMatrix(DVec3(0, -3, 2.5) * scale, DVec3(0, 0, 0.2) * scale, DVec3(0, 0, 1));
  d.film.width = 48;
  d.film.height = 36;
  return d;
}

Image render(const SceneDesc& d, int spp, uint64_t seed, int threads) {
  auto scene = prepareScene(d);
  WhittedIntegrator w(*scene);
  RenderJob job;
  job.width = d.film.width;
  job.height = d.film.height;
  job.spp = spp;
  job.seed = seed;
  job.threads = threads;
  job.tileSize = 8;
  RunStats stats;
  return renderImage(*scene, w, job, nullptr, stats);
}

TEST(Render, SameSeedGivesBitIdenticalImageWhateverTheThreadCount) {
  const SceneDesc d = boxScene(1.0);
  const Image a = render(d, 8, 42, 1);
  const Image b = render(d, 8, 42, 2);
  const Image c = render(d, 8, 42, 2);
  ASSERT_EQ(a.data().size(), b.data().size());
  EXPECT_EQ(0, std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(b.data().data(), c.data().data(), b.data().size() * sizeof(float)));
  const Image e = render(d, 8, 43, 2);
  EXPECT_NE(0, std::memcmp(a.data().data(), e.data().data(), a.data().size() * sizeof(float)));
}

TEST(Render, SameImageAtScales1e3And1e4) {
  // Area-lamp radiance is scale-free: the image must not change with the units.
  const Image ref = render(boxScene(1.0), 16, 3, 0);
  for (double scale : {1e-3, 1e4}) {
    const Image img = render(boxScene(scale), 16, 3, 0);
    double err = 0.0;
    int n = 0, dark = 0;
    for (int y = 0; y < ref.height(); ++y)
      for (int x = 0; x < ref.width(); ++x)
        for (int c = 0; c < 3; ++c) {
          const double r = ref.at(x, y, c), v = img.at(x, y, c);
          err += (v - r) * (v - r) / (r * r + 0.01);  // relMSE (DESIGN.md section 7)
          ++n;
          dark += (r > 0.05 && v < 0.5 * r);  // acne: a lit pixel gone dark
        }
    // Same samples, so only rounding differs; measured relMSE ~1e-9 (one pixel whose
    // shadow-ray sample flips at an edge can add ~1e-5).
    EXPECT_LT(err / n, 1e-4) << "scale " << scale;
    EXPECT_LE(dark, 2) << "scale " << scale;
  }
}

TEST(Render, StratifiedSamplerCellsAreAPermutation) {
  // 16 samples in a 4x4 grid: each cell exactly once, in every dimension.
  PixelSampler s(9, 77, 16);
  for (int dim = 0; dim < 3; ++dim) {
    std::set<int> cells;
    for (uint32_t i = 0; i < 16; ++i) {
      s.startSample(i);
      Vec2 u;
      for (int k = 0; k <= dim; ++k) u = s.next2D();
      ASSERT_GE(u.x, 0.0f);
      ASSERT_LT(u.x, 1.0f);
      cells.insert(static_cast<int>(u.x * 4) + 4 * static_cast<int>(u.y * 4));
    }
    EXPECT_EQ(cells.size(), 16u) << "dimension " << dim;
  }
}

TEST(Render, StratifiedSamplerStratifiesEachAxisOnItsOwn) {
  // Correlated multi-jittered: count samples in a cols x rows grid (cols = floor(sqrt),
  // rows = ceil(count / cols)), each in its own one of the cols*rows strata of x and of
  // y. So the samples below any line y = t number N t to within the cells left empty
  // plus one: a straight edge across a pixel (a lamp's) is sampled as a 1D integral.
  for (uint32_t count : {2u, 3u, 4u, 5u, 12u, 16u, 34u}) {
    const uint32_t cols = static_cast<uint32_t>(std::floor(std::sqrt(double(count))));
    const uint32_t cells = cols * ((count + cols - 1) / cols);
    double worst = 0.0;
    for (uint64_t pixel = 0; pixel < 200; ++pixel) {
      PixelSampler s(21, pixel, count);
      for (int dim = 0; dim < 3; ++dim) {
        std::set<int> xs, ys;
        std::vector<float> y(count);
        for (uint32_t i = 0; i < count; ++i) {
          s.startSample(i);
          Vec2 u;
          for (int k = 0; k <= dim; ++k) u = s.next2D();
          xs.insert(static_cast<int>(u.x * cells));
          ys.insert(static_cast<int>(u.y * cells));
          y[i] = u.y;
        }
        ASSERT_EQ(xs.size(), count) << count << " samples, dimension " << dim;
        ASSERT_EQ(ys.size(), count) << count << " samples, dimension " << dim;
        for (double t : {0.031, 0.1, 0.37, 0.5, 0.81}) {
          const double below = double(std::count_if(y.begin(), y.end(), [&](float v) { return v < t; }));
          worst = std::max(worst, std::abs(below - count * t));
        }
      }
    }
    EXPECT_LT(worst, 1.0 + (cells - count)) << count << " samples";
  }
}

TEST(Render, StratifiedSamplerIsUniformWhenCountIsNoProduct) {
  // 5 samples in 2 x 3 cells: one cell stays empty in each pixel, a different one each
  // time, so each sample on its own is uniform. Sample 4's x and y over 60000 pixels in
  // six bins: 10000 each, binomial standard deviation 91; asserted 5 of them.
  std::vector<int> bx(6, 0), by(6, 0);
  for (uint64_t pixel = 0; pixel < 60000; ++pixel) {
    PixelSampler s(4, pixel, 5);
    s.startSample(4);
    const Vec2 u = s.next2D();
    ++bx[static_cast<int>(u.x * 6)], ++by[static_cast<int>(u.y * 6)];
  }
  for (int b = 0; b < 6; ++b) {
    EXPECT_NEAR(bx[b], 10000, 455) << "x bin " << b;
    EXPECT_NEAR(by[b], 10000, 455) << "y bin " << b;
  }
}

TEST(Render, PermuteIndexIsABijection) {
  for (uint32_t n : {1u, 2u, 7u, 64u, 1000u}) {
    std::set<uint32_t> seen;
    for (uint32_t i = 0; i < n; ++i) seen.insert(permuteIndex(i, n, 0xabcdu + n));
    EXPECT_EQ(seen.size(), n);
    EXPECT_LT(*seen.rbegin(), n);
  }
}

TEST(Render, FilterSamplesFollowTheTent) {
  // Tent of radius 1: P(|x| < 0.5) = 0.75.
  Pcg32 rng(3, 4);
  int inside = 0, total = 200000;
  for (int i = 0; i < total; ++i) {
    const Vec2 o = sampleFilter(FilterType::Tent, 1.0f, rng.next2D());
    ASSERT_LE(std::abs(o.x), 1.0f);
    inside += std::abs(o.x) < 0.5f;
  }
  EXPECT_NEAR(inside / double(total), 0.75, 0.005);  // 5 sigma of the binomial
}

TEST(Render, AdaptiveSamplingSpendsItsSamplesWhereThePixelsAreNoisy) {
  // The Cornell box at 32 x 32 with the classic ray tracer: the lamp seen straight is
  // 150 times brighter than the ceiling beside it, so its edge pixels hold most of an
  // 8-spp image's noise. Adaptive sampling gives those pixels more samples.
  SceneDesc d = loadScene(std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml");
  PrepareOptions po;
  po.width = po.height = 32;
  const auto scene = prepareScene(d, po);
  WhittedIntegrator w(*scene);
  auto run = [&](int spp, float adaptive, int threads, RunStats& stats) {
    RenderJob job = test::jobFor(*scene, spp, 3);
    job.threads = threads;
    job.tileSize = 8;
    job.adaptiveError = adaptive;
    return renderImage(*scene, w, job, nullptr, stats);
  };
  RunStats sr, s0, s1, s2;
  const Image ref = run(1024, 0.0f, 0, sr);
  const Image plain = run(8, 0.0f, 0, s0), one = run(8, 0.1f, 1, s1), two = run(8, 0.1f, 2, s2);
  EXPECT_EQ(s0.counter("rays.camera"), 32u * 32u * 8u);
  const uint64_t pixels = s1.counter("samples.adaptive_pixels"), extra = s1.counter("samples.adaptive_extra");
  EXPECT_EQ(s1.counter("rays.camera"), 32u * 32u * 8u + extra);
  EXPECT_GT(pixels, 0u);
  EXPECT_LT(pixels, 32u * 32u / 2);  // the lamp, its neighbours and the penumbrae, not the image
  EXPECT_LE(extra, pixels * kAdaptiveMaxFactor * 8u);
  // The same on any thread count: a pixel's decision uses its own samples only.
  ASSERT_EQ(one.data().size(), two.data().size());
  EXPECT_EQ(0, std::memcmp(one.data().data(), two.data().data(), one.data().size() * sizeof(float)));
  const double ePlain = relMse(plain, ref), eAdaptive = relMse(one, ref);
  std::printf("[measured] adaptive: relMSE %.3g -> %.3g, %llu pixels, %llu extra samples (%.0f%% more)\n",
              ePlain, eAdaptive, static_cast<unsigned long long>(pixels),
              static_cast<unsigned long long>(extra), 100.0 * double(extra) / (32 * 32 * 8));
  EXPECT_LT(eAdaptive, 0.1 * ePlain);  // measured 0.0083 -> 0.00056 for 131 % more samples
}

/// Looking straight down at the edge of an emitter of radiance 100 at x = -0.25, one
/// world unit per pixel (16 x 16), with the tent filter of radius 1.
std::unique_ptr<PreparedScene> brightEdgeScene() {
  SceneDesc d;
  test::lookDown(d, 10.0, 16.0, 16, 16);
  d.film.filter = FilterType::Tent;
  d.film.filterRadius = 1.0;
  auto& lamp = test::addShape(d, "lamp", makeRectangle(),
                              test::translateMatrix(-10.25, 0, 0) * test::scaleMatrix(10, 20, 1),
                              test::addMaterial(d, "black", Rgb(0.0f)));
  lamp.emission = Rgb(100.0f);
  return prepareScene(d);
}

TEST(Render, AdaptiveSamplingReachesThePixelsBesideABrightEdge) {
  // Looking straight down at the edge of a bright emitter (radiance 100), one world unit
  // per pixel, with the tent filter of radius 1: column 8's centre is 0.75 px beyond
  // the edge, so 3.1 % of its samples land on the emitter ((1 - 0.75)^2 / 2) and its
  // value is 3.125, but at 8 spp 78 % of its pixels see only black and have no spread
  // of their own. Their neighbours in column 7 (72 % covered) are noisy; adaptive
  // sampling judges a pixel by the noise within its filter's reach, so column 8 takes
  // more samples too.
  const auto scene = brightEdgeScene();
  WhittedIntegrator w(*scene);
  auto column = [&](float adaptive, int& zeros) {
    RenderJob job = test::jobFor(*scene, 8, 11);
    job.adaptiveError = adaptive;
    RunStats st;
    const Image img = renderImage(*scene, w, job, nullptr, st);
    double sum = 0.0;
    zeros = 0;
    for (int y = 0; y < 16; ++y) {
      const float v = img.at(8, y, img.channelIndex("R"));
      sum += v;
      zeros += v == 0.0f;
      EXPECT_EQ(img.at(9, y, img.channelIndex("R")), 0.0f);  // beyond the filter's reach
    }
    return sum / 16.0;
  };
  int zerosPlain = 0, zerosAdaptive = 0;
  const double plain = column(0.0f, zerosPlain), adaptive = column(0.1f, zerosAdaptive);
  std::printf(
      "[measured] column 8 (expected 3.125): %d of 16 black, mean %.3f without adaptive sampling; %d, %.3f "
      "with\n",
      zerosPlain, plain, zerosAdaptive, adaptive);
  EXPECT_GE(zerosPlain, 8);  // the case: most of the column never saw the emitter (P = 0.78 each)
  // 136 samples each: P(black) = 0.969^136 = 1.4 %; the mean's standard error 0.37.
  EXPECT_LE(zerosAdaptive, 2);
  EXPECT_NEAR(adaptive, 3.125, 1.5);
}

TEST(Render, AdaptiveSamplingJudgesAPixelWithoutSpreadByItsNeighboursContrast) {
  // The emitter's edge above at 1 spp: no pixel has two samples, so none has a spread
  // to judge by. The contrast within the filter's reach does: column 8 (3.125, its
  // filter's tail on the emitter) beside column 7 (72 % covered) takes 16 extra
  // samples per pixel, and column 9, beyond the reach, stays black.
  const auto scene = brightEdgeScene();
  WhittedIntegrator w(*scene);
  double mean[2] = {0.0, 0.0};
  uint64_t extra = 0;
  for (int a = 0; a < 2; ++a) {
    RenderJob job = test::jobFor(*scene, 1, 11);
    job.adaptiveError = a == 0 ? 0.0f : 0.1f;
    RunStats st;
    const Image img = renderImage(*scene, w, job, nullptr, st);
    for (int y = 0; y < 16; ++y) {
      mean[a] += img.at(8, y, img.channelIndex("R")) / 16.0;
      EXPECT_EQ(img.at(9, y, img.channelIndex("R")), 0.0f);
      EXPECT_EQ(img.at(5, y, img.channelIndex("R")), 100.0f);  // wholly on the emitter
    }
    if (a == 1) extra = st.counter("samples.adaptive_extra");
  }
  std::printf(
      "[measured] column 8 at 1 spp (expected 3.125): mean %.3f plain, %.3f adaptive, %llu extra samples\n",
      mean[0], mean[1], static_cast<unsigned long long>(extra));
  // Column 8 at least, 10 to 16 extra per pixel (16 x spp is the most a pixel takes; a
  // pixel whose sample hit the emitter is judged against its mean of 100 and takes 10).
  EXPECT_GE(extra, 16u * 10u);
  EXPECT_LE(extra, 5u * 16u * 16u);
  // 17 samples each: the column's mean has a standard error of about 0.7.
  EXPECT_NEAR(mean[1], 3.125, 2.1);
}

// A rectangle of the image (RenderJob::region, the tiles of a render across MPI ranks)
// holds bit for bit the pixels the whole image holds there, with adaptive sampling on,
// whose second pass reads the first pass's errors of the neighbours within the filter's
// reach: for the tent's one pixel and a Gaussian of radius 2.5's two, at the image's
// edges and in the middle. The Cornell box with its lamp's bright edge, at 8 spp.
TEST(Render, ARegionHoldsTheWholeImagesPixelsBitForBit) {
  SceneDesc d = loadScene(std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml");
  PrepareOptions po;
  po.width = 40;
  po.height = 30;
  const auto scene = prepareScene(d, po);
  WhittedIntegrator w(*scene);
  for (const auto& [filter, radius] :
       {std::pair{FilterType::Tent, 1.0f}, std::pair{FilterType::Gaussian, 2.5f}}) {
    RenderJob job = test::jobFor(*scene, 8, 5);
    job.tileSize = 8;
    job.adaptiveError = 0.05f;
    job.filter = filter;
    job.filterRadius = radius;
    RunStats stats;
    const Image whole = renderImage(*scene, w, job, nullptr, stats);
    ASSERT_GT(stats.counter("samples.adaptive_pixels"), 0u)
        << "the second pass must run for this test to mean anything";
    for (const RenderJob::Region r : {RenderJob::Region{0, 0, 13, 11}, RenderJob::Region{13, 11, 29, 22},
                                      RenderJob::Region{29, 22, 40, 30}, RenderJob::Region{0, 17, 40, 18}}) {
      RenderJob part = job;
      part.region = r;
      RunStats ps;
      const Image tile = renderImage(*scene, w, part, nullptr, ps);
      ASSERT_EQ(tile.width(), r.x1 - r.x0);
      ASSERT_EQ(tile.height(), r.y1 - r.y0);
      ASSERT_EQ(tile.channels(), whole.channels());
      for (int y = r.y0; y < r.y1; ++y)
        ASSERT_EQ(0, std::memcmp(tile.pixel(0, y - r.y0), whole.pixel(r.x0, y),
                                 sizeof(float) * static_cast<size_t>(whole.channels() * (r.x1 - r.x0))))
            << "row " << y << " of region (" << r.x0 << ", " << r.y0 << ")-(" << r.x1 << ", " << r.y1
            << "), radius " << radius;
    }
  }
  // A region outside the image is refused.
  RenderJob bad = test::jobFor(*scene, 1, 5);
  bad.region = {30, 0, 41, 10};
  RunStats bs;
  EXPECT_THROW(renderImage(*scene, w, bad, nullptr, bs), Error);
}

}  // namespace
}  // namespace radray
