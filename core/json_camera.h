// The parts of radray's JSON format that both the scene file and the views file hold:
// transforms (a list of steps or one step) and the camera.
#pragma once

#include <string>

#include "core/json_doc.h"

namespace radray::json {

/// Mitsuba's Transform::look_at: {"eye", "target", "up"} (camera +z looks at the target).
DMat4 readLookAt(Doc& doc, const Json& j, const std::string& name);

/// A list of transform steps (the first listed acts first) or a single step: translate,
/// rotate (axis, angle in degrees), scale, matrix (row-major) or look_at.
DMat4 readTransform(Doc& doc, const Json& j);

/// The "camera" object into `cam` (unset keys keep `cam`'s values).
void readCamera(Doc& doc, const Json& j, CameraDesc& cam);

}  // namespace radray::json
