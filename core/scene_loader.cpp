// loadScene (core/scene_desc.h): the loader by the file's extension. The one place that
// knows every format, so that no loader depends on another.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

#include "core/gltf_loader.h"
#include "core/scene_desc.h"

namespace radray {

SceneDesc loadScene(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".json") return loadJsonScene(path);
  if (ext == ".xml") return loadMitsubaScene(path);
  if (ext == ".pbrt") return loadPbrtScene(path);
  if (ext == ".gltf" || ext == ".glb") return loadGltfScene(path);
  throw SceneError(SourceLoc{path},
                   (ext.empty() ? std::string("scene file has no extension")
                                : "unknown scene file extension '" + ext + "'") +
                       "; valid extensions: .glb, .gltf, .json, .pbrt, .xml",
                   ext);
}

}  // namespace radray
