// The program end to end: flags, outputs, errors and exit codes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli_runner.h"
#include "radray/image.h"

namespace fs = std::filesystem;

namespace {

using radray::test::CliRun;
using radray::test::freshDir;
using radray::test::runCli;

std::string data(const std::string& name) {
  return std::string(RADRAY_SOURCE_DIR) + "/tests/data/cli/" + name;
}

TEST(Cli, HelpListsEveryFlag) {
  const CliRun r = runCli("render --help");
  EXPECT_EQ(r.exitCode, 0);
  for (const char* flag : {"--output", "--method", "--width", "--height", "--spp", "--seed", "--threads",
                           "--stats", "--exposure", "whitted"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
}

TEST(Cli, RendersExrPngAndStats) {
  const fs::path d = freshDir("render");
  const CliRun r =
      runCli("render " + data("lamp_plane.json") + " -o " + (d / "a.exr").string() + " -o " +
             (d / "a.png").string() + " --stats " + (d / "s.json").string() + " --width 8 --height 8");
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_NE(r.out.find("rays.camera"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Mrays/s"), std::string::npos) << r.out;
  const radray::Image img = radray::readImage((d / "a.exr").string());
  EXPECT_EQ(img.width(), 8);
  EXPECT_EQ(img.height(), 8);
  EXPECT_GE(img.channelIndex("direct.R"), 0);
  EXPECT_GE(img.channelIndex("N.Z"), 0);
  EXPECT_TRUE(fs::exists(d / "a.png"));
  std::ifstream f(d / "s.json");
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_NE(ss.str().find("\"rays_per_second\""), std::string::npos);
  EXPECT_NE(ss.str().find("\"method\": \"hybrid\""), std::string::npos) << "the default method";
  // Only the finished files: no temporaries left beside them.
  int files = 0;
  for (const auto& e : fs::directory_iterator(d)) files += e.is_regular_file();
  EXPECT_EQ(files, 3);
}

TEST(Cli, BadSceneNamesFileLineColumnAndWritesNothing) {
  const fs::path d = freshDir("bad");
  const CliRun r = runCli("render " + data("typo.json") + " -o " + (d / "x.exr").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find(data("typo.json") + ":2:37: error: unknown key 'fovv' in camera"), std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(d / "x.exr"));
}

TEST(Cli, MissingSceneFileIsAnError) {
  const CliRun r = runCli("render /nonexistent/scene.json -o /tmp/never.exr");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find("/nonexistent/scene.json"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists("/tmp/never.exr"));
}

TEST(Cli, UnknownMethodListsTheValidOnes) {
  const fs::path d = freshDir("method");
  const CliRun r =
      runCli("render " + data("lamp_plane.json") + " --method pathh -o " + (d / "x.exr").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(
      r.out.find("radray: error: unknown method 'pathh'; valid methods: whitted, path, radiosity, hybrid\n"),
      std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(d / "x.exr"));
}

TEST(Cli, UnsupportedOutputFormatFailsBeforeRendering) {
  const CliRun r = runCli("render " + data("lamp_plane.json") + " -o /tmp/radray_never.jpg");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find("unsupported image format; valid formats: .exr, .png"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("render:"), std::string::npos) << "must fail before rendering";
}

TEST(Cli, ExistingOutputSurvivesAFailedRun) {
  const fs::path d = freshDir("keep");
  {
    std::ofstream f(d / "x.exr");
    f << "old";
  }
  const CliRun r = runCli("render " + data("typo.json") + " -o " + (d / "x.exr").string());
  EXPECT_EQ(r.exitCode, 1);
  std::ifstream f(d / "x.exr");
  std::string s;
  f >> s;
  EXPECT_EQ(s, "old");
}

}  // namespace

namespace {

/// The counters of a --stats JSON file.
nlohmann::json countersOf(const fs::path& statsFile) {
  std::ifstream f(statsFile);
  return nlohmann::json::parse(f).at("counters");
}

/// Renders the Cornell box at 16 x 16 with 64 elements and `flags` into dir/name.exr and
/// returns the run's counters (--stats dir/name.json).
nlohmann::json cornellCounters(const fs::path& dir, const std::string& flags, const std::string& name) {
  const std::string box = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";
  const CliRun r = runCli("render " + box + " --width 16 --height 16 --elements 64 -q " + flags + " -o " +
                          (dir / (name + ".exr")).string() + " --stats " + (dir / (name + ".json")).string());
  EXPECT_EQ(r.exitCode, 0) << r.out;
  return countersOf(dir / (name + ".json"));
}

/// `radray ARGS` (with an output under dir) exits non-zero and names `option`.
void expectRefused(const fs::path& dir, const std::string& args, const std::string& option) {
  const CliRun bad = runCli(args + " -o " + (dir / "refused.exr").string());
  EXPECT_NE(bad.exitCode, 0) << args;
  EXPECT_NE(bad.out.find(option), std::string::npos) << bad.out;
}

}  // namespace

TEST(Cli, LampSamplesReachTheHybridsShadowRays) {
  const fs::path d = freshDir("lamp_samples");
  const std::string box = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";
  auto shadowRays = [&](const std::string& flag, const std::string& name) {
    return cornellCounters(d, "--spp 4 --adaptive-error 0 " + flag, name).at("rays.shadow").get<uint64_t>();
  };
  // Per diffuse hit: one lamp point by default (and a material direction only where
  // the lamp is large from the hit, estimateDirect); with 4 points, three more shadow
  // rays where the lamp faces the hit. Measured 922 and 3,116 (3.38 times).
  const uint64_t one = shadowRays("", "a"), four = shadowRays("--lamp-samples 4", "b");
  EXPECT_GT(four, 3 * one);
  EXPECT_LT(four, 4 * one);
  expectRefused(d, "render " + box + " --lamp-samples 0", "--lamp-samples");
}

TEST(Cli, VertexGatherIsTheHybridsDefaultAndCanBeTurnedOff) {
  const fs::path d = freshDir("vertex_gather");
  const std::string box = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";
  auto counters = [&](const std::string& flag, const std::string& name) {
    return cornellCounters(d, "--spp 2 " + flag, name);
  };
  // Default: 256 rays (a 16 x 16 grid) per lit fan side; --vertex-gather 64: 64. Each lit
  // leaf side's mean besides: a point's count at the median leaf area (4 at least).
  const auto on = counters("", "a"), less = counters("--vertex-gather 64", "b"),
             off = counters("--vertex-gather 0", "c");
  const uint64_t points = on.at("vertex_gather.points").get<uint64_t>();
  EXPECT_GT(points, 64u);
  EXPECT_GT(on.at("vertex_gather.leaf_sides").get<uint64_t>(), points / 2);
  // And the repeat gather at every 16th point that measures the estimates' noise.
  EXPECT_EQ(on.at("rays.vertex_gather").get<uint64_t>(),
            256u * points + on.at("vertex_gather.leaf_rays").get<uint64_t>() +
                on.at("vertex_gather.repeat_rays").get<uint64_t>());
  EXPECT_EQ(less.at("rays.vertex_gather").get<uint64_t>(),
            64u * points + less.at("vertex_gather.leaf_rays").get<uint64_t>() +
                less.at("vertex_gather.repeat_rays").get<uint64_t>());
  const uint64_t once = 256u * points + on.at("vertex_gather.leaf_rays").get<uint64_t>();
  EXPECT_GT(on.at("vertex_gather.repeat_rays").get<uint64_t>(), once / 20);
  EXPECT_LT(on.at("vertex_gather.repeat_rays").get<uint64_t>(), once / 12);
  EXPECT_FALSE(off.contains("rays.vertex_gather"));
  // Per-pixel gather replaces it; the radiosity display never gathers.
  EXPECT_FALSE(counters("--gather 2", "d").contains("rays.vertex_gather"));
  EXPECT_FALSE(counters("--method radiosity", "e").contains("rays.vertex_gather"));
  expectRefused(d, "render " + box + " --vertex-gather -3", "--vertex-gather");
}

TEST(Cli, LocalGatherIsOffByDefaultAndReachesTheHybrid) {
  const fs::path d = freshDir("local_gather");
  const std::string box = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";
  const auto off = cornellCounters(d, "--spp 2", "a"),
             on = cornellCounters(d, "--spp 2 --local-gather 4", "b");
  EXPECT_FALSE(off.contains("samples.local_gather"));
  ASSERT_TRUE(on.contains("samples.local_gather"));
  EXPECT_GT(on.at("samples.local_gather").get<uint64_t>(), 0u);
  // The box has no mirror or glossy lobe: its only reflection rays are the gathered
  // hits' 4 each (flat walls: none falls below the surface).
  EXPECT_EQ(off.at("rays.reflection").get<uint64_t>(), 0u);
  EXPECT_EQ(on.at("rays.reflection").get<uint64_t>(), 4 * on.at("samples.local_gather").get<uint64_t>());
  expectRefused(d, "render " + box + " --local-gather -1", "--local-gather");
}

TEST(Cli, ClosedFormLampsAreTheHybridsDefaultAndCanBeTurnedOff) {
  const fs::path d = freshDir("closed_form_lamps");
  auto counters = [&](const std::string& flag, const std::string& name) {
    return cornellCounters(d, "--spp 2 --adaptive-error 0 " + flag, name);
  };
  const auto on = counters("", "a"), off = counters("--no-closed-form-lamps", "b");
  // The Cornell box's one lamp over 193 elements: every leaf side classified, most
  // seen whole or past a few blockers or not at all (measured 56 and 97 of 386, 167
  // dark, 66 sampled: the patches along the boxes' contact lines are slivers as long
  // as the finest element, ElementMeshOptions::patchLength, where they were cut into
  // squares as wide as they are, 593 elements and 64 sampled of 1186), and most camera
  // hits need no shadow ray (measured 164 against 461).
  const uint64_t pairs = on.at("lamp_visibility.pairs").get<uint64_t>();
  EXPECT_EQ(pairs, 2 * on.at("radiosity.elements").get<uint64_t>());
  EXPECT_GT(on.at("lamp_visibility.whole").get<uint64_t>() + on.at("lamp_visibility.blocked").get<uint64_t>(),
            pairs / 3);
  EXPECT_LT(on.at("lamp_visibility.sampled").get<uint64_t>(), pairs / 5);
  EXPECT_FALSE(off.contains("lamp_visibility.pairs"));
  EXPECT_LT(on.at("rays.shadow").get<uint64_t>(), off.at("rays.shadow").get<uint64_t>() / 2);
}

TEST(Cli, LinkBudgetStopsTheRefinementWithAWarning) {
  const fs::path d = freshDir("link_budget");
  const std::string box = std::string(RADRAY_SOURCE_DIR) + "/scenes/hard/box_on_floor.json";
  auto budgetWarning = [](const fs::path& stats) {
    std::ifstream f(stats);
    const nlohmann::json j = nlohmann::json::parse(f);  // kept: a range-for over a temporary's member dangles
    for (const auto& w : j.at("warnings"))
      if (w.get<std::string>().find("refinement stopped at its link budget") != std::string::npos)
        return w.get<std::string>();
    return std::string();
  };
  // The default budget (4000 per budget element, 128 per patch) is far above what the
  // box on its floor needs at 64 elements.
  CliRun r = runCli("solve " + box + " -o " + (d / "a.sol").string() + " --elements 64 -q --stats " +
                    (d / "a.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_EQ(budgetWarning(d / "a.json"), "");
  const uint64_t links = countersOf(d / "a.json").at("radiosity.links");
  // 300 links: the refinement stops there and links the rest where it stands, which
  // the warning names (the solve still succeeds).
  r = runCli("solve " + box + " -o " + (d / "b.sol").string() +
             " --elements 64 -q --link-budget 300 --stats " + (d / "b.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  const std::string w = budgetWarning(d / "b.json");
  EXPECT_NE(
      w.find("link budget (300 links: 4000 per budget element and 128 per input patch, or --link-budget;"),
      std::string::npos)
      << "warning: " << w;
  EXPECT_LT(countersOf(d / "b.json").at("radiosity.links").get<uint64_t>(), links);
  r = runCli("solve " + box + " -o " + (d / "c.sol").string() + " --link-budget 0");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.out.find("--link-budget"), std::string::npos) << r.out;
}

TEST(Cli, MemoryLimitTakesASizeAndReachesTheSolve) {
  const fs::path d = freshDir("memory_limit");
  const std::string box = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";
  // A size with K, M, G or T; under 1M or without digits is refused, naming the option.
  for (const char* bad : {"12Q", "100", "G", "0.5K"}) {
    const CliRun r = runCli("solve " + box + " -o " + (d / "x.sol").string() + " --memory-limit " + bad);
    EXPECT_NE(r.exitCode, 0) << bad;
    EXPECT_NE(r.out.find("--memory-limit"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("is not a size of at least 1M"), std::string::npos) << r.out;
  }
  const CliRun r = runCli("solve " + box + " -o " + (d / "a.sol").string() +
                          " --elements 64 -q --memory-limit 3G --stats " + (d / "a.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_EQ(countersOf(d / "a.json").at("radiosity.memory_limit_mb").get<uint64_t>(), 3072u);
}

TEST(Cli, MirrorBouncesAndShadowConstraintsReachTheSolve) {
  const fs::path d = freshDir("solve_flags");
  const std::string mirror = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-mirror/scene.json";
  // Default: mirrors followed 2 deep, and mirror passes until what the rest would add is
  // small (three here, measured: they change the reflected light by 9.4e-2, 1.6e-2 and
  // 3.3e-3, whose ratio 0.21 leaves about 9e-4 for the rest).
  CliRun r = runCli("solve " + mirror + " -o " + (d / "a.sol").string() + " --elements 64 -q --stats " +
                    (d / "a.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  nlohmann::json c = countersOf(d / "a.json");
  EXPECT_EQ(c.at("radiosity.mirror_bounces"), 2);
  EXPECT_EQ(c.at("radiosity.mirror_passes"), 3);
  // --mirror-passes caps them; 0: none.
  r = runCli("solve " + mirror + " -o " + (d / "c.sol").string() +
             " --elements 64 -q --mirror-passes 1 --stats " + (d / "c.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_EQ(countersOf(d / "c.json").at("radiosity.mirror_passes"), 1);
  r = runCli("solve " + mirror + " -o " + (d / "c.sol").string() +
             " --elements 64 -q --mirror-passes 0 --stats " + (d / "c.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_FALSE(countersOf(d / "c.json").contains("radiosity.mirror_passes"));
  EXPECT_EQ(c.at("radiosity.shadow_constraints"), 1);  // on by default
  // --mirror-bounces 0: mirrors dark to the solve, no pre-solve.
  r = runCli("solve " + mirror + " -o " + (d / "b.sol").string() +
             " --elements 64 -q --mirror-bounces 0 --stats " + (d / "b.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  c = countersOf(d / "b.json");
  EXPECT_EQ(c.at("radiosity.mirror_bounces"), 0);
  EXPECT_FALSE(c.contains("radiosity.mirror_passes"));
  // The box's shadow edges enter the mesh as constraints (the default, and
  // --shadow-constraints), so the floor is meshed differently from --no-shadow-constraints.
  const std::string box = std::string(RADRAY_SOURCE_DIR) + "/scenes/hard/box_on_floor.json";
  r = runCli("solve " + box + " -o " + (d / "c.sol").string() +
             " --elements 64 -q --no-shadow-constraints --stats " + (d / "c.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  r = runCli("solve " + box + " -o " + (d / "e.sol").string() +
             " --elements 64 -q --shadow-constraints --stats " + (d / "e.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.out;
  const nlohmann::json plain = countersOf(d / "c.json"), constrained = countersOf(d / "e.json");
  EXPECT_EQ(plain.at("radiosity.shadow_constraints"), 0);
  EXPECT_EQ(constrained.at("radiosity.shadow_constraints"), 1);
  EXPECT_NE(constrained.at("radiosity.elements"), plain.at("radiosity.elements"));
  r = runCli("solve " + box + " -o " + (d / "f.sol").string() + " --mirror-bounces 9");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.out.find("--mirror-bounces"), std::string::npos) << r.out;
}
