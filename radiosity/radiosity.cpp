// solveRadiosity and the pieces the solvers share: sources per element side, threads,
// progress, statistics.
#include "radiosity/radiosity.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "radiosity/form_factor.h"
#include "radiosity/solver_common.h"
#include "raytrace/lights.h"
#include "raytrace/sampler.h"

namespace radray {
namespace detail {

SourceEvaluator::SourceEvaluator(const PreparedScene& scene, const ElementMesh& mesh, const RadiosityOptions& options)
    : mScene(scene), mMesh(mesh), mOptions(options) {}

SideSource SourceEvaluator::material(int32_t node, int side) const {
  SideSource out;
  const ElementNode& n = mMesh.node(node);
  const PreparedShape& shape = mScene.shapes[n.shape];
  const Material& m = mScene.materials[static_cast<size_t>(shape.material)];
  if (m.hasDiffuse() && (side == 0 || m.twoSided)) out.rho = m.kd;
  if (shape.emissive() && (side == 0 || shape.emitTwoSided)) out.emit = kPi * shape.emission;  // B = pi L
  return out;
}

float SourceEvaluator::lampIrradianceBounds(const ElementNode& n, const Vec3& nside) const {
  // Bounding sphere of the element; per lamp, upper and lower bounds of I h / d^3 over
  // it (shadows ignored: the samples see those).
  const Vec3 c = n.centroid();
  float r = 0.0f;
  for (int k = 0; k < 3; ++k) r = std::max(r, glm::length(n.p[k] - c));
  float total = 0.0f;
  for (const PointLight& lamp : mScene.lights) {
    if (lamp.type == LightType::Directional) continue;  // uniform but for shadows
    const float intensity = maxComponent(lamp.intensity);
    const Vec3 toC = c - lamp.position;
    const float d = glm::length(toC);
    // On a planar element the lamp's height h above the plane is the same everywhere,
    // so E = I cos / d^2 = I h / d^3 exactly (unshadowed), bounded by d in [d - r, d + r].
    const float h = glm::dot(nside, lamp.position - c);
    if (h <= 0.0f) continue;  // behind the element's plane
    const float dlo = std::max(d - r, h), dhi = d + r;
    float lo = intensity * h / (dhi * dhi * dhi);
    const float hi = intensity * h / (dlo * dlo * dlo);
    if (lamp.type == LightType::Spot) {
      const float alpha = std::acos(glm::clamp(glm::dot(toC / std::max(d, 1e-30f), lamp.direction), -1.0f, 1.0f));
      const float delta = d > r ? std::asin(r / d) : kPi;
      const float cutoff = std::acos(glm::clamp(lamp.cosCutoff, -1.0f, 1.0f));
      const float falloff = std::acos(glm::clamp(lamp.cosFalloff, -1.0f, 1.0f));
      if (alpha - delta >= cutoff) continue;    // outside the cone
      if (alpha + delta > falloff) lo = 0.0f;   // crosses the fall-off or the cut-off
    }
    total += hi - lo;
  }
  return total;
}

SideSource SourceEvaluator::evaluate(int32_t node, int side, uint64_t& rays) const {
  SideSource out = material(node, side);
  if (maxComponent(out.rho) <= 0.0f) return out;  // nothing to reflect: lamps do not matter here
  const ElementNode& n = mMesh.node(node);
  const Vec3 nside = side ? -n.n : n.n;
  const Rgb ambient = mScene.render.ambient;
  const bool haveLamps = !mScene.lights.empty(), haveAmbient = maxComponent(ambient) > 0.0f;
  if (!haveLamps && !haveAmbient) return out;
  Pcg32 rng(hashCombine(mOptions.seed ^ 0x1a3b5c7d, static_cast<uint64_t>(node) * 2 + side));
  // Lamps: stratified jittered points over the element (sqrt warp), shadow-tested.
  if (haveLamps) {
    const int g = std::max(1, static_cast<int>(std::ceil(std::sqrt(double(std::max(1, mOptions.lampSamples))) - 1e-9)));
    Rgb sum(0.0f);
    float lo = std::numeric_limits<float>::infinity(), hi = 0.0f;
    const float rhoMax = maxComponent(out.rho);
    for (int gy = 0; gy < g; ++gy)
      for (int gx = 0; gx < g; ++gx) {
        const Vec2 u = rng.next2D();
        const double u1 = (gx + u.x) / g, u2 = (gy + u.y) / g, su = std::sqrt(u1);
        const SurfacePoint sp = nodeSurfacePoint(mScene, n, glm::dvec3(1.0 - su, u2 * su, su * (1.0 - u2)));
        Rgb h(0.0f);
        for (const PointLight& lamp : mScene.lights) {
          LightSample ls;
          if (!sampleLamp(lamp, sp, ls)) continue;
          const float c = glm::dot(nside, ls.wi);
          if (c <= 0.0f) continue;
          ++rays;
          if (mScene.accel->occluded(ls.shadowRay)) continue;
          h += ls.irradiance * c;
        }
        sum += h;
        lo = std::min(lo, rhoMax * maxComponent(h));
        hi = std::max(hi, rhoMax * maxComponent(h));
      }
    out.lampH = sum / static_cast<float>(g * g);
    out.lampSpread = hi - lo;
    out.lampBound = rhoMax * lampIrradianceBounds(n, nside);
  }
  // Ambient: uniform radiance L_a arriving from outside the scene, i.e. along every ray
  // that leaves without hitting anything: E = pi L_a * (cosine-weighted escaping fraction).
  if (haveAmbient && mOptions.ambientRays > 0) {
    const int g = std::max(1, static_cast<int>(std::ceil(std::sqrt(double(mOptions.ambientRays)) - 1e-9)));
    Vec3 t, b;
    makeBasis(nside, t, b);
    int escaped = 0;
    for (int gy = 0; gy < g; ++gy)
      for (int gx = 0; gx < g; ++gx) {
        const Vec2 u = rng.next2D(), v = rng.next2D();
        const SurfacePoint sp = nodeSurfacePoint(mScene, n, [&] {
          const double su = std::sqrt(double(v.x));
          return glm::dvec3(1.0 - su, v.y * su, su * (1.0 - v.y));
        }());
        // Cosine-weighted direction (Malley): a stratified disk point lifted to the hemisphere.
        const float r = std::sqrt((gx + u.x) / g), phi = 2.0f * kPi * (gy + u.y) / g;
        const float x = r * std::cos(phi), y = r * std::sin(phi), z = std::sqrt(std::max(0.0f, 1.0f - r * r));
        const Vec3 w = glm::normalize(x * t + y * b + z * nside);
        ++rays;
        if (!mScene.accel->occluded(spawnRay(sp, w))) ++escaped;
      }
    out.ambientH = kPi * ambient * (static_cast<float>(escaped) / (g * g));
  }
  return out;
}

void parallelFor(size_t n, int threads, const std::function<void(size_t)>& body) {
  auto run = [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
      Accel::prepareThread();
      for (size_t i = r.begin(); i != r.end(); ++i) body(i);
    });
  };
  if (threads > 0) {
    tbb::task_arena arena(threads);
    arena.execute(run);
  } else {
    run();
  }
}

void reportProgress(Observer* observer, const std::string& stage, double fraction) {
  if (observer && !observer->progress(stage, std::clamp(fraction, 0.0, 1.0))) throw Cancelled();
}

void warn(Observer* observer, RunStats& stats, RadiositySolution* sol, const std::string& message) {
  if (observer) observer->diagnostic(Severity::Warning, message);
  stats.warnings.push_back(message);
  if (sol) sol->addDiagnostic({SourceLoc{}, message});
}

void recordResiduals(RunStats& stats, const std::vector<double>& residuals) {
  stats.add("radiosity.iterations", residuals.size());
  stats.series.emplace_back("radiosity.residual", residuals);
}

double diffuseArea(const PreparedScene& scene, const ElementMesh& mesh) {
  double a = 0.0;
  for (uint32_t s = 0; s < scene.shapes.size(); ++s)
    for (uint32_t t = 0; t < scene.shapes[s].indices.size(); ++t) {
      const int32_t top = mesh.topNode(s, t);
      if (top != kNoNode) a += mesh.node(top).area;
    }
  return a;
}

}  // namespace detail

std::unique_ptr<RadiositySolution> solveRadiosity(const PreparedScene& scene, const RadiosityOptions& options,
                                                  Observer* observer, RunStats& stats) {
  const auto t0 = std::chrono::steady_clock::now();
  ElementMeshOptions mo;
  mo.maxAspect = options.maxAspect;
  ElementMesh probe(scene, mo);
  const double area = detail::diffuseArea(scene, probe);
  const int budget = std::max(1, options.elementBudget);
  for (const Diagnostic& d : probe.diagnostics()) {
    if (observer) observer->diagnostic(Severity::Warning, d.loc.str() + ": " + d.message);
    stats.warnings.push_back(d.message);
  }
  std::unique_ptr<RadiositySolution> sol;
  if (options.method == RadiosityMethod::Hierarchical) {
    RadiosityOptions o = options;
    if (!(o.minElementArea > 0.0)) o.minElementArea = area / (4.0 * budget);
    sol = detail::solveHierarchical(scene, std::move(probe), o, observer, stats);
  } else {
    mo.maxElementArea = options.maxElementArea > 0.0 ? options.maxElementArea : area / budget;
    ElementMesh mesh(scene, mo);
    sol = options.method == RadiosityMethod::Dense
              ? detail::solveDense(scene, std::move(mesh), options, observer, stats)
              : detail::solveProgressive(scene, std::move(mesh), options, observer, stats);
  }
  detail::recordResiduals(stats, sol->residuals());
  stats.add("radiosity.elements", sol->elementCount());
  stats.add("radiosity.vertices", sol->vertexCount());
  stats.add("radiosity.links", sol->linkCount());
  stats.addStage("radiosity", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return sol;
}

}  // namespace radray
