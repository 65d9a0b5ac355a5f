// The shading frame at a ray's hit: the one place every ray-based method (hybrid, path,
// whitted, the radiosity display) finds the surface point, the material and the side it
// shades, and records the first hit's auxiliary layers.
#pragma once

#include "raytrace/integrator.h"
#include "raytrace/prepared_scene.h"

namespace radray {

/// What an integrator knows at a hit before it shades it.
///
/// The material is PreparedScene::materialAt: texture maps looked up at the hit over the
/// rendering camera's pixel footprint, and a bump map's tilt applied to sp.ns (so `n`
/// is the bumped normal). Without maps that is the base material
/// (PreparedScene::materials[shape.material]) unchanged, so there is one material per hit
/// whichever method shades it, and the first-hit albedo and normal layers agree across
/// methods. (The hybrid's gather rays, which read the solution rather than shade, keep the
/// base material: HybridIntegrator::gatherRadiance.)
struct ShadingFrame {
  /// `ray` found `hit`; `footprint` is the pixel of the camera that made the ray.
  ShadingFrame(const PreparedScene& scene, const Ray& ray, const Hit& hit, const PixelFootprint& footprint);

  SurfacePoint sp;             ///< the surface point, its ns bumped by the material's bump map
  const PreparedShape& shape;  ///< the shape hit
  Material mat;                ///< resolved at the hit (materialAt)
  Vec3 wo;                     ///< unit, toward where the ray came from
  bool front;                  ///< wo is on the side of sp.ng (the shape's front, CCW side)
  Vec3 ng;                     ///< geometric normal on wo's side
  Vec3 n;                      ///< shading normal on wo's side
  float distance;              ///< along the ray, in world units (hit.t |ray.dir|)

  /// The hit's side emits toward wo (an emissive shape's front, or either side of a
  /// two-sided emitter).
  bool emitsTowardWo() const { return shape.emissive() && (front || shape.emitTwoSided); }
  /// Sets the first hit's layers of `out`: shape, normal n, depth `distance`, albedo
  /// k_d + k_r (SampleResult).
  void recordFirstHit(SampleResult& out) const;
};

}  // namespace radray
