#include "raytrace/shading_frame.h"

namespace radray {

ShadingFrame::ShadingFrame(const PreparedScene& scene, const Ray& ray, const Hit& hit,
                           const PixelFootprint& footprint)
    : sp(scene.surfacePoint(hit)),
      shape(scene.shapes[hit.shape]),
      mat(scene.materialAt(sp, ray.dir, footprint)),  // texture maps and bump, resolved once
      wo(-glm::normalize(ray.dir)),
      front(glm::dot(sp.ng, wo) > 0.0f),
      ng(front ? sp.ng : -sp.ng),
      n(front ? sp.ns : -sp.ns),
      distance(hit.t * glm::length(ray.dir)) {}

void ShadingFrame::recordFirstHit(SampleResult& out) const {
  out.shape = sp.shape;
  out.normal = n;
  out.depth = distance;
  out.albedo = mat.kd + mat.kr;
}

}  // namespace radray
