// MeshLineOverlay: black lines over the input polygons' edges, around any method.
#pragma once

#include "raytrace/integrator.h"

namespace radray {

/// Wraps an integrator: a sample whose camera ray first hits a surface within half of
/// `width` pixels (of the camera that made the ray, at that distance) of an input
/// polygon's edge is black (all its terms zero; the first-hit layers are the inner
/// integrator's). The text's "black mesh over the polygons" (RenderJob::meshLines).
class MeshLineOverlay final : public Integrator {
 public:
  MeshLineOverlay(const Integrator& inner, const PreparedScene& scene, float width)
      : mInner(inner), mScene(scene), mWidth(width) {}
  std::string name() const override { return mInner.name(); }
  std::vector<std::string> termNames() const override { return mInner.termNames(); }
  void sample(const Ray& ray, const PixelFootprint& footprint, PixelSampler& sampler, SampleResult& out,
              RayCounters& counters) const override;

 private:
  const Integrator& mInner;
  const PreparedScene& mScene;
  float mWidth;  ///< pixels
};

}  // namespace radray
