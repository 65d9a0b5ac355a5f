// radray::Session (include/radray/session.h): the public face of the pipeline's stages
// (integrate/pipeline_internal.h), with per-session progress and cancellation.
#include "radray/session.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <mutex>

#include "core/scene_desc.h"
#include "integrate/pipeline_internal.h"
#include "integrate/scene_builder_impl.h"
#include "radray/scene_builder.h"

namespace radray {

template <>
const std::vector<std::pair<std::string, RenderMethod>>& enumNames<RenderMethod>() {
  static const std::vector<std::pair<std::string, RenderMethod>> k = {{"whitted", RenderMethod::Whitted},
                                                                      {"path", RenderMethod::Path},
                                                                      {"radiosity", RenderMethod::Radiosity},
                                                                      {"hybrid", RenderMethod::Hybrid}};
  return k;
}
template <>
const std::vector<std::pair<std::string, SolverKind>>& enumNames<SolverKind>() {
  static const std::vector<std::pair<std::string, SolverKind>> k = {
      {"dense", SolverKind::Dense},
      {"progressive", SolverKind::Progressive},
      {"hierarchical", SolverKind::Hierarchical}};
  return k;
}
template <>
const std::vector<std::pair<std::string, ShadingMode>>& enumNames<ShadingMode>() {
  static const std::vector<std::pair<std::string, ShadingMode>> k = {
      {"flat", ShadingMode::Flat}, {"gouraud", ShadingMode::Gouraud}, {"phong", ShadingMode::Phong}};
  return k;
}
template <>
const std::vector<std::pair<std::string, MeshEdges>>& enumNames<MeshEdges>() {
  static const std::vector<std::pair<std::string, MeshEdges>> k = {{"elements", MeshEdges::Elements},
                                                                   {"polygons", MeshEdges::Polygons}};
  return k;
}

RenderOptions toRenderOptions(const SessionOptions& s) {
  RenderOptions o;
  if (s.method) o.method = nameOf(*s.method);
  o.width = s.width.value_or(0);
  o.height = s.height.value_or(0);
  o.spp = s.spp.value_or(0);
  o.seed = s.seed;
  o.threads = s.threads;
  o.mirrorDepth = s.mirrorDepth.value_or(-1);
  if (s.pathUnlimited)
    o.pathDepth = -1;
  else if (s.pathDepth)
    o.pathDepth = *s.pathDepth;
  o.adaptiveError = s.adaptiveError.value_or(-1.0f);
  o.solver = nameOf(s.radiosity.solver);
  o.elements = s.radiosity.elements.value_or(0);
  o.tolerance = s.radiosity.tolerance.value_or(0.0);
  o.mirrorBounces = s.radiosity.mirrorBounces.value_or(-1);
  o.mirrorPasses = s.radiosity.mirrorPasses.value_or(-1);
  o.shadowConstraints = s.radiosity.shadowConstraints;
  o.linkBudget = s.radiosity.linkBudget.value_or(0);
  o.linkEpsilon = s.radiosity.linkEpsilon.value_or(0.0);
  o.memoryLimit = s.radiosity.memoryLimit.value_or(0);
  o.solution = s.radiosity.solutionFile;
  o.gather = s.hybrid.gather.value_or(0);
  o.vertexGather = s.hybrid.vertexGather.value_or(-1);
  o.localGather = s.hybrid.localGather;
  o.lampSamples = s.hybrid.lampSamples.value_or(0);
  o.closedFormLamps = s.hybrid.closedFormLamps;
  o.vertexGatherFile = s.hybrid.vertexGatherFile;
  if (s.display.shading) o.shading = nameOf(*s.display.shading);
  o.meshLines = s.display.meshLines;
  o.meshEdges = nameOf(s.display.meshEdges);
  o.maxPixels = s.limits.maxPixels;
  o.maxTriangles = s.limits.maxTriangles;
  o.maxElements = s.limits.maxElements;
  return o;
}

SessionOptions fromRenderOptions(const RenderOptions& o) {
  SessionOptions s;
  if (!o.method.empty()) s.method = parseName<RenderMethod>("method", o.method);
  if (o.width > 0) s.width = o.width;
  if (o.height > 0) s.height = o.height;
  if (o.spp > 0) s.spp = o.spp;
  s.seed = o.seed;
  s.threads = o.threads;
  if (o.mirrorDepth >= 0) s.mirrorDepth = o.mirrorDepth;
  if (o.pathDepth) {
    if (*o.pathDepth < 0)
      s.pathUnlimited = true;
    else
      s.pathDepth = *o.pathDepth;
  }
  if (o.adaptiveError >= 0.0f) s.adaptiveError = o.adaptiveError;
  s.radiosity.solver = parseName<SolverKind>("solver", o.solver);
  if (o.elements > 0) s.radiosity.elements = o.elements;
  if (o.tolerance > 0.0) s.radiosity.tolerance = o.tolerance;
  if (o.mirrorBounces >= 0) s.radiosity.mirrorBounces = o.mirrorBounces;
  if (o.mirrorPasses >= 0) s.radiosity.mirrorPasses = o.mirrorPasses;
  s.radiosity.shadowConstraints = o.shadowConstraints;
  if (o.linkBudget > 0) s.radiosity.linkBudget = o.linkBudget;
  if (o.linkEpsilon > 0.0) s.radiosity.linkEpsilon = o.linkEpsilon;
  if (o.memoryLimit > 0) s.radiosity.memoryLimit = o.memoryLimit;
  s.radiosity.solutionFile = o.solution;
  if (o.gather > 0) s.hybrid.gather = o.gather;
  if (o.vertexGather >= 0) s.hybrid.vertexGather = o.vertexGather;
  s.hybrid.localGather = o.localGather;
  if (o.lampSamples > 0) s.hybrid.lampSamples = o.lampSamples;
  s.hybrid.closedFormLamps = o.closedFormLamps;
  s.hybrid.vertexGatherFile = o.vertexGatherFile;
  if (!o.shading.empty()) s.display.shading = parseName<ShadingMode>("shading", o.shading);
  s.display.meshLines = o.meshLines;
  s.display.meshEdges = parseName<MeshEdges>("mesh edges", o.meshEdges);
  s.limits = {o.maxPixels, o.maxTriangles, o.maxElements};
  return s;
}

const Decision* Plan::find(const std::string& what) const {
  for (const Decision& d : decisions)
    if (d.what == what) return &d;
  return nullptr;
}

CameraSpec CameraSpec::lookAt(std::array<double, 3> eye, std::array<double, 3> target,
                              std::array<double, 3> up, double fovDeg) {
  CameraSpec c;
  c.eye = eye, c.target = target, c.up = up, c.fovDeg = fovDeg;
  return c;
}

namespace {

using Clock = std::chrono::steady_clock;

/// Decisions as the analysis words them: "modelled: why" / "skipped: why".
Decision toDecision(const std::string& what, const std::string& text) {
  Decision d{what, true, text};
  for (const char* prefix : {"modelled: ", "skipped: "}) {
    const std::string p = prefix;
    if (text.compare(0, p.size(), p) == 0) {
      d.modelled = p[0] == 'm';
      d.reason = text.substr(p.size());
    }
  }
  return d;
}

/// The session's Observer: progress with the stage's elapsed time and ETA to the
/// callback, and the cancel token read on every report.
class SessionObserver : public Observer {
 public:
  ProgressCallback callback;
  CancelToken token;

  bool progress(const std::string& stage, double fraction) override {
    const auto now = Clock::now();
    if (stage != mStage || fraction < mLast) mStage = stage, mStart = now;
    mLast = fraction;
    if (callback) {
      Progress p;
      p.stage = stage;
      p.fraction = fraction;
      p.elapsedSeconds = std::chrono::duration<double>(now - mStart).count();
      if (fraction >= 0.01) p.etaSeconds = p.elapsedSeconds * (1.0 - fraction) / fraction;
      callback(p);
    }
    return !token.cancelled();
  }

 private:
  std::string mStage;
  double mLast = 0.0;
  Clock::time_point mStart = Clock::now();
};

}  // namespace

DMat4 toDMat4(const std::array<double, 16>& rowMajor) {
  DMat4 m(1.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = rowMajor[r * 4 + c];
  return m;
}

CameraDesc toCameraDesc(const CameraSpec& c, const SourceLoc& loc) {
  CameraDesc d;
  d.loc = loc;
  d.type = c.projection == Projection::Orthographic ? CameraType::Orthographic : CameraType::Perspective;
  if (c.matrix) {
    d.toWorld = toDMat4(*c.matrix);
  } else {
    const DVec3 eye(c.eye[0], c.eye[1], c.eye[2]), target(c.target[0], c.target[1], c.target[2]),
        up(c.up[0], c.up[1], c.up[2]);
    if (!(glm::length(target - eye) > 0.0))
      throw SceneError(loc, "camera: eye and target are the same point");
    if (!(glm::length(glm::cross(target - eye, up)) > 0.0))
      throw SceneError(loc, "camera: up is parallel to the viewing direction (or zero)");
    d.toWorld = lookAtMatrix(eye, target, up);
  }
  d.fovDeg = c.fovDeg;
  d.fovAxis = static_cast<FovAxis>(static_cast<int>(c.fovSpan));
  d.orthoHeight = c.orthoHeight;
  d.nearClip = c.nearClip;
  return d;
}

struct Session::Impl {
  std::string name;
  SessionOptions options;
  SceneDesc desc;  ///< the scene as loaded or built, kept for edits (meshes are shared, not copied)
  StagedScene staged;
  RunStats stats;
  Plan plan;
  SessionObserver observer;
  bool everSolved = false;    ///< some solve() ran (a kept state may be there)
  std::string noStateReason;  ///< why the last solve kept no solver state
};

Session::Session(std::unique_ptr<Impl> impl) : mImpl(std::move(impl)) {}
Session::Session(Session&&) noexcept = default;
Session& Session::operator=(Session&&) noexcept = default;
Session::~Session() = default;

namespace {

/// A value that is set must mean something: unset is how the scene's value is asked for.
void checkOptions(const SessionOptions& o) {
  auto positive = [](const char* name, const auto& v) {
    if (v && !(*v > 0))
      throw Error(std::string("SessionOptions::") + name + " must be positive, got " + std::to_string(*v));
  };
  auto nonNegative = [](const char* name, const auto& v) {
    if (v && !(*v >= 0))
      throw Error(std::string("SessionOptions::") + name + " must not be negative, got " +
                  std::to_string(*v));
  };
  positive("width", o.width);
  positive("height", o.height);
  positive("spp", o.spp);
  positive("radiosity.elements", o.radiosity.elements);
  positive("radiosity.tolerance", o.radiosity.tolerance);
  positive("radiosity.linkEpsilon", o.radiosity.linkEpsilon);
  nonNegative("mirrorDepth", o.mirrorDepth);
  nonNegative("pathDepth", o.pathDepth);
  nonNegative("adaptiveError", o.adaptiveError);
  nonNegative("radiosity.mirrorBounces", o.radiosity.mirrorBounces);
  nonNegative("radiosity.mirrorPasses", o.radiosity.mirrorPasses);
  nonNegative("hybrid.gather", o.hybrid.gather);
  nonNegative("hybrid.vertexGather", o.hybrid.vertexGather);
  positive("hybrid.lampSamples", o.hybrid.lampSamples);
  if (o.threads < 0)
    throw Error("SessionOptions::threads must not be negative, got " + std::to_string(o.threads));
  if (o.hybrid.localGather < 0)
    throw Error("SessionOptions::hybrid.localGather must not be negative, got " +
                std::to_string(o.hybrid.localGather));
}

/// Prepares and plans `impl->desc` (a copy: stageLoad consumes what it is given).
void stage(Session::Impl& impl, double loadSeconds) {
  SceneDesc copy = impl.desc;
  impl.stats = RunStats{};
  impl.staged = stageLoad(impl.name, &copy, toRenderOptions(impl.options), &impl.observer, impl.stats);
  for (auto& [stageName, seconds] : impl.stats.stageSeconds)
    if (stageName == "load") seconds = loadSeconds;
  Plan& p = impl.plan;
  p = Plan{};
  const StagedScene& s = impl.staged;
  p.method = s.kind;
  p.radiosityPass = s.needs.radiosityPass;
  p.mirrorRays = s.needs.mirrorRays;
  p.glossyRays = s.needs.glossyRays;
  p.lampShadowRays = s.needs.lampShadowRays;
  p.solve = s.solveWanted;
  p.vertexGather = s.solveWanted && s.vertexGather;
  for (const auto& [what, text] : s.needs.decisions) p.decisions.push_back(toDecision(what, text));
}

/// The session's keepSolverState in bytes (StagedScene::keepStateBytes).
uint64_t keepStateBytes(const SessionOptions& o) {
  if (!o.radiosity.keepSolverState) return SessionOptions::kKeepSolverStateBytes;
  return *o.radiosity.keepSolverState ? std::numeric_limits<uint64_t>::max() : 0;
}

bool samePlan(const Plan& a, const Plan& b, std::string& what) {
  if (a.method != b.method || a.radiosityPass != b.radiosityPass || a.mirrorRays != b.mirrorRays ||
      a.glossyRays != b.glossyRays || a.lampShadowRays != b.lampShadowRays || a.solve != b.solve ||
      a.vertexGather != b.vertexGather || a.decisions.size() != b.decisions.size()) {
    what = "the plan changes";
    return false;
  }
  for (size_t i = 0; i < a.decisions.size(); ++i)
    if (a.decisions[i].what != b.decisions[i].what || a.decisions[i].modelled != b.decisions[i].modelled ||
        a.decisions[i].reason != b.decisions[i].reason) {
      what = "the plan's decision \"" + b.decisions[i].what + "\" changes";
      return false;
    }
  return true;
}

/// After an edit of a lamp's or an emitter's power: prepares and plans the edited scene
/// and hands the kept solver state to the next solve when the lamp set stays as it was
/// (`lampSetChange` empty: the same lamps and emitters, none turned on or off) and the
/// plan does not change; else the next solve is a full one. The decision "radiosity
/// re-solve" says which, and why.
void restage(Session::Impl& impl, const std::string& lampSetChange) {
  std::unique_ptr<RadiosityState> state = std::move(impl.staged.radiosityState);
  const Plan before = impl.plan;
  stage(impl, 0.0);
  std::string why;
  if (!impl.everSolved)
    why = "nothing solved yet";
  else if (!lampSetChange.empty())
    why = lampSetChange + " (the lamp set changes)";
  else if (!state)
    why = impl.noStateReason;
  else if (samePlan(before, impl.plan, why) && !state->fits(*impl.staged.scene))
    why = "the prepared scene differs in more than its lamps' power";
  if (why.empty()) {
    impl.stats.add("radiosity.state_mb", (state->bytes() + (1u << 19)) >> 20);
    impl.staged.radiosityState = std::move(state);
    impl.stats.decisions.emplace_back(
        "radiosity re-solve",
        "modelled: by linearity over the kept links (the lamps' power changed, nothing else): the elements' "
        "sources evaluated again and the change of the radiosity gathered over the same links; no meshing, "
        "refinement or link visibility");
  } else {
    impl.stats.decisions.emplace_back("radiosity re-solve", "skipped: a full solve: " + why);
  }
}

}  // namespace

Session Session::load(const std::string& path, const SessionOptions& options) {
  checkOptions(options);
  auto impl = std::make_unique<Impl>();
  impl->name = path;
  impl->options = options;
  const auto t0 = Clock::now();
  impl->desc = loadScene(path);
  stage(*impl, std::chrono::duration<double>(Clock::now() - t0).count());
  return Session(std::move(impl));
}

Session Session::build(const SceneBuilder& builder, const SessionOptions& options) {
  checkOptions(options);
  auto impl = std::make_unique<Impl>();
  impl->name = builder.impl().desc.path;
  impl->options = options;
  impl->desc = builder.impl().desc;
  validateScene(impl->desc, impl->desc.warnings);
  stage(*impl, 0.0);
  return Session(std::move(impl));
}

size_t Session::lampCount() const { return mImpl->desc.lights.size(); }

void Session::setLampPower(size_t lamp, const std::array<float, 3>& value) {
  SceneDesc& d = mImpl->desc;
  if (lamp >= d.lights.size())
    throw Error("setLampPower: lamp " + std::to_string(lamp) + " out of range (" +
                std::to_string(d.lights.size()) + " lamps)");
  const LightDesc before = d.lights[lamp];
  LightDesc& l = d.lights[lamp];
  Rgb& power = l.type == LightType::Directional ? l.irradiance : l.intensity;
  const bool wasOn = maxComponent(power) > 0.0f;
  power = Rgb(value[0], value[1], value[2]);
  try {
    validateScene(d);
  } catch (...) {
    l = before;
    throw;
  }
  const bool isOn = maxComponent(power) > 0.0f;
  restage(*mImpl, wasOn == isOn ? std::string()
                                : "lamp " + std::to_string(lamp) + (isOn ? " turns on" : " turns off"));
}

void Session::setEmission(const std::string& shapeId, const std::array<float, 3>& radiance) {
  SceneDesc& d = mImpl->desc;
  const auto it =
      std::find_if(d.shapes.begin(), d.shapes.end(), [&](const ShapeDesc& s) { return s.id == shapeId; });
  if (it == d.shapes.end()) throw Error("setEmission: the scene has no shape '" + shapeId + "'");
  const std::optional<Rgb> before = it->emission;
  if (it->emissionMap.present()) throw Error("setEmission: shape '" + shapeId + "' emits through a map");
  const bool wasOn = before && maxComponent(*before) > 0.0f;
  it->emission = Rgb(radiance[0], radiance[1], radiance[2]);
  try {
    validateScene(d);
  } catch (...) {
    it->emission = before;
    throw;
  }
  const bool isOn = maxComponent(*it->emission) > 0.0f;
  restage(*mImpl, wasOn == isOn ? std::string()
                                : "shape '" + shapeId + (isOn ? "' starts to emit" : "' stops emitting"));
}

const Plan& Session::plan() const { return mImpl->plan; }

void Session::solve() {
  Impl& impl = *mImpl;
  if (impl.staged.integrator) return;
  const bool resolve = impl.staged.radiosityState != nullptr;
  impl.staged.keepStateBytes = keepStateBytes(impl.options);
  stageSolve(impl.staged, &impl.observer, impl.stats);
  if (resolve) return;  // the state is the first solve's, kept as it was
  impl.everSolved = true;
  const StagedScene& s = impl.staged;
  if (s.radiosityState) {
    impl.noStateReason.clear();
  } else if (!s.solveWanted) {
    impl.noStateReason = "the method solves no radiosity here";
  } else if (!s.options.solution.empty()) {
    impl.noStateReason = "the solution was read from a file";
  } else if (impl.options.radiosity.solver != SolverKind::Hierarchical) {
    impl.noStateReason = "the " + nameOf(impl.options.radiosity.solver) + " solver keeps no state";
  } else if (impl.staged.keepStateBytes == 0) {
    impl.noStateReason = "SessionOptions::radiosity.keepSolverState is false";
    impl.stats.decisions.emplace_back("solver state",
                                      "skipped: SessionOptions::radiosity.keepSolverState is false: a lamp "
                                      "edit solves afresh");
  } else {
    impl.noStateReason = "the solver state was not kept (decision \"solver state\")";
  }
}

bool Session::solved() const { return mImpl->staged.integrator != nullptr; }

Frame Session::render(const CameraSpec& camera, FrameOptions frame) {
  frame.camera = camera;
  return render(frame);
}

Frame Session::render(const FrameOptions& frame) {
  solve();
  const StagedScene& s = mImpl->staged;
  RenderJob job = s.job;
  job.partialOnCancel = true;
  if (frame.width) job.width = *frame.width;
  if (frame.height) job.height = *frame.height;
  if (frame.spp) job.spp = *frame.spp;
  if (frame.seed) job.seed = *frame.seed;
  if (job.width <= 0 || job.height <= 0 || job.spp <= 0)
    throw Error("render: width, height and spp must be positive, got " + std::to_string(job.width) + " x " +
                std::to_string(job.height) + " at " + std::to_string(job.spp) + " spp");
  const uint64_t pixels = uint64_t(job.width) * uint64_t(job.height);
  if (s.options.maxPixels > 0 && pixels > s.options.maxPixels)
    throw Error("image size " + std::to_string(job.width) + " x " + std::to_string(job.height) +
                " exceeds the limit of " + std::to_string(s.options.maxPixels) +
                " pixels (Limits::maxPixels)");
  CameraDesc view;
  if (frame.camera) {
    view = toCameraDesc(*frame.camera, SourceLoc{mImpl->name});
    SceneDesc check;  // the loaders' checks of a camera, on the camera alone
    check.camera = view;
    validateScene(check);
    view.toWorld = s.scene->toLocal(view.toWorld);
    job.camera = &view;
  } else if (job.width != s.job.width || job.height != s.job.height) {
    job.camera = &s.scene->cameraDesc;  // the scene's view at another size
  }
  Frame out;
  if (!(frame.timeBudget >= 0.0)) throw Error("render: the time budget must not be negative");
  if (frame.timeBudget > 0.0) {
    Image img = renderWithinBudget(*s.scene, *s.integrator, job, frame.timeBudget,
                                   RenderContext{s.arena, &mImpl->observer, &out.stats});
    out.stats.spp = std::stoi(img.metadata()["spp"]);
    out.image = std::move(img);
  } else {
    out.image = stageRender(s, job, &mImpl->observer, out.stats);
  }
  out.stats.scene = mImpl->name;
  out.stats.method = s.method;
  out.stats.width = job.width;
  out.stats.height = job.height;
  out.stats.seed = job.seed;
  out.stats.triangles = mImpl->stats.triangles;
  out.image.metadata()["scene"] = mImpl->name;
  out.partial = out.image.metadata().count("radray:partial") > 0;
  return out;
}

CameraSpec Session::camera() const {
  const PreparedScene& scene = *mImpl->staged.scene;
  const CameraDesc& d = scene.cameraDesc;
  CameraSpec c;
  c.projection = d.type == CameraType::Orthographic ? Projection::Orthographic : Projection::Perspective;
  DMat4 m = d.toWorld;
  m[3] += glm::dvec4(scene.origin, 0.0);
  std::array<double, 16> rm{};
  for (int r = 0; r < 4; ++r)
    for (int col = 0; col < 4; ++col) rm[r * 4 + col] = m[col][r];
  c.matrix = rm;
  c.fovDeg = d.fovDeg;
  c.fovSpan = static_cast<FovSpan>(static_cast<int>(d.fovAxis));
  c.orthoHeight = d.orthoHeight;
  c.nearClip = d.nearClip;
  return c;
}

void Session::setProgress(ProgressCallback callback) { mImpl->observer.callback = std::move(callback); }
CancelToken Session::cancelToken() const { return mImpl->observer.token; }
const RunStats& Session::stats() const { return mImpl->stats; }

void Session::saveSolution(const std::string& path) const {
  if (!mImpl->staged.solution)
    throw Error(
        "saveSolution: the session holds no radiosity solution (solve first; "
        "method " +
        mImpl->staged.method + (mImpl->staged.needsSolution ? "" : " reads none") + ")");
  mImpl->staged.solution->save(path);
}

void Session::saveVertexGather(const std::string& path) const {
  if (!mImpl->staged.gather)
    throw Error(
        "saveVertexGather: the session holds no vertex gather (solve first; method " + mImpl->staged.method +
        (mImpl->staged.kind == RenderMethod::Hybrid ? " with the vertex gather on" : " gathers none") + ")");
  mImpl->staged.gather->save(path);
}

}  // namespace radray
