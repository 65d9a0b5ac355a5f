// Checks the vertex gather against gathers made where it is read: at the first diffuse
// hits of the scene camera's pixels, the value the hybrid reads from the VertexGather (corners, bubble)
// against a dense gather at that very point by the vertex gather's own estimator
// (gatherHere, exact direct light near) and by the per-pixel gather's (--gather: the
// solution read where the rays land). Per shape and overall, area-weighted luminance; the
// shapes listed by how much light they gather. Not a test: a diagnostic for where the
// vertex gather's interpolation is off, with its own estimator's noise and bias taken out.
//
//   bench_check_gather SCENE SOLUTION [width] [rays] [gather rays] [leaf means 0/1] [most gather rays]
//
// width: of the pixel grid (default 80; the height by the film's aspect); rays: of the
// dense gathers per point (default 1024); gather rays: the vertex gather's per point
// (default: the hybrid's, 256 within its budget). Weighted by the base material's k_d.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "bench/check_common.h"
#include "integrate/bake.h"
#include "integrate/hybrid.h"
#include "integrate/vertex_gather.h"
#include "raytrace/camera.h"
#include "raytrace/sampler.h"

using namespace radray;

int main(int argc, char** argv) {
  return bench::runCheck(
      argc, argv, "bench_check_gather", "[width] [rays] [gather rays] [leaf means 0/1] [most gather rays]",
      [&](const PreparedScene& scene, const RadiositySolution& sol) {
        const int width = argc > 3 ? std::atoi(argv[3]) : 80;
        const int height = width * scene.film.height / std::max(1, scene.film.width);
        const int rays = argc > 4 ? std::atoi(argv[4]) : 1024;
        VertexGatherOptions vo;
        if (argc > 5) vo.rays = std::atoi(argv[5]);
        if (argc > 6) vo.leafMeans = std::atoi(argv[6]) != 0;
        if (argc > 7) vo.maxTotalRays = std::strtoull(argv[7], nullptr, 10);
        const auto gather = gatherAtVertices(scene, sol, vo);
        std::printf("vertex gather: %zu points, %u rays each, leaf means %s\n", gather->stats().points,
                    gather->stats().raysPerPoint, vo.leafMeans ? "on" : "off");
        HybridOptions ho;
        ho.shading = Shading::Gouraud;
        ho.closedFormLamps = false;
        const HybridIntegrator integ(scene, &sol, ho);

        // The points: the first diffuse hits of camera rays through pixel centres.
        const Camera camera(scene.cameraDesc, width, height);
        struct Row {
          double area = 0.0, vertex = 0.0, exact = 0.0, solution = 0.0;
          uint32_t shape = 0;
          bool used = false;
        };
        std::vector<Row> rows(static_cast<size_t>(width) * height);
        tbb::parallel_for(size_t(0), rows.size(), [&](size_t k) {
          Accel::prepareThread();
          const int x = static_cast<int>(k % width), y = static_cast<int>(k / width);
          const Ray ray = camera.generateRay(x + 0.5f, y + 0.5f);
          Hit hit;
          if (!scene.accel->intersect(ray, hit)) return;
          SurfacePoint sp = scene.surfacePoint(hit);
          const Material& m = scene.materials[static_cast<size_t>(scene.shapes[hit.shape].material)];
          const bool front = glm::dot(sp.ng, ray.dir) < 0.0f;
          if (!m.hasDiffuse() || (!front && !m.twoSided)) return;
          const Vec3 ns = front == (glm::dot(sp.ns, sp.ng) >= 0.0f) ? sp.ns : -sp.ns;
          if (!front) sp.ng = -sp.ng;
          Rgb vg(0.0f), flat(0.0f);
          const SolutionPoint at = sol.place(sp);
          if (!gather->at(at, front, Shading::Gouraud, vg)) return;
          gather->at(at, front, Shading::Flat, flat);

          RayCounters rc;
          PixelSampler a(0x5eed, k, 1);
          a.startSample(0);
          const Rgb ex = integ.gatherHere(sp, ns, sp.ng, rays, true, scene.cameraFootprint, a, rc);
          PixelSampler b(0x5eee, k, 1);
          b.startSample(0);
          const Rgb so = integ.gatherHere(sp, ns, sp.ng, rays, false, scene.cameraFootprint, b, rc);
          if (std::getenv("RADRAY_CHECK_ROWS"))
            std::printf("P %s leaf %d side %d w %.3f %.3f %.3f vg %.4g flat %.4g exact %.4g solution %.4g\n",
                        scene.shapes[hit.shape].id.c_str(), at.leaf, front ? 0 : 1, at.w.x, at.w.y, at.w.z,
                        luminance(vg), luminance(flat), luminance(ex), luminance(so));
          Row& row = rows[k];
          const double kd = luminance(m.kd);
          row = Row{1.0, kd * luminance(vg), kd * luminance(ex), kd * luminance(so), hit.shape, true};
        });
        std::map<uint32_t, Row> byShape;
        Row all;
        for (const Row& r : rows) {
          if (!r.used) continue;
          {
            Row& s = byShape[r.shape];
            for (Row* t : {&s, &all}) {
              t->area += r.area;
              t->vertex += r.area * r.vertex;
              t->exact += r.area * r.exact;
              t->solution += r.area * r.solution;
            }
          }
        }
        std::vector<std::pair<double, uint32_t>> order;
        for (const auto& [shape, r] : byShape) order.emplace_back(-r.exact, shape);
        std::sort(order.begin(), order.end());
        std::printf("%-28s %10s %12s %12s %12s %8s %8s\n", "shape", "area", "vertex E.A", "exact E.A",
                    "solution E.A", "vtx/ex", "sol/ex");
        auto line = [](const char* name, const Row& r) {
          std::printf("%-28s %10.4g %12.5g %12.5g %12.5g %8.3f %8.3f\n", name, r.area, r.vertex, r.exact,
                      r.solution, r.exact > 0.0 ? r.vertex / r.exact : 0.0,
                      r.exact > 0.0 ? r.solution / r.exact : 0.0);
        };
        for (size_t i = 0; i < order.size() && i < 30; ++i)
          line(scene.shapes[order[i].second].id.c_str(), byShape[order[i].second]);
        line("ALL", all);
        std::printf("(%d x %d pixels' first diffuse hits, %d rays a point; area: pixels)\n", width, height,
                    rays);
      });
}
