#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>

#include "core/scene_desc.h"
#include "core/text.h"
#include "integrate/analysis.h"
#include "integrate/bake.h"
#include "integrate/hybrid.h"
#include "integrate/pipeline_internal.h"
#include "radiosity/radiosity.h"
#include "radray/radray.h"
#include "radray/session.h"
#include "raytrace/integrator.h"
#include "raytrace/path.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/whitted.h"

namespace radray {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// How the radiosity solution is read: flat per element, or vertex values interpolated
/// (Gouraud; Phong has no other meaning for a solution of radiosities).
Shading parseShading(const RenderOptions& o) {
  if (o.shading.empty()) return Shading::Gouraud;
  return parseName<ShadingMode>("shading", o.shading) == ShadingMode::Flat ? Shading::Flat : Shading::Gouraud;
}

/// The shading model of every shape when --shading is given.
ShadingModel parseShadingModel(const RenderOptions& o) {
  if (o.shading.empty()) return ShadingModel::Default;
  switch (parseName<ShadingMode>("shading", o.shading)) {
    case ShadingMode::Flat:
      return ShadingModel::Flat;
    case ShadingMode::Gouraud:
      return ShadingModel::Gouraud;
    case ShadingMode::Phong:
      break;
  }
  return ShadingModel::Phong;
}

struct MethodContext {
  const PreparedScene& scene;
  const RadiositySolution* solution;  ///< never written after the solve
  const RenderOptions& options;
  const RenderJob& job;
  RunStats& stats;
  Observer* observer;        ///< progress of the method's own set-up (the vertex gather)
  const ThreadArena& arena;  ///< the run's threads (options.threads)
  /// The hybrid's vertex gather: in, one loaded (options.vertexGatherFile); out, the one
  /// prepareHybridInputs made. Null for the other methods.
  std::shared_ptr<const VertexGather>* vertexGather = nullptr;
};

struct Method {
  std::string name;
  std::string description;
  bool needsSolution;
  std::function<std::unique_ptr<Integrator>(const MethodContext&)> make;
};

/// The "soft lamps" decision: each area lamp soft or sharp, with the least view factor
/// that decided it (at most four named per list).
std::string describeSoftness(const PreparedScene& scene, const LampSoftness& soft) {
  std::vector<std::string> softNames, sharpNames;
  for (size_t i = 0; i < scene.areaLights.size(); ++i) {
    const std::string id = "'" + scene.shapes[scene.areaLights[i].shape].id + "'";
    const bool isSoft = soft.soft.contains(i);
    std::string why;
    if (!soft.judged[i])
      why = i < LampVisibility::kMaxLamps ? "too many triangles to judge" : "beyond the first 64";
    else if (soft.leastViewFactor[i] < 0.0)
      why = "lights no diffuse surface";
    else
      why = fmt::format("{} of {} element sides it lights see it fill {:g} or more; least {:.3g}{}",
                        soft.filledSides[i], soft.litSides[i], kSoftViewFactor, soft.leastViewFactor[i],
                        soft.exponentSides[i] > 0
                            ? fmt::format("; {} have a Lambert exponent other than 1", soft.exponentSides[i])
                        : soft.occluded[i] ? std::string("; something stands between it and what it lights")
                                           : std::string());
    (isSoft ? softNames : sharpNames).push_back(id + " (" + why + ")");
  }
  auto list = [](const std::vector<std::string>& v) {
    std::string out;
    for (size_t i = 0; i < v.size() && i < 4; ++i) out += (i ? ", " : "") + v[i];
    if (v.size() > 4) out += fmt::format(" and {} more", v.size() - 4);
    return out;
  };
  std::string out = softNames.empty() ? std::string("none")
                                      : fmt::format("modelled: {} of {} area lamp(s)", softNames.size(),
                                                    scene.areaLights.size());
  out += fmt::format(
      " (soft: every diffuse element side it lights sees it fill at least {:g} of its hemisphere; "
      "its direct light then comes from the gather, not per-pixel samples)",
      kSoftViewFactor);
  if (!softNames.empty()) out += "; soft: " + list(softNames);
  if (!sharpNames.empty()) out += "; sharp, per pixel: " + list(sharpNames);
  return out;
}

/// The hybrid's inputs, a named step after the solve (docs/hybrid.md): which elements
/// see which lamps whole (lamp visibility), which area lamps are soft (left to the
/// gather), and the final gather at the solution's vertices, each with its stage, its
/// counters and its decision in the stats.
HybridOptions prepareHybridInputs(const MethodContext& c) {
  HybridOptions o;
  o.shading = parseShading(c.options);
  o.gather = c.options.gather;
  if (c.options.lampSamples > 0) o.lampSamples = c.options.lampSamples;
  o.closedFormLamps = c.options.closedFormLamps;
  o.localGatherRays = c.options.localGather;
  if (c.solution && o.closedFormLamps) {
    const auto t0 = Clock::now();
    auto vis = std::make_shared<LampVisibility>(c.scene, *c.solution, RenderContext{c.arena});
    c.stats.addStage("lamp visibility", since(t0));
    const LampVisibility::Stats& ls = vis->stats();
    c.stats.add("lamp_visibility.pairs", ls.pairs);
    c.stats.add("lamp_visibility.whole", ls.whole);
    c.stats.add("lamp_visibility.blocked", ls.blocked);
    c.stats.add("lamp_visibility.dark", ls.dark);
    c.stats.add("lamp_visibility.sampled", ls.sampled);
    c.stats.add("lamp_visibility.triangle_tests", ls.triangleTests);
    if (ls.pairs > 0)
      c.stats.decisions.emplace_back(
          "lamp visibility",
          fmt::format("of {} element-lamp pairs, {} see the whole lamp (flat lamps: Lambert's closed form; "
                      "point lamps: no shadow ray), {} a flat lamp past at most {} triangles (exact by "
                      "clipping), {} none of it; {} sampled",
                      ls.pairs, ls.whole, ls.blocked, LampVisibility::kMaxBlockers, ls.dark, ls.sampled));
    o.lampVisibility = std::move(vis);
  }
  const int vertexRays = c.options.vertexGather >= 0 ? c.options.vertexGather : VertexGatherOptions{}.rays;
  if (c.solution && !c.scene.areaLights.empty()) {
    // Soft lamps: left to the gather, where there is one (docs/hybrid.md, "Soft lamps").
    if (o.gather > 0 || vertexRays > 0) {
      const auto t0 = Clock::now();
      const LampSoftness soft = judgeLampSoftness(c.scene, *c.solution, RenderContext{c.arena});
      c.stats.addStage("lamp softness", since(t0));
      o.softLamps = soft.soft;
      c.stats.add("soft_lamps", static_cast<uint64_t>(soft.soft.count(c.scene.areaLights.size())));
      c.stats.decisions.emplace_back("soft lamps", describeSoftness(c.scene, soft));
    } else {
      c.stats.decisions.emplace_back(
          "soft lamps",
          "skipped: without a gather (--vertex-gather 0) the hybrid reads the elements, whose "
          "direct light is not kept per lamp: every area lamp is sampled per pixel");
    }
  }
  std::shared_ptr<const VertexGather> given = c.vertexGather ? *c.vertexGather : nullptr;
  if (given) {
    o.vertexGather = std::move(given);
    c.stats.decisions.emplace_back("vertex gather", "read from the file given (gathered over this solution)");
  } else if (c.solution && o.gather == 0 && vertexRays > 0) {
    const auto t0 = Clock::now();
    VertexGatherOptions vg;
    vg.rays = vertexRays;
    vg.seed = c.job.seed;
    vg.softLamps = o.softLamps;
    o.vertexGather = gatherAtVertices(c.scene, *c.solution, vg, RenderContext{c.arena, c.observer, &c.stats});
    const VertexGatherStats& st = o.vertexGather->stats();
    c.stats.addStage("vertex gather", since(t0));
    c.stats.add("vertex_gather.points", st.points);
    c.stats.add("vertex_gather.leaf_sides", st.leafSides);
    c.stats.add("vertex_gather.leaf_rays", st.leafRays);
    c.stats.add("vertex_gather.rays_per_point", st.raysPerPoint);
    c.stats.add("vertex_gather.repeat_rays", st.repeatRays);
    c.stats.add("vertex_gather.noise_scale_fans_ppm",
                static_cast<uint64_t>(std::lround(st.noiseScaleFans * 1e6)));
    c.stats.add("vertex_gather.noise_scale_leaves_ppm",
                static_cast<uint64_t>(std::lround(st.noiseScaleLeaves * 1e6)));
    c.stats.add("rays.vertex_gather", st.rays);
    c.stats.add("rays.vertex_gather_shadow", st.shadowRays);
  }
  if (c.vertexGather) *c.vertexGather = o.vertexGather;
  return o;
}

const std::vector<Method>& methods() {
  static const std::vector<Method> kMethods = {
      {"whitted", "classic ray tracer: lamps' direct light, Blinn-Phong, mirrors, constant ambient", false,
       [](const MethodContext& c) { return std::make_unique<WhittedIntegrator>(c.scene); }},
      {"path", "reference path tracer: unbiased, next-event estimation with MIS, Russian roulette", false,
       [](const MethodContext& c) {
         auto path = std::make_unique<PathIntegrator>(c.scene);
         const std::optional<int> depth = path->maxDepth();
         c.stats.decisions.emplace_back(
             "path length",
             depth ? fmt::format("at most {} bounces (render.path_depth); Russian roulette from bounce {}",
                                 *depth, path->rouletteDepth())
                   : fmt::format("unlimited: Russian roulette from bounce {} ends the paths",
                                 path->rouletteDepth()));
         return path;
       }},
      {"radiosity", "the radiosity solution itself, flat or Gouraud, with optional mesh lines", true,
       [](const MethodContext& c) {
         RadiosityDisplayOptions o;
         o.shading = parseShading(c.options);
         o.meshLines = c.options.meshLines;
         o.meshEdges = parseName<MeshEdges>("mesh edges", c.options.meshEdges) == MeshEdges::Elements
                           ? EdgeKind::Elements
                           : EdgeKind::Polygons;
         return std::make_unique<RadiosityDisplayIntegrator>(c.scene, c.solution, o);
       }},
      {"hybrid", "radiosity for diffuse interreflection + ray tracing for lamps, highlights and mirrors",
       true,
       [](const MethodContext& c) {
         return std::make_unique<HybridIntegrator>(c.scene, c.solution, prepareHybridInputs(c));
       }},
  };
  return kMethods;
}

/// The hybrid's solve when it gathers at the vertices (docs/hybrid.md, "The gather at the
/// vertices"): the solution is then read by the gather rays, where its errors average
/// out, and at the pixels only through the vertices' point values, so a coarser link
/// bound with more elements (more vertices) reaches an error sooner than the radiosity
/// display's 1024 elements at 1e-3.
constexpr int kGatherElementBudget = 2048;
/// Every method's default adaptive sampling threshold (RenderJob::adaptiveError).
constexpr float kDefaultAdaptiveError = 0.1f;
constexpr double kGatherLinkEpsilon = 2e-2;

bool gathersAtVertices(RenderMethod method, const RenderOptions& o) {
  return method == RenderMethod::Hybrid && o.gather == 0 && o.vertexGather != 0;
}

RadiosityOptions radiosityOptions(const RenderOptions& o, uint64_t seed, bool forVertexGather = false) {
  RadiosityOptions r;
  if (forVertexGather) {
    r.elementBudget = kGatherElementBudget;
    r.bfEpsilon = kGatherLinkEpsilon;
  }
  switch (parseName<SolverKind>("solver", o.solver)) {
    case SolverKind::Dense:
      r.method = RadiosityMethod::Dense;
      break;
    case SolverKind::Progressive:
      r.method = RadiosityMethod::Progressive;
      break;
    case SolverKind::Hierarchical:
      r.method = RadiosityMethod::Hierarchical;
      break;
  }
  if (o.maxElements > 0 && o.elements > o.maxElements)
    throw Error("element budget " + std::to_string(o.elements) + " exceeds the limit of " +
                std::to_string(o.maxElements) + " elements (RenderOptions::maxElements)");
  if (o.elements > 0) r.elementBudget = o.elements;
  if (o.tolerance > 0.0) r.tolerance = o.tolerance;
  if (o.mirrorBounces >= 0) r.mirrorBounces = o.mirrorBounces;
  if (o.mirrorPasses >= 0) r.mirrorPasses = o.mirrorPasses;
  r.shadowConstraints = o.shadowConstraints;
  r.linkBudget = o.linkBudget;
  r.memoryLimit = o.memoryLimit;
  if (o.linkEpsilon > 0.0) r.bfEpsilon = o.linkEpsilon;
  r.threads = o.threads;
  r.seed = seed;
  return r;
}

/// Refuses, before anything big is allocated, an image or a scene over the limits.
void checkLimits(const SceneDesc& desc, const RenderOptions& o) {
  const uint64_t w = static_cast<uint64_t>(o.width > 0 ? o.width : std::max(0, desc.film.width));
  const uint64_t h = static_cast<uint64_t>(o.height > 0 ? o.height : std::max(0, desc.film.height));
  if (o.maxPixels > 0 && w * h > o.maxPixels)
    throw Error("image size " + std::to_string(w) + " x " + std::to_string(h) + " exceeds the limit of " +
                std::to_string(o.maxPixels) + " pixels (RenderOptions::maxPixels)");
  uint64_t tris = 0;
  for (const auto& s : desc.shapes)
    if (s.mesh) tris += s.mesh->indices.size();
  if (o.maxTriangles > 0 && tris > o.maxTriangles)
    throw Error("the scene has " + std::to_string(tris) + " triangles, over the limit of " +
                std::to_string(o.maxTriangles) + " (RenderOptions::maxTriangles)");
}

/// Loads and prepares a scene, reporting its warnings; `given`, when set, is the scene
/// already loaded (renderSceneDesc), `scenePath` then only its name.
std::unique_ptr<PreparedScene> loadAndPrepare(const std::string& scenePath, const RenderOptions& options,
                                              Observer* observer, RunStats& stats,
                                              SceneDesc* given = nullptr) {
  auto t0 = Clock::now();
  SceneDesc desc = given ? std::move(*given) : loadScene(scenePath);
  stats.addStage("load", since(t0));
  for (const auto& w : desc.warnings) {
    const std::string msg = w.loc.str() + ": warning: " + w.message;
    stats.warnings.push_back(msg);
    if (observer) observer->diagnostic(Severity::Warning, msg);
  }
  if (options.mirrorDepth >= 0) desc.render.mirrorDepth = options.mirrorDepth;
  if (options.pathDepth) desc.render.pathDepth = *options.pathDepth >= 0 ? options.pathDepth : std::nullopt;
  checkLimits(desc, options);
  t0 = Clock::now();
  PrepareOptions po;
  po.width = options.width;
  po.height = options.height;
  po.shading = parseShadingModel(options);
  auto scene = prepareScene(desc, po);
  stats.addStage("prepare", since(t0));
  for (const auto& w : scene->warnings) {
    const std::string msg = (w.loc.str().empty() ? "" : w.loc.str() + ": ") + "warning: " + w.message;
    stats.warnings.push_back(msg);
    if (observer) observer->diagnostic(Severity::Warning, msg);
  }
  stats.triangles = scene->triangleCount();
  return scene;
}

std::unique_ptr<RadiositySolution> solveOrLoad(const PreparedScene& scene, const RenderOptions& options,
                                               uint64_t seed, Observer* observer, RunStats& stats,
                                               bool forVertexGather = false,
                                               std::unique_ptr<RadiosityState>* keep = nullptr) {
  if (!options.solution.empty()) {
    const auto t0 = Clock::now();
    auto sol = RadiositySolution::load(options.solution, scene);
    stats.addStage("load solution", since(t0));
    // What the solve that wrote the file warned of (a fresh solve's warnings reached the
    // observer and the stats as they were found).
    for (const auto& d : sol->diagnostics()) {
      const std::string msg = (d.loc.str().empty() ? "" : d.loc.str() + ": ") + "warning: " + d.message;
      stats.warnings.push_back(msg);
      if (observer) observer->diagnostic(Severity::Warning, msg);
    }
    return sol;
  }
  const RadiosityOptions ro = radiosityOptions(options, seed, forVertexGather);
  if (forVertexGather)
    stats.decisions.emplace_back(
        "radiosity solve",
        fmt::format("{} elements, link epsilon {:g}{}: read through the hybrid's gather at the vertices",
                    ro.elementBudget, ro.bfEpsilon,
                    options.elements > 0 || options.linkEpsilon > 0.0
                        ? " (as asked)"
                        : fmt::format(" (the radiosity display's: {}, {:g})",
                                      RadiosityOptions{}.elementBudget, RadiosityOptions{}.bfEpsilon)));
  return solveRadiosity(scene, ro, observer, stats, keep);
}

}  // namespace

const std::vector<std::string>& availableMethods() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> n;
    for (const auto& m : methods()) n.push_back(m.name);
    return n;
  }();
  return kNames;
}

std::string describeMethod(const std::string& name) {
  for (const auto& m : methods())
    if (m.name == name) return m.description;
  return {};
}

std::string defaultMethod() { return "hybrid"; }

StagedScene stageLoad(const std::string& scenePath, SceneDesc* given, const RenderOptions& options,
                      Observer* observer, RunStats& stats) {
  stats.scene = scenePath;
  if (options.width < 0 || options.height < 0 || options.spp < 0 || options.threads < 0)
    throw Error("width, height, spp and threads must not be negative");
  if (!(options.timeBudget >= 0.0)) throw Error("the time budget must not be negative");
  const auto& all = methods();
  auto find = [&](const std::string& n) -> const Method* {
    const auto it = std::find_if(all.begin(), all.end(), [&](const Method& m) { return m.name == n; });
    return it == all.end() ? nullptr : &*it;
  };
  if (!options.method.empty() && !find(options.method))
    throw Error(unknownName("method", options.method, "methods", availableMethods(), NameOrder::AsGiven));

  StagedScene s;
  s.options = options;
  s.arena = ThreadArena(options.threads);
  s.scene = loadAndPrepare(scenePath, options, observer, stats, given);
  const std::string name = !options.method.empty()           ? options.method
                           : !s.scene->render.method.empty() ? s.scene->render.method
                                                             : defaultMethod();
  const Method* method = find(name);
  if (!method) throw Error(unknownName("method", name, "methods", availableMethods(), NameOrder::AsGiven));
  s.method = name;
  s.kind = parseName<RenderMethod>("method", name);
  s.needsSolution = method->needsSolution;

  RenderJob& job = s.job;
  job.width = s.scene->film.width;
  job.height = s.scene->film.height;
  job.spp = options.spp > 0 ? options.spp : std::max(1, s.scene->render.spp);
  job.seed = options.seed.value_or(s.scene->render.seed);
  job.threads = options.threads;
  job.filter = s.scene->film.filter;
  job.filterRadius = static_cast<float>(s.scene->film.filterRadius);
  job.adaptiveError = options.adaptiveError >= 0.0f ? options.adaptiveError : kDefaultAdaptiveError;
  if (job.width <= 0 || job.height <= 0) throw Error("image size must be positive");
  stats.method = name;
  stats.width = job.width;
  stats.height = job.height;
  stats.seed = job.seed;

  // The mesh overlay: the radiosity display draws element or polygon edges itself; every
  // other method gets the renderer's overlay of the input polygons' edges.
  if (options.meshLines > 0.0f && s.kind != RenderMethod::Radiosity) {
    if (options.meshEdges == "elements")
      throw Error(
          "--mesh-edges elements needs --method radiosity (the other methods draw polygon edges: "
          "--mesh-edges polygons)");
    job.meshLines = options.meshLines;
  }
  s.needs = analyzeScene(*s.scene);
  stats.decisions = s.needs.decisions;
  s.solveWanted = s.needsSolution && (s.needs.radiosityPass || !options.solution.empty());
  s.vertexGather = gathersAtVertices(s.kind, options);
  if (!options.vertexGatherFile.empty()) {
    // A gather belongs to the solution it was gathered over: only with that solution's file.
    if (s.kind != RenderMethod::Hybrid)
      throw Error("a vertex gather file ('" + options.vertexGatherFile +
                  "') is read by method hybrid only, not " + name);
    if (options.solution.empty())
      throw Error("a vertex gather file ('" + options.vertexGatherFile +
                  "') needs the solution file it was gathered over (--solution)");
    if (!s.vertexGather)
      throw Error("a vertex gather file ('" + options.vertexGatherFile +
                  "') with --gather or --vertex-gather 0: those read no vertex gather");
  }
  return s;
}

void stageSolveRadiosity(StagedScene& s, Observer* observer, RunStats& stats) {
  if (!s.solveWanted || s.solution) return;
  if (s.radiosityState && s.options.solution.empty()) {
    s.solution = resolveRadiosity(*s.scene, *s.radiosityState, observer, stats);
    return;
  }
  s.radiosityState.reset();
  s.solution = solveOrLoad(*s.scene, s.options, s.job.seed, observer, stats, s.vertexGather,
                           s.keepStateBytes > 0 && s.options.solution.empty() ? &s.radiosityState : nullptr);
  if (!s.radiosityState) return;
  // Kept or dropped before the method's set-up (the vertex gather) allocates its own.
  const uint64_t bytes = s.radiosityState->bytes();
  const std::string size =
      fmt::format("{:.1f} MB ({} element nodes, {} element and {} cluster links)", double(bytes) / (1 << 20),
                  s.radiosityState->elements(), s.radiosityState->links(), s.radiosityState->clusterLinks());
  if (bytes <= s.keepStateBytes) {
    stats.decisions.emplace_back("solver state", "modelled: kept for lamp edits: " + size);
  } else {
    stats.decisions.emplace_back("solver state",
                                 fmt::format("skipped: {} is over the {:.0f} MB a session keeps unless asked "
                                             "(SessionOptions::radiosity.keepSolverState): a lamp edit "
                                             "solves afresh",
                                             size, double(s.keepStateBytes) / (1 << 20)));
    s.radiosityState.reset();
  }
}

void stageSolve(StagedScene& s, Observer* observer, RunStats& stats) {
  if (s.integrator) return;
  stageSolveRadiosity(s, observer, stats);
  if (s.solution && !s.options.vertexGatherFile.empty()) {
    const auto t0 = Clock::now();
    s.gather = VertexGather::load(s.options.vertexGatherFile, *s.solution);
    stats.addStage("load vertex gather", since(t0));
  }
  const auto& all = methods();
  const auto it = std::find_if(all.begin(), all.end(), [&](const Method& m) { return m.name == s.method; });
  s.integrator = it->make(MethodContext{*s.scene, s.solution.get(), s.options, s.job, stats, observer,
                                        s.arena, s.kind == RenderMethod::Hybrid ? &s.gather : nullptr});
}

Image stageRender(const StagedScene& s, const RenderJob& job, Observer* observer, RunStats& stats) {
  if (!s.integrator) throw Error("render before solve (internal: stageSolve makes the integrator)");
  if (s.options.timeBudget > 0.0) {
    Image img = renderWithinBudget(*s.scene, *s.integrator, job, s.options.timeBudget,
                                   RenderContext{s.arena, observer, &stats});
    stats.spp = std::stoi(img.metadata()["spp"]);
    return img;
  }
  stats.spp = job.spp;
  return renderImage(*s.scene, *s.integrator, job, RenderContext{s.arena, observer, &stats});
}

namespace {

StagedScene startSession(const std::string& scenePath, const RenderOptions& options, Observer* observer,
                         RunStats& stats, SceneDesc* given = nullptr) {
  StagedScene s = stageLoad(scenePath, given, options, observer, stats);
  stageSolve(s, observer, stats);
  return s;
}

/// renderScene and renderSceneDesc: `given`, when set, is the scene already loaded.
RenderResult renderFrom(const std::string& name, SceneDesc* given, const RenderOptions& options,
                        Observer* observer) {
  RenderResult result;
  const StagedScene s = startSession(name, options, observer, result.stats, given);
  RenderJob job = s.job;
  job.partialOnCancel = options.partialOnCancel;
  result.image = stageRender(s, job, observer, result.stats);
  result.image.metadata()["scene"] = name;
  return result;
}

}  // namespace

RenderResult renderSceneDesc(SceneDesc desc, const std::string& name, const RenderOptions& options,
                             Observer* observer) {
  return renderFrom(name, &desc, options, observer);
}

RenderResult renderScene(const std::string& scenePath, const RenderOptions& options, Observer* observer) {
  return renderFrom(scenePath, nullptr, options, observer);
}

RunStats renderViews(const std::string& scenePath, const std::string& viewsPath, const RenderOptions& options,
                     const std::function<void(int, const Image&)>& onView, Observer* observer) {
  RunStats stats;
  const StagedScene s = startSession(scenePath, options, observer, stats);
  // Views are in the scene's world; the prepared scene is relative to its origin.
  CameraDesc base = s.scene->cameraDesc;
  base.toWorld[3] += glm::dvec4(s.scene->origin, 0.0);
  std::vector<CameraDesc> views = loadJsonViews(viewsPath, base);
  for (CameraDesc& v : views) v.toWorld = s.scene->toLocal(v.toWorld);
  for (size_t i = 0; i < views.size(); ++i) {
    RenderJob job = s.job;
    job.camera = &views[i];
    RunStats viewStats;
    const auto t0 = Clock::now();
    Image img = stageRender(s, job, observer, viewStats);
    stats.addStage("view " + std::to_string(i), since(t0));
    for (const auto& [c, v] : viewStats.counters) stats.add(c, v);
    stats.spp = viewStats.spp;
    img.metadata()["scene"] = scenePath;
    img.metadata()["view"] = std::to_string(i);
    onView(static_cast<int>(i), img);
  }
  stats.add("views", views.size());
  return stats;
}

RunStats solveScene(const std::string& scenePath, const RenderOptions& options,
                    const std::string& solutionPath, Observer* observer) {
  RunStats stats;
  stats.scene = scenePath;
  stats.method = "solve";
  const auto scene = loadAndPrepare(scenePath, options, observer, stats);
  // For `render --solution`, whose default method is the hybrid: its solve's defaults.
  auto sol = solveRadiosity(
      *scene, radiosityOptions(options, options.seed.value_or(scene->render.seed), true), observer, stats);
  const auto t0 = Clock::now();
  sol->save(solutionPath);
  stats.addStage("write", since(t0));
  if (!options.vertexGatherOut.empty()) {
    // The hybrid's own set-up over this solution (soft lamps, then the gather), as
    // `render --solution` would run it: rendering with the file gives the same image.
    if (options.gather > 0 || options.vertexGather == 0)
      throw Error("a vertex gather file ('" + options.vertexGatherOut +
                  "') with --gather or --vertex-gather 0: those make no vertex gather");
    RenderOptions ho = options;
    ho.closedFormLamps = false;  // the lamp visibility is the render's; the gather does not read it
    RenderJob job;
    job.seed = options.seed.value_or(scene->render.seed);
    std::shared_ptr<const VertexGather> gather;
    prepareHybridInputs(
        MethodContext{*scene, sol.get(), ho, job, stats, observer, ThreadArena(options.threads), &gather});
    const auto t1 = Clock::now();
    gather->save(options.vertexGatherOut);
    stats.addStage("write vertex gather", since(t1));
  }
  return stats;
}

SolvedScene loadPrepareAndSolve(const std::string& scenePath, const RenderOptions& options,
                                Observer* observer, RunStats& stats) {
  stats.scene = scenePath;
  if (options.threads < 0) throw Error("threads must not be negative");
  SolvedScene out;
  out.scene = loadAndPrepare(scenePath, options, observer, stats);
  const uint64_t seed = options.seed.value_or(out.scene->render.seed);
  stats.seed = seed;
  out.solution = solveOrLoad(*out.scene, options, seed, observer, stats);
  return out;
}

}  // namespace radray
