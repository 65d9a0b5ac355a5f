// Lamps' direct light at a surface point: the one estimator the classic ray tracer and
// the hybrid share (the path tracer does the same inside its path loop).
#pragma once

#include "raytrace/integrator.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"

namespace radray {

/// Reflected radiance W/(m^2 sr) toward wo from lamps' direct light, by lobe.
struct DirectLight {
  Rgb diffuse{0.0f};
  Rgb specular{0.0f};
};

/// Point, spot and directional lamps: one exact shadow ray each. Every area lamp: one
/// point sampled by area and one direction sampled from the material, combined by
/// multiple importance sampling (power heuristic; Veach 1997, eq. 9.13), so that points
/// next to a lamp (a floor meeting a glowing wall, a corner of a lit box) are not left
/// to the 1/d^2 tail of area sampling. `n` and `ng` face the side wo is on.
///
/// `areaSamples` > 1 takes that many points on every area lamp (the one material
/// direction stays), weighted as areaSamples draws of the area density against one of
/// the material's (Veach's multi-sample model); each point takes its own 2D dimension
/// of the sampler (stratified over the pixel's samples, independent of the others: a
/// grid of k points shifted together collapsed onto one corner of the lamp through
/// its triangle-picking warp, and cut no variance). Shadow rays are cheaper than the camera
/// ray and material sample that come with every camera sample, so where the lamp's
/// light is the noise (penumbrae) k points per hit reach an error sooner than k
/// camera samples.
///
/// `known` (the hybrid's lamps seen whole, integrate/lamp_visibility.h): area lamps whose
/// light at sp the caller has computed itself are left out of both strategies (their
/// 2D samples are still drawn, so the sampler's later dimensions stay aligned, unless
/// every area lamp is the caller's: then none is drawn); point,
/// spot and directional lamps known to be unoccluded there are added without a shadow
/// ray, and those known to be hidden are left out.
struct KnownLamps {
  uint64_t areaDone = 0;      ///< bit i: area lamp i is the caller's
  uint64_t pointVisible = 0;  ///< bit j: point lamp j is unoccluded at sp
  uint64_t pointHidden = 0;   ///< bit j: point lamp j sends nothing to sp
  /// Lamps past the 64 the masks hold: the caller's too (area) and sending nothing
  /// (point). For a call that asks for some lamps only.
  bool restDone = false;
};
DirectLight estimateDirect(const PreparedScene& scene, const SurfacePoint& sp, const Vec3& n, const Vec3& ng,
                           const Vec3& wo, const Material& mat, PixelSampler& sampler, RayCounters& counters,
                           int areaSamples = 1, const KnownLamps& known = {});

}  // namespace radray
