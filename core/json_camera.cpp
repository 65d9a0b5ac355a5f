// Transforms and the camera of radray's JSON format (core/json_camera.h).
#include "core/json_camera.h"

#include <cmath>

namespace radray::json {

/// Mitsuba's Transform::look_at: columns left, up', dir, eye (camera +z looks at target).
DMat4 readLookAt(Doc& doc, const Json& j, const std::string& name) {
  Obj o(doc, j, name, "look_at", {"eye", "target", "up"});
  const Json* eyeV = o.take("eye");
  const Json* targetV = o.take("target");
  if (eyeV == nullptr) doc.fail(j, quote(name) + " needs 'eye'");
  if (targetV == nullptr) doc.fail(j, quote(name) + " needs 'target'");
  const DVec3 eye = doc.readVec3(*eyeV, "eye");
  const DVec3 target = doc.readVec3(*targetV, "target");
  DVec3 up(0, 1, 0);
  const Json* upV = o.take("up");
  if (upV != nullptr) up = doc.readVec3(*upV, "up");
  o.finish();
  if (!(glm::length(target - eye) > 0.0)) doc.fail(*targetV, "'target' must differ from 'eye'");
  const DVec3 dir = glm::normalize(target - eye);
  const DVec3 cross = glm::cross(up, dir);
  if (!(glm::length(cross) > 1e-12 * glm::length(up))) {
    doc.fail(upV != nullptr ? *upV : j, "'up' must not be parallel to the viewing direction");
  }
  return lookAtMatrix(eye, target, up);
}

namespace {

constexpr double kPiD = 3.14159265358979323846;

/// One step of a transform list.
DMat4 readTransformStep(Doc& doc, const Json& step, const std::string& name) {
  if (!step.is_object()) doc.fail(step, quote(name) + " must be an object, got " + describeType(step));
  if (step.size() != 1) {
    doc.fail(step, quote(name) +
                       " must have exactly one key (translate, rotate, scale, matrix or look_at), got " +
                       std::to_string(step.size()));
  }
  const std::string key = step.begin().key();
  const Json& v = *step.begin();
  if (key == "translate") return glm::translate(DMat4(1.0), doc.readVec3(v, "translate"));
  if (key == "scale") {
    const DVec3 s = v.is_number() ? DVec3(doc.readNumber(v, "scale")) : doc.readVec3(v, "scale");
    if (s.x == 0.0 || s.y == 0.0 || s.z == 0.0) doc.fail(v, "'scale' must not be zero");
    return glm::scale(DMat4(1.0), s);
  }
  if (key == "rotate") {
    Obj o(doc, v, "rotate", "rotate", {"axis", "angle"});
    const Json* axisV = o.take("axis");
    const Json* angleV = o.take("angle");
    if (axisV == nullptr) doc.fail(v, "'rotate' needs 'axis'");
    if (angleV == nullptr) doc.fail(v, "'rotate' needs 'angle' (degrees)");
    const DVec3 axis = doc.readVec3(*axisV, "axis");
    const double angle = doc.readNumber(*angleV, "angle");
    o.finish();
    if (!(glm::length(axis) > 0.0)) doc.fail(*axisV, "'axis' must not be zero");
    return glm::rotate(DMat4(1.0), angle * kPiD / 180.0, glm::normalize(axis));
  }
  if (key == "matrix") return doc.readMatrix(v, "matrix");
  if (key == "look_at") return readLookAt(doc, v, "look_at");
  doc.failKey(
      v, key,
      "unknown key '" + key + "' in transform; valid keys: look_at, matrix, rotate, scale, translate");
}

}  // namespace

/// A list of steps (the first listed acts first) or a single step.
DMat4 readTransform(Doc& doc, const Json& j) {
  if (j.is_object()) return readTransformStep(doc, j, "transform");
  if (!j.is_array()) {
    doc.fail(j, "'transform' must be an array of transform steps or one step, got " +
                    std::string(describeType(j)));
  }
  DMat4 m(1.0);
  for (size_t i = 0; i < j.size(); ++i)
    m = readTransformStep(doc, j[i], "transform[" + std::to_string(i) + "]") * m;
  return m;
}

void readCamera(Doc& doc, const Json& j, CameraDesc& cam) {
  Obj o(doc, j, "camera", "camera",
        {"type", "fov", "fov_axis", "focal_length", "film_size", "look_at", "matrix", "height", "near"});
  cam.loc = doc.locateKey(j);
  if (const Json* v = o.take("type")) {
    cam.type = doc.readChoice<CameraType>(
        *v, "type", "camera type", true,
        {{"perspective", CameraType::Perspective}, {"orthographic", CameraType::Orthographic}});
  }
  if (cam.type == CameraType::Perspective) {
    const Json* fov = o.take("fov");
    const Json* focal = o.take("focal_length");
    if (fov != nullptr && focal != nullptr)
      doc.failKey(*focal, "focal_length", "give either 'fov' or 'focal_length', not both");
    if (focal == nullptr) {
      if (fov != nullptr) cam.fovDeg = doc.readInRange(*fov, "fov", 0.0, 180.0, true, true);
      if (const Json* axis = o.take("fov_axis")) {
        cam.fovAxis = doc.readChoice<FovAxis>(*axis, "fov_axis", "fov_axis", false,
                                              {{"x", FovAxis::X},
                                               {"y", FovAxis::Y},
                                               {"diagonal", FovAxis::Diagonal},
                                               {"smaller", FovAxis::Smaller},
                                               {"larger", FovAxis::Larger}});
      }
    } else {
      // Mitsuba's focal_length: fov = 2 atan(d / 2f) across the film's diagonal d.
      const double f = doc.readPositive(*focal, "focal_length");
      glm::dvec2 film(36.0, 24.0);
      if (const Json* fs = o.take("film_size")) {
        film = doc.readVec2(*fs, "film_size");
        if (!(film.x > 0.0) || !(film.y > 0.0)) doc.fail(*fs, "'film_size' must be positive");
      }
      cam.fovDeg = 2.0 * std::atan(std::hypot(film.x, film.y) / (2.0 * f)) * 180.0 / kPiD;
      cam.fovAxis = FovAxis::Diagonal;
    }
  } else if (const Json* h = o.take("height")) {
    cam.orthoHeight = doc.readPositive(*h, "height");
  }
  if (const Json* n = o.take("near")) cam.nearClip = doc.readNonNegative(*n, "near");
  const Json* lookAt = o.take("look_at");
  const Json* matrix = o.take("matrix");
  if (lookAt != nullptr && matrix != nullptr)
    doc.failKey(*matrix, "matrix", "give either 'look_at' or 'matrix', not both");
  if (lookAt != nullptr) cam.toWorld = readLookAt(doc, *lookAt, "look_at");
  if (matrix != nullptr) cam.toWorld = doc.readMatrix(*matrix, "matrix");
  o.finish();
}

}  // namespace radray::json
