// `radray bake` and `radray probe` end to end: files written (atomically), bad input
// refused with the file:line and no output.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_runner.h"

namespace fs = std::filesystem;

namespace {

using radray::test::CliRun;
using radray::test::freshDir;
using radray::test::runCli;

std::string data(const std::string& f) {
  return std::string(RADRAY_SOURCE_DIR) + "/tests/data/radiosity/" + f;
}

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}

TEST(BakeCli, WritesPlyAndGlb) {
  const fs::path d = freshDir("bakecli_bake");
  for (const char* name : {"lit.ply", "lit.glb"}) {
    const CliRun r = runCli("bake " + data("box_on_floor.json") + " --elements 100 --threads 2 --seed 1 -o " +
                            (d / name).string() + " --stats " + (d / (std::string(name) + ".json")).string());
    ASSERT_EQ(r.exitCode, 0) << r.out;
    EXPECT_NE(r.out.find("wrote " + (d / name).string()), std::string::npos) << r.out;
    EXPECT_GT(fs::file_size(d / name), 1000u);
  }
  const auto ply = lines(d / "lit.ply");
  ASSERT_GT(ply.size(), 10u);
  EXPECT_EQ(ply[0], "ply");
  bool red = false;
  for (const auto& l : ply) red = red || l == "property uchar red";
  EXPECT_TRUE(red);
  // Only the outputs and their stats: no temporaries left.
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 4);
}

TEST(BakeCli, RefusesAnUnknownFormatBeforeSolving) {
  const fs::path d = freshDir("bakecli_badext");
  const CliRun r = runCli("bake " + data("box_on_floor.json") + " -o " + (d / "lit.obj").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find("unsupported mesh format; valid formats: .ply, .glb"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("radiosity"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_empty(d));
}

TEST(ProbeCli, WritesOneRowPerPointMatchingTheCornerFormula) {
  const fs::path d = freshDir("bakecli_probe");
  const fs::path out = d / "E.csv";
  const CliRun r = runCli("probe " + data("square_lamp.json") + " --points " + data("points.csv") + " -o " +
                          out.string() + " --elements 16 --threads 2 -q");
  ASSERT_EQ(r.exitCode, 0) << r.out;
  const auto rows = lines(out);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], "x,y,z,direct_r,direct_g,direct_b,indirect_r,indirect_g,indirect_b");
  // Row 1: under the lamp's corner, E = pi L F (KNOWN-ANSWERS.md), 2 x 1 lamp 1 above, L = 5.
  const double A = 2, B = 1, pi = 3.14159265358979323846;
  const double F = (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
                    B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B))) /
                   (2 * pi);
  std::vector<double> v;
  std::stringstream ss(rows[1]);
  for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
  ASSERT_EQ(v.size(), 9u);
  EXPECT_EQ(v[0], 0.0);
  for (int c = 3; c < 6; ++c) EXPECT_NEAR(v[c] / (pi * 5 * F), 1.0, 1e-2) << rows[1];
  for (int c = 6; c < 9; ++c) EXPECT_EQ(v[c], 0.0) << rows[1];
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);
}

TEST(ProbeCli, BadPointsFileNamesFileAndLineAndWritesNothing) {
  const fs::path d = freshDir("bakecli_probebad");
  const CliRun h = runCli("probe " + data("square_lamp.json") + " --points " + data("bad_header.csv") +
                          " -o " + (d / "E.csv").string());
  EXPECT_EQ(h.exitCode, 1);
  EXPECT_NE(h.out.find(data("bad_header.csv") +
                       ":1: the header must be exactly 'x,y,z,nx,ny,nz', got 'x,y,z,nx,ny'"),
            std::string::npos)
      << h.out;
  const CliRun l = runCli("probe " + data("square_lamp.json") + " --points " + data("bad_line.csv") + " -o " +
                          (d / "E.csv").string());
  EXPECT_EQ(l.exitCode, 1);
  EXPECT_NE(l.out.find(data("bad_line.csv") + ":3: column ny: 'abc' is not a number"), std::string::npos)
      << l.out;
  EXPECT_EQ(l.out.find("radiosity:"), std::string::npos) << "solved before checking the points: " << l.out;
  EXPECT_TRUE(fs::is_empty(d));
}

}  // namespace
