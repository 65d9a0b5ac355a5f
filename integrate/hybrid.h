// The hybrid pass (DESIGN.md section 2): radiosity for diffuse interreflection, ray
// tracing for everything the element mesh cannot hold, each light path counted once.
#pragma once

#include <memory>

#include "integrate/lamp_visibility.h"
#include "integrate/vertex_gather.h"
#include "radiosity/solution.h"
#include "radiosity/specular_images.h"
#include "radray/observer.h"
#include "raytrace/direct.h"
#include "raytrace/integrator.h"

namespace radray {

struct HybridOptions {
  Shading shading = Shading::Gouraud;  ///< how the solution is read at diffuse hits
  int gather = 0;                      ///< > 0: final gather with this many rays per diffuse hit
  int maxDepth = -1;                   ///< mirror chain length; -1: the scene's
  int lampSamples = 1;                 ///< points on each area lamp per hit (estimateDirect's areaSamples)
  /// Lamps seen whole (integrate/lamp_visibility.h): at a diffuse hit whose element sees a
  /// flat lamp whole, that lamp's light in closed form (no samples, no shadow ray); one
  /// that sees a point, spot or directional lamp whole adds it without a shadow ray.
  bool closedFormLamps = true;
  /// The classification to use; null: the constructor makes one (with a solution).
  std::shared_ptr<const LampVisibility> lampVisibility;
  /// The soft area lamps (judgeLampSoftness): their direct light on diffuse lobes
  /// comes from the gather (the vertex gather's or --gather's rays count its emission
  /// where they reach it), not from per-pixel samples; glossy lobes still sample it for
  /// their highlights. Only with a gather (gather > 0, or vertexGather): the elements'
  /// direct part is not per lamp.
  LampSet softLamps;
  /// The final gather at the solution's vertices (gatherAtVertices, or VertexGather::
  /// load), gathered over the solution this integrator reads: at diffuse hits its values,
  /// times k_d, stand for the elements' interreflected light. Null: read the elements.
  std::shared_ptr<const VertexGather> vertexGather;
  /// With the vertex gather: where a leaf's corner values differ by more than
  /// kLocalGatherSpread (largest over smallest luminance), the pixel gathers itself with
  /// this many rays per sample (the vertex gather's own per-ray estimator) instead of
  /// interpolating the corners: a dark corner under a lamp's back, or behind a block's
  /// foot, otherwise smears over the whole element. 0: always interpolate (the
  /// default: on the Cornell box 4 rays cost a 2-spp view half as much again).
  int localGatherRays = 0;
};
/// HybridOptions::localGatherRays' threshold on a leaf's gathered corner values.
constexpr float kLocalGatherSpread = 2.0f;

/// The final gather at the solution's vertices (docs/hybrid.md): at every vertex fan
/// and side that the solution lights, `rays` stratified cosine-weighted rays, each
/// adding what it sees leave its first hit without emission: at a hit nearer than that
/// element's size, lamps' and area emitters' direct light is computed exactly (shadow
/// rays, as the ray pass does at a pixel) and only the interreflected rest is read
/// from the solution (farther, all of it is the solution's); mirrors and
/// glossy lobes as in gatherRadiance. The means are a VertexGather of their own (the
/// solution is not written), and the hybrid given it (HybridOptions::vertexGather) reads
/// them, times k_d, for the
/// interreflected light instead of the elements' (B - B_direct - B_emitted): vertex
/// values are then point values, not averages of the elements around them, and what
/// falls on a surface from a coarse source element's bright or shadowed part follows
/// the exact direct light there. Deterministic: each fan and side has its own sampler.
struct VertexGatherOptions {
  int rays = 256;  ///< per fan and side (rounded up to a square: the stratification grid)
  /// Most gather rays in all: a mesh with more fan sides than this / rays gets fewer
  /// per point (the grid's side rounded down, at least 4 x 4), so the cost is bounded
  /// by the budget and not the mesh (a vertex's noise then shows less: its neighbours
  /// are near). 2^21 rays are about a 4-spp 256 x 256 render's camera rays and shadow rays.
  uint64_t maxTotalRays = uint64_t(1) << 21;
  uint64_t seed = 0;
  /// Gather each leaf's mean too (its rays spread over its area), for the interpolant's
  /// bubble (VertexGather): about twice the points, and each element's mean right where
  /// its corners are darker or brighter than its middle.
  bool leafMeans = true;
  /// With the leaves' means: fit the fans' values to both gathers (VertexGather's
  /// constructor), so that a corner follows the means around it as well as its own point.
  bool fitCorners = true;
  /// With the leaves' means: smooth the gathered values' differences from the solution
  /// over each point's neighbours, keeping what the noise cannot explain (docs/hybrid.md,
  /// "The gather's noise"), so that where the solution is right the rays' noise goes.
  bool smoothTowardSolution = true;
  LampSet softLamps;  ///< HybridOptions::softLamps: the gather rays count these lamps' emission
};
/// Runs in `context`'s arena; progress ("vertex gather") and cancellation through its
/// observer (its stats are not written: the caller records VertexGather::stats()).
std::shared_ptr<const VertexGather> gatherAtVertices(const PreparedScene& scene,
                                                     const RadiositySolution& solution,
                                                     const VertexGatherOptions& options,
                                                     const RenderContext& context = {});

/// Camera rays follow perfect mirrors (E S*) to the first non-mirror hit. There:
///  - emission seen directly (term "emission");
///  - lamps' direct light, exactly: shadow rays to point, spot and directional lamps,
///    area lamps sampled by area, on the Lambertian lobe ("direct") and the glossy lobe
///    ("specular");
///  - interreflected diffuse light from the solution with the lamps' first bounce
///    removed: (B - B_direct - B_emitted) / pi, which keeps the light that reached the
///    element through mirrors (L S+ D, D S+ D) and from the light at infinity; or with
///    --gather, a one-bounce hemisphere gather of (B - B_emitted) / pi at the gathered
///    points (gather rays follow perfect mirrors), plus the lamps and emitters seen in
///    mirrors by their virtual images (SpecularImages) ("indirect");
///  - the glossy lobe's reflection of the diffuse scene: one lobe-sampled ray reading
///    (B - B_emitted) / pi where it lands, through mirrors (emitters seen straight are
///    left to the lamp samples, so nothing is counted twice; seen through a mirror they
///    count) ("glossy").
/// Everything seen through mirrors goes to "reflection". Escaping rays see the ambient
/// radiance (as in the path tracer).
class HybridIntegrator : public Integrator {
 public:
  /// `solution` may be null when the scene analysis skipped the radiosity pass: then
  /// there is no diffuse interreflection to add.
  HybridIntegrator(const PreparedScene& scene, const RadiositySolution* solution,
                   const HybridOptions& options);
  std::string name() const override { return "hybrid"; }
  std::vector<std::string> termNames() const override;
  void sample(const Ray& ray, const PixelFootprint& footprint, PixelSampler& sampler, SampleResult& out,
              RayCounters& counters) const override;

  enum Term { kEmission = 0, kDirect, kSpecular, kIndirect, kGlossy, kReflection, kTermCount };

  /// One final-gather ray from a diffuse point: the radiance arriving along `ray` without
  /// emission seen straight. At a purely diffuse first hit nearer than its element's
  /// size (sqrt of the area): the exact direct light there (estimateDirect) plus the
  /// solution's interreflected part (B - B_direct - B_emitted) / pi; farther, the
  /// solution's (B - B_emitted) / pi; at a mirror or glossy first hit, gatherRadiance.
  /// `footprint`: texture filtering at the hit (the rendering camera's, or the scene
  /// camera's for the view-independent gather at the vertices).
  Rgb gatherExactDirect(const Ray& ray, const PixelFootprint& footprint, PixelSampler& sampler,
                        RayCounters& counters) const;
  /// `rays` cosine-weighted gather rays from sp about n (those below ng count as 0): the
  /// mean radiance they bring, by gatherExactDirect (`exact`: the vertex gather's
  /// estimator) or by gatherRadiance with soft lamps' emission (--gather), plus the
  /// lamps seen in mirrors (mirrorImageIrradiance / pi).
  Rgb gatherHere(const SurfacePoint& sp, const Vec3& n, const Vec3& ng, int rays, bool exact,
                 const PixelFootprint& footprint, PixelSampler& sampler, RayCounters& counters) const;
  /// Lamps and emitters seen in mirrors by their virtual images (L S+ D), which gather
  /// rays leave out: irradiance at sp on the side of `n` (0 without mirrors).
  Rgb mirrorImageIrradiance(const SurfacePoint& sp, const Vec3& n, PixelSampler& sampler,
                            RayCounters& counters) const;

 private:
  /// Outgoing radiance of the surface at `sp` toward `wo` that the solution holds
  /// without emission: (B - B_emitted) / pi on the side facing wo (0 off the solution).
  Rgb reflectedFromSolution(const SurfacePoint& sp, const Vec3& wo) const;
  /// Radiance arriving along `ray` as seen by a gather or glossy ray: follows perfect
  /// mirrors (up to the mirror chain length), and glass through one Fresnel-chosen lobe
  /// when it has `glossySampler` to choose with; emission counts only after a mirror and
  /// only when `emissionViaMirrors`. With `glossySampler` (final-gather rays), a glossy
  /// surface it lands on adds what its lobe reflects: lamps' highlights (shadow rays)
  /// and one lobe-sampled ray into the solution, as the solve does (L S_g D, D S_g D).
  /// `softStraight`: the ray leaves a diffuse point to gather there: a soft lamp's
  /// emission counts also where the ray reaches it first, and escaping straight away it
  /// sees the sky without the sun (mSunAtPixels: the sun is directLight's).
  Rgb gatherRadiance(Ray ray, bool emissionViaMirrors, PixelSampler* glossySampler, RayCounters& counters,
                     bool softStraight = false) const;
  /// The emission of a soft lamp at sp seen along dir (0 for any other surface, or its back).
  Rgb softEmission(const Hit& hit, const SurfacePoint& sp, const Vec3& dir) const;
  /// Lamps' direct light at a hit (estimateDirect), with the lamps its element sees whole
  /// taken from the classification: a flat lamp's diffuse light in closed form, a point
  /// lamp's without a shadow ray. `front`: the hit is on the element's front side.
  /// `at`: sp's place in the solution (RadiositySolution::place; leaf kNoNode without).
  /// `withSoft`: soft lamps too (a gather ray's hit: the light they send on from there);
  /// else their diffuse light is left out (the gather holds it) and only glossy lobes
  /// sample them.
  /// The sun's straight light on the diffuse lobe (mSunAtPixels), one sample of it.
  Rgb sunDirect(const SurfacePoint& sp, const Vec3& n, const Vec3& ng, const Material& mat,
                PixelSampler& sampler, RayCounters& counters) const;
  DirectLight directLight(const SurfacePoint& sp, const SolutionPoint& at, const Vec3& n, const Vec3& ng,
                          const Vec3& wo, const Material& mat, bool front, PixelSampler& sampler,
                          RayCounters& counters, bool withSoft) const;

  const PreparedScene& mScene;
  const RadiositySolution* mSolution;
  HybridOptions mOptions;
  int mMaxDepth;
  std::unique_ptr<SpecularImages> mImages;  ///< --gather with mirrors: lamps and emitters seen in them
  std::shared_ptr<const LampVisibility> mVisibility;  ///< null: every lamp sampled
  LampSet mSoftAtPixels;                              ///< softLamps when a gather holds them, else none
  /// The environment map's sun lights diffuse lobes per pixel (directLight), and gathers
  /// from diffuse points see the sky without it: the solution holds it in "direct".
  bool mSunAtPixels = false;
};

/// `--method radiosity`: shows the solution itself, B / pi at the first hit (following
/// perfect mirrors), flat or Gouraud, with optional black mesh lines.
struct RadiosityDisplayOptions {
  Shading shading = Shading::Gouraud;
  float meshLines = 0.0f;  ///< line width in pixels; 0 = none
  EdgeKind meshEdges = EdgeKind::Elements;
};

class RadiosityDisplayIntegrator : public Integrator {
 public:
  /// `solution` null (no radiosity pass): only emission is shown.
  RadiosityDisplayIntegrator(const PreparedScene& scene, const RadiositySolution* solution,
                             const RadiosityDisplayOptions& options);
  std::string name() const override { return "radiosity"; }
  std::vector<std::string> termNames() const override { return {"emission", "direct", "indirect"}; }
  /// Mesh lines are `meshLines` pixels of the camera that made the ray (`footprint`) wide.
  void sample(const Ray& ray, const PixelFootprint& footprint, PixelSampler& sampler, SampleResult& out,
              RayCounters& counters) const override;

 private:
  const PreparedScene& mScene;
  const RadiositySolution* mSolution;
  RadiosityDisplayOptions mOptions;
};

}  // namespace radray
