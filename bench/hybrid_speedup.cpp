// Speed of the hybrid against the path tracer (issue 5, "Speed"), in one run:
//  1. one converged path-traced reference of the Cornell box at 256 x 256;
//  2. the path tracer and the default hybrid (solve + view, through renderScene) at a
//     ladder of spp (the path tracer's doubling from 16; the hybrid's 1, 2, 3, 4, 6, 8,
//     12, ...), each timed and measured (relMSE) against that reference; the time
//     each needs to reach relMSE 1e-3 is read off its ladder (log-log interpolation
//     between the two rungs around 1e-3); the hybrid also without its gather at the
//     vertices (--vertex-gather 0) and with 256 elements;
//  3. the walkthroughs: ten views after one solve (renderViews), the first view's time
//     (solve, vertex gather and its render) against the mean of the other nine: the Cornell box
//     (--views, at --size) and the window room (scenes/window-room, its film size), at
//     16 spp and at the spp of the hybrid's first rung at or below the target error.
// Usage: bench_hybrid_speedup [--size 256 | --width W --height H] [--reference-relmse 1e-4]
//                             [--reference-time 600] [--target 1e-3] [--csv out.csv] [--scene PATH]
//                             [--views PATH] [--save-reference REF.exr] [--reference REF.exr]
//                             [--variants 0]
// (--reference reuses a saved reference instead of rendering one; its size must match.
// --variants 0: the path tracer and the default hybrid only, and the scene's own
// walkthrough, not the window room's: issue 17's classroom runs.)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "core/metrics.h"
#include "core/scene_desc.h"
#include "radray/radray.h"
#include "raytrace/path.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/reference.h"

using namespace radray;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Rung {
  std::string method;
  int spp = 0;
  int elements = 0;  // 0: the default budget
  double seconds = 0.0;
  double solveSeconds = 0.0;
  double relMse = 0.0;
};

/// Seconds at which the ladder's relMSE first reaches `target` (log-log interpolation
/// between the rung before and the first rung at or below it); < 0 if never.
double timeToTarget(const std::vector<Rung>& rungs, double target) {
  for (size_t i = 0; i < rungs.size(); ++i) {
    if (rungs[i].relMse > target) continue;
    if (i == 0) return rungs[0].seconds;
    const Rung &a = rungs[i - 1], &b = rungs[i];
    const double f = (std::log(target) - std::log(a.relMse)) / (std::log(b.relMse) - std::log(a.relMse));
    return std::exp(std::log(a.seconds) + f * (std::log(b.seconds) - std::log(a.seconds)));
  }
  return -1.0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";
  std::string views = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/walkthrough.json";
  std::string csv, saveRef, loadRef;
  int size = 256, width = 0, height = 0;
  bool variants = true;
  double refTarget = 1e-4, refSeconds = 600.0, target = 1e-3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--size")
      size = std::atoi(v.c_str());
    else if (a == "--width")
      width = std::atoi(v.c_str());
    else if (a == "--height")
      height = std::atoi(v.c_str());
    else if (a == "--variants")
      variants = std::atoi(v.c_str()) != 0;
    else if (a == "--reference-relmse")
      refTarget = std::atof(v.c_str());
    else if (a == "--reference-time")
      refSeconds = std::atof(v.c_str());
    else if (a == "--target")
      target = std::atof(v.c_str());
    else if (a == "--csv")
      csv = v;
    else if (a == "--scene")
      scene = v;
    else if (a == "--views")
      views = v;
    else if (a == "--save-reference")
      saveRef = v;
    else if (a == "--reference")
      loadRef = v;
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }

  if (width <= 0) width = size;
  if (height <= 0) height = size;
  // 1. The reference.
  const SceneDesc desc = loadScene(scene);
  PrepareOptions po;
  po.width = width;
  po.height = height;
  const auto prepared = prepareScene(desc, po);
  // The scene's own path length, as the ladder's renders use it (the classroom's
  // max_depth 17 is 16 bounces; a fixed 64 here made the reference brighter than every
  // rung of its ladder).
  const PathOptions popt = PathOptions::fromScene(desc.render);
  PathIntegrator pt(*prepared, popt);
  RenderJob job;
  job.width = width;
  job.height = height;
  job.seed = 977;
  job.filter = prepared->film.filter;
  job.filterRadius = static_cast<float>(prepared->film.filterRadius);
  ReferenceOptions ro;
  ro.targetRelMse = refTarget;
  ro.timeBudgetSeconds = refSeconds;
  ro.startSpp = 64;
  RunStats refStats;
  ReferenceReport rep;
  Image ref;
  if (!loadRef.empty()) {
    ref = readImage(loadRef);
    rep.spp = std::atoi(ref.metadata()["spp"].c_str());
    rep.noiseRelMse = std::atof(ref.metadata()["noise_relmse"].c_str());
    rep.converged = true;
  } else {
    ref = renderReference(*prepared, pt, job, ro, nullptr, refStats, &rep);
    if (!saveRef.empty()) writeImage(ref, saveRef);
  }
  std::printf("reference: %dx%d, %d spp, estimated noise relMSE %.2g, %.1f s%s\n", width, height, rep.spp,
              rep.noiseRelMse, rep.seconds, rep.converged ? "" : " (time cap: not converged)");
  std::fflush(stdout);

  // 2. The ladders, one after another in this process.
  auto run = [&](const std::string& method, int spp, int elements, int lampSamples = 0,
                 int vertexGather = -1) {
    RenderOptions o;
    o.lampSamples = lampSamples;
    o.vertexGather = vertexGather;
    o.method = method;
    o.width = width;
    o.height = height;
    o.spp = spp;
    o.seed = 5;
    o.elements = elements;
    const auto t0 = Clock::now();
    const RenderResult r = renderScene(scene, o);
    Rung g;
    g.seconds = since(t0);
    g.method = method;
    g.spp = spp;
    g.elements = elements;
    g.solveSeconds = r.stats.stage("radiosity") + r.stats.stage("vertex gather");
    g.relMse = relMse(r.image, ref);
    std::printf(
        "  %-7s elements %-7s lamp samples %d vertex gather %4s spp %5d: %8.3f s (solve + gather %6.3f s)  "
        "relMSE %.3g\n",
        method.c_str(), elements ? std::to_string(elements).c_str() : "default", std::max(1, lampSamples),
        vertexGather < 0 ? "dflt" : std::to_string(vertexGather).c_str(), spp, g.seconds, g.solveSeconds,
        g.relMse);
    std::fflush(stdout);
    return g;
  };
  std::vector<Rung> path, hybrid, hybrid256, budgets, hybridVg0;
  for (int spp = 16; spp <= 4096; spp *= 2) {
    path.push_back(run("path", spp, 0));
    if (path.back().relMse <= target * 0.7) break;  // one rung past the target is enough
  }
  // The default hybrid on a finer ladder (1, 2, 3, 4, 6, 8, 12, 16, ...): with its lamps'
  // light exact where elements see them, its error falls steeply with spp, and the
  // walkthrough below runs at this ladder's first rung at the target.
  for (int spp = 1; spp <= 256;
       spp = spp < 2 ? spp + 1 : ((spp & (spp - 1)) == 0 ? spp * 3 / 2 : spp * 4 / 3)) {
    hybrid.push_back(run("hybrid", spp, 0));
    if (hybrid.back().relMse <= target * 0.7) break;
  }
  // A coarser mesh: the error left at these sizes is mostly the lamp samples' noise.
  for (int spp = 4; variants && spp <= 256; spp *= 2) {
    hybrid256.push_back(run("hybrid", spp, 256));
    if (hybrid256.back().relMse <= target * 0.7) break;
  }
  // The elements' own values for the interreflected light (--vertex-gather 0, the
  // default before the gather at the vertices).
  for (int spp = 4; variants && spp <= 256; spp *= 2) {
    hybridVg0.push_back(run("hybrid", spp, 0, 0, 0));
    hybridVg0.back().method = "hybrid-no-vertex-gather";
    if (hybridVg0.back().relMse <= target * 0.7) break;
  }
  // A finer one, at 32 spp: the meshing floor and the solve's cost.
  if (variants) budgets.push_back(run("hybrid", 32, 2048));

  const double tPath = timeToTarget(path, target), tHybrid = timeToTarget(hybrid, target),
               tHybrid256 = timeToTarget(hybrid256, target), tHybridVg0 = timeToTarget(hybridVg0, target);
  auto show = [](double t) { return t > 0 ? std::to_string(t) : std::string("not reached"); };
  std::printf("\n| method | time to relMSE %.0e (s) | against the path tracer |\n|---|---|---|\n", target);
  std::printf("| path | %s | 1 |\n", show(tPath).c_str());
  std::printf("| hybrid, default (solve + vertex gather + view) | %s | %.3f |\n", show(tHybrid).c_str(),
              tPath > 0 && tHybrid > 0 ? tHybrid / tPath : -1.0);
  std::printf("| hybrid, --elements 256 (solve + view) | %s | %.3f |\n", show(tHybrid256).c_str(),
              tPath > 0 && tHybrid256 > 0 ? tHybrid256 / tPath : -1.0);
  std::printf("| hybrid, --vertex-gather 0 (solve + view) | %s | %.3f |\n", show(tHybridVg0).c_str(),
              tPath > 0 && tHybridVg0 > 0 ? tHybridVg0 / tPath : -1.0);
  std::fflush(stdout);

  // 3. The walkthroughs: ten views after one solve, of the Cornell box (at the ladder's
  // size) and of the window room (the architectural case, at its own film size); at 16
  // spp, and at the spp of the hybrid's first rung at the target error (the views at
  // the quality the speed target is measured at).
  int sppAtTarget = 16;
  for (const Rung& g : hybrid)
    if (g.relMse <= target) {
      sppAtTarget = g.spp;
      break;
    }
  struct Walk {
    std::string name;
    int spp = 16;
    double solve = 0.0, first = 0.0, rest = 0.0;
  };
  auto walk = [&](const std::string& name, const std::string& sceneFile, const std::string& viewsFile, int w,
                  int h, int spp) {
    RenderOptions wo;
    wo.method = "hybrid";
    wo.width = w;
    wo.height = h;
    wo.seed = 5;
    wo.spp = spp;
    int width = 0, height = 0;
    const RunStats ws = renderViews(
        sceneFile, viewsFile, wo, [&](int, const Image& img) { width = img.width(), height = img.height(); });
    Walk r;
    r.name = name;
    r.spp = spp;
    r.solve = ws.stage("radiosity") + ws.stage("vertex gather");  // both once, before view 0
    int nRest = 0;
    for (const auto& [stage, sec] : ws.stageSeconds) {
      if (stage == "view 0")
        r.first = sec;
      else if (stage.rfind("view ", 0) == 0)
        r.rest += sec, ++nRest;
    }
    r.rest /= std::max(1, nRest);
    std::printf("\nwalkthrough %s: %llu views at %dx%d, %d spp, one solve and vertex gather %.3f s\n",
                name.c_str(), static_cast<unsigned long long>(ws.counter("views")), width, height, spp,
                r.solve);
    std::printf("| first view (solve and gather + render) | mean of the other %d | ratio |\n|---|---|---|\n",
                nRest);
    std::printf("| %.3f s (%.3f + %.3f) | %.3f s | %.3f |\n", r.solve + r.first, r.solve, r.first, r.rest,
                r.rest / (r.solve + r.first));
    std::fflush(stdout);
    return r;
  };
  std::vector<Walk> walks;
  for (int spp : {16, sppAtTarget}) {
    if (spp == 16 && !walks.empty()) break;  // the target's rung is 16: done
    walks.push_back(walk(variants ? "cornell" : "scene", scene, views, width, height, spp));
    if (variants)
      walks.push_back(walk("window-room", std::string(RADRAY_SOURCE_DIR) + "/scenes/window-room/scene.json",
                           std::string(RADRAY_SOURCE_DIR) + "/scenes/window-room/walkthrough.json", 0, 0,
                           spp));
  }

  if (!csv.empty()) {
    std::ofstream f(csv);
    f << "method,elements,spp,seconds,solve_seconds,relmse\n";
    for (const auto* v : {&path, &hybrid, &hybrid256, &hybridVg0, &budgets})
      for (const auto& g : *v)
        f << g.method << ',' << g.elements << ',' << g.spp << ',' << g.seconds << ',' << g.solveSeconds << ','
          << g.relMse << '\n';
    for (const Walk& w : walks) {
      f << "walkthrough_" << w.name << "_first,0," << w.spp << ',' << w.solve + w.first << ',' << w.solve
        << ",\n";
      f << "walkthrough_" << w.name << "_rest_mean,0," << w.spp << ',' << w.rest << ",0,\n";
    }
  }
  return 0;
}
