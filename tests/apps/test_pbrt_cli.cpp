// The program on pbrt-v4 files: the Bitterli Cornell box renders, a malformed file
// exits 1 with its file:line:column message and writes nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_runner.h"
#include "radray/image.h"

namespace fs = std::filesystem;

namespace {

using radray::test::CliRun;
using radray::test::freshDir;
using radray::test::runCli;

TEST(PbrtCli, RendersTheBitterliBox) {
  const fs::path d = freshDir("pbrt_render");
  const std::string scene = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-bitterli/pbrt/scene-v4.pbrt";
  const CliRun r = runCli("render " + scene + " -o " + (d / "box.exr").string() +
                          " --width 16 --height 16 --spp 4 --method path --threads 2");
  ASSERT_EQ(r.exitCode, 0) << r.out;
  // The file's one finding reaches the user with its location.
  EXPECT_NE(r.out.find(scene + ":1:1: warning: integrator 'path' is not modelled"), std::string::npos)
      << r.out;
  const radray::Image img = radray::readImage((d / "box.exr").string());
  EXPECT_EQ(img.width(), 16);
  EXPECT_EQ(img.height(), 16);
  double sum = 0.0;
  for (float v : img.data()) sum += v;
  EXPECT_GT(sum, 0.0);
  fs::remove_all(d);
}

TEST(PbrtCli, BadFileExitsOneWithFileLineColumn) {
  const fs::path d = freshDir("pbrt_bad");
  const std::string scene = std::string(RADRAY_SOURCE_DIR) + "/tests/data/pbrt/bad_shape.pbrt";
  const CliRun r = runCli("render " + scene + " -o " + (d / "x.exr").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(
      r.out.find(scene +
                 ":4:7: error: unknown shape 'sphre'; valid shapes: bilinearmesh, curve, cylinder, disk, "
                 "loopsubdiv, plymesh, sphere, trianglemesh"),
      std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(d / "x.exr"));
  fs::remove_all(d);
}

}  // namespace
