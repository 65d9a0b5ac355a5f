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
#include "integrate/hybrid.h"
#include "radiosity/radiosity.h"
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
  // Measured: relMSE 3.1e-4 (reference noise 1.6e-4 at 1024 spp; 3.2e-4 against a
  // 2048-spp reference before correlated multi-jittered samples), with adaptive sampling
  // over the filter's reach and the lamp sampled by solid angle; 6.5e-4 before them,
  // 1.8e-3 before the vertex gather, most of it the hybrid's own 64-spp noise on the
  // lamp's edge pixels and the short block's penumbra.
  const Measured m = measure("cornell-box", scenePath("cornell-box/scene.xml"), 32, 32, 2e-4, 256, 8e-4);
  EXPECT_LT(m.relMse, 8e-4);
}

/// Mean luminance of `img` over the pixels whose first hit (read from the hybrid's
/// normal and emission layers) has normal component `axis` (0: x, 1: y) beyond `sign` *
/// 0.99 and lies in columns [x0, x1) and rows [y0, y1), away from the lamp (the filter
/// spreads it one pixel).
double regionMean(const Image& img, const Image& hybrid, int axis, float sign, int x0, int x1, int y0,
                  int y1) {
  const int na = hybrid.channelIndex(axis == 0 ? "N.X" : "N.Y"), em = hybrid.channelIndex("emission.R");
  double sum = 0.0;
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      if (sign * hybrid.at(x, y, na) < 0.99f || hybrid.at(x, y, em) > 0.0f) continue;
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

TEST(Scenes, CornellBoxLocalGatherClearsTheDarkRimAroundTheLamp) {
  // The ceiling beside the lamp is lit by interreflection only. The vertices above the
  // lamp see its black back and gather almost nothing; interpolated, they darken the
  // visible ceiling around the lamp's outline by a whole element (a dark rim the path
  // tracer does not show). --local-gather 4 gathers at such pixels instead. The row
  // just above the lamp at 128 x 128 (y = 7, x = 52..75), against the path tracer at
  // 128 spp: measured 0.054 in the reference, 0.037 interpolated, 0.053 gathered.
  // Since the lamp's outline is a contact line on the ceiling (a face hovering near a
  // plane, radiosity/mesher_cdt.h) and the vertex gather keeps each leaf's mean, the
  // default itself (no local gather): 0.0493 against 0.0541 (docs/hard-cases.md, "The
  // ceiling halo").
  const std::string path = scenePath("cornell-box/scene.xml");
  RenderOptions o;
  o.width = o.height = 128;
  o.seed = 7;
  o.method = "path";
  o.spp = 128;
  const RenderResult ref = renderScene(path, o);
  o.method = "hybrid";
  o.spp = 16;
  const RenderResult plain = renderScene(path, o);
  o.localGather = 4;
  const RenderResult local = renderScene(path, o);
  auto rim = [](const Image& img) {
    double m = 0.0;
    for (int x = 52; x < 76; ++x) m += img.at(x, 7, 1) / 24.0;
    return m;
  };
  const double r = rim(ref.image), p = rim(plain.image), l = rim(local.image);
  std::printf(
      "[measured] the ceiling's row above the lamp: reference %.4f, interpolated %.4f, local gather %.4f "
      "(%llu hits gathered)\n",
      r, p, l, static_cast<unsigned long long>(local.stats.counter("samples.local_gather")));
  EXPECT_EQ(plain.stats.counter("samples.local_gather"), 0u);  // off by default
  EXPECT_GT(local.stats.counter("samples.local_gather"), 0u);
  EXPECT_NEAR(l, r, 0.08 * r);
  EXPECT_NEAR(p, r, 0.12 * r);  // the default image: no dark rim
}

TEST(Scenes, CornellMirror) {
  Image hy, ref;
  // Measured: relMSE 1.1e-3 (1.4e-3 before correlated multi-jittered samples, 3.1e-3
  // before the vertex gather; reference noise 8.5e-4 at 4096 spp, most of it); before extended form
  // factors 2.9e-2. The solve now holds the light the mirror block throws onto the room (L S D: the lamp's
  // images in its faces, exact; D S D: a coarser first pass seen through the mirror) and the glossy short
  // block's reflection of the lamp onto the ceiling (L S_g D).
  const Measured m =
      measure("cornell-mirror", scenePath("cornell-mirror/scene.json"), 32, 32, 1e-3, 256, 6e-3, &hy, &ref);
  EXPECT_LT(m.relMse, 6e-3);
  // Regions where the mirror throws light (image left: the tall mirror block; right:
  // the glossy short block): the ceiling's two halves, the left (red) wall's upper part
  // beside the block and the floor in front of it.
  struct Region {
    const char* name;
    int axis;
    float sign;
    int x0, x1, y0, y1;
    double lo, hi;  // bounds of hybrid / reference
  };
  // Measured hybrid / reference at default settings (64 spp, 1024 hierarchical
  // elements): ceiling 0.93 (left) and 0.85 to 0.89 (right, between runs of the
  // hierarchical solver as it changed today), left wall 0.97, floor 0.995; the
  // reference's region means are good to 0.5% (4096 spp), the hybrid's to 1%. What
  // remains is bias of the solution's mesh (the dense solver with 1500 elements: 0.94 /
  // 0.97; hierarchical with 4096: 0.96 / 0.95) and of the one coarse D S D pass; the
  // final gather below, which reads the solution one bounce later, gets 0.98 / 0.95.
  // Before extended form factors: ceiling 0.29 and 0.65.
  const Region regions[] = {
      {"ceiling left", 1, -1.0f, 0, 16, 0, 32, 0.88, 1.05},
      {"ceiling right", 1, -1.0f, 16, 32, 0, 32, 0.80, 1.05},
      {"left wall", 0, 1.0f, 0, 16, 0, 16, 0.92, 1.05},
      {"floor", 1, 1.0f, 0, 32, 24, 32, 0.95, 1.05},
  };
  for (const Region& r : regions) {
    const double a = regionMean(hy, hy, r.axis, r.sign, r.x0, r.x1, r.y0, r.y1);
    const double b = regionMean(ref, hy, r.axis, r.sign, r.x0, r.x1, r.y0, r.y1);
    std::printf("%s: reference %.4f, hybrid %.4f (%.3f)\n", r.name, b, a, a / b);
    ASSERT_GT(b, 0.0) << r.name;
    EXPECT_GT(a / b, r.lo) << r.name;
    EXPECT_LT(a / b, r.hi) << r.name;
  }
  // The reflected lamp patch: the reference's ceiling is brighter on the mirror block's
  // side (measured 0.106 against 0.063: 1.7x), and so is the hybrid's now (1.76x).
  const double refL = regionMean(ref, hy, 1, -1.0f, 0, 16, 0, 32),
               refR = regionMean(ref, hy, 1, -1.0f, 16, 32, 0, 32);
  const double hyL = regionMean(hy, hy, 1, -1.0f, 0, 16, 0, 32),
               hyR = regionMean(hy, hy, 1, -1.0f, 16, 32, 0, 32);
  EXPECT_GT(refL, 1.4 * refR);
  EXPECT_GT(hyL, 1.4 * hyR);

  // Before and after in the same run, through the library (same solver, same seed):
  // the default solve, and the solve with black mirrors (mirrorBounces = 0: the solve
  // as it was before extended form factors), each read by the hybrid at 64 spp.
  {
    PrepareOptions po;
    po.width = po.height = 32;
    const auto scene = prepareScene(loadScene(scenePath("cornell-mirror/scene.json")), po);
    double err[2], secs[2];
    for (int k = 0; k < 2; ++k) {
      RadiosityOptions ro;
      ro.mirrorBounces = k == 0 ? 0 : 2;
      RunStats st;
      const auto sol = solveRadiosity(*scene, ro, nullptr, st);
      secs[k] = st.stage("radiosity");
      HybridIntegrator h(*scene, sol.get(), HybridOptions{});
      RenderJob job;
      job.width = job.height = 32;
      job.spp = 64;
      job.seed = 5;
      job.filter = scene->film.filter;
      job.filterRadius = static_cast<float>(scene->film.filterRadius);
      err[k] = relMse(renderImage(*scene, h, job, nullptr, st), ref);
    }
    std::printf(
        "black mirrors: relMSE %.3g, solve %.2f s; extended form factors: relMSE %.3g, solve %.2f s\n",
        err[0], secs[0], err[1], secs[1]);
    EXPECT_LT(err[1], err[0] / 4.0);  // measured: 2.9e-2 -> 2.8e-3
  }

  // The same with the final gather (--gather 16): the gather rays follow the mirrors and
  // the lamp's images in them are added per pixel, so nothing the mirror throws is lost.
  RenderOptions o;
  o.method = "hybrid";
  o.width = o.height = 32;
  o.seed = 5;
  o.gather = 16;
  const RenderResult g = renderScene(scenePath("cornell-mirror/scene.json"), o);
  const double eg = relMse(g.image, ref);
  const double gL = regionMean(g.image, hy, 1, -1.0f, 0, 16, 0, 32),
               gR = regionMean(g.image, hy, 1, -1.0f, 16, 32, 0, 32);
  std::printf("gather 16: relMSE %.3g, ceiling left/right %.3f / %.3f of the reference\n", eg, gL / refL,
              gR / refR);
  // Measured: relMSE 2.4e-3, ceiling 0.98 / 0.95 (gather rays landing on the glossy
  // block add its lobe's reflection of the lamp and of the solution, as the solve does).
  EXPECT_LT(eg, 6e-3);
  EXPECT_GT(gL / refL, 0.93);
  EXPECT_GT(gR / refR, 0.90);
  EXPECT_LT(gL / refL, 1.05);
  EXPECT_LT(gR / refR, 1.05);
}

TEST(Scenes, WindowRoom) {
  // Measured: relMSE 8.4e-4 (9.4e-4 before correlated multi-jittered samples; reference
  // noise 2.9e-4 at 8192
  // spp, 10-15 s: the path tracer's slow case; the hybrid's solve 0.24 s; 1.2e-3 with a 2.8 s solve before
  // the vertex gather). The error map is uniform noise (the reference's and the
  // hybrid's lamp samples), no meshing pattern. Under load the reference's 20 s cap
  // stopped at 4096 spp (noise 6.4e-4): then 1.5e-3 (before the gather).
  const Measured m = measure("window-room", scenePath("window-room/scene.json"), 40, 30, 4e-4, 256, 3e-3);
  EXPECT_LT(m.relMse, 3e-3);
}

TEST(Scenes, Heightfield) {
  // Measured: relMSE 5.4e-5 (6.8e-5 before correlated multi-jittered samples; reference
  // noise 5.5e-6, 512
  // spp): a directional lamp is exact per pixel in both, the ambient's occlusion is read
  // from the solution.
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
