#include "raytrace/ray.h"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace radray {

namespace {

/// Safety factor over pbrt's bound: Embree's robust intersection computes t with a
/// formula of its own, whose rounding we do not bound exactly.
constexpr float kOffsetSafety = 8.0f;

}  // namespace

namespace {

/// The next float toward +infinity (v > -inf, finite) or -infinity: std::nextafter's
/// result for those directions, by the bits, inline (it was 3 % of a render as a call).
inline float nextFloat(float v, bool up) {
  if (!std::isfinite(v)) return v;
  if (v == 0.0f)
    return up ? std::numeric_limits<float>::denorm_min() : -std::numeric_limits<float>::denorm_min();
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  bits += (v > 0.0f) == up ? 1u : uint32_t(-1);
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

}  // namespace

Vec3 offsetRayOrigin(const Vec3& p, const Vec3& pError, const Vec3& ng, const Vec3& w) {
  const float d = kOffsetSafety * glm::dot(glm::abs(ng), pError);
  Vec3 offset = d * ng;
  if (glm::dot(w, ng) < 0.0f) offset = -offset;
  Vec3 po = p + offset;
  // Round away from p so that the offset survives the addition's rounding.
  for (int i = 0; i < 3; ++i) {
    if (offset[i] > 0.0f)
      po[i] = nextFloat(po[i], true);
    else if (offset[i] < 0.0f)
      po[i] = nextFloat(po[i], false);
  }
  return po;
}

Ray spawnRay(const SurfacePoint& sp, const Vec3& w) {
  Ray r;
  r.origin = offsetRayOrigin(sp.p, sp.pError, sp.ng, w);
  r.dir = w;
  return r;
}

Ray spawnRayTo(const SurfacePoint& sp, const Vec3& target) {
  Ray r;
  r.origin = offsetRayOrigin(sp.p, sp.pError, sp.ng, target - sp.p);
  r.dir = target - r.origin;
  r.tMax = 1.0f - 1e-4f;  // pbrt's ShadowEpsilon: stop just short of the target
  return r;
}

Ray spawnRayTo(const SurfacePoint& sp, const Vec3& target, const Vec3& targetNormal) {
  constexpr float kGamma7 = 7.0f * std::numeric_limits<float>::epsilon() * 0.5f;
  const Vec3 targetError(kGamma7 * maxComponent(glm::abs(target)));
  const Vec3 t = offsetRayOrigin(target, targetError, targetNormal, sp.p - target);
  return spawnRayTo(sp, t);
}

}  // namespace radray
