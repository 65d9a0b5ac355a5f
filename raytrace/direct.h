// Lamps' direct light at a surface point: the one next-event estimator the classic ray
// tracer, the hybrid and the path tracer share (as Tungsten's TraceBase shares one), each
// with its light-selection policy (DirectPolicy).
#pragma once

#include <vector>

#include "raytrace/integrator.h"
#include "raytrace/lamp_set.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"
#include "raytrace/sampling.h"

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
/// `policy`: which lamps are sampled, and who samples the material (DirectPolicy).
/// A lamp direction that no lobe reflects casts no shadow ray.
///
/// `known` (the hybrid's lamps seen whole, integrate/lamp_visibility.h): area lamps whose
/// light at sp the caller has computed itself are left out of both strategies (their
/// 2D samples are still drawn, so the sampler's later dimensions stay aligned, unless
/// every area lamp is the caller's: then none is drawn); point,
/// spot and directional lamps known to be unoccluded there are added without a shadow
/// ray, and those known to be hidden are left out.
struct KnownLamps {
  LampSet areaDone;      ///< area lamps that are the caller's
  LampSet pointVisible;  ///< point lamps unoccluded at sp
  LampSet pointHidden;   ///< point lamps that send nothing to sp
};

/// A light-selection policy: one area lamp per estimate, picked with probability
/// proportional to its power (mean emitted radiance x area x sides), the path tracer's.
class PowerLampPicker {
 public:
  explicit PowerLampPicker(const PreparedScene& scene);
  bool empty() const { return mPick.empty(); }
  /// Picks an area lamp (an index into PreparedScene::areaLights); `pmf` its probability.
  size_t pick(float u, float& pmf) const { return mPick.sample(u, pmf); }
  /// The area lamp that is shape `shape`, or -1.
  int areaLightOf(uint32_t shape) const { return mAreaLightOfShape[shape]; }
  /// Solid-angle density with which estimateDirect, picking with this, samples the point
  /// `y` (normal `ny`) of area lamp `light` as seen from `x`: P(light) d^2 / (|cos theta_y| A).
  /// The other half of the MIS pair: a path that reaches y weights its emission with it.
  float pdf(size_t light, const Vec3& x, const Vec3& y, const Vec3& ny) const;

 private:
  const PreparedScene& mScene;
  Distribution1D mPick;                ///< over mScene.areaLights, by power
  std::vector<int> mAreaLightOfShape;  ///< shape index -> area light index, or -1
};

/// The light-selection policy of estimateDirect, and with it who takes the material half
/// of MIS.
struct DirectPolicy {
  /// null (the classic ray tracer, the hybrid): every area lamp, `areaSamples` points
  /// each, and one material direction of the estimator's own (a ray) as the other half of
  /// their MIS pairs; diffuse lobes lit by diffuseCos (with the Lambert exponent n_d).
  /// Set (the path tracer): a path vertex. One area lamp picked by this (its light divided
  /// by its probability), and the caller's next path segment, drawn from the same
  /// material, is the material half: it weights the emission it reaches by the power
  /// heuristic against PowerLampPicker::pdf (area lamps) and Environment::pdf. The
  /// environment map, when it can be importance-sampled, is light-sampled here too (one
  /// direction, MIS against that segment). Lobes are evalCos's (n_d = 1): the BSDF the
  /// path's bounces sample.
  const PowerLampPicker* picker = nullptr;
};

DirectLight estimateDirect(const PreparedScene& scene, const SurfacePoint& sp, const Vec3& n, const Vec3& ng,
                           const Vec3& wo, const Material& mat, PixelSampler& sampler, RayCounters& counters,
                           int areaSamples = 1, const KnownLamps& known = {},
                           const DirectPolicy& policy = {});

}  // namespace radray
