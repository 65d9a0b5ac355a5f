// The reference path tracer: unbiased, the ground truth every other method is measured
// against (issue 4). Reads the same Material and lamp objects as every other method.
#pragma once

#include <optional>
#include <vector>

#include "raytrace/direct.h"
#include "raytrace/integrator.h"
#include "raytrace/sampling.h"

namespace radray {

struct PathOptions {
  /// Most bounces (scattering events, mirror or not) on a path: 0 shows emission (and the
  /// ambient background) only; k truncates a closed furnace to E (1 - rho^(k+1)) / (1 - rho).
  /// Unset: unlimited; Russian roulette ends every path (see kMaxPathBounces).
  std::optional<int> maxDepth;
  /// Bounces before Russian roulette starts (at least 1).
  int rouletteDepth = 3;

  /// The scene's settings: RenderSettings::pathDepth and rrDepth.
  static PathOptions fromScene(const RenderSettings& render);
};

/// Largest survival probability of Russian roulette. A path survives a bounce with
/// q = min(largest component of its throughput, this), so in a closed room of albedo
/// rho <= kMaxSurvival the cap never binds: every survivor's throughput is 1 again, and a
/// sample's variance stays finite (with a cap q_max it is finite only while
/// rho^2 < q_max: a cap of 0.95 or 0.99 makes a furnace of albedo 0.999 heavy-tailed).
/// Where the throughput does not fall (white closed rooms, a Raw lobe that reflects more
/// than it receives) paths still end, after about 1 / (1 - kMaxSurvival) bounces.
constexpr float kMaxSurvival = 0.9999f;
/// Safety bound on an unlimited path's bounces (and the largest explicit one). It cannot
/// matter: a path reaches it with probability at most
/// kMaxSurvival^(kMaxPathBounces - rouletteDepth), below 1e-42 in any scene for the
/// roulette depths the loaders accept (<= 65536), and in a furnace of albedo rho it cuts
/// a fraction rho^kMaxPathBounces of the light (< 1e-45 at rho = 0.9999). It bounds one
/// path's cost where roulette starts late.
constexpr int kMaxPathBounces = 1 << 20;

/// Unidirectional path tracing (Kajiya 1986) with next-event estimation (estimateDirect at
/// a path vertex, DirectPolicy):
/// - point, spot and directional lamps: one deterministic shadow ray each per vertex;
/// - area lamps (emissive shapes): one picked per vertex with probability proportional
///   to its power (mean emitted radiance x area x sides), a point on it uniform by area;
///   combined with BSDF sampling by multiple importance sampling, power heuristic
///   (Veach 1997, ch. 9) when a BSDF-sampled ray hits an emitter;
/// - the perfect mirror k_r is a delta lobe: no next-event estimation through it, and
///   emission seen through it counts fully;
/// - glass (Material::sampleGlass) is two delta lobes, chosen by Fresnel, likewise; a
///   refraction scales radiance by 1 / eta^2. Shadow rays cross thin panes
///   (shadowTransmittance), and the path's own pass through a pane is not a vertex: what
///   it finds beyond is MIS-weighted against the last real vertex, and it is no bounce;
/// - Russian roulette after PathOptions::rouletteDepth bounces: the path survives with
///   q = min(max component of the throughput times the refractions' eta^2, kMaxSurvival)
///   and its throughput is divided by q.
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
  /// With the scene's path depth and roulette depth (PathOptions::fromScene).
  explicit PathIntegrator(const PreparedScene& scene);
  PathIntegrator(const PreparedScene& scene, const PathOptions& options);
  std::string name() const override { return "path"; }
  std::vector<std::string> termNames() const override;
  void sample(const Ray& ray, const PixelFootprint& footprint, PixelSampler& sampler, SampleResult& out,
              RayCounters& counters) const override;

  enum Term { kEmission = 0, kDirect, kIndirect, kTermCount };

  /// The path length in bounces; unset: unlimited.
  std::optional<int> maxDepth() const { return mUnlimited ? std::nullopt : std::optional<int>(mMaxDepth); }
  int rouletteDepth() const { return mRouletteDepth; }

 private:
  const PreparedScene& mScene;
  int mMaxDepth;  ///< kMaxPathBounces when unlimited
  bool mUnlimited;
  int mRouletteDepth;
  PowerLampPicker mLampPick;  ///< next-event estimation's light selection (estimateDirect)
};

}  // namespace radray
