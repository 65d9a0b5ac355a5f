#include <algorithm>
#include <chrono>

#include "core/scene_desc.h"
#include "radray/radray.h"
#include "raytrace/integrator.h"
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

}  // namespace

const std::vector<std::string>& availableMethods() {
  static const std::vector<std::string> kMethods = {"whitted"};
  return kMethods;
}

std::string defaultMethod() { return "whitted"; }

RenderResult renderScene(const std::string& scenePath, const RenderOptions& options, Observer* observer) {
  RenderResult result;
  RunStats& stats = result.stats;
  stats.scene = scenePath;

  auto t0 = Clock::now();
  const SceneDesc desc = loadScene(scenePath);
  stats.addStage("load", since(t0));
  for (const auto& w : desc.warnings) {
    const std::string msg = w.loc.str() + ": warning: " + w.message;
    stats.warnings.push_back(msg);
    if (observer) observer->diagnostic(Severity::Warning, msg);
  }

  std::string method = !options.method.empty() ? options.method
                       : !desc.render.method.empty() ? desc.render.method
                                                     : defaultMethod();
  const auto& methods = availableMethods();
  if (std::find(methods.begin(), methods.end(), method) == methods.end())
    throw Error("unknown method '" + method + "'; valid methods: " + joined(methods));
  if (options.width < 0 || options.height < 0 || options.spp < 0 || options.threads < 0)
    throw Error("width, height, spp and threads must not be negative");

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

  stats.method = method;
  stats.width = job.width;
  stats.height = job.height;
  stats.spp = job.spp;
  stats.seed = job.seed;
  stats.triangles = scene->triangleCount();

  WhittedIntegrator whitted(*scene);
  result.image = renderImage(*scene, whitted, job, observer, stats);
  result.image.metadata()["scene"] = scenePath;
  return result;
}

}  // namespace radray
