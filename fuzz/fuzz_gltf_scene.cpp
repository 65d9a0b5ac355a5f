// libFuzzer target: the glTF 2.0 loader (.gltf text and .glb binary: the input's first
// bytes decide, as the loader does by the "glTF" magic).
#include "core/gltf_loader.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool glb = size >= 4 && data[0] == 'g' && data[1] == 'l' && data[2] == 'T' && data[3] == 'F';
  const std::string path = radray::fuzz::writeInput(data, size, glb ? ".glb" : ".gltf");
  try {
    radray::SceneDesc d = radray::loadGltfScene(path);
    (void)d;
  } catch (const radray::Error&) {
  }
  return 0;
}
