#include <algorithm>
#include <chrono>
#include <functional>

#include "core/scene_desc.h"
#include "radray/radray.h"
#include "raytrace/integrator.h"
#include "raytrace/path.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/whitted.h"

namespace radray {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

struct Method {
  std::string name;
  std::string description;
  std::function<std::unique_ptr<Integrator>(const PreparedScene&, const RenderOptions&)> make;
};

const std::vector<Method>& methods() {
  static const std::vector<Method> kMethods = {
      {"whitted", "classic ray tracer: lamps' direct light, Blinn-Phong, mirrors, constant ambient",
       [](const PreparedScene& s, const RenderOptions&) { return std::make_unique<WhittedIntegrator>(s); }},
      {"path", "reference path tracer: unbiased, next-event estimation with MIS, Russian roulette",
       [](const PreparedScene& s, const RenderOptions&) { return std::make_unique<PathIntegrator>(s); }},
  };
  return kMethods;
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

std::string defaultMethod() { return "whitted"; }

RenderResult renderScene(const std::string& scenePath, const RenderOptions& options, Observer* observer) {
  RenderResult result;
  RunStats& stats = result.stats;
  stats.scene = scenePath;
  if (options.width < 0 || options.height < 0 || options.spp < 0 || options.threads < 0)
    throw Error("width, height, spp and threads must not be negative");
  if (!(options.timeBudget >= 0.0)) throw Error("the time budget must not be negative");

  auto t0 = Clock::now();
  SceneDesc desc = loadScene(scenePath);
  stats.addStage("load", since(t0));
  for (const auto& w : desc.warnings) {
    const std::string msg = w.loc.str() + ": warning: " + w.message;
    stats.warnings.push_back(msg);
    if (observer) observer->diagnostic(Severity::Warning, msg);
  }

  const std::string name = !options.method.empty()      ? options.method
                           : !desc.render.method.empty() ? desc.render.method
                                                         : defaultMethod();
  const auto& all = methods();
  const auto method = std::find_if(all.begin(), all.end(), [&](const Method& m) { return m.name == name; });
  if (method == all.end())
    throw Error("unknown method '" + name + "'; valid methods: " + joined(availableMethods()));
  if (options.maxDepth >= 0) desc.render.maxDepth = options.maxDepth;

  t0 = Clock::now();
  PrepareOptions po;
  po.width = options.width;
  po.height = options.height;
  const auto scene = prepareScene(desc, po);
  stats.addStage("prepare", since(t0));

  RenderJob job;
  job.width = scene->film.width;
  job.height = scene->film.height;
  job.spp = options.spp > 0 ? options.spp : std::max(1, scene->render.spp);
  job.seed = options.seed.value_or(scene->render.seed);
  job.threads = options.threads;
  job.filter = scene->film.filter;
  job.filterRadius = static_cast<float>(scene->film.filterRadius);
  if (job.width <= 0 || job.height <= 0) throw Error("image size must be positive");

  stats.method = name;
  stats.width = job.width;
  stats.height = job.height;
  stats.seed = job.seed;
  stats.triangles = scene->triangleCount();

  const auto integrator = method->make(*scene, options);
  if (options.timeBudget > 0.0) {
    result.image = renderWithinBudget(*scene, *integrator, job, options.timeBudget, observer, stats);
    stats.spp = std::stoi(result.image.metadata()["spp"]);
  } else {
    result.image = renderImage(*scene, *integrator, job, observer, stats);
    stats.spp = job.spp;
  }
  result.image.metadata()["scene"] = scenePath;
  return result;
}

}  // namespace radray
