// The gather at the solution's vertices as a value of its own (integrate/vertex_gather.h):
// the solution is not written by it, a saved and loaded gather renders the same image bit
// for bit as a fresh one (library, renderScene and Session), and a bad or mismatched
// gather file is refused with its exact message.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "../bit_identical.h"
#include "../raytrace/scene_builder.h"
#include "../temp_dir.h"
#include "core/scene_desc.h"
#include "integrate/hybrid.h"
#include "radiosity/radiosity.h"
#include "radray/radray.h"
#include "radray/session.h"
#include "raytrace/integrator.h"
#include "raytrace/sampler.h"

namespace radray {
namespace {

const std::string kCornell = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";

using test::expectBitIdentical;

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

struct Cornell {
  std::unique_ptr<PreparedScene> scene;
  std::unique_ptr<RadiositySolution> solution;
  explicit Cornell(int elements) {
    PrepareOptions po;
    po.width = 16;
    po.height = 12;
    scene = prepareScene(loadScene(kCornell), po);
    RadiosityOptions o;
    o.elementBudget = elements;
    RunStats stats;
    solution = solveRadiosity(*scene, o, nullptr, stats);
  }
  Image render(const std::shared_ptr<const VertexGather>& gather) const {
    HybridOptions ho;
    ho.vertexGather = gather;
    const HybridIntegrator h(*scene, solution.get(), ho);
    RunStats stats;
    return renderImage(*scene, h, test::jobFor(*scene, 2, 5), nullptr, stats);
  }
};

VertexGatherOptions fewRays() {
  VertexGatherOptions vg;
  vg.rays = 16;
  vg.seed = 7;
  return vg;
}

TEST(VertexGather, LeavesTheSolutionUnchanged) {
  const Cornell c(200);
  const RadiositySolution& sol = *c.solution;
  std::vector<SideValues> before;
  for (size_t n = 0; n < sol.mesh().nodeCount(); ++n)
    for (int side = 0; side < 2; ++side) before.push_back(sol.values(static_cast<int32_t>(n), side));
  const uint64_t fingerprint = fingerprintSolution(sol);
  const auto gather = gatherAtVertices(*c.scene, sol, fewRays());
  const Image img = c.render(gather);  // the hybrid prepared and run with it
  EXPECT_EQ(fingerprintSolution(sol), fingerprint);
  EXPECT_EQ(gather->solutionFingerprint(), fingerprint);
  size_t i = 0, differ = 0;
  for (size_t n = 0; n < sol.mesh().nodeCount(); ++n)
    for (int side = 0; side < 2; ++side, ++i) {
      const SideValues& v = sol.values(static_cast<int32_t>(n), side);
      differ += std::memcmp(&v, &before[i], sizeof(SideValues)) != 0;
    }
  EXPECT_EQ(differ, 0u);
  // The gather changes the image (it is read), and a render without it is as before.
  const Image without = c.render(nullptr);
  EXPECT_NE(std::memcmp(img.data().data(), without.data().data(), img.data().size() * sizeof(float)), 0);
  expectBitIdentical(without, Cornell(200).render(nullptr));
}

TEST(VertexGather, TheBubbleKeepsEachLeafsMeanAndItsEdges) {
  // Corners 1 everywhere, every leaf's gathered mean 2: on a leaf's edges the interpolant is
  // its corners' (1), at its centroid 1 + 1 / 0.62187 (the bubble sqrt(27 w0 w1 w2), mean
  // 4 pi sqrt(3) / 35), flat shading reads the mean (2), and so does the interpolant's
  // average over the leaf (midpoint rule on 160^2 sub-triangles; its error about 3e-4).
  const Cornell c(200);
  const RadiositySolution& sol = *c.solution;
  const VertexGather g(sol, std::vector<Rgb>(sol.fans().size() * 2, Rgb(1.0f)),
                       std::vector<Rgb>(sol.leaves().size() * 2, Rgb(2.0f)));
  const int32_t leaf = sol.leaves()[sol.leaves().size() / 2];
  auto value = [&](const Vec3& w, Shading mode = Shading::Gouraud) {
    SolutionPoint at;
    at.leaf = leaf;
    at.w = w;
    Rgb out(-1.0f);
    EXPECT_TRUE(g.at(at, true, mode, out));
    return out.y;
  };
  EXPECT_FLOAT_EQ(value(Vec3(0.3f, 0.7f, 0.0f)), 1.0f);
  EXPECT_FLOAT_EQ(value(Vec3(1.0f, 0.0f, 0.0f)), 1.0f);
  EXPECT_NEAR(value(Vec3(1.0f / 3.0f)), 1.0f + 1.0f / 0.621874f, 3e-5f);  // w as floats
  EXPECT_NEAR(value(Vec3(1.0f / 3.0f), Shading::Flat), 2.0f, 1e-6f);
  constexpr int kN = 160;
  double sum = 0.0;
  int cells = 0;
  for (int i = 0; i < kN; ++i)
    for (int j = 0; i + j < kN; ++j)
      for (int up = 0; up < (i + j + 1 < kN ? 2 : 1); ++up) {  // the grid's upright and inverted cells
        const float a = (i + (up ? 2.0f : 1.0f) / 3.0f) / kN, b = (j + (up ? 2.0f : 1.0f) / 3.0f) / kN;
        sum += value(Vec3(a, b, 1.0f - a - b));
        ++cells;
      }
  EXPECT_EQ(cells, kN * kN);
  EXPECT_NEAR(sum / cells, 2.0, 1e-3);
  // Without leaf means the interpolant is the corners' alone.
  const VertexGather corners(sol, std::vector<Rgb>(sol.fans().size() * 2, Rgb(1.0f)));
  SolutionPoint mid;
  mid.leaf = leaf;
  Rgb out(0.0f);
  ASSERT_TRUE(corners.at(mid, true, Shading::Gouraud, out));
  EXPECT_FLOAT_EQ(out.y, 1.0f);
  // With each mean's noise given: d = 1 (luminance) above the corners, sigma^2 = 1 keeps
  // d^2 / (d^2 + sigma^2) = half of it, sigma^2 = 0 all of it.
  auto shrunk = [&](float variance) {
    const VertexGather v(sol, std::vector<Rgb>(sol.fans().size() * 2, Rgb(1.0f)),
                         std::vector<Rgb>(sol.leaves().size() * 2, Rgb(2.0f)), {},
                         std::vector<float>(sol.leaves().size() * 2, variance));
    SolutionPoint at;
    at.leaf = leaf;
    Rgb out(-1.0f);
    EXPECT_TRUE(v.at(at, true, Shading::Flat, out));
    return out.y;
  };
  EXPECT_NEAR(shrunk(1.0f), 1.5f, 1e-6f);
  EXPECT_NEAR(shrunk(0.0f), 2.0f, 1e-6f);
  EXPECT_EQ(errorOf([&] {
              VertexGather(sol, std::vector<Rgb>(sol.fans().size() * 2),
                           std::vector<Rgb>(sol.leaves().size() * 2), {}, std::vector<float>(3));
            }),
            "VertexGather: 3 variances for " + std::to_string(sol.leaves().size() * 2) + " leaf means");
  EXPECT_EQ(
      errorOf([&] { VertexGather(sol, std::vector<Rgb>(sol.fans().size() * 2), std::vector<Rgb>(4)); }),
      "VertexGather: 4 leaf means for " + std::to_string(sol.leaves().size()) + " leaves (two sides each)");
}

TEST(VertexGather, TheFitFollowsTheLeavesMeans) {
  // A linear field f over the Cornell box's solution: each fan's point value P is f at
  // its vertex, each leaf's mean M the mean of f at its corners (a linear field's mean).
  const Cornell c(200);
  const RadiositySolution& sol = *c.solution;
  const auto& fans = sol.fans();
  const auto& leaves = sol.leaves();
  auto f = [](const Vec3& p) { return 1.0f + 0.3f * p.x + 0.2f * p.y + 0.1f * p.z; };
  std::vector<Rgb> exact(fans.size() * 2), means(leaves.size() * 2);
  for (size_t i = 0; i < fans.size(); ++i) exact[i * 2] = exact[i * 2 + 1] = Rgb(f(fans[i].p));
  for (size_t i = 0; i < leaves.size(); ++i) {
    float m = 0.0f;
    for (int k = 0; k < 3; ++k) m += f(fans[static_cast<size_t>(sol.cornerFan(leaves[i], k))].p) / 3.0f;
    means[i * 2] = means[i * 2 + 1] = Rgb(m);
  }
  // Consistent data is its own fit: the values come back as given.
  const VertexGather same(sol, exact, means, {}, std::vector<float>(means.size(), 1.0f),
                          std::vector<float>(exact.size(), 1.0f));
  float worst = 0.0f;
  for (size_t i = 0; i < exact.size(); ++i)
    worst = std::max(worst, std::abs(same.values()[i].y - exact[i].y) / exact[i].y);
  EXPECT_LT(worst, 1e-5f);
  // Points with noise of variance 1/12 (uniform in +-0.5), means nearly exact: the fitted
  // values follow the means and keep a fraction of the points' noise (measured: RMS
  // 0.418 of it at 200 elements, where a wall has about as many leaves as corners: the
  // rest lies where the leaves' means cannot tell corners apart).
  std::vector<Rgb> noisy(exact.size());
  double noise2 = 0.0;
  for (size_t i = 0; i < exact.size(); ++i) {
    const float u = static_cast<float>(hashCombine(i / 2, 0x5eed) >> 40) / float(1 << 24) - 0.5f;
    noisy[i] = exact[i] + Rgb(u);
    noise2 += double(u) * u;
  }
  const VertexGather fit(sol, noisy, means, {}, std::vector<float>(means.size(), 1e-6f),
                         std::vector<float>(exact.size(), 1.0f / 12.0f));
  double err2 = 0.0;
  for (size_t i = 0; i < exact.size(); ++i) err2 += std::pow(double(fit.values()[i].y - exact[i].y), 2.0);
  const double ratio = std::sqrt(err2 / noise2);
  std::printf("fitted RMS error / the points' noise: %.4f\n", ratio);
  EXPECT_LT(ratio, 0.45);
  // Without the fan variances (or a side not gathered: variance -1) there is no fit.
  const VertexGather unfitted(sol, noisy, means, {}, std::vector<float>(means.size(), 1e-6f));
  EXPECT_EQ(std::memcmp(unfitted.values().data(), noisy.data(), noisy.size() * sizeof(Rgb)), 0);
  EXPECT_EQ(errorOf([&] {
              VertexGather(sol, noisy, means, {}, std::vector<float>(means.size(), 1.0f),
                           std::vector<float>(3));
            }),
            "VertexGather: 3 variances for " + std::to_string(exact.size()) + " fan sides");
}

TEST(VertexGather, SmoothingTowardTheSolutionTakesTheNoiseOut) {
  // The Cornell box's 200-element solution gathered with 16 rays a point, with and
  // without the smoothing toward the solution, against a 1024-ray gather: the smoothed
  // fan values are nearer (measured RMS relative error 0.112 against 0.153), and the
  // repeat gather measures the stratified estimates' noise below what their rays state
  // (measured 0.437 of it at the fans, 0.597 at the leaves).
  const Cornell c(200);
  const RadiositySolution& sol = *c.solution;
  VertexGatherOptions dense = fewRays();
  dense.rays = 1024;
  dense.seed = 11;
  const auto ref = gatherAtVertices(*c.scene, sol, dense);
  auto error = [&](bool smooth) {
    VertexGatherOptions o = fewRays();
    o.smoothTowardSolution = smooth;
    const auto g = gatherAtVertices(*c.scene, sol, o);
    double e2 = 0.0, r2 = 0.0;
    for (size_t i = 0; i < g->values().size(); ++i) {
      const double r = luminance(ref->values()[i]);
      if (!(r > 0.0)) continue;
      e2 += std::pow(luminance(g->values()[i]) - r, 2.0), r2 += r * r;
    }
    std::printf("smoothing %s: RMS error %.4f of the 1024-ray gather; noise scale fans %.3f leaves %.3f\n",
                smooth ? "on" : "off", std::sqrt(e2 / r2), g->stats().noiseScaleFans,
                g->stats().noiseScaleLeaves);
    return std::sqrt(e2 / r2);
  };
  const double off = error(false), on = error(true);
  EXPECT_LT(on, 0.8 * off);
  const auto g = gatherAtVertices(*c.scene, sol, fewRays());
  EXPECT_GT(g->stats().noiseScaleFans, 0.2f);
  EXPECT_LT(g->stats().noiseScaleFans, 0.7f);
  EXPECT_GT(g->stats().noiseScaleLeaves, 0.3f);
  EXPECT_LT(g->stats().noiseScaleLeaves, 0.8f);
}

TEST(VertexGather, LoadedGatherRendersTheSameImage) {
  const test::TempDir dir("vertex-gather");
  const Cornell c(200);
  const auto fresh = gatherAtVertices(*c.scene, *c.solution, fewRays());
  fresh->save(dir.file("g.vg"));
  const auto loaded = VertexGather::load(dir.file("g.vg"), *c.solution);
  ASSERT_EQ(loaded->values().size(), fresh->values().size());
  EXPECT_EQ(
      std::memcmp(loaded->values().data(), fresh->values().data(), fresh->values().size() * sizeof(Rgb)), 0);
  EXPECT_EQ(loaded->stats().rays, fresh->stats().rays);
  expectBitIdentical(c.render(fresh), c.render(loaded));
  // No temporary is left beside the file.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

TEST(VertexGather, BadFilesAreRefusedWithTheirExactMessage) {
  const test::TempDir dir("vertex-gather");
  const Cornell c(200);
  const auto gather = gatherAtVertices(*c.scene, *c.solution, fewRays());
  const std::string path = dir.file("g.vg");
  gather->save(path);
  // Gathered over another solution of the same scene (another element budget).
  const Cornell other(120);
  EXPECT_EQ(errorOf([&] { VertexGather::load(path, *other.solution); }),
            "vertex gather file '" + path + "' was gathered over another radiosity solution (" +
                std::to_string(c.solution->fans().size()) + " vertex fans; this solution has " +
                std::to_string(other.solution->fans().size()) + "): gather again");
  // Truncated.
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = dir.file("cut.vg");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() - 5);
  EXPECT_EQ(errorOf([&] { VertexGather::load(cut, *c.solution); }),
            "vertex gather file '" + cut + "' is truncated or corrupt");
  // Trailing bytes.
  const std::string longer = dir.file("long.vg");
  std::ofstream(longer, std::ios::binary) << bytes << "x";
  EXPECT_EQ(errorOf([&] { VertexGather::load(longer, *c.solution); }),
            "vertex gather file '" + longer + "' is truncated or corrupt");
  // Not a gather file at all, another version, none there.
  const std::string junk = dir.write("junk.vg", "not a gather");
  EXPECT_EQ(errorOf([&] { VertexGather::load(junk, *c.solution); }),
            "'" + junk + "' is not a radray vertex gather file");
  std::string v3 = bytes;
  v3[8] = 3;
  const std::string version = dir.file("v3.vg");
  std::ofstream(version, std::ios::binary) << v3;
  EXPECT_EQ(errorOf([&] { VertexGather::load(version, *c.solution); }),
            "vertex gather file '" + version + "' has version 3; this build reads version 2");
  EXPECT_EQ(errorOf([&] { VertexGather::load(dir.file("none.vg"), *c.solution); }),
            "cannot open vertex gather file '" + dir.file("none.vg") + "'");
  EXPECT_EQ(errorOf([&] { VertexGather(*c.solution, std::vector<Rgb>(3)); }),
            "spreadToCorners: 3 values for " + std::to_string(c.solution->fans().size()) +
                " fans (two sides each)");
}

TEST(VertexGather, ItsBytesAreItsFilesAndReadBackTheSame) {
  // toBytes() is what save() writes (an MPI job broadcasts them, docs/mpi.md); fromBytes
  // reads them with load()'s errors, `name` standing for the file.
  const test::TempDir dir("vertex-gather");
  const Cornell c(200);
  const auto fresh = gatherAtVertices(*c.scene, *c.solution, fewRays());
  fresh->save(dir.file("g.vg"));
  std::ifstream in(dir.file("g.vg"), std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string bytes = fresh->toBytes();
  EXPECT_EQ(bytes, file);
  const auto back = VertexGather::fromBytes(bytes, "the broadcast gather", *c.solution);
  ASSERT_EQ(back->values().size(), fresh->values().size());
  EXPECT_EQ(std::memcmp(back->values().data(), fresh->values().data(), fresh->values().size() * sizeof(Rgb)),
            0);
  ASSERT_EQ(back->leafMeans().size(), fresh->leafMeans().size());
  EXPECT_EQ(std::memcmp(back->leafMeans().data(), fresh->leafMeans().data(),
                        fresh->leafMeans().size() * sizeof(Rgb)),
            0);
  EXPECT_EQ(back->stats().rays, fresh->stats().rays);
  EXPECT_EQ(back->stats().leafRays, fresh->stats().leafRays);
  EXPECT_EQ(back->solutionFingerprint(), fresh->solutionFingerprint());
  EXPECT_EQ(back->toBytes(), bytes);
  expectBitIdentical(c.render(fresh), c.render(back));
  EXPECT_EQ(errorOf([&] {
              VertexGather::fromBytes(bytes.substr(0, bytes.size() - 1), "the broadcast gather", *c.solution);
            }),
            "vertex gather file 'the broadcast gather' is truncated or corrupt");
  EXPECT_EQ(errorOf([&] { VertexGather::fromBytes("", "the broadcast gather", *c.solution); }),
            "'the broadcast gather' is not a radray vertex gather file");
  const Cornell other(120);
  EXPECT_EQ(errorOf([&] { VertexGather::fromBytes(bytes, "the broadcast gather", *other.solution); }),
            "vertex gather file 'the broadcast gather' was gathered over another radiosity solution (" +
                std::to_string(c.solution->fans().size()) + " vertex fans; this solution has " +
                std::to_string(other.solution->fans().size()) + "): gather again");
}

TEST(VertexGather, SolveWritesAGatherThatRenderSceneReads) {
  // `radray solve --vertex-gather-out` then `radray render --solution --vertex-gather-file`:
  // the same image as `render --solution` gathering afresh.
  const test::TempDir dir("vertex-gather");
  RenderOptions o;
  o.width = 16;
  o.height = 12;
  o.spp = 2;
  o.vertexGather = 16;
  o.vertexGatherOut = dir.file("g.vg");
  solveScene(kCornell, o, dir.file("s.sol"));
  o.vertexGatherOut.clear();
  o.solution = dir.file("s.sol");
  const RenderResult fresh = renderScene(kCornell, o);
  o.vertexGatherFile = dir.file("g.vg");
  const RenderResult loaded = renderScene(kCornell, o);
  expectBitIdentical(fresh.image, loaded.image);
  EXPECT_GT(fresh.stats.stageSeconds.size(), 0u);
  bool gathered = false, read = false;
  for (const auto& [stage, s] : fresh.stats.stageSeconds) gathered |= stage == "vertex gather";
  for (const auto& [stage, s] : loaded.stats.stageSeconds) read |= stage == "load vertex gather";
  EXPECT_TRUE(gathered);
  EXPECT_TRUE(read);
  for (const auto& [stage, s] : loaded.stats.stageSeconds) EXPECT_NE(stage, "vertex gather");

  // Only with the solution it was gathered over, and only for a method that reads it.
  RenderOptions bad = o;
  bad.solution.clear();
  EXPECT_EQ(errorOf([&] { renderScene(kCornell, bad); }),
            "a vertex gather file ('" + o.vertexGatherFile +
                "') needs the solution file it was gathered over (--solution)");
  bad = o;
  bad.method = "path";
  EXPECT_EQ(errorOf([&] { renderScene(kCornell, bad); }),
            "a vertex gather file ('" + o.vertexGatherFile + "') is read by method hybrid only, not path");
  bad = o;
  bad.vertexGather = 0;
  EXPECT_EQ(errorOf([&] { renderScene(kCornell, bad); }),
            "a vertex gather file ('" + o.vertexGatherFile +
                "') with --gather or --vertex-gather 0: those read no vertex gather");
}

TEST(VertexGather, SessionHoldsTheGatherAndSavesIt) {
  const test::TempDir dir("vertex-gather");
  SessionOptions so;
  so.width = 16;
  so.height = 12;
  so.spp = 2;
  so.hybrid.vertexGather = 16;
  Session a = Session::load(kCornell, so);
  a.solve();
  a.saveSolution(dir.file("s.sol"));
  a.saveVertexGather(dir.file("g.vg"));
  so.radiosity.solutionFile = dir.file("s.sol");
  so.hybrid.vertexGatherFile = dir.file("g.vg");
  Session b = Session::load(kCornell, so);
  expectBitIdentical(a.render().image, b.render().image);
  SessionOptions path = so;
  path.method = RenderMethod::Path;
  path.radiosity.solutionFile.clear();
  path.hybrid.vertexGatherFile.clear();
  Session p = Session::load(kCornell, path);
  p.solve();
  EXPECT_EQ(errorOf([&] { p.saveVertexGather(dir.file("p.vg")); }),
            "saveVertexGather: the session holds no vertex gather (solve first; method path gathers none)");
}

}  // namespace
}  // namespace radray
