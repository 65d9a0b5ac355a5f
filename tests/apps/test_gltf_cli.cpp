// `radray render` on glTF files (issue 18): the Blender-exported Cornell box renders, and
// a malformed file exits 1 with its file:line:column message and writes nothing.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_runner.h"

namespace fs = std::filesystem;

namespace {

using radray::test::CliRun;
using radray::test::freshDir;
using radray::test::runCli;

const std::string kSrc = RADRAY_SOURCE_DIR;

TEST(GltfCli, RendersTheBlenderCornellBox) {
  const fs::path d = freshDir("gltf_render");
  for (const char* f : {"cornell-box.gltf", "cornell-box.glb"}) {
    const fs::path out = d / (std::string(f) + ".png");
    const CliRun r = runCli("render " + kSrc + "/scenes/cornell-gltf/" + f + " -o " + out.string() +
                            " --method hybrid --width 16 --height 16 --spp 1 --elements 64 --threads 2");
    EXPECT_EQ(r.exitCode, 0) << r.out;
    EXPECT_TRUE(fs::exists(out)) << r.out;
  }
  fs::remove_all(d);
}

TEST(GltfCli, BadFileExitsOneWithFileLineColumn) {
  const fs::path d = freshDir("gltf_bad");
  const std::string bad = kSrc + "/tests/data/gltf/bad/index_range.gltf";
  const CliRun r = runCli("render " + bad + " -o " + (d / "x.png").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find(bad + ":87:17: error: index 7 at position 2 is out of range (3 vertices)"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(d / "x.png"));
  const std::string glb = kSrc + "/tests/data/gltf/bad/truncated.glb";
  const CliRun g = runCli("render " + glb + " -o " + (d / "y.png").string());
  EXPECT_EQ(g.exitCode, 1);
  EXPECT_NE(g.out.find(glb + ": error: truncated .glb file"), std::string::npos) << g.out;
  fs::remove_all(d);
}

}  // namespace
