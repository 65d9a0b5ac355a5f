// libFuzzer target: the JSON scene loader. A malformed scene must throw radray::Error
// (SceneError), never crash, hang or trip a sanitizer.
#include "core/scene_desc.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = radray::fuzz::writeInput(data, size, ".json");
  try {
    radray::SceneDesc d = radray::loadJsonScene(path);
    (void)d;
  } catch (const radray::Error&) {
  }
  return 0;
}
