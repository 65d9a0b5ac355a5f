// Rays and hit records, free of Embree types.
#pragma once

#include <cstdint>
#include <limits>

#include "core/math.h"

namespace radray {

struct Ray {
  Vec3 origin{0.0f};
  Vec3 dir{0.0f, 0.0f, 1.0f};  ///< need not be unit; t is measured in units of |dir|
  float tMin = 0.0f;
  float tMax = std::numeric_limits<float>::infinity();
};

inline constexpr uint32_t kInvalidId = 0xffffffffu;

/// The first surface a ray meets, mapped back to the scene's shapes.
struct Hit {
  float t = std::numeric_limits<float>::infinity();
  uint32_t shape = kInvalidId;  ///< index into PreparedScene::shapes
  uint32_t prim = kInvalidId;   ///< triangle index within the shape
  float b1 = 0.0f, b2 = 0.0f;   ///< barycentrics of vertices 1 and 2 (vertex 0 has 1 - b1 - b2)

  bool valid() const { return shape != kInvalidId; }
};

/// The local geometry at a hit, in world space.
struct SurfacePoint {
  Vec3 p{0.0f};       ///< position, recomputed from barycentrics
  Vec3 pError{0.0f};  ///< conservative absolute error bound of p, per component
  Vec3 ng{0.0f};      ///< unit geometric normal of the triangle, on its front (CCW) side
  Vec3 ns{0.0f};      ///< unit shading normal (interpolated vertex normals, or ng)
  Vec2 uv{0.0f};
  uint32_t shape = kInvalidId;
  uint32_t prim = kInvalidId;
  float b1 = 0.0f, b2 = 0.0f;  ///< barycentrics of vertices 1 and 2 on the triangle
  int material = -1;
};

/// Offsets a ray origin off a surface, along its geometric normal to the side of `w`,
/// by more than the floating-point error of the point (pbrt-v3's OffsetRayOrigin,
/// sec. 3.9.5): scale-invariant, so no epsilon depends on the scene's units.
Vec3 offsetRayOrigin(const Vec3& p, const Vec3& pError, const Vec3& ng, const Vec3& w);

/// A ray leaving surface point `sp` in direction `w`.
Ray spawnRay(const SurfacePoint& sp, const Vec3& w);
/// A shadow ray from `sp` toward a point `target` (itself offset when it lies on a
/// surface); it stops just short of the target.
Ray spawnRayTo(const SurfacePoint& sp, const Vec3& target);
/// The same toward a point on another surface (normal `targetNormal`): the target is
/// offset off that surface too, toward sp, so the ray cannot end inside it.
Ray spawnRayTo(const SurfacePoint& sp, const Vec3& target, const Vec3& targetNormal);

}  // namespace radray
