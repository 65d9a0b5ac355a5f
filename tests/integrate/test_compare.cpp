// `radray compare` as a library: the files it writes, the error it measures (the path
// tracer converges, Whitted does not), references given or made, and its pictures.
// Figures in the comments were measured on this machine (24x24 Bitterli box, seeds 1-8).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "integrate/compare.h"
#include "integrate/compare_plot.h"
#include "radray/error.h"
#include "radray/radray.h"

namespace radray {
namespace {

namespace fs = std::filesystem;

const std::string kCornell = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("radray_compare_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& s, char c) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, c);) out.push_back(x);
  return out;
}

CompareOptions cornellOptions(const fs::path& out) {
  CompareOptions o;
  o.scenePath = kCornell;
  o.methods = {"whitted", "path"};
  o.width = 24;
  o.height = 24;
  o.sppLadder = {1, 4, 16, 64};
  o.render.adaptiveError = 0.0f;  // each rung exactly its spp: the 1/spp law below
  o.seed = 1;
  o.referenceRelMse = 1e-3;
  o.referenceSeconds = 30;
  o.outDir = out.string();
  return o;
}

/// One comparison shared by the tests that only read its outputs (about 0.5 s).
struct CornellRun {
  fs::path dir = freshDir("cornell");
  CompareOptions options = cornellOptions(dir);
  CompareResult result = runCompare(options);
  ~CornellRun() {  // kept when a test failed: its images, reference and error maps
    if (!::testing::UnitTest::GetInstance()->Failed()) fs::remove_all(dir);
  }
  const CompareRun& run(const std::string& method, const std::string& setting) const {
    for (const auto& r : result.runs)
      if (r.method == method && r.setting == setting) return r;
    throw Error("no run " + method + " " + setting);
  }
};

const CornellRun& cornell() {
  static const CornellRun run;
  return run;
}

TEST(Compare, WritesEveryFileAndNoTemporaries) {
  const auto& c = cornell();
  std::vector<std::string> expected = {"reference.exr", "reference.png", "error_scale.png", "results.csv",
                                       "plot.svg",      "plot.png",      "index.html"};
  for (const char* m : {"whitted", "path"})
    for (const char* s : {"spp1", "spp4", "spp16", "spp64"})
      for (const char* suffix : {".exr", ".png", "_error.png"})
        expected.push_back(std::string(m) + "_" + s + suffix);
  for (const auto& f : expected) {
    EXPECT_TRUE(fs::is_regular_file(c.dir / f)) << f;
    EXPECT_GT(fs::file_size(c.dir / f), 0u) << f;
    EXPECT_NE(std::find(c.result.files.begin(), c.result.files.end(), f), c.result.files.end()) << f;
  }
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(c.dir)) {
    ++files;
    EXPECT_NE(e.path().filename().string()[0], '.') << "temporary left: " << e.path();
  }
  EXPECT_EQ(files, expected.size());
  EXPECT_EQ(c.result.files.size(), expected.size());
}

TEST(Compare, ReferenceRecordsItsSamplesAndNoise) {
  const auto& c = cornell();
  const Image ref = readImage((c.dir / "reference.exr").string());
  EXPECT_EQ(ref.width(), 24);
  EXPECT_EQ(ref.height(), 24);
  EXPECT_EQ(ref.metadata().at("method"), "path");
  EXPECT_EQ(std::stoi(ref.metadata().at("spp")), c.result.referenceSpp);
  EXPECT_EQ(ref.metadata().at("reference.max_depth"), "unlimited");  // whatever the scene's max_depth (65)
  EXPECT_EQ(ref.metadata().at("reference.rr_depth"), "5");           // Mitsuba's default, the scene's
  const double noise = std::stod(ref.metadata().at("noise_relmse"));
  EXPECT_LE(noise, 1e-3);  // measured: 256 spp, 7.6e-4
  EXPECT_EQ(ref.metadata().at("reference.converged"), "true");
  EXPECT_TRUE(c.result.referenceMade);
}

TEST(Compare, ResultsCsvHasOneRowPerRun) {
  const auto& c = cornell();
  const auto rows = lines(c.dir / "results.csv");
  ASSERT_EQ(rows.size(), 9u);
  EXPECT_EQ(rows[0], "method,setting,spp,seconds,relmse,rmse,ssim");
  for (size_t i = 1; i < rows.size(); ++i) {
    const auto f = split(rows[i], ',');
    ASSERT_EQ(f.size(), 7u) << rows[i];
    EXPECT_EQ(f[0], i <= 4 ? "whitted" : "path");
    EXPECT_EQ(f[1], "spp" + f[2]);
    EXPECT_GT(std::stod(f[3]), 0.0);
    EXPECT_GT(std::stod(f[4]), 0.0);
    EXPECT_GT(std::stod(f[5]), 0.0);
    EXPECT_LE(std::stod(f[6]), 1.0);
  }
  // The CSV carries the numbers the result holds.
  EXPECT_EQ(split(rows[8], ',')[4], [&] {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", c.run("path", "spp64").error.relMse);
    return std::string(b);
  }());
}

TEST(Compare, PathTracerErrorFallsAsOneOverSpp) {
  const auto& c = cornell();
  // Unbiased: relMSE ~ 1/spp, so 16x the samples -> about 1/16 the error (a little less:
  // the pixel samples are stratified, raytrace/sampler.h; and the reference's own noise,
  // 7.6e-4, adds to both). Measured 4 -> 64 spp over seeds 1-8: ratio 15.5 .. 20.5
  // (relMSE 0.062..0.079 -> 0.0033..0.0045). Accepted: 10 .. 32. (1 spp is left out of the
  // ratio: its error is dominated by rare bright samples, ratio 1 -> 64 spp 74 .. 134.)
  const double e4 = c.run("path", "spp4").error.relMse, e64 = c.run("path", "spp64").error.relMse;
  EXPECT_GT(e4 / e64, 10.0) << e4 << " " << e64;
  EXPECT_LT(e4 / e64, 32.0) << e4 << " " << e64;
  // Falls at every step of the ladder; SSIM rises.
  double last = 1e30;
  for (const char* s : {"spp1", "spp4", "spp16", "spp64"}) {
    EXPECT_LT(c.run("path", s).error.relMse, last) << s;
    last = c.run("path", s).error.relMse;
  }
  EXPECT_GT(c.run("path", "spp64").error.ssim, c.run("path", "spp4").error.ssim);
  EXPECT_GT(c.run("path", "spp64").error.ssim, 0.95);  // measured 0.98
}

TEST(Compare, PathRowsUseTheReferencesPathLengthNotTheScenesDepthCut) {
  // A closed box of albedo 0.5 whose inside emits radiance 1: L = 1/(1 - 0.5) = 2. The
  // scene says path_depth 1, which would cut the path tracer at 1 + 0.5 = 1.5; the
  // reference runs at unlimited depth, and so must the ladder's path rows, or they
  // measure the depth cut (25% darker) instead of noise.
  const fs::path dir = freshDir("depth");
  fs::create_directories(dir);
  const fs::path scene = dir / "box.json";
  std::ofstream(scene)
      << R"({"camera": {"fov": 90, "look_at": {"eye": [0.1, -0.2, 0.05], "target": [0.4, 0.3, 1],
    "up": [0, 1, 0]}}, "film": {"width": 8, "height": 8}, "render": {"spp": 4, "path_depth": 1},
    "materials": {"wall": {"kd": 0.5}},
    "shapes": [{"type": "box", "material": "wall", "min": [-1, -1, -1], "max": [1, 1, 1],
                "flip_normals": true, "emission": 1}]})";
  CompareOptions o;
  o.scenePath = scene.string();
  o.methods = {"path"};
  o.sppLadder = {64};
  o.seed = 3;
  o.referenceRelMse = 1e-4;
  o.referenceSeconds = 20;
  o.outDir = (dir / "out").string();
  auto meanOfRun = [&](const std::string& outDir) {
    const Image img = readImage((fs::path(outDir) / "path_spp64.exr").string());
    double mean = 0.0;
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x) mean += img.at(x, y, img.channelIndex("G"));
    return mean / (img.width() * img.height());
  };
  const CompareResult r = runCompare(o);
  ASSERT_EQ(r.runs.size(), 1u);
  // Measured mean 1.99 and relMSE 2.4e-3 (Russian-roulette noise at 64 spp); the cut
  // would give 1.5 and relMSE ~0.06.
  EXPECT_NEAR(meanOfRun(o.outDir), 2.0, 0.04);
  EXPECT_LT(r.runs[0].error.relMse, 1e-2);
  // An explicit path length in the options still wins.
  o.render.pathDepth = 1;
  o.referencePath = (dir / "out" / "reference.exr").string();
  o.outDir = (dir / "cut").string();
  const CompareResult cut = runCompare(o);
  EXPECT_NEAR(meanOfRun(o.outDir), 1.5, 0.03);
  EXPECT_GT(cut.runs[0].error.relMse, 0.03);
  fs::remove_all(dir);
}

TEST(Compare, WhittedErrorStaysHigh) {
  const auto& c = cornell();
  // No interreflection: the error levels off at its bias. Measured at 64 spp over seeds
  // 1-8: relMSE 0.0721 .. 0.0738 (16 spp: 0.0729 .. 0.0766); the path tracer's 0.0033..0.0045.
  const double w16 = c.run("whitted", "spp16").error.relMse, w64 = c.run("whitted", "spp64").error.relMse;
  EXPECT_GT(w64, 0.05);
  EXPECT_LT(w16 / w64, 1.3) << "Whitted's error should have levelled off";
  EXPECT_GT(w64, 8.0 * c.run("path", "spp64").error.relMse);
}

TEST(Compare, GivenReferenceIsReadAndGivesTheSameErrors) {
  const auto& c = cornell();
  const fs::path d = freshDir("given");
  CompareOptions o = cornellOptions(d);
  o.methods = {"path"};
  o.sppLadder = {16};
  o.referencePath = (c.dir / "reference.exr").string();
  const CompareResult r = runCompare(o);
  EXPECT_FALSE(r.referenceMade);
  EXPECT_FALSE(fs::exists(d / "reference.exr"));
  EXPECT_EQ(r.referenceSpp, c.result.referenceSpp);
  ASSERT_EQ(r.runs.size(), 1u);
  // Same seed, same reference: the same image and so the same error.
  EXPECT_DOUBLE_EQ(r.runs[0].error.relMse, c.run("path", "spp16").error.relMse);
  fs::remove_all(d);
}

TEST(Compare, ReferenceOfAnotherSizeIsAClearError) {
  const auto& c = cornell();
  const fs::path d = freshDir("size");
  CompareOptions o = cornellOptions(d);
  o.width = o.height = 16;
  o.referencePath = (c.dir / "reference.exr").string();
  try {
    runCompare(o);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "reference '" + o.referencePath +
                                         "' is 24x24 but the renders are 16x16; give --width and --height to "
                                         "match it");
  }
  // Nothing was written.
  EXPECT_TRUE(!fs::exists(d) || fs::is_empty(d));
  fs::remove_all(d);
}

TEST(Compare, UnknownMethodListsTheValidOnesAsRenderDoes) {
  std::string valid;
  for (const auto& m : availableMethods()) valid += (valid.empty() ? "" : ", ") + m;
  for (const std::string name : {"radiosity", "hybrid", "pathh"}) {
    const auto& all = availableMethods();
    if (std::find(all.begin(), all.end(), name) != all.end()) continue;  // this build has it
    const fs::path d = freshDir("method");
    CompareOptions o = cornellOptions(d);
    o.methods = {"path", name};
    std::string compareMsg, renderMsg;
    try {
      runCompare(o);
    } catch (const Error& e) {
      compareMsg = e.what();
    }
    RenderOptions ro;
    ro.method = name;
    try {
      renderScene(kCornell, ro);
    } catch (const Error& e) {
      renderMsg = e.what();
    }
    EXPECT_EQ(compareMsg, "unknown method '" + name + "'; valid methods: " + valid);
    EXPECT_EQ(compareMsg, renderMsg);
    EXPECT_FALSE(fs::exists(d)) << "checked before anything is written";
  }
}

TEST(Compare, TimeBudgetLadder) {
  const auto& c = cornell();
  const fs::path d = freshDir("budget");
  CompareOptions o = cornellOptions(d);
  o.methods = {"path"};
  o.timeBudgets = {0.02, 0.08};
  o.referencePath = (c.dir / "reference.exr").string();
  const CompareResult r = runCompare(o);
  ASSERT_EQ(r.runs.size(), 2u);
  EXPECT_EQ(r.runs[0].setting, "t0.02s");
  EXPECT_EQ(r.runs[1].setting, "t0.08s");
  EXPECT_TRUE(fs::exists(d / "path_t0.08s.exr"));
  EXPECT_GE(r.runs[1].spp, r.runs[0].spp);
  fs::remove_all(d);
}

TEST(Compare, BadLaddersAreErrors) {
  CompareOptions o = cornellOptions(freshDir("ladder"));
  o.sppLadder = {4, 0};
  EXPECT_THROW(runCompare(o), Error);
  o.sppLadder = {};
  EXPECT_THROW(runCompare(o), Error);
  o.sppLadder = {4};
  o.timeBudgets = {-1};
  EXPECT_THROW(runCompare(o), Error);
  o.timeBudgets = {};
  o.methods = {"path", "path"};
  EXPECT_THROW(runCompare(o), Error);
}

TEST(ComparePlot, InfernoEndsAndScale) {
  EXPECT_EQ(hexColor(inferno(0.0)), "#000004");
  EXPECT_EQ(hexColor(inferno(1.0)), "#fcffa4");
  EXPECT_EQ(hexColor(inferno(0.5)), "#bc3754");
  EXPECT_EQ(hexColor(inferno(-1.0)), "#000004");  // clamped
  const ErrorScale s{1e-4, 1.0};
  EXPECT_DOUBLE_EQ(s.position(1e-4), 0.0);
  EXPECT_NEAR(s.position(1e-2), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(s.position(10.0), 1.0);
  EXPECT_DOUBLE_EQ(s.position(0.0), 0.0);
  Image map(2, 1, {"relMSE"});
  map.at(0, 0, 0) = 0.0f;
  map.at(1, 0, 0) = 5.0f;
  const Image fc = falseColor(map, s);
  EXPECT_LT(fc.at(0, 0, 0) + fc.at(0, 0, 1) + fc.at(0, 0, 2), 0.01f);  // inferno's black
  EXPECT_GT(fc.at(1, 0, 1), 0.9f);                                     // inferno's pale yellow
}

TEST(ComparePlot, SvgAndPngShowTheSameSeries) {
  PlotSpec spec;
  spec.series = {{"whitted", {{0.01, 0.3}, {0.04, 0.09}, {0.16, 0.08}}},
                 {"path", {{0.02, 0.4}, {0.08, 0.02}, {0.32, 0.004}}}};
  const auto shapes = layoutLogLogPlot(spec);
  const std::string svg = plotToSvg(spec, shapes);
  size_t polylines = 0, circles = 0;
  for (size_t p = 0; (p = svg.find("<polyline", p)) != std::string::npos; ++p) ++polylines;
  for (size_t p = 0; (p = svg.find("<circle", p)) != std::string::npos; ++p) ++circles;
  EXPECT_EQ(polylines, 2u);
  EXPECT_EQ(circles, 6u + 2u);  // the points and the legend's markers
  // Decades 1e-3 .. 1 on y, 0.01 .. 1 on x; labels and legend.
  for (const char* t :
       {">1e-3<", ">0.01<", ">0.1<", ">1<", ">whitted<", ">path<", ">relMSE<", ">wall time (s)<"})
    EXPECT_NE(svg.find(t), std::string::npos) << t;
  EXPECT_NE(svg.find("stroke=\"" + hexColor(seriesColor(0)) + "\""), std::string::npos);
  const Image png = plotToImage(spec, shapes);
  ASSERT_EQ(png.width(), spec.width);
  ASSERT_EQ(png.height(), spec.height);
  // Every series colour shows in the raster (the lines and markers were drawn).
  for (int i = 0; i < 2; ++i) {
    const SrgbColor c = seriesColor(i);
    auto lin = [](float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); };
    int hits = 0;
    for (int y = 0; y < png.height(); ++y)
      for (int x = 0; x < png.width(); ++x)
        hits += std::abs(png.at(x, y, 0) - lin(c.r)) < 0.01f &&
                std::abs(png.at(x, y, 1) - lin(c.g)) < 0.01f && std::abs(png.at(x, y, 2) - lin(c.b)) < 0.01f;
    EXPECT_GT(hits, 200) << "series " << i;
  }
}

}  // namespace
}  // namespace radray
