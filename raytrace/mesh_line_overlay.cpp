#include "raytrace/mesh_line_overlay.h"

#include "raytrace/accel.h"

namespace radray {

void MeshLineOverlay::sample(const Ray& ray, const PixelFootprint& footprint, PixelSampler& sampler,
                             SampleResult& out, RayCounters& counters) const {
  mInner.sample(ray, footprint, sampler, out, counters);
  Hit h;
  if (!mScene.accel->intersect(ray, h)) return;
  const SurfacePoint sp = mScene.surfacePoint(h);
  const float dist = h.t * glm::length(ray.dir);
  const float pixel = footprint.orthographic ? footprint.spread : dist * footprint.spread;
  if (mScene.polygonEdgeDistance(sp) < 0.5f * mWidth * pixel) out.terms = {};
}

}  // namespace radray
