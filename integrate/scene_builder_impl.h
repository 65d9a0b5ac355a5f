// Internal to radray: what a SceneBuilder holds (a SceneDesc) and the conversions from
// the public value types that Session and SceneBuilder share.
#pragma once

#include <array>

#include "core/scene_desc.h"
#include "radray/scene_builder.h"

namespace radray {

struct SceneBuilder::Impl {
  SceneDesc desc;
};

/// A row-major 4x4 (the scene files' order) as a matrix.
DMat4 toDMat4(const std::array<double, 16>& rowMajor);
/// A public camera as the loaders' description, at `loc` (look-at errors name the camera).
CameraDesc toCameraDesc(const CameraSpec& camera, const SourceLoc& loc);

}  // namespace radray
