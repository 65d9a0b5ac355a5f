// libFuzzer target: the radiosity solution file reader, RadiositySolution::load, against
// one fixed scene (tests/data/cli/room.json; the seed corpus is its solved solution, so
// inputs get past the scene-hash check and into the body).
#include <memory>

#include "core/scene_desc.h"
#include "fuzz_common.h"
#include "radiosity/solution.h"
#include "raytrace/prepared_scene.h"

namespace {

const radray::PreparedScene& scene() {
  static const std::unique_ptr<radray::PreparedScene> s =
      radray::prepareScene(radray::loadScene(RADRAY_SOURCE_DIR "/tests/data/cli/room.json"));
  return *s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const radray::PreparedScene& s = scene();
  const std::string path = radray::fuzz::writeInput(data, size, ".sol");
  try {
    auto sol = radray::RadiositySolution::load(path, s);
    (void)sol;
  } catch (const radray::Error&) {
  }
  return 0;
}
