// Replays the fuzzers' seed corpora (fuzz/corpus/<target>/) through the loaders in the
// normal build: every input loads or throws radray::Error, never crashes. An input that
// crashed a fuzzer goes into its corpus directory and so becomes a regression test here.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <memory>

#include "core/scene_desc.h"
#include "radiosity/solution.h"
#include "raytrace/prepared_scene.h"

namespace radray {
namespace {

namespace fs = std::filesystem;
const fs::path kCorpus = fs::path(RADRAY_SOURCE_DIR) / "fuzz" / "corpus";

/// Copies each corpus file to a temporary with `ext` (the loaders go by extension) and
/// runs `load` on it; returns how many inputs there were.
int replay(const std::string& target, const std::string& ext,
           const std::function<void(const std::string&)>& load) {
  const fs::path tmpDir = fs::path(RADRAY_BINARY_DIR) / "fuzz_replay" / target;
  fs::create_directories(tmpDir);
  int n = 0;
  for (const auto& e : fs::directory_iterator(kCorpus / target)) {
    if (!e.is_regular_file()) continue;
    const fs::path tmp = tmpDir / ("input" + ext);
    fs::copy_file(e.path(), tmp, fs::copy_options::overwrite_existing);
    try {
      load(tmp.string());
    } catch (const Error&) {
    }
    ++n;
  }
  return n;
}

TEST(HardFuzzCorpus, JsonScenesLoadOrThrow) {
  EXPECT_GT(replay("fuzz_json_scene", ".json", [](const std::string& p) { loadJsonScene(p); }), 10);
}

TEST(HardFuzzCorpus, MitsubaScenesLoadOrThrow) {
  EXPECT_GT(replay("fuzz_mitsuba_scene", ".xml", [](const std::string& p) { loadMitsubaScene(p); }), 5);
}

TEST(HardFuzzCorpus, PbrtScenesLoadOrThrow) {
  EXPECT_GT(replay("fuzz_pbrt_scene", ".pbrt", [](const std::string& p) { loadPbrtScene(p); }), 5);
}

TEST(HardFuzzCorpus, ObjMeshesLoadOrThrow) {
  EXPECT_GT(replay("fuzz_obj_mesh", ".obj",
                   [](const std::string& p) {
                     SceneDesc d;
                     loadMeshFile(p, SourceLoc{"fuzz.json", 1, 1}, d, true);
                   }),
            3);
}

TEST(HardFuzzCorpus, SolutionFilesLoadOrThrow) {
  const auto scene = prepareScene(loadScene(std::string(RADRAY_SOURCE_DIR) + "/tests/data/cli/room.json"));
  // The seed is this scene's own solution: it must load (so mutations reach the body).
  EXPECT_NO_THROW(RadiositySolution::load((kCorpus / "fuzz_solution" / "room.sol").string(), *scene));
  replay("fuzz_solution", ".sol", [&](const std::string& p) { RadiositySolution::load(p, *scene); });
}

}  // namespace
}  // namespace radray
