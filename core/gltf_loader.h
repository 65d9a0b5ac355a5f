// glTF 2.0 scenes (.gltf, .glb) read through tinygltf into a SceneDesc (docs/gltf.md).
#pragma once

#include <string>

#include "core/scene_desc.h"

namespace radray {

/// Reads a glTF 2.0 file (JSON .gltf with external, data-URI or no buffers, or binary
/// .glb): the default scene's node hierarchy, triangle meshes, the first camera,
/// metallic-roughness materials mapped onto radray's model, KHR_lights_punctual lamps
/// converted from photometric units (cd, lx) at 683 lm/W, and emissive materials as area
/// lamps. Embedded images are written once to a content-named cache file for OIIO.
/// Throws SceneError at the file's line:column (for .glb: within its JSON chunk).
SceneDesc loadGltfScene(const std::string& path);

}  // namespace radray
