// Walkthroughs: many views after one solve; solve once, render from the saved solution.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_runner.h"
#include "radray/image.h"

namespace fs = std::filesystem;

namespace {

using radray::test::CliRun;
using radray::test::freshDir;
using radray::test::runCli;

std::string data(const std::string& f) { return std::string(RADRAY_SOURCE_DIR) + "/tests/data/cli/" + f; }

bool sameImage(const radray::Image& a, const radray::Image& b) {
  return a.data().size() == b.data().size() &&
         std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(Views, ThreeViewsAfterOneSolve) {
  const fs::path d = freshDir("views_three");
  const CliRun r =
      runCli("render " + data("room.json") + " --method hybrid --elements 200 --seed 3 --views " +
             data("room_views.json") + " -o " + (d / "v_{i}.exr").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_EQ(count(r.out, "\n  radiosity    "), 1u) << r.out;   // one solve
  EXPECT_EQ(count(r.out, "\n  vertex gather "), 1u) << r.out;  // and one gather at its vertices
  for (int i = 0; i < 3; ++i) EXPECT_NE(r.out.find("view " + std::to_string(i)), std::string::npos) << r.out;
  const radray::Image v0 = radray::readImage((d / "v_0.exr").string());
  const radray::Image v1 = radray::readImage((d / "v_1.exr").string());
  EXPECT_FALSE(sameImage(v0, v1));
  // View 0 is the scene's own camera: the same image as a plain render with that seed.
  const CliRun single =
      runCli("render " + data("room.json") + " --method hybrid --elements 200 --seed 3 -q -o " +
             (d / "single.exr").string());
  ASSERT_EQ(single.exitCode, 0) << single.out;
  EXPECT_TRUE(sameImage(v0, radray::readImage((d / "single.exr").string())));
}

TEST(Views, OutputsNeedTheIndexPlaceholder) {
  const fs::path d = freshDir("views_noindex");
  const CliRun r = runCli("render " + data("room.json") + " --views " + data("room_views.json") + " -o " +
                          (d / "v.exr").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find("with --views every output needs '{i}'"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_empty(d));
}

TEST(Views, SolveOnceThenRenderFromTheSolution) {
  const fs::path d = freshDir("views_solve");
  const CliRun s =
      runCli("solve " + data("room.json") + " --elements 200 --seed 1 -o " + (d / "room.sol").string());
  ASSERT_EQ(s.exitCode, 0) << s.out;
  ASSERT_TRUE(fs::exists(d / "room.sol"));
  const CliRun a = runCli("render " + data("room.json") + " --method hybrid --elements 200 --seed 1 -q -o " +
                          (d / "a.exr").string());
  const CliRun b = runCli("render " + data("room.json") + " --method hybrid --seed 1 --solution " +
                          (d / "room.sol").string() + " -o " + (d / "b.exr").string());
  ASSERT_EQ(a.exitCode, 0) << a.out;
  ASSERT_EQ(b.exitCode, 0) << b.out;
  EXPECT_EQ(b.out.find("\n  radiosity    "), std::string::npos) << "no solve when the solution is given";
  EXPECT_TRUE(
      sameImage(radray::readImage((d / "a.exr").string()), radray::readImage((d / "b.exr").string())));
  // Against another scene: a clear error.
  const CliRun c = runCli("render " + data("lamp_plane.json") + " --method hybrid --solution " +
                          (d / "room.sol").string() + " -o " + (d / "c.exr").string());
  EXPECT_EQ(c.exitCode, 1);
  EXPECT_NE(c.out.find("was made for another scene"), std::string::npos) << c.out;
  EXPECT_FALSE(fs::exists(d / "c.exr"));
}

// --resume (one process; tests/apps/test_mpi_cli.cpp runs it across ranks): the views
// written whole are skipped, the others rendered as a full run renders them.
TEST(Views, ResumeRendersOnlyTheViewsNotWritten) {
  const fs::path d = freshDir("views_resume");
  const std::string args = "render " + data("room.json") +
                           " --method hybrid --elements 200 --seed 3 --views " + data("room_views.json");
  const CliRun full = runCli(args + " -q -o " + (d / "full_{i}.exr").string());
  ASSERT_EQ(full.exitCode, 0) << full.out;
  fs::copy_file(d / "full_1.exr", d / "v_1.exr");
  std::ofstream(d / ".v_2.exr.tmp-1-2-3.exr") << "a write a killed run left";
  const CliRun r = runCli(args + " --resume -o " + (d / "v_{i}.exr").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_NE(r.out.find("  skipped 1 view(s) already written (--resume)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  wrote " + (d / "v_0.exr").string() + "\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("  wrote " + (d / "v_1.exr").string()), std::string::npos) << r.out;
  for (int i : {0, 2})
    EXPECT_TRUE(sameImage(radray::readImage((d / ("full_" + std::to_string(i) + ".exr")).string()),
                          radray::readImage((d / ("v_" + std::to_string(i) + ".exr")).string())));
  EXPECT_FALSE(fs::exists(d / ".v_2.exr.tmp-1-2-3.exr"));
  // Everything written: nothing to do.
  const CliRun again = runCli(args + " --resume -o " + (d / "v_{i}.exr").string());
  ASSERT_EQ(again.exitCode, 0) << again.out;
  EXPECT_NE(again.out.find("  skipped 3 view(s) already written (--resume)"), std::string::npos) << again.out;
  // Without --views there is nothing to resume.
  const CliRun bad = runCli("render " + data("room.json") + " --resume -o " + (d / "x.exr").string());
  EXPECT_EQ(bad.exitCode, 1);
  EXPECT_NE(bad.out.find("--resume skips the views already written: it needs --views"), std::string::npos)
      << bad.out;
  EXPECT_FALSE(fs::exists(d / "x.exr"));
}

}  // namespace
