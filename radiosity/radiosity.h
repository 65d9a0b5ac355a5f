// solveRadiosity: the radiosity pass behind one interface. Three solvers share the
// element model (element_mesh.h), the form factors (form_factor.h) and the light
// sources: area emitters, point / spot / directional lamps and the ambient light.
#pragma once

#include <cstdint>
#include <memory>

#include "radiosity/solution.h"
#include "radray/observer.h"
#include "radray/stats.h"
#include "raytrace/prepared_scene.h"

namespace radray {

enum class RadiosityMethod {
  Dense,         ///< full form-factor matrix, GMRES (or Gauss-Seidel / SOR); small scenes, the reference
  Progressive,   ///< progressive refinement: shoot the largest unshot power
  Hierarchical,  ///< hierarchical radiosity: BF-refined links, gathering with push-pull
};

enum class DenseMethod {
  Gmres,        ///< restarted GMRES(30) on (I - rho F) B = B0: fast at albedo 0.99
  GaussSeidel,  ///< Gauss-Seidel with over-relaxation `sorOmega` (1: plain Gauss-Seidel)
};

struct RadiosityOptions {
  RadiosityMethod method = RadiosityMethod::Hierarchical;
  // Elements.
  int elementBudget = 1024;     ///< target element count for the automatic sizes below
  double maxElementArea = 0.0;  ///< m^2, dense / progressive uniform mesh; 0: diffuse area / elementBudget
  double minElementArea = 0.0;  ///< m^2, hierarchical finest element; 0: diffuse area / (4 elementBudget)
  float maxAspect = 4.0f;       ///< longest edge^2 / (2 area) of a root patch
  bool shadowConstraints =
      true;  ///< mesh along sharp lamps' shadow edges (ElementMeshOptions::shadowConstraints)
  // Form factors and sources.
  int rulePoints = 3;    ///< receiver quadrature points (1, 3, 6, 7)
  int raysPerPoint = 4;  ///< shadow rays per receiver point per link (0: no visibility)
  int lampSamples = 16;  ///< sample points per element for point / spot / directional lamps
  /// Hierarchical: the straight light of flat area lamps (no emission map, at most 1024
  /// outline edges) goes into the elements' source terms, Lambert's formula over the
  /// lamp's outline at the lampSamples points times a shadow ray each, as point lamps'
  /// does, instead of through links: the receivers' refinement then no longer depends on
  /// how the lamp is cut into triangles (docs/hard-cases.md, "A lamp cut into many triangles").
  bool sampleAreaLamps = true;
  int ambientRays = 64;  ///< cosine-weighted rays per element to gather the light at infinity (and, through
                         ///< mirrors, the previous pass's solution)
  // Extended form factors: perfect mirrors in the solve (docs/radiosity.md section 3).
  int mirrorBounces = 2;  ///< longest chain of mirror reflections followed (0: mirrors black and glossy lobes
                          ///< dark to the solve, as before extended form factors)
  int mirrorRaysPerImage =
      1;  ///< shadow rays per emitter image per sample point (lampSamples points per element)
  /// Most mirror passes (D S+ D). Hierarchical: each gathers the diffuse light that
  /// mirrors and glossy lobes pass on from the solve's own result and solves again (one
  /// more mirror hop a pass), stopping once a pass changes the reflected light by less
  /// than 10 x tolerance; dense and progressive: coarser solves first (a quarter of the
  /// elements), each gathering from the one before. -1: 64 (hierarchical), 1 (the others).
  int mirrorPasses = -1;
  /// The pre-passes run only when mirrors and glossy lobes reflect at least this share
  /// of the light the surfaces reflect (area times albedo; the run's decisions say which):
  /// below it their D S+ D light is under the solve's accuracy. 0: whenever there are any.
  double minSpecularShare = 0.02;
  /// Internal (set by solveRadiosity between passes): the solution whose (B - B_emitted)
  /// is gathered through mirrors. Null in a single pass.
  const RadiositySolution* gatherFrom = nullptr;
  // Convergence.
  double tolerance = 1e-4;  ///< relative; see each solver in docs/radiosity.md
  int maxIterations =
      5000;  ///< per solve (dense: iterations; progressive: shots / elements; hierarchical: gathers)
  float sorOmega = 1.0f;  ///< DenseMethod::GaussSeidel over-relaxation
  DenseMethod dense = DenseMethod::Gmres;
  bool ambientCorrection =
      false;                ///< progressive: add the ambient estimate of the unshot power to the result
  double bfEpsilon = 1e-3;  ///< hierarchical: link error bound, relative to the mean source radiosity
  int refineRounds = 2;     ///< hierarchical: refine-solve rounds (the later ones use the solved B)
  /// Hierarchical: most links (and 8 times as many pairs examined) before refinement
  /// stops and links what is left where it stands; 0: 4000 per element of elementBudget.
  uint64_t linkBudget = 0;
  /// Hierarchical: bytes of memory the whole process may hold while the solve links
  /// (0: half the machine's physical memory). What the process holds when linking
  /// starts is taken off, and the rest, at kBytesPerLink a link, caps the link budget;
  /// past it refinement stops as at the link budget, with a warning that names the limit.
  uint64_t memoryLimit = 0;
  bool clustering =
      true;  ///< hierarchical: link through a cluster tree over the patches (n log n initial linking)
  uint64_t seed = 0;
  int threads = 0;  ///< 0: all cores
};

/// A hierarchical solve kept for re-solves after a change of its lamps' and emitters'
/// power (resolveRadiosity): its options, its element hierarchy, its element and
/// cluster links with their form factors and visibility, the cluster tree, and each
/// element side's radiosity and source terms as the solve left them. What it costs:
/// the links, 28 bytes each (element) and 36 (cluster), about 500 bytes per element
/// node (its node, sources, radiosities and base values) and 1.4 k per patch (the
/// cluster tree); bytes() counts it (docs/api.md, "Edits after the solve": the
/// classroom's is 720 MB).
/// Opaque; move-only.
class RadiosityState {
 public:
  RadiosityState();
  ~RadiosityState();
  RadiosityState(RadiosityState&&) noexcept;
  RadiosityState& operator=(RadiosityState&&) noexcept;
  /// Bytes it holds.
  uint64_t bytes() const;
  size_t links() const;         ///< element links kept
  size_t clusterLinks() const;  ///< cluster links kept
  size_t elements() const;      ///< element nodes
  /// True when `scene` differs from the solved one in its lamps' and emitters' power
  /// (W/sr, W/m^2, W/(m^2 sr)) at most: the same geometry and materials, the same lamps
  /// and emitters, none of them turned on or off, the same light at infinity.
  bool fits(const PreparedScene& scene) const;

  struct Impl;
  std::unique_ptr<Impl> impl;
};

/// Solves the diffuse interreflection of `scene`. Counts elements, links, rays and
/// iterations into `stats` ("radiosity.*" counters, stage "radiosity"); reports budget
/// overruns and skipped faces to `observer` as warnings. Throws Cancelled when the
/// observer's progress() returns false. With `keep` (hierarchical solver only; the
/// others leave it null), the solve's state goes there for resolveRadiosity.
std::unique_ptr<RadiositySolution> solveRadiosity(const PreparedScene& scene, const RadiosityOptions& options,
                                                  Observer* observer, RunStats& stats,
                                                  std::unique_ptr<RadiosityState>* keep = nullptr);

/// Re-solves a kept hierarchical solve for `scene`, which differs from the solved one in
/// its lamps' and emitters' power only (RadiosityState::fits; else throws Error), by
/// linearity: B = B_solved + dB, where dB = (I - T)^-1 (b0 - b0_solved) is gathered over
/// the kept links T, from 0, to the solve's tolerance relative to dB. Every element's
/// source term b0 is evaluated again (the same lamp sample points and shadow rays as
/// the solve's, so the same bits where the power did not change); no meshing, no
/// refinement, no form factors or link visibility. The mirror passes, when the solve
/// ran them, run again (their gathers' rays; not when b0 did not change). `state` keeps
/// the first solve as its base: re-solves do not drift with their number or order, and
/// an edit undone gives the first solution bit for bit. Stages "radiosity.sources",
/// "radiosity.gather", "radiosity"; decisions are the caller's.
std::unique_ptr<RadiositySolution> resolveRadiosity(const PreparedScene& scene, RadiosityState& state,
                                                    Observer* observer, RunStats& stats);

}  // namespace radray
