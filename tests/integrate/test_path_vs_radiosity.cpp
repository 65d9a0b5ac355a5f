// The reference path tracer and the dense radiosity solver agree on a small diffuse
// scene (issue 4): two independent methods, one answer.
#include <gtest/gtest.h>

#include "core/metrics.h"
#include "integrate/hybrid.h"
#include "radiosity/radiosity.h"
#include "raytrace/path.h"
#include "raytrace/reference.h"

namespace radray {
namespace {

TEST(PathVsRadiosity, DenseSolverAgreesWithThePathTracerOnTheCornellBox) {
  SceneDesc d = loadScene(std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml");
  PrepareOptions po;
  po.width = po.height = 24;
  const auto scene = prepareScene(d, po);
  RenderJob job;
  job.width = job.height = 24;
  job.filter = scene->film.filter;
  job.filterRadius = static_cast<float>(scene->film.filterRadius);
  job.seed = 21;

  PathOptions popt;
  popt.maxDepth = 64;
  PathIntegrator path(*scene, popt);
  ReferenceOptions ro;
  ro.targetRelMse = 3e-4;
  ro.startSpp = 256;
  RunStats stats;
  const Image ref = renderReference(*scene, path, job, ro, nullptr, stats);

  // The solution converges to the path tracer as the mesh is refined: the error left
  // is the element mesh's interpolation error (shadow boundaries, corners).
  auto errorAt = [&](int budget) {
    RadiosityOptions opt;
    opt.method = RadiosityMethod::Dense;
    opt.elementBudget = budget;
    const auto sol = solveRadiosity(*scene, opt, nullptr, stats);
    RadiosityDisplayOptions dopt;
    dopt.shading = Shading::Gouraud;
    RadiosityDisplayIntegrator display(*scene, sol.get(), dopt, 24, 24);
    RenderJob j = job;
    j.spp = 64;  // pixel-footprint noise only: the solution is deterministic per point
    const double e = relMse(renderImage(*scene, display, j, nullptr, stats), ref);
    std::printf("dense radiosity, %zu elements, vs path reference: relMSE %.3g (reference noise %s)\n",
                sol->elementCount(), e, ref.metadata().at("noise_relmse").c_str());
    return e;
  };
  const double coarse = errorAt(256), fine = errorAt(1024);
  // Measured: 4.2e-3 at 738 elements, 1.6e-3 at 2,952 (reference noise 1.7e-4); Whitted,
  // lacking interreflection, is at ~0.07 on this scene.
  EXPECT_LT(fine, 4e-3);
  EXPECT_LT(fine, 0.6 * coarse);
}

}  // namespace
}  // namespace radray
