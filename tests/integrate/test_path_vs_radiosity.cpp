// The reference path tracer, the dense radiosity solver and the hybrid agree on a small
// diffuse scene (issues 4 and 5): independent methods, one answer.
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
  // The hybrid at its defaults' solve (hierarchical) with its vertex gather, 64 spp.
  RadiosityOptions hopt;
  hopt.elementBudget = 2048;
  hopt.bfEpsilon = 2e-2;
  auto hsol = solveRadiosity(*scene, hopt, nullptr, stats);
  VertexGatherOptions vg;
  vg.seed = 3;
  HybridOptions ho;
  ho.vertexGather = gatherAtVertices(*scene, *hsol, vg);
  HybridIntegrator hybrid(*scene, hsol.get(), ho);
  RenderJob hj = job;
  hj.spp = 64;
  const Image hy = renderImage(*scene, hybrid, hj, nullptr, stats);

  auto errorAt = [&](int budget, double& againstHybrid) {
    RadiosityOptions opt;
    opt.method = RadiosityMethod::Dense;
    opt.elementBudget = budget;
    const auto sol = solveRadiosity(*scene, opt, nullptr, stats);
    RadiosityDisplayOptions dopt;
    dopt.shading = Shading::Gouraud;
    RadiosityDisplayIntegrator display(*scene, sol.get(), dopt);
    RenderJob j = job;
    j.spp = 64;  // pixel-footprint noise only: the solution is deterministic per point
    const Image img = renderImage(*scene, display, j, nullptr, stats);
    const double e = relMse(img, ref);
    againstHybrid = relMse(img, hy);
    std::printf(
        "dense radiosity, %zu elements, vs path reference: relMSE %.3g (reference noise %s); vs the hybrid "
        "%.3g\n",
        sol->elementCount(), e, ref.metadata().at("noise_relmse").c_str(), againstHybrid);
    return e;
  };
  double coarseH = 0.0, fineH = 0.0;
  const double coarse = errorAt(256, coarseH), fine = errorAt(1024, fineH);
  // Measured: 5.0e-3 at 1,022 elements, 1.1e-3 at 2,801 (reference noise 2.9e-4; 4.2e-3
  // and 1.6e-3 before correlated multi-jittered samples); Whitted, lacking
  // interreflection, is at ~0.07 on this scene.
  EXPECT_LT(fine, 4e-3);
  EXPECT_LT(fine, 0.6 * coarse);
  // The hybrid converges to the same image: pure radiosity nears it as its mesh refines
  // as it nears the path tracer, and the hybrid itself is nearer the path tracer.
  // Measured: radiosity against the hybrid 4.5e-3 (1,022 elements) and 6.9e-4 (2,801);
  // the hybrid against the path tracer 5.1e-4.
  const double hybridError = relMse(hy, ref);
  std::printf("hybrid vs path reference: relMSE %.3g\n", hybridError);
  EXPECT_LT(fineH, 4e-3);
  EXPECT_LT(fineH, 0.6 * coarseH);
  EXPECT_LT(hybridError, 0.5 * fine);
}

}  // namespace
}  // namespace radray
