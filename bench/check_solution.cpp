// Checks a radiosity solution against the path tracer, element by element: for a sample
// of leaves, the reflected radiosity the solve holds, B - B_emitted, against rho times
// the irradiance the path tracer finds there: pi times the mean radiance along cosine-
// weighted rays from random points on the element (the real materials: glossy lobes,
// mirrors, textures, the sky), plus the point, spot and directional lamps straight.
// Per shape and overall, area-weighted; the shapes listed by how much light they hold.
// Not a test: a diagnostic for where a solve is off.
//
//   bench_check_solution SCENE SOLUTION [leaves] [rays]
//
// leaves: about this many sampled (evenly over the leaf list; default 3000); rays: per
// leaf side (default 256). Writes per-leaf rows to stdout as "L shape side x y z nx ny
// nz area solveE pathE" when RADRAY_CHECK_ROWS is set.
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
#include "radiosity/form_factor.h"
#include "raytrace/lights.h"
#include "raytrace/path.h"
#include "raytrace/sampler.h"
#include "raytrace/sampling.h"

using namespace radray;

int main(int argc, char** argv) {
  return bench::runCheck(
      argc, argv, "bench_check_solution", "[leaves] [rays]",
      [&](const PreparedScene& scene, const RadiositySolution& sol) {
        const size_t want = argc > 3 ? std::strtoul(argv[3], nullptr, 10) : 3000;
        const int rays = argc > 4 ? std::atoi(argv[4]) : 256;
        const std::vector<int32_t>& leaves = sol.leaves();
        const size_t stride = std::max<size_t>(1, leaves.size() / std::max<size_t>(1, want));
        std::vector<int32_t> picked;
        for (size_t i = 0; i < leaves.size(); i += stride) picked.push_back(leaves[i]);
        PathIntegrator path(scene);
        const Environment& env = scene.environment;
        const int terms = static_cast<int>(path.termNames().size());
        struct Row {
          double area = 0.0, solveB = 0.0, pathB = 0.0;
          bool used = false;
        };
        std::vector<Row> rows(picked.size() * 2);
        tbb::parallel_for(size_t(0), picked.size(), [&](size_t k) {
          Accel::prepareThread();
          const int32_t e = picked[k];
          const ElementNode& n = sol.mesh().node(e);
          const Rgb rho = scene.meanAlbedo(n.shape, n.prim, n.bary);
          const Material& m = scene.materials[static_cast<size_t>(scene.shapes[n.shape].material)];
          for (int side = 0; side < 2; ++side) {
            if (!(maxComponent(rho) > 0.0f) || (side == 1 && !m.twoSided)) continue;
            int ch = 0;
            for (int c = 1; c < 3; ++c)
              if (rho[c] > rho[ch]) ch = c;
            const SideValues& v = sol.values(e, side);
            const Vec3 nside = side ? -n.n : n.n;
            PixelSampler sampler(0x5eed, static_cast<uint64_t>(e) * 2 + side, static_cast<uint32_t>(rays));
            Pcg32 rng(static_cast<uint64_t>(e) * 2 + side, 0x9e37);
            double sum = 0.0;
            for (int r = 0; r < rays; ++r) {
              sampler.startSample(static_cast<uint32_t>(r));
              const Vec2 u = rng.next2D();
              const double su = std::sqrt(double(u.x));
              SurfacePoint sp = nodeSurfacePoint(scene, n, glm::dvec3(1.0 - su, u.y * su, su * (1.0 - u.y)));
              const Vec3 dir = toWorld(sampleCosineHemisphere(rng.next2D()), nside);
              // The sky straight from the element by MIS (cosine rays and the map's own
              // sampling, balance heuristic): a sun in the map is found by its samples, not
              // missed by the cosine rays. What the cosine rays hit: the path tracer from there.
              Hit hit;
              const float cosD = std::max(glm::dot(dir, nside), 1e-8f);
              if (!scene.accel->intersect(spawnRay(sp, dir), hit)) {
                const float pc = cosD * kInvPi, pe = env.canSample() ? env.pdf(dir) : 0.0f;
                sum += double(env.radiance(dir)[ch]) *
                       (pc / (pc + pe));  // L w_c: the cosine estimate pi L, over pi
              } else {
                SampleResult out;
                RayCounters rc;
                path.sample(spawnRay(sp, dir), PixelFootprint{}, sampler, out, rc);
                const float l = out.beauty(terms)[ch];
                if (std::isfinite(l)) sum += l;
              }
              // Point, spot and directional lamps straight (no ray finds them): E / pi, in
              // the cosine estimator's units.
              uint64_t lampRays = 0;
              sum += double(pointLampsIrradiance(scene, sp, nside, lampRays)[ch]) * kInvPi;
              Vec3 wi;
              float pe = 0.0f;
              if (env.canSample() && env.sample(rng.next2D(), wi, pe) && pe > 0.0f) {
                const float c = glm::dot(wi, nside);
                if (c > 0.0f) {
                  const float pc = c * kInvPi;
                  const Rgb t = shadowTransmittance(scene, spawnRay(sp, wi));
                  // L cos / pe * w_e, in units of the cosine estimator's pi L (divided by pi).
                  sum += double(t[ch] * env.radiance(wi)[ch]) * c / pe * (pe / (pc + pe)) * kInvPi;
                }
              }
            }
            Row& row = rows[k * 2 + side];
            row.used = true;
            row.area = n.area;
            row.solveB = double(v.total[ch] - v.emitted[ch]);
            row.pathB = double(rho[ch]) * kPi * sum / rays;
          }
        });
        std::map<uint32_t, Row> byShape;
        Row all;
        const bool dump = std::getenv("RADRAY_CHECK_ROWS") != nullptr;
        for (size_t k = 0; k < picked.size(); ++k)
          for (int side = 0; side < 2; ++side) {
            const Row& r = rows[k * 2 + side];
            if (!r.used) continue;
            const ElementNode& n = sol.mesh().node(picked[k]);
            Row& s = byShape[n.shape];
            for (Row* t : {&s, &all}) {
              t->area += r.area;
              t->solveB += r.area * r.solveB;
              t->pathB += r.area * r.pathB;
            }
            if (dump) {
              const Vec3 c = n.centroid();
              std::printf("L %s %d %.3f %.3f %.3f %.2f %.2f %.2f %.4g %.5g %.5g\n",
                          scene.shapes[n.shape].id.c_str(), side, c.x, c.y, c.z, n.n.x, n.n.y, n.n.z, r.area,
                          r.solveB, r.pathB);
            }
          }
        std::vector<std::pair<double, uint32_t>> order;
        for (const auto& [shape, r] : byShape) order.emplace_back(-r.pathB, shape);
        std::sort(order.begin(), order.end());
        std::printf("%-28s %10s %12s %12s %7s\n", "shape", "area", "solve B.A", "path B.A", "ratio");
        for (const auto& [neg, shape] : order) {
          const Row& r = byShape[shape];
          std::printf("%-28s %10.4g %12.5g %12.5g %7.3f\n", scene.shapes[shape].id.c_str(), r.area, r.solveB,
                      r.pathB, r.pathB > 0.0 ? r.solveB / r.pathB : 0.0);
        }
        std::printf("%-28s %10.4g %12.5g %12.5g %7.3f  (%zu of %zu leaves, %d rays a side)\n", "ALL",
                    all.area, all.solveB, all.pathB, all.pathB > 0.0 ? all.solveB / all.pathB : 0.0,
                    picked.size(), leaves.size(), rays);
      });
}
