// libFuzzer target: the pbrt-v4 scene loader.
#include "core/scene_desc.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = radray::fuzz::writeInput(data, size, ".pbrt");
  try {
    radray::SceneDesc d = radray::loadPbrtScene(path);
    (void)d;
  } catch (const radray::Error&) {
  }
  return 0;
}
