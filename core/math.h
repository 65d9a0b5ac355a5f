// Vector math for the library's internals (GLM). Never included by a public header.
#pragma once

#include <cmath>
#include <limits>

#define GLM_FORCE_XYZW_ONLY
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace radray {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Vec4 = glm::vec4;
using DVec3 = glm::dvec3;
using DMat4 = glm::dmat4;
using UVec3 = glm::uvec3;

/// Linear RGB; for radiance W/(m^2 sr), for reflectances unitless.
using Rgb = glm::vec3;

inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kInvPi = 0.31830988618379067154f;

inline bool isFinite(const Vec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
inline float luminance(const Rgb& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
inline float maxComponent(const Vec3& v) { return glm::max(v.x, glm::max(v.y, v.z)); }

/// An orthonormal basis around a unit normal n (Duff et al. 2017, "Building an
/// orthonormal basis, revisited").
inline void makeBasis(const Vec3& n, Vec3& t, Vec3& b) {
  const float sign = std::copysign(1.0f, n.z);
  const float a = -1.0f / (sign + n.z);
  const float c = n.x * n.y * a;
  t = Vec3(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
  b = Vec3(c, sign + n.y * n.y * a, -n.y);
}

/// Transforms a point / a direction / a normal by an affine 4x4 matrix.
inline DVec3 transformPoint(const DMat4& m, const DVec3& p) { return DVec3(m * glm::dvec4(p, 1.0)); }
inline DVec3 transformDir(const DMat4& m, const DVec3& d) { return DVec3(m * glm::dvec4(d, 0.0)); }
inline DVec3 transformNormal(const DMat4& m, const DVec3& n) {
  return glm::transpose(glm::inverse(glm::dmat3(m))) * n;
}

/// Camera-to-world (or object-to-world) matrix looking from `eye` toward `target`,
/// exactly Mitsuba's Transform::look_at: columns left, up', dir, eye, with
/// dir = normalize(target - eye), left = normalize(cross(up, dir)), up' = cross(dir, left).
inline DMat4 lookAtMatrix(const DVec3& eye, const DVec3& target, const DVec3& up) {
  const DVec3 dir = glm::normalize(target - eye);
  const DVec3 left = glm::normalize(glm::cross(up, dir));
  const DVec3 newUp = glm::cross(dir, left);
  DMat4 m(1.0);
  m[0] = glm::dvec4(left, 0.0);
  m[1] = glm::dvec4(newUp, 0.0);
  m[2] = glm::dvec4(dir, 0.0);
  m[3] = glm::dvec4(eye, 1.0);
  return m;
}

}  // namespace radray
