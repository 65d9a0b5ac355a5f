// The reference path tracer: unbiased, the ground truth every other method is measured
// against (issue 4). Reads the same Material and lamp objects as every other method.
#pragma once

#include <vector>

#include "raytrace/integrator.h"
#include "raytrace/sampling.h"

namespace radray {

struct PathOptions {
  /// Most scattering events (bounces) on a path; a negative value takes the scene's
  /// RenderSettings::maxDepth. 0 shows emission (and the ambient background) only; k
  /// truncates a closed furnace to E (1 - rho^(k+1)) / (1 - rho). Russian roulette keeps
  /// the estimate unbiased for every path up to this length; longer paths are cut.
  int maxDepth = -1;
  /// Bounces before Russian roulette starts.
  int rouletteDepth = 3;
};

/// Unidirectional path tracing (Kajiya 1986) with next-event estimation:
/// - point, spot and directional lamps: one deterministic shadow ray each per vertex;
/// - area lamps (emissive shapes): one picked per vertex with probability proportional
///   to its power (mean emitted radiance x area x sides), a point on it uniform by area;
///   combined with BSDF sampling by multiple importance sampling, power heuristic
///   (Veach 1997, ch. 9) when a BSDF-sampled ray hits an emitter;
/// - the perfect mirror k_r is a delta lobe: no next-event estimation through it, and
///   emission seen through it counts fully;
/// - Russian roulette after PathOptions::rouletteDepth bounces: the path survives with
///   q = min(max component of the throughput, 0.99) and its throughput is divided by q.
/// Constant ambient RenderSettings::ambient is radiance W/(m^2 sr) arriving along every
/// ray that escapes the scene, the camera's too (so the background shows it): it is
/// shadowed and interreflected, unlike Whitted's unshadowed k_d L_ambient term.
/// Terms, by the number of non-delta (diffuse or glossy) bounces on the path (each path
/// lands in exactly one): emission (0: emitters and background seen directly or through
/// mirrors), direct (1: lamps' and ambient light after one diffuse/glossy bounce, both
/// halves of the MIS pair), indirect (2 or more).
/// Continuation rays are counted as RayCounters::reflection.
class PathIntegrator : public Integrator {
 public:
  explicit PathIntegrator(const PreparedScene& scene, const PathOptions& options = {});
  std::string name() const override { return "path"; }
  std::vector<std::string> termNames() const override;
  void sample(const Ray& ray, PixelSampler& sampler, SampleResult& out, RayCounters& counters) const override;

  enum Term { kEmission = 0, kDirect, kIndirect, kTermCount };

  int maxDepth() const { return mMaxDepth; }

 private:
  /// Solid-angle density with which next-event estimation picks the point `y` (normal
  /// `ny`) of area light `light` as seen from `x`: P(light) d^2 / (|cos theta_y| A).
  float areaLampPdf(int light, const Vec3& x, const Vec3& y, const Vec3& ny) const;

  const PreparedScene& mScene;
  int mMaxDepth;
  int mRouletteDepth;
  Distribution1D mLampPick;            ///< over mScene.areaLights, by power
  std::vector<int> mAreaLightOfShape;  ///< shape index -> area light index, or -1
};

}  // namespace radray
