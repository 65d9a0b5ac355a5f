// Every scene shipped in scenes/ (docs/scenes.md), rendered by the hybrid at its default
// settings through the public pipeline (renderScene, --method hybrid), against a
// converged path-traced reference of the same file at the same small size. Bounds
// are set from measured values (in the comments: the measured relMSE and the
// reference's own estimated noise, which adds to every measured error).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/metrics.h"
#include "core/scene_desc.h"
#include "radray/radray.h"
#include "raytrace/path.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/reference.h"

namespace radray {
namespace {

std::string scenePath(const std::string& rel) { return std::string(RADRAY_SOURCE_DIR) + "/scenes/" + rel; }

/// The hybrid at default settings (solver, element budget, shading, no gather; the
/// scene's spp) through the same call `radray render --method hybrid` makes.
RenderResult renderHybrid(const std::string& path, int w, int h, uint64_t seed) {
  RenderOptions o;
  o.method = "hybrid";
  o.width = w;
  o.height = h;
  o.seed = seed;
  return renderScene(path, o);
}

/// A converged reference: the path tracer 64 bounces deep, two halves doubled until
/// their estimated relMSE is at most `target` (or the time cap is reached).
Image pathReference(const std::string& path, int w, int h, double target, int startSpp, double seconds,
                    ReferenceReport& report) {
  const SceneDesc d = loadScene(path);
  PrepareOptions po;
  po.width = w;
  po.height = h;
  const auto scene = prepareScene(d, po);
  PathOptions popt;
  popt.maxDepth = 64;
  PathIntegrator pt(*scene, popt);
  RenderJob job;
  job.width = w;
  job.height = h;
  job.seed = 1234;
  job.filter = scene->film.filter;
  job.filterRadius = static_cast<float>(scene->film.filterRadius);
  ReferenceOptions ro;
  ro.targetRelMse = target;
  ro.startSpp = startSpp;
  ro.timeBudgetSeconds = seconds;
  RunStats stats;
  return renderReference(*scene, pt, job, ro, nullptr, stats, &report);
}

/// `img`'s R, G, B enlarged k times (nearest pixel), so a 32 x 32 render can be looked at.
Image enlarged(const Image& img, int k) {
  Image out(img.width() * k, img.height() * k, {"R", "G", "B"});
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x)
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = img.at(x / k, y / k, c);
  return out;
}

/// Writes the hybrid image, the reference and the per-pixel relMSE map (grey, 1 = relMSE
/// 0.1) as PNG (and the two images as EXR) into <build>/test_scenes_out/.
void writeEvidence(const std::string& name, const Image& hybrid, const Image& ref) {
  const std::string dir = std::string(RADRAY_BINARY_DIR) + "/test_scenes_out/";
  std::filesystem::create_directories(dir);
  writeImage(hybrid, dir + name + "_hybrid.exr");
  writeImage(enlarged(hybrid, 8), dir + name + "_hybrid.png");
  writeImage(ref, dir + name + "_reference.exr");
  writeImage(enlarged(ref, 8), dir + name + "_reference.png");
  const Image map = relMseMap(hybrid, ref);
  Image grey(map.width(), map.height(), {"R", "G", "B"});
  for (int y = 0; y < map.height(); ++y)
    for (int x = 0; x < map.width(); ++x)
      for (int c = 0; c < 3; ++c) grey.at(x, y, c) = static_cast<float>(std::min(1.0, map.at(x, y, 0) / 0.1));
  writeImage(enlarged(grey, 8), dir + name + "_error.png");
  std::printf("  wrote %s%s_{hybrid,reference,error}.png\n", dir.c_str(), name.c_str());
}

struct Measured {
  double relMse = 0.0;
  double noise = 0.0;
  double solveSeconds = 0.0;
};

/// Renders the reference and the hybrid, prints the numbers, and writes the evidence
/// when the error reaches `bound` (or RADRAY_SCENES_OUT is set).
Measured measure(const std::string& name, const std::string& path, int w, int h, double target, int startSpp,
                 double bound, Image* hybridOut = nullptr, Image* refOut = nullptr) {
  ReferenceReport rep;
  Image ref = pathReference(path, w, h, target, startSpp, 20.0, rep);
  RenderResult hy = renderHybrid(path, w, h, 5);
  Measured m;
  m.relMse = relMse(hy.image, ref);
  m.noise = rep.noiseRelMse;
  m.solveSeconds = hy.stats.stage("radiosity");
  std::printf("%s %dx%d: hybrid relMSE %.3g (reference %d spp, noise %.2g, %.1f s; solve %.2f s)\n",
              name.c_str(), w, h, m.relMse, rep.spp, rep.noiseRelMse, rep.seconds, m.solveSeconds);
  if (m.relMse >= bound || std::getenv("RADRAY_SCENES_OUT")) writeEvidence(name, hy.image, ref);
  if (hybridOut) *hybridOut = std::move(hy.image);
  if (refOut) *refOut = std::move(ref);
  return m;
}

TEST(Scenes, CornellBox) {
  // Measured: relMSE 1.8e-3 (reference noise 1.0e-4; 2048 spp). Most of it is the
  // hybrid's own 64-spp noise on the lamp's edge pixels and the short block's penumbra
  // (test_hybrid's 256 spp and 2000 elements: 5.3e-4).
  const Measured m = measure("cornell-box", scenePath("cornell-box/scene.xml"), 32, 32, 2e-4, 256, 4e-3);
  EXPECT_LT(m.relMse, 4e-3);
}

/// Mean luminance over the ceiling's pixels (the hybrid's first-hit normal faces down,
/// nothing emitted) with x in [x0, x1).
double ceilingMean(const Image& img, const Image& hybrid, int x0, int x1) {
  const int ny = hybrid.channelIndex("N.Y"), em = hybrid.channelIndex("emission.R");
  double sum = 0.0;
  int n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = x0; x < x1; ++x) {
      if (hybrid.at(x, y, ny) > -0.99f || hybrid.at(x, y, em) > 0.0f) continue;
      // Skip the pixels that touch the lamp (the filter spreads it one pixel).
      bool nearLamp = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = std::clamp(x + dx, 0, img.width() - 1), yy = std::clamp(y + dy, 0, img.height() - 1);
          nearLamp |= hybrid.at(xx, yy, em) > 0.0f;
        }
      if (nearLamp) continue;
      sum += 0.2126 * img.at(x, y, 0) + 0.7152 * img.at(x, y, 1) + 0.0722 * img.at(x, y, 2);
      ++n;
    }
  return n ? sum / n : 0.0;
}

TEST(Scenes, CornellMirror) {
  Image hy, ref;
  // Measured: relMSE 2.9e-2 (reference noise 4.4e-4 at 8192 spp; 1e-3 here, far below
  // the error). The hybrid is biased here, and knowingly: extended form factors are not
  // implemented, so light that a mirror throws onto diffuse surfaces (L S D..., the
  // caustics of the tall block's faces) is in neither the solution nor the ray pass.
  // The error map shows it on the ceiling above the block (its top face reflects the
  // lamp up), the left wall and the floor beside it; the glossy short block's highlight
  // and its reflection of the room agree with the reference.
  const Measured m =
      measure("cornell-mirror", scenePath("cornell-mirror/scene.json"), 32, 32, 1e-3, 256, 4.5e-2, &hy, &ref);
  EXPECT_LT(m.relMse, 4.5e-2);
  const double refL = ceilingMean(ref, hy, 0, 16), refR = ceilingMean(ref, hy, 16, 32);
  const double hyL = ceilingMean(hy, hy, 0, 16), hyR = ceilingMean(hy, hy, 16, 32);
  std::printf("ceiling left/right: reference %.4f / %.4f, hybrid %.4f / %.4f\n", refL, refR, hyL, hyR);
  // The reflected lamp patch: the reference's ceiling is brighter on the mirror block's
  // side (measured 0.108 against 0.063 on the other side: 1.7x).
  EXPECT_GT(refL, 1.4 * refR);
  // What the hybrid achieves there today: 0.031 of 0.108 (0.28): it lacks the patch
  // (and the mirror's other D S D light: 0.041 of 0.063 on the right). Lower bounds
  // only, so this holds, and should be raised toward 1, when extended form factors land.
  EXPECT_GT(hyL, 0.2 * refL);
  EXPECT_GT(hyR, 0.5 * refR);
}

TEST(Scenes, WindowRoom) {
  // Measured: relMSE 1.2e-3 (reference noise 3.1e-4 at 8192 spp, 13-15 s: the path
  // tracer's slow case; the hybrid's solve took 2.8 s). The error map is uniform noise
  // (the reference's and the hybrid's lamp samples), no meshing pattern. Under load
  // the reference's 20 s cap stops at 4096 spp (noise 6.4e-4): then 1.5e-3.
  const Measured m = measure("window-room", scenePath("window-room/scene.json"), 40, 30, 4e-4, 256, 3e-3);
  EXPECT_LT(m.relMse, 3e-3);
}

TEST(Scenes, Heightfield) {
  // Measured: relMSE 8.9e-5 (reference noise 9.5e-6, 512 spp): a directional lamp is
  // exact per pixel in both, the ambient's occlusion is read from the solution.
  const Measured m = measure("heightfield", scenePath("heightfield/scene.json"), 32, 24, 2e-4, 256, 3e-4);
  EXPECT_LT(m.relMse, 3e-4);
}

TEST(Scenes, CornellMirrorHasTheBitterliGeometry) {
  // The JSON copy must place every shape, the camera and the lamp exactly where the
  // Mitsuba file does (only the two blocks' materials differ).
  const auto xml = prepareScene(loadScene(scenePath("cornell-box/scene.xml")));
  const auto json = prepareScene(loadScene(scenePath("cornell-mirror/scene.json")));
  ASSERT_EQ(xml->shapes.size(), json->shapes.size());
  for (const auto& a : xml->shapes) {
    const auto it = std::find_if(json->shapes.begin(), json->shapes.end(),
                                 [&](const PreparedShape& b) { return b.id == a.id; });
    ASSERT_NE(it, json->shapes.end()) << a.id;
    ASSERT_EQ(a.indices.size(), it->indices.size()) << a.id;
    ASSERT_EQ(a.positions.size(), it->positions.size()) << a.id;
    for (size_t i = 0; i < a.positions.size(); ++i)
      EXPECT_LT(glm::length(a.positions[i] - it->positions[i]), 1e-5f) << a.id << " vertex " << i;
    EXPECT_EQ(a.emission, it->emission) << a.id;
  }
  EXPECT_EQ(xml->cameraDesc.toWorld, json->cameraDesc.toWorld);
  EXPECT_EQ(xml->cameraDesc.fovDeg, json->cameraDesc.fovDeg);
  EXPECT_EQ(xml->film.filter, json->film.filter);
}

}  // namespace
}  // namespace radray
