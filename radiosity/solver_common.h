// Internal to radiosity/: what the three solvers share (light sources per element
// side, progress and statistics plumbing). Not part of the public API.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/progress.h"
#include "radiosity/element_mesh.h"
#include "radiosity/radiosity.h"
#include "radiosity/specular_images.h"
#include "raytrace/sampler.h"

namespace radray::detail {

/// What one element side receives from the sources outside the linear system, and its
/// reflectance. Irradiances in W/m^2, radiosities in W/m^2.
struct SideSource {
  Rgb rho{0.0f};       ///< kd when the side reflects, else 0
  Rgb emit{0.0f};      ///< pi * L_e when the side emits, else 0
  Rgb lampH{0.0f};     ///< irradiance from point / spot / directional lamps (shadow-tested)
  Rgb ambientH{0.0f};  ///< irradiance from the light at infinity (ambient, gradient or map) through the
                       ///< unoccluded sky, straight or via mirrors; without the sun straight
  /// Irradiance straight from the sun of an environment map (Environment::hasSun), drawn
  /// from the sun's table at the lamps' sample points: like lampH, the ray pass's to
  /// compute per pixel, so in "direct".
  Rgb sunH{0.0f};
  /// Irradiance from lamps and area emitters via perfect mirrors (L S+ x; virtual
  /// images, SpecularImages): not lamp-direct for the ray pass, so never in "direct".
  Rgb specularH{0.0f};
  /// Irradiance from diffuse surfaces via perfect mirrors (D S+ x), gathered from the
  /// previous solve's solution (RadiosityOptions::gatherFrom; 0 in a first solve), and
  /// from lamps, emitters and the previous solution via glossy lobes (L S_g x, D S_g x).
  Rgb reflectedH{0.0f};
  /// Irradiance straight from the area lamps sampled into the source terms
  /// (RadiosityOptions::sampleAreaLamps: Lambert's formula per lamp triangle, times a
  /// shadow ray, at the lamps' sample points): like lampH, in "direct".
  Rgb areaH{0.0f};
  /// pi * L_e of a side of such a lamp: its light reaches the others through their areaH,
  /// so it is not in emit (the links do not carry it); the solution's total and emitted
  /// add it back.
  Rgb emitSampled{0.0f};
  float lampSpread =
      0.0f;  ///< max - min of rho * (lampH + sunH + specularH + areaH) over the sample points (max channel)
  /// rho * (upper - lower bound) of the point and spot lamps' unshadowed irradiance over
  /// the element (max channel): catches a cone edge or a nearby lamp the samples missed.
  float lampBound = 0.0f;
  bool ambientTraced = false;  ///< the cosine rays ran (SourceEvaluator::ambient): seesSpecular is known
  bool seesSpecular =
      false;  ///< one of them met a mirror or a glossy lobe (a re-gather can change reflectedH)

  bool active() const { return maxComponent(rho) > 0.0f || maxComponent(emit) > 0.0f; }
  /// The source term of the linear system: B0 = emit + rho (lampH + sunH + areaH + ambientH + specularH +
  /// reflectedH).
  Rgb b0() const { return emit + rho * (lampH + sunH + areaH + ambientH + specularH + reflectedH); }
  /// What the ray pass computes itself: the lamps', the sampled area lamps' and the sun's straight
  /// irradiance.
  Rgb directH() const { return lampH + sunH + areaH; }
};

/// The stopping rule of the fixed-point iterations (Gauss-Seidel, the hierarchical
/// gathers): the error left after a change delta is about delta q / (1 - q) for the
/// contraction factor q, estimated as the largest ratio of successive changes over the
/// last kWindow iterations. One ratio alone is fooled by a transient: after a
/// re-refinement the first gathers fall fast, and a single ratio of 1e-3 once stopped a
/// furnace of albedo 0.999 at 0.3 % of its answer where the tolerance was 1e-4.
class ConvergenceTest {
 public:
  /// True when the iteration whose relative change is `delta` may stop at `tol`.
  bool converged(double delta, double tol) {
    mRatios[mCount % kWindow] = mPrev > 0.0 ? delta / mPrev : 0.0;
    mPrev = delta;
    ++mCount;
    if (delta == 0.0) return true;
    double q = 0.0;
    for (double r : mRatios) q = std::max(q, r);
    q = std::min(q, 0.999999);
    return mCount > kWindow && delta * q / (1.0 - q) <= tol;
  }

 private:
  static constexpr int kWindow = 4;
  double mRatios[kWindow] = {0.0, 0.0, 0.0, 0.0};
  double mPrev = 0.0;
  int mCount = 0;
};

/// Computes SideSource for nodes of an ElementMesh (thread-safe).
class SourceEvaluator {
 public:
  /// `sampleAreaLamps`: the small area lamps' straight light into the source terms
  /// (SideSource::areaH, emitSampled) rather than through the solver's form factors; the
  /// hierarchical solver's choice (RadiosityOptions::sampleAreaLamps).
  SourceEvaluator(const PreparedScene& scene, const ElementMesh& mesh, const RadiosityOptions& options,
                  bool sampleAreaLamps = false);
  /// True when some area lamp is sampled into the source terms.
  bool samplesAreaLamps() const { return !mLamps.empty(); }
  SideSource evaluate(int32_t node, int side, uint64_t& rays) const;
  /// Reflectance and emission only (no rays).
  SideSource material(int32_t node, int side) const;
  /// Gathers out.reflectedH again, reading `from` where the cosine rays land after a
  /// mirror or a glossy lobe (D S+ x, D S_g x; the lamps' highlights, L S_g x, as in
  /// evaluate()): solveHierarchical's mirror passes, from its own solve at its own
  /// resolution. The same rays every call, so the passes iterate one linear operator.
  void regather(int32_t node, int side, const RadiositySolution& from, SideSource& out, uint64_t& rays) const;

 private:
  /// The cosine-weighted rays of evaluate() (see there): out.ambientH and out.reflectedH,
  /// gathering through mirrors and lobes from `from` when not null; `straightEnvRays`
  /// adds the environment-sampled rays (the ambient light's MIS half).
  void ambient(int32_t node, int side, Pcg32& rng, const RadiositySolution* from, bool straightEnvRays,
               SideSource& out, uint64_t& rays) const;
  float lampIrradianceBounds(const ElementNode& n, const Vec3& nside) const;
  /// Irradiance at sp (plane normal n) straight from the sampled area lamps: Lambert's
  /// formula, exact unoccluded, times the transmittance of one shadow ray to a lamp point
  /// drawn with u (which lamp, which triangle) and v (where in it).
  Rgb areaLampsIrradiance(const SurfacePoint& sp, const Vec3& n, Vec2 u, Vec2 v, uint64_t& rays) const;

  /// A triangle of a sampled area lamp.
  struct LampTri {
    DVec3 p[3];
    Vec3 n;  ///< unit geometric normal (the emitting front side)
  };
  /// A sampled area lamp (one emissive shape).
  struct SampledLamp {
    std::vector<LampTri> tris;
    std::vector<double> cdf;  ///< cumulative triangle areas, ending at 1
    Rgb radiance{0.0f};       ///< L_e, W/(m^2 sr)
    bool twoSided = false;
    double size = 0.0;  ///< sqrt of its area (m)
    /// Flat, all triangles wound alike: the sum of Lambert's formula over its triangles
    /// is the formula over its outline, the directed edges that no triangle shares in the
    /// opposite direction (`outline`), evaluated so where the lamp lies wholly above x's
    /// plane. The same sum to rounding however the polygon is cut.
    bool planar = false;
    Vec3 normal{0.0f};
    double offset = 0.0;
    std::vector<std::pair<DVec3, DVec3>> outline;
  };
  std::vector<SampledLamp> mLamps;
  std::vector<uint8_t> mSampledShape;  ///< per shape: its emission is in areaH, not emit

  const PreparedScene& mScene;
  const ElementMesh& mMesh;
  const RadiosityOptions& mOptions;
  std::shared_ptr<const SpecularImages> mImages;  ///< mirror images of lamps and emitters (null: none)
  bool mHasMirrors = false;                       ///< some shape has a perfect-mirror lobe
  bool mHasGlossy = false;                        ///< some shape has a glossy (Blinn-Phong / microfacet) lobe
};

/// The unknowns of the dense and progressive solvers: every reflecting or emitting
/// side of every leaf element.
struct PatchSystem {
  std::vector<int32_t> node;
  std::vector<uint8_t> side;
  std::vector<double> area;  ///< m^2
  std::vector<SideSource> src;
  size_t size() const { return node.size(); }
};
/// Collects the patches and evaluates their sources (in parallel); counts rays.
PatchSystem buildPatches(const PreparedScene& scene, const ElementMesh& mesh, const RadiosityOptions& options,
                         RunStats& stats);
/// Writes per-patch B / direct / emitted into a solution (inactive sides stay zero).
void storePatchValues(RadiositySolution& sol, const PatchSystem& ps, const std::vector<Rgb>& total,
                      const std::vector<Rgb>& direct);

/// Runs body(i) for i in [0, n) on the options' thread count; each worker prepares
/// itself for tracing (flush-to-zero). With `progress`, each item advances it by one.
void parallelFor(size_t n, int threads, const std::function<void(size_t)>& body,
                 StageProgress* progress = nullptr);

/// Reports progress; throws Cancelled when the observer says stop.
void reportProgress(Observer* observer, const std::string& stage, double fraction);
/// A warning to the observer and the run's statistics.
void warn(Observer* observer, RunStats& stats, RadiositySolution* sol, const std::string& message);
/// Residual history into RunStats: the counter "radiosity.iterations" and the series
/// "radiosity.residual" (the relative residual after each iteration).
void recordResiduals(RunStats& stats, const std::vector<double>& residuals);

std::unique_ptr<RadiositySolution> solveDense(const PreparedScene& scene, ElementMesh mesh,
                                              const RadiosityOptions& options, Observer* observer,
                                              RunStats& stats);
std::unique_ptr<RadiositySolution> solveProgressive(const PreparedScene& scene, ElementMesh mesh,
                                                    const RadiosityOptions& options, Observer* observer,
                                                    RunStats& stats);
/// With `keep`, the solve's state goes there (resolveRadiosity).
std::unique_ptr<RadiositySolution> solveHierarchical(const PreparedScene& scene, ElementMesh mesh,
                                                     const RadiosityOptions& options, Observer* observer,
                                                     RunStats& stats,
                                                     std::unique_ptr<RadiosityState>* keep = nullptr);
/// resolveRadiosity's work (radiosity.h).
std::unique_ptr<RadiositySolution> resolveHierarchical(const PreparedScene& scene, RadiosityState& state,
                                                       Observer* observer, RunStats& stats);

}  // namespace radray::detail
