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

inline bool isFinite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
inline float luminance(const Rgb& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
inline float maxComponent(const Vec3& v) { return glm::max(v.x, glm::max(v.y, v.z)); }
inline float meanComponent(const Vec3& v) { return (v.x + v.y + v.z) * (1.0f / 3.0f); }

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

/// Translation, scale and rotation matrices as the scene loaders write them. Rotation
/// by `deg` degrees about `axis` (normalised here), right-handed: Mitsuba's
/// Transform::rotate, and pbrt's Rotate (the same matrix in its left-handed frame).
inline DMat4 translateMatrix(const DVec3& t) {
  DMat4 m(1.0);
  m[3] = glm::dvec4(t, 1.0);
  return m;
}
inline DMat4 scaleMatrix(const DVec3& s) {
  DMat4 m(1.0);
  m[0][0] = s.x;
  m[1][1] = s.y;
  m[2][2] = s.z;
  return m;
}
inline DMat4 rotateMatrix(const DVec3& axis, double deg) {
  const DVec3 a = glm::normalize(axis);
  const double th = deg * 3.14159265358979323846 / 180.0, s = std::sin(th), c = std::cos(th), t = 1.0 - c;
  const double r[3][3] = {{a.x * a.x * t + c, a.x * a.y * t - a.z * s, a.x * a.z * t + a.y * s},
                          {a.x * a.y * t + a.z * s, a.y * a.y * t + c, a.y * a.z * t - a.x * s},
                          {a.x * a.z * t - a.y * s, a.y * a.z * t + a.x * s, a.z * a.z * t + c}};
  DMat4 m(1.0);
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) m[col][row] = r[row][col];
  return m;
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
