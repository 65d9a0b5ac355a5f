// The stage API: a scene held between the pipeline's stages (load or build -> plan ->
// solve -> render any number of views), with typed options, per-session progress and a
// cancel token. renderScene (radray.h) is this in one call.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "radray/error.h"
#include "radray/image.h"
#include "radray/radray.h"
#include "radray/stats.h"

namespace radray {

class SceneBuilder;

/// How a session renders (describeMethod gives each a line).
enum class RenderMethod { Whitted, Path, Radiosity, Hybrid };
/// The radiosity solver (docs/radiosity.md).
enum class SolverKind { Dense, Progressive, Hierarchical };
/// Shading of every shape, overriding each shape's own (flat, Gouraud, Phong); for the
/// radiosity solution flat reads an element's value, Gouraud and Phong the interpolated
/// vertex values.
enum class ShadingMode { Flat, Gouraud, Phong };
/// Which edges the mesh-line overlay draws: the solution's elements (method radiosity
/// only) or the input polygons.
enum class MeshEdges { Elements, Polygons };

/// The one name <-> enum table of each enum: the names the command line and the scene
/// files use ("hybrid", "hierarchical", "gouraud", "polygons").
template <class E>
const std::vector<std::pair<std::string, E>>& enumNames();
template <>
const std::vector<std::pair<std::string, RenderMethod>>& enumNames<RenderMethod>();
template <>
const std::vector<std::pair<std::string, SolverKind>>& enumNames<SolverKind>();
template <>
const std::vector<std::pair<std::string, ShadingMode>>& enumNames<ShadingMode>();
template <>
const std::vector<std::pair<std::string, MeshEdges>>& enumNames<MeshEdges>();

/// The name of a value ("hybrid").
template <class E>
std::string nameOf(E value) {
  for (const auto& [n, e] : enumNames<E>())
    if (e == value) return n;
  return {};
}
/// Every name of the table, in order (a command line's choices).
template <class E>
std::vector<std::string> namesOf() {
  std::vector<std::string> out;
  for (const auto& [n, e] : enumNames<E>()) out.push_back(n);
  return out;
}
/// The value of a name; throws Error "unknown <what> 'x'; valid values: a, b, c".
template <class E>
E parseName(const std::string& what, const std::string& name) {
  std::string valid;
  for (const auto& [n, e] : enumNames<E>()) {
    if (n == name) return e;
    valid += (valid.empty() ? "" : ", ") + n;
  }
  throw Error("unknown " + what + " '" + name + "'; valid values: " + valid);
}

/// Options fixed for the life of a session, grouped by the stage that reads them. Unset
/// optionals take the scene's value, else the stage's documented default.
struct SessionOptions {
  std::optional<RenderMethod> method;  ///< unset: the scene's render.method, else hybrid
  std::optional<int> width;            ///< the scene's film size unless set (renders may override)
  std::optional<int> height;
  std::optional<int> spp;        ///< samples per pixel; unset: the scene's render.spp
  std::optional<uint64_t> seed;  ///< unset: the scene's render.seed
  int threads = 0;               ///< 0: all cores
  /// whitted, hybrid, radiosity: the longest chain of mirror reflections a camera ray follows.
  std::optional<int> mirrorDepth;
  /// path: the most bounces on a path (0: emitters and background only).
  std::optional<int> pathDepth;
  bool pathUnlimited = false;  ///< path: no bounce limit (Russian roulette ends paths)
  /// Adaptive sampling threshold (relative standard error); 0: off; unset: 0.1.
  std::optional<float> adaptiveError;

  struct Radiosity {
    SolverKind solver = SolverKind::Hierarchical;
    std::optional<int> elements;          ///< element budget; unset: the solver's default
    std::optional<double> tolerance;      ///< solver tolerance; unset: the solver's default
    std::optional<int> mirrorBounces;     ///< mirror chains the solve follows; unset: 2
    std::optional<int> mirrorPasses;      ///< most mirror passes (D S+ D); unset: 64 (dense, progressive: 1)
    bool shadowConstraints = true;        ///< mesh along sharp lamps' shadow edges
    std::optional<uint64_t> linkBudget;   ///< hierarchical: most links
    std::optional<double> linkEpsilon;    ///< hierarchical: link error bound (relative)
    std::optional<uint64_t> memoryLimit;  ///< bytes the hierarchical solve plans to fit; unset: half of RAM
    std::string solutionFile;             ///< read this solution instead of solving (empty: solve)
    /// Keep the hierarchical solver's state after the solve (its element hierarchy and
    /// links with their form factors and visibility, each element's sources and
    /// radiosity), so that a later setLampPower / setEmission that keeps the lamp set
    /// re-solves by linearity instead of meshing and refining again. It stays in memory
    /// while the session lives: 28 bytes an element link, 36 a cluster link, about 500
    /// an element node and 1.4 k a patch (the Cornell box 6 MB, the classroom 720 MB; the
    /// decision "solver state" gives the size). Unset: kept when
    /// it holds at most kKeepSolverStateBytes, else dropped after the solve (saying so);
    /// true: always; false: never. Hierarchical solver only.
    std::optional<bool> keepSolverState;
  } radiosity;
  /// keepSolverState unset: the largest state kept (512 MB).
  static constexpr uint64_t kKeepSolverStateBytes = uint64_t(512) << 20;

  struct Hybrid {
    std::optional<int> gather;        ///< final-gather rays per diffuse hit; unset: 0 (read the solution)
    std::optional<int> vertexGather;  ///< gather rays per vertex after the solve; unset: 256; 0: off
    int localGather = 0;              ///< per-pixel gather where corners differ > 2x; 0: off
    std::optional<int> lampSamples;   ///< points per area lamp per hit; unset: the hybrid's default
    bool closedFormLamps = true;      ///< elements that see a lamp whole: closed form, no shadow rays
    /// With radiosity.solutionFile: read the vertex gather from this file (Session::
    /// saveVertexGather, `radray solve --vertex-gather-out`) instead of gathering again.
    std::string vertexGatherFile;
  } hybrid;

  struct Display {
    std::optional<ShadingMode> shading;  ///< unset: each shape's own
    float meshLines = 0.0f;              ///< black edges this many pixels wide; 0: none
    MeshEdges meshEdges = MeshEdges::Elements;
  } display;

  /// Refusals with a clear message instead of exhausting memory (0: no limit).
  struct Limits {
    uint64_t maxPixels = uint64_t(1) << 26;
    uint64_t maxTriangles = uint64_t(1) << 26;
    int maxElements = 1 << 22;
  } limits;
};

/// The options in the string-typed form renderScene takes, and back (the command line
/// parses through the same tables). fromRenderOptions throws Error for an unknown name.
RenderOptions toRenderOptions(const SessionOptions& options);
SessionOptions fromRenderOptions(const RenderOptions& options);

/// One decision of the analysis or the method's set-up, with its reason.
struct Decision {
  std::string what;      ///< "radiosity pass", "mirror rays", "soft lamps", ...
  bool modelled = true;  ///< false: skipped
  std::string reason;
};

/// What the session will do, decided from the scene and the options before any solve.
struct Plan {
  RenderMethod method = RenderMethod::Hybrid;
  bool radiosityPass = false;       ///< some diffuse surface is lit (the analysis)
  bool mirrorRays = false;          ///< some surface is a perfect mirror
  bool glossyRays = false;          ///< some surface has a glossy lobe
  bool lampShadowRays = false;      ///< lamps or emitters give per-pixel direct light
  bool solve = false;               ///< solve() computes (or reads) a radiosity solution
  bool vertexGather = false;        ///< the hybrid gathers at the solution's vertices after the solve
  std::vector<Decision> decisions;  ///< the analysis' decisions, in a fixed order

  /// The decision named `what`, or null.
  const Decision* find(const std::string& what) const;
};

/// Progress of one stage ("load", "radiosity sources", "vertex gather", "render", ...).
struct Progress {
  std::string stage;
  double fraction = 0.0;             ///< of the stage, in [0, 1]
  double elapsedSeconds = 0.0;       ///< since the stage started
  std::optional<double> etaSeconds;  ///< remaining, extrapolated; unset below 1 % done
};
/// Called from any thread, never two calls at once, on the thread doing the work.
using ProgressCallback = std::function<void(const Progress&)>;

/// A flag shared by copies: cancel() from any thread stops the session's current and
/// later work (solve throws Cancelled; render returns the partial image) until reset().
class CancelToken {
 public:
  CancelToken() : mFlag(std::make_shared<std::atomic<bool>>(false)) {}
  void cancel() const { mFlag->store(true); }
  void reset() const { mFlag->store(false); }
  bool cancelled() const { return mFlag->load(); }

 private:
  std::shared_ptr<std::atomic<bool>> mFlag;
};

enum class Projection { Perspective, Orthographic };
/// Which image extent the field of view spans.
enum class FovSpan { X, Y, Diagonal, Smaller, Larger };

/// A camera in the scene's world. Camera space: +z looks forward, +y is up, +x points to
/// the image's left (Mitsuba's). Either eye/target/up or a camera-to-world matrix.
struct CameraSpec {
  Projection projection = Projection::Perspective;
  std::array<double, 3> eye{0.0, 0.0, 0.0};
  std::array<double, 3> target{0.0, 0.0, -1.0};
  std::array<double, 3> up{0.0, 1.0, 0.0};
  /// Camera-to-world, row-major, affine; replaces eye, target and up when set.
  std::optional<std::array<double, 16>> matrix;
  double fovDeg = 39.3077;  ///< perspective: full field of view, degrees
  FovSpan fovSpan = FovSpan::X;
  double orthoHeight = 2.0;  ///< orthographic: visible height, world units
  double nearClip = 0.0;     ///< world units

  static CameraSpec lookAt(std::array<double, 3> eye, std::array<double, 3> target,
                           std::array<double, 3> up = {0.0, 1.0, 0.0}, double fovDeg = 39.3077);
};

/// Per render: any of these may differ between the renders of one session.
struct FrameOptions {
  std::optional<CameraSpec> camera;  ///< unset: the scene's camera
  std::optional<int> width;          ///< unset: the session's
  std::optional<int> height;
  std::optional<int> spp;
  std::optional<uint64_t> seed;
  double timeBudget = 0.0;  ///< seconds; > 0 renders passes until it is spent (spp ignored)
};

/// A rendered image: channels R,G,B, the method's term layers ("direct.R", ...),
/// albedo.RGB, N.XYZ and Z (Image::channelNames), interleaved row-major.
struct Frame {
  Image image;
  RunStats stats;        ///< this render only
  bool partial = false;  ///< cancelled: unrendered tiles are black (metadata radray:partial)
};

/// A scene held between the stages. Not for concurrent use by two threads (each thread
/// its own Session: sessions share no progress, cancellation or state). Move-only.
class Session {
 public:
  /// Loads a scene file (.json, .xml, .pbrt, .gltf/.glb), prepares it and plans.
  /// Throws SceneError for a bad scene, Error for a bad option.
  static Session load(const std::string& path, const SessionOptions& options = {});
  /// The same from a scene built in memory (validated as the loaders validate).
  static Session build(const SceneBuilder& builder, const SessionOptions& options = {});

  Session(Session&&) noexcept;
  Session& operator=(Session&&) noexcept;
  ~Session();

  const Plan& plan() const;
  /// Solves the radiosity (or reads options.radiosity.solutionFile) when the plan says so
  /// and prepares the method's inputs; once: later calls return at once. Throws Cancelled.
  void solve();
  bool solved() const;
  /// Renders a view (solving first if needed). A cancel returns the partial frame.
  Frame render(const FrameOptions& frame = {});
  Frame render(const CameraSpec& camera, FrameOptions frame = {});

  /// The scene's camera, in the scene's world.
  CameraSpec camera() const;
  void setProgress(ProgressCallback callback);
  /// The session's token (copies share the flag).
  CancelToken cancelToken() const;
  /// Load, prepare, plan and solve: stages, counters, warnings and every decision
  /// (the solve's set-up adds "lamp visibility", "soft lamps", ...).
  const RunStats& stats() const;
  /// Writes the solution (versioned binary; needs a solve that computed one).
  void saveSolution(const std::string& path) const;
  /// Writes the hybrid's gather at the solution's vertices (versioned binary, atomic),
  /// for a later session with the same solution file and hybrid.vertexGatherFile; needs
  /// a solve that gathered (method hybrid, vertex gather on).
  void saveVertexGather(const std::string& path) const;

  // Edits after the solve (docs/api.md, "Edits after the solve"). Each prepares the
  // scene again from the session's copy of the loaded (or built) scene (the file is not
  // read again; every option, the progress callback and the cancel token are kept), and
  // the next solve() or render() then:
  // - re-solves by linearity when the lamp set stays as it was (only power or colour
  //   changes, a lamp that emitted still emits, the plan unchanged) and the session kept
  //   the solver's state (radiosity.keepSolverState): the elements' sources evaluated
  //   again and the change of the radiosity gathered over the kept links, to the
  //   solver's tolerance; no meshing, refinement or link visibility. It agrees with a
  //   fresh session of the edited scene to the refinement the fresh one would do
  //   differently (tests Session.LampColourEditAgreesWithAFreshRun,
  //   Session.LampEditReSolvesByLinearity), and an edit undone gives the first image
  //   bit for bit (Session.LampEditUndoneGivesTheFirstImage);
  // - solves afresh, meshing included, otherwise: the result then equals a fresh session
  //   of the edited scene bit for bit (Session.LampEditEqualsAFreshRun,
  //   Session.LampSetChangeSolvesAfresh).
  // Either way the hybrid's inputs (lamp visibility, soft lamps, vertex gather) are made
  // again. stats() gives the decision "radiosity re-solve": which path, and why. A camera
  // or frame change costs no solve at all (render()).

  /// The scene's lamps without extent (point, spot, directional), in the scene's order.
  size_t lampCount() const;
  /// A point or spot lamp's intensity (W/sr) or a directional lamp's irradiance (W/m^2).
  /// Throws Error for an index out of range, SceneError for a bad value.
  void setLampPower(size_t lamp, const std::array<float, 3>& value);
  /// An emissive shape's radiance (W/(m^2 sr), front side), by id; a shape that did not
  /// emit becomes an area lamp. Throws Error naming the shape when there is none.
  void setEmission(const std::string& shapeId, const std::array<float, 3>& radiance);

  struct Impl;

 private:
  explicit Session(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> mImpl;
};

}  // namespace radray
