// libFuzzer target: OBJ meshes through assimp (core/mesh_loader.cpp).
#include "core/scene_desc.h"
#include "fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = radray::fuzz::writeInput(data, size, ".obj");
  try {
    radray::SceneDesc desc;
    const auto shapes = radray::loadMeshFile(path, radray::SourceLoc{"fuzz.json", 1, 1}, desc, true);
    (void)shapes;
  } catch (const radray::Error&) {
  }
  return 0;
}
