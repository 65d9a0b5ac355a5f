// `radray compare` end to end: flags, the files, exact errors, and the report page as
// headless Chromium renders it (Debian's chromium package; scripts/test.sh installs it).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "cli_runner.h"
#include "integrate/compare.h"
#include "radray/image.h"
#include "radray/radray.h"

namespace fs = std::filesystem;

namespace {

using CmdRun = radray::test::CliRun;
using radray::test::runCli;
using radray::test::runCommand;

const std::string kCornell = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("radray_cmpcli_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

/// The Cornell box compared once per process (about 1 s): whitted and path, 32x32. The
/// directory is removed at exit unless a test failed (then it holds the evidence).
struct ComparedDir {
  fs::path dir = freshDir("cornell");
  ComparedDir() {
    const CmdRun r = runCli("compare " + kCornell +
                            " --methods whitted,path --width 32 --height 32 --ladder 1,4,16 "
                            "--seed 3 --reference-relmse 2e-3 --out " +
                            dir.string());
    if (r.exitCode != 0) ADD_FAILURE() << r.out;
  }
  ~ComparedDir() {
    if (!::testing::UnitTest::GetInstance()->Failed()) fs::remove_all(dir);
  }
};

const fs::path& comparedDir() {
  static const ComparedDir d;
  return d.dir;
}

TEST(CompareCli, HelpListsEveryFlag) {
  const CmdRun r = runCli("compare --help");
  EXPECT_EQ(r.exitCode, 0);
  for (const char* flag :
       {"--methods", "--reference", "--reference-relmse", "--reference-time", "--width", "--height",
        "--ladder", "--time-budgets", "--seed", "--threads", "--out", "whitted"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
}

TEST(CompareCli, WritesTheReport) {
  const fs::path& d = comparedDir();
  for (const char* f :
       {"reference.exr", "reference.png", "results.csv", "plot.svg", "plot.png", "index.html",
        "error_scale.png", "whitted_spp1.exr", "whitted_spp16.png", "path_spp4_error.png", "path_spp16.exr"})
    EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
  std::ifstream csv(d / "results.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "method,setting,spp,seconds,relmse,rmse,ssim");
  int rows = 0;
  for (std::string l; std::getline(csv, l);) ++rows;
  EXPECT_EQ(rows, 6);
  // The page links only to files beside it: it works offline.
  std::ifstream f(d / "index.html");
  const std::string html((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  for (const char* ref :
       {"plot.png", "reference.png", "path_spp16.png", "path_spp16_error.png", "results.csv"})
    EXPECT_NE(html.find(std::string("\"") + ref + "\""), std::string::npos) << ref;
}

TEST(CompareCli, UnknownMethodIsTheRenderError) {
  std::string valid;
  for (const auto& m : radray::availableMethods()) valid += (valid.empty() ? "" : ", ") + m;
  for (const std::string name : {"radiosity", "hybrid", "bogus"}) {
    const auto& all = radray::availableMethods();
    if (std::find(all.begin(), all.end(), name) != all.end()) continue;  // this build has it
    const fs::path d = freshDir("method");
    const CmdRun r = runCli("compare " + kCornell + " --methods whitted," + name + " --out " + d.string());
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_NE(r.out.find("radray: error: unknown method '" + name + "'; valid methods: " + valid),
              std::string::npos)
        << r.out;
    EXPECT_FALSE(fs::exists(d));
  }
}

TEST(CompareCli, GivenReferenceMustMatchTheSize) {
  const fs::path ref = comparedDir() / "reference.exr";
  const fs::path d = freshDir("size");
  const CmdRun r = runCli("compare " + kCornell + " --methods path --width 16 --height 16 --reference " +
                          ref.string() + " --out " + d.string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find("radray: error: reference '" + ref.string() +
                       "' is 32x32 but the renders are 16x16; give --width and --height to match it"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(!fs::exists(d) || fs::is_empty(d));
  fs::remove_all(d);
}

TEST(CompareCli, TimeBudgetsWithAGivenReference) {
  const fs::path d = freshDir("budgets");
  const CmdRun r = runCli("compare " + kCornell +
                          " --methods path --width 32 --height 32 --time-budgets 0.02,0.05 "
                          "--reference " +
                          (comparedDir() / "reference.exr").string() + " --out " + d.string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_TRUE(fs::exists(d / "path_t0.02s.png"));
  EXPECT_TRUE(fs::exists(d / "path_t0.05s_error.png"));
  EXPECT_FALSE(fs::exists(d / "reference.exr"));
  fs::remove_all(d);
}

/// Mean and standard deviation of the luminance of a screenshot's box, and the fraction
/// of its pixels that are not (near) white.
struct BoxStats {
  double mean = 0, stddev = 0, inked = 0;
};

BoxStats boxStats(const radray::Image& img, int x0, int y0, int w, int h) {
  double s = 0, s2 = 0, ink = 0;
  int n = 0;
  for (int y = y0; y < std::min(y0 + h, img.height()); ++y)
    for (int x = x0; x < std::min(x0 + w, img.width()); ++x) {
      const double v = (img.at(x, y, 0) + img.at(x, y, 1) + img.at(x, y, 2)) / 3.0;
      s += v;
      s2 += v * v;
      ink += v < 0.9;
      ++n;
    }
  BoxStats b;
  if (n == 0) return b;
  b.mean = s / n;
  b.stddev = std::sqrt(std::max(0.0, s2 / n - b.mean * b.mean));
  b.inked = ink / n;
  return b;
}

/// Screenshots `page` with headless Chromium at kW x kH CSS pixels (scale 1).
constexpr int kW = 1400, kH = 1100;
radray::Image screenshot(const fs::path& page, const std::string& name) {
  const std::string chromium = "/usr/bin/chromium";
  if (!fs::exists(chromium))
    throw std::runtime_error("Debian's chromium is not installed at " + chromium +
                             ": the report's screenshot test needs it (scripts/test.sh installs it; by hand: "
                             "apt-get install -y --no-install-recommends chromium)");
  const fs::path profile = freshDir("chromium_profile_" + name);
  fs::create_directories(profile);
  const fs::path shot = freshDir("shot_" + name).string() + ".png";
  const CmdRun r = runCommand(
      chromium +
      " --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking "
      "--disable-component-update --disable-sync --hide-scrollbars "
      "--force-device-scale-factor=1 --user-data-dir=" +
      profile.string() + " --screenshot=" + shot.string() + " --window-size=" + std::to_string(kW) + "," +
      std::to_string(kH) + " file://" + fs::absolute(page).string());
  fs::remove_all(profile);
  if (!fs::exists(shot)) throw std::runtime_error("chromium wrote no screenshot:\n" + r.out);
  radray::Image img = radray::readImage(shot.string());
  fs::remove(shot);
  return img;
}

/// What is wrong with a screenshot of the report: "" when the plot, the reference and the
/// runs' images all show where the page lays them out.
std::string reportProblems(const radray::Image& img) {
  std::string problems;
  auto bad = [&](const std::string& what, const BoxStats& b) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s (mean %.3f, stddev %.3f, inked %.3f); ", what.c_str(), b.mean,
                  b.stddev, b.inked);
    problems += buf;
  };
  if (img.width() != kW || img.height() != kH)
    return "screenshot is not " + std::to_string(kW) + "x" + std::to_string(kH);
  // The plot: white with black axes and coloured lines; a few percent of it inked.
  const auto* p = radray::kReportPlotBox;
  const BoxStats plot = boxStats(img, p[0], p[1], p[2], p[3]);
  if (!(plot.stddev > 0.08 && plot.inked > 0.01 && plot.mean > 0.6))
    bad("plot region blank or not a plot", plot);
  // The reference image fills its box: dark walls and a bright lamp, nothing white.
  const auto* q = radray::kReportReferenceBox;
  const BoxStats ref = boxStats(img, q[0], q[1], q[2], q[3]);
  if (!(ref.stddev > 0.05 && ref.inked > 0.9)) bad("reference image not in its box", ref);
  // The runs' images and error maps below: count 40x40 tiles that are mostly inked. The
  // 160x160 px pictures hold about 9 whole tiles each; 12 pictures, most in view.
  int imageTiles = 0;
  for (int y = radray::kReportRunsTop; y + 40 <= kH; y += 40)
    for (int x = 0; x + 40 <= kW; x += 40) imageTiles += boxStats(img, x, y, 40, 40).inked > 0.95;
  if (imageTiles <= 40) problems += "run images missing (" + std::to_string(imageTiles) + " inked tiles); ";
  // A control: the page's margin left of the plot is blank.
  const BoxStats margin = boxStats(img, 0, p[1], 10, p[3]);
  if (!(margin.stddev < 0.01)) bad("left margin not blank", margin);
  return problems;
}

TEST(CompareCli, ReportRendersInHeadlessChromium) {
  const fs::path& d = comparedDir();
  ASSERT_TRUE(fs::exists(d / "index.html"));
  radray::Image img;
  try {
    img = screenshot(d / "index.html", "report");
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  EXPECT_EQ(reportProblems(img), "");
}

TEST(CompareCli, ScreenshotCheckSeesAPageWithoutItsImages) {
  // The same page without the pictures beside it (broken links): the check must say so.
  const fs::path d = freshDir("noimages");
  fs::create_directories(d);
  fs::copy_file(comparedDir() / "index.html", d / "index.html");
  radray::Image img;
  try {
    img = screenshot(d / "index.html", "noimages");
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const std::string problems = reportProblems(img);
  EXPECT_NE(problems.find("plot region"), std::string::npos) << problems;
  EXPECT_NE(problems.find("reference image"), std::string::npos) << problems;
  EXPECT_NE(problems.find("run images missing"), std::string::npos) << problems;
  fs::remove_all(d);
}

}  // namespace
