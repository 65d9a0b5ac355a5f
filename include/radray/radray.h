// radray's public API: load a scene, render it with a method, get a linear image and
// the run's statistics. Include this header (and link radray::radray) to embed it.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "radray/error.h"
#include "radray/image.h"
#include "radray/observer.h"
#include "radray/stats.h"

namespace radray {

struct RenderOptions {
  std::string method;  ///< empty: the scene's render.method, else defaultMethod()
  int width = 0;       ///< 0: the scene's film
  int height = 0;
  int spp = 0;                   ///< 0: the scene's render.spp
  std::optional<uint64_t> seed;  ///< unset: the scene's render.seed
  int threads = 0;               ///< 0: all cores
  /// whitted, hybrid, radiosity: the longest chain of mirror reflections a camera ray
  /// follows; -1: the scene's render.max_depth.
  int mirrorDepth = -1;
  /// path: the most bounces on a path (0: emitters and background only); -1: unlimited
  /// (Russian roulette ends paths); unset: the scene's render.path_depth (default unlimited).
  std::optional<int> pathDepth;
  double timeBudget = 0.0;  ///< seconds; > 0 renders passes until the budget is spent (spp ignored)

  // Radiosity (methods radiosity and hybrid).
  std::string solver = "hierarchical";  ///< dense, progressive or hierarchical
  int elements = 0;                     ///< element budget; 0: the solver's default
  double tolerance = 0.0;               ///< solver tolerance; 0: the solver's default
  int mirrorBounces = -1;  ///< longest chain of mirror reflections the solve follows; -1: its default (2); 0:
                           ///< mirrors dark to the solve
  /// most mirror passes (D S+ D: the solve's diffuse light gathered through mirrors and
  /// glossy lobes, then solved again); they stop earlier once a pass changes little;
  /// -1: the solver's default (RadiosityOptions::mirrorPasses); 0: none
  int mirrorPasses = -1;
  bool shadowConstraints =
      true;                  ///< mesh along sharp lamps' shadow edges (CDT constraints; docs/radiosity.md)
  uint64_t linkBudget = 0;   ///< hierarchical: most links before refinement stops; 0: 4000 per budget element
                             ///< + 128 per input patch
  double linkEpsilon = 0.0;  ///< hierarchical: link error bound relative to the mean source radiosity
                             ///< (RadiosityOptions::bfEpsilon); 0: its default
  /// Bytes of memory the hierarchical solve plans its links to fit (RadiosityOptions::
  /// memoryLimit); 0: half the machine's physical memory.
  uint64_t memoryLimit = 0;
  std::string solution;  ///< read this solution file instead of solving
  /// hybrid, with `solution`: read the gather at the vertices from this file (written by
  /// solveScene's vertexGatherOut over that solution) instead of gathering again
  std::string vertexGatherFile;
  /// solveScene: also gather at the solution's vertices as the hybrid does (its soft
  /// lamps, `vertexGather` rays, the seed) and write the gather to this file
  std::string vertexGatherOut;
  /// flat, gouraud or phong for every shape (empty: each shape's own); for the radiosity
  /// solution: flat per element, gouraud (and phong) vertex values interpolated.
  std::string shading;
  float meshLines = 0.0f;              ///< radiosity display: black element edges this many pixels wide
  std::string meshEdges = "elements";  ///< elements or polygons
  int gather = 0;                      ///< hybrid: final-gather rays per diffuse hit (0: read the solution)
  /// hybrid: final-gather rays per vertex of the solution, once after the solve, read
  /// instead of the elements' interreflected values (docs/hybrid.md); 0: off; -1: 256
  int vertexGather = -1;
  /// hybrid with the vertex gather: rays per sample of a gather at the pixel itself where
  /// the hit's element has corner values that differ by more than 2x (HybridOptions::
  /// localGatherRays); 0: off (the default)
  int localGather = 0;
  /// Adaptive sampling (RenderJob::adaptiveError): a pixel whose relative standard error
  /// after spp samples is above this takes more, up to 16 x spp; 0: off; < 0: 0.1
  float adaptiveError = -1.0f;
  int lampSamples =
      0;  ///< hybrid: points on each area lamp per diffuse or glossy hit; 0: HybridOptions' default
  /// hybrid: where an element sees a lamp whole (a shaft test after the solve), its direct
  /// light in closed form / without shadow rays (docs/hybrid.md, "Lamps seen whole")
  bool closedFormLamps = true;

  /// renderScene only: when the observer cancels, return the image so far (unrendered
  /// tiles black, metadata radray:partial = "true") instead of throwing Cancelled.
  bool partialOnCancel = false;

  // Limits that refuse a scene or an option with a clear message instead of exhausting
  // memory (0: no limit). An image holds about 80 bytes a pixel with its layers.
  uint64_t maxPixels = uint64_t(1) << 26;     ///< width x height (64 Mpixel, ~5 GB of layers)
  uint64_t maxTriangles = uint64_t(1) << 26;  ///< triangles after loading (~67 M)
  int maxElements = 1 << 22;                  ///< radiosity element budget (--elements)
};

/// The methods this build can render with, e.g. {"whitted", "path"}.
const std::vector<std::string>& availableMethods();
/// A one-line description of a method (for --help), or "" for an unknown name.
std::string describeMethod(const std::string& name);
/// The method used when neither the options nor the scene name one.
std::string defaultMethod();

struct RenderResult {
  Image image;
  RunStats stats;
};

/// Renders every camera of the views file `viewsPath` (see docs/cli.md) after one
/// solve (or one load of options.solution): the view-independent radiosity solution is
/// reused by every view. `onView(index, image)` receives each image as it is done.
/// The stats hold the solve once and one stage "view N" per view.
RunStats renderViews(const std::string& scenePath, const std::string& viewsPath, const RenderOptions& options,
                     const std::function<void(int, const Image&)>& onView, Observer* observer = nullptr);

/// Solves the radiosity of `scenePath` and writes the solution file (versioned binary
/// with a hash of the scene; written atomically). Returns the run's statistics.
RunStats solveScene(const std::string& scenePath, const RenderOptions& options,
                    const std::string& solutionPath, Observer* observer = nullptr);

/// Loads, prepares and renders `scenePath`. Scene warnings go to the observer (and to
/// the stats); throws SceneError for a bad scene, Error for a bad option (an unknown
/// method lists the valid ones), Cancelled when the observer stops the work.
RenderResult renderScene(const std::string& scenePath, const RenderOptions& options,
                         Observer* observer = nullptr);

/// How `bakeScene` writes vertex colours.
struct BakeOptions {
  /// Colour = linear radiance B / pi (W/(m^2 sr)) times 2^exposure.
  double exposure = 0.0;
  /// "linear": the scaled radiance as is (floats, may exceed 1);
  /// "srgb": clamped to [0, 1] and sRGB-encoded, for viewers that show colours as they are.
  std::string colors = "linear";
};

/// Solves the radiosity of `scenePath` (or loads options.solution) and writes the lit
/// mesh to `outputPath` (.ply or .glb): the element leaves' triangles in world space,
/// with per-vertex colours from the Gouraud vertex values (see docs/radiosity.md).
/// Written atomically. Counters "bake.vertices", "bake.triangles"; stage "bake".
RunStats bakeScene(const std::string& scenePath, const RenderOptions& options, const std::string& outputPath,
                   const BakeOptions& bake = {}, Observer* observer = nullptr);

/// How `probeScene` estimates irradiance.
struct ProbeOptions {
  int directSamples = 4096;  ///< light samples per point for lamps and emitters (direct)
  int gatherRays = 4096;     ///< stratified cosine-weighted rays per point into the solution (interreflected)
};

/// Reads points and normals from `pointsPath` (CSV, header exactly `x,y,z,nx,ny,nz`),
/// solves (or loads options.solution) and writes `outputPath` (CSV, one row a point:
/// x,y,z,direct_r,direct_g,direct_b,indirect_r,indirect_g,indirect_b; irradiance W/m^2
/// on the side the normal points to). A bad points file throws Error naming file:line,
/// before anything is solved or written. Written atomically.
RunStats probeScene(const std::string& scenePath, const RenderOptions& options, const std::string& pointsPath,
                    const std::string& outputPath, const ProbeOptions& probe = {},
                    Observer* observer = nullptr);

}  // namespace radray
