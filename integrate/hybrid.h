// The hybrid pass (DESIGN.md section 2): radiosity for diffuse interreflection, ray
// tracing for everything the element mesh cannot hold, each light path counted once.
#pragma once

#include <memory>

#include "radiosity/form_factor.h"
#include "radiosity/solution.h"
#include "raytrace/integrator.h"

namespace radray {

struct HybridOptions {
  Shading shading = Shading::Gouraud;  ///< how the solution is read at diffuse hits
  int gather = 0;                      ///< > 0: final gather with this many rays per diffuse hit
  int maxDepth = -1;                   ///< mirror chain length; -1: the scene's
  int lampSamples = 1;                 ///< points on each area lamp per hit (estimateDirect's areaSamples)
};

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
  HybridIntegrator(const PreparedScene& scene, const RadiositySolution* solution, const HybridOptions& options);
  std::string name() const override { return "hybrid"; }
  std::vector<std::string> termNames() const override;
  void sample(const Ray& ray, PixelSampler& sampler, SampleResult& out, RayCounters& counters) const override;

  enum Term { kEmission = 0, kDirect, kSpecular, kIndirect, kGlossy, kReflection, kTermCount };

 private:
  /// Outgoing radiance of the surface at `hit` toward `wo` that the solution holds
  /// without emission: (B - B_emitted) / pi on the side facing wo (0 off the solution).
  Rgb reflectedFromSolution(const Hit& hit, const Vec3& wo) const;
  /// Radiance arriving along `ray` as seen by a gather or glossy ray: follows perfect
  /// mirrors (up to the mirror chain length); emission counts only after a mirror and
  /// only when `emissionViaMirrors`. With `glossySampler` (final-gather rays), a glossy
  /// surface it lands on adds what its lobe reflects: lamps' highlights (shadow rays)
  /// and one lobe-sampled ray into the solution, as the solve does (L S_g D, D S_g D).
  Rgb gatherRadiance(Ray ray, bool emissionViaMirrors, PixelSampler* glossySampler, RayCounters& counters) const;

  const PreparedScene& mScene;
  const RadiositySolution* mSolution;
  HybridOptions mOptions;
  int mMaxDepth;
  std::unique_ptr<SpecularImages> mImages;  ///< --gather with mirrors: lamps and emitters seen in them
};

/// `--method radiosity`: shows the solution itself, B / pi at the first hit (following
/// perfect mirrors), flat or Gouraud, with optional black mesh lines.
struct RadiosityDisplayOptions {
  Shading shading = Shading::Gouraud;
  float meshLines = 0.0f;              ///< line width in pixels; 0 = none
  EdgeKind meshEdges = EdgeKind::Elements;
};

class RadiosityDisplayIntegrator : public Integrator {
 public:
  /// `solution` null (no radiosity pass): only emission is shown.
  RadiosityDisplayIntegrator(const PreparedScene& scene, const RadiositySolution* solution,
                             const RadiosityDisplayOptions& options, int width, int height);
  std::string name() const override { return "radiosity"; }
  std::vector<std::string> termNames() const override { return {"emission", "direct", "indirect"}; }
  void sample(const Ray& ray, PixelSampler& sampler, SampleResult& out, RayCounters& counters) const override;

 private:
  const PreparedScene& mScene;
  const RadiositySolution* mSolution;
  RadiosityDisplayOptions mOptions;
  float mPixelAngle;   ///< perspective: radians per pixel (vertical)
  float mPixelWorld;   ///< orthographic: world units per pixel
};

}  // namespace radray
