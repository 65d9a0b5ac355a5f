#include "raytrace/path.h"

#include <algorithm>
#include <cmath>

#include "raytrace/direct.h"
#include "raytrace/lights.h"
#include "raytrace/shading_frame.h"

namespace radray {

PathOptions PathOptions::fromScene(const RenderSettings& render) {
  PathOptions o;
  o.maxDepth = render.pathDepth;
  o.rouletteDepth = render.rrDepth;
  return o;
}

PathIntegrator::PathIntegrator(const PreparedScene& scene)
    : PathIntegrator(scene, PathOptions::fromScene(scene.render)) {}

PathIntegrator::PathIntegrator(const PreparedScene& scene, const PathOptions& options)
    : mScene(scene),
      mMaxDepth(options.maxDepth ? std::clamp(*options.maxDepth, 0, kMaxPathBounces) : kMaxPathBounces),
      mUnlimited(!options.maxDepth),
      mRouletteDepth(std::max(1, options.rouletteDepth)),
      mLampPick(scene) {}

std::vector<std::string> PathIntegrator::termNames() const { return {"emission", "direct", "indirect"}; }

void PathIntegrator::sample(const Ray& cameraRay, const PixelFootprint& footprint, PixelSampler& sampler,
                            SampleResult& out, RayCounters& counters) const {
  Ray ray = cameraRay;
  Rgb beta(1.0f);         // throughput: product of f cos / pdf (and 1/q of roulette)
  int nonDelta = 0;       // diffuse or glossy bounces so far: picks the term
  bool prevDelta = true;  // the camera counts as a delta "bounce": emission counts fully
  float prevPdf = 0.0f;   // solid-angle density of the last non-delta BSDF sample
  Vec3 prevP(0.0f);       // the vertex that sampled it
  float etaScale = 1.0f;  // product of eta^2 over refractions: roulette undoes glass's 1 / eta^2
  bool aovsSet = false;
  auto add = [&](int bounces, const Rgb& l) { out.terms[std::min(bounces, 2)] += l; };

  for (int depth = 0;; ++depth) {
    Hit hit;
    if (!mScene.accel->intersect(ray, hit)) {
      // Escapes: the light at infinity, MIS-weighted against the environment's next-event
      // estimate at the previous vertex when the environment is importance-sampled.
      const Environment& env = mScene.environment;
      float w = 1.0f;
      if (!prevDelta && env.canSample()) w = powerHeuristic(prevPdf, env.pdf(ray.dir));
      add(nonDelta, beta * env.radiance(ray.dir) * w);
      break;
    }
    const ShadingFrame frame(mScene, ray, hit, footprint);
    const SurfacePoint& sp = frame.sp;
    const Material& mat = frame.mat;
    const Vec3 &wo = frame.wo, &ng = frame.ng, &n = frame.n;
    const bool front = frame.front;

    if (!aovsSet) {  // the first hit (past nothing: a pane's pass-through is not a hit here)
      aovsSet = true;
      frame.recordFirstHit(out);
    }

    // Emission reached by this ray: fully after the camera or a mirror, else MIS-weighted
    // against the next-event estimate at the previous vertex.
    if (frame.emitsTowardWo()) {
      float w = 1.0f;
      const int li = mLampPick.areaLightOf(hit.shape);
      if (!prevDelta && li >= 0)
        w = powerHeuristic(prevPdf, mLampPick.pdf(static_cast<size_t>(li), prevP, sp.p, sp.ng));
      add(nonDelta, beta * mScene.emissionAt(sp) * w);
    }

    if (depth >= mMaxDepth) break;
    if (!front && !mat.twoSided && !mat.hasGlass()) break;  // one-sided: the back is black (glass has two)

    // Next-event estimation through the non-delta lobes (none on glass: its reflection and
    // transmission are delta lobes, never light-sampled; a lamp beyond refracting glass
    // is found by the path itself, with full weight as after a mirror, one beyond a thin
    // pane by both, see the pass-through below): the one estimator, at a path vertex
    // (DirectPolicy): one area lamp picked by power and the environment map, MIS with
    // the material sample below that continues the path.
    if (mat.hasNonDelta()) {
      DirectPolicy vertex;
      vertex.picker = &mLampPick;
      const DirectLight dl = estimateDirect(mScene, sp, n, ng, wo, mat, sampler, counters, 1, {}, vertex);
      add(nonDelta + 1, beta * (dl.diffuse + dl.specular));
    }

    // Continue the path by sampling the material.
    LobeSample bs;
    const float uLobe = sampler.next1D();
    const Vec2 u = sampler.next2D();
    // Glass: `front` is the outside (normals point out), where a ray enters.
    if (!(mat.hasGlass() ? mat.sampleGlass(n, wo, front, uLobe, bs) : mat.sample(n, wo, uLobe, u, bs))) break;
    if ((glm::dot(bs.wi, ng) <= 0.0f) != bs.transmitted) break;  // on the wrong side of the geometric surface
    if (bs.delta && mat.reflectionMap && !mat.hasGlass()) {  // reflection mapping: the mirror reads the map
      add(nonDelta, beta * bs.weight * mat.reflectionMap->radiance(bs.wi));
      break;
    }
    beta *= bs.weight;
    if (!bs.delta) ++nonDelta;
    if (bs.transmitted) etaScale *= bs.eta * bs.eta;
    // Straight through a thin pane: not a scattering vertex. Shadow rays cross panes
    // (shadowTransmittance), so the light this path finds beyond is MIS-weighted against
    // the last real vertex's next-event estimate, with its density and position, and the
    // pane is not a bounce of the path depth.
    const bool passThrough = bs.transmitted && mat.glass == GlassType::Thin;
    if (passThrough) {
      --depth;
    } else {
      prevDelta = bs.delta;
      prevPdf = bs.pdf;
      prevP = sp.p;
    }
    if (!(maxComponent(beta) > 0.0f)) break;

    // Russian roulette (unbiased: survivors are weighted by 1 / q).
    if (depth + 1 >= mRouletteDepth) {
      const float q = std::min(maxComponent(beta) * etaScale, kMaxSurvival);
      if (sampler.next1D() >= q) break;
      beta /= q;
    }
    ++counters.reflection;
    ray = spawnRay(sp, bs.wi);
  }
}

}  // namespace radray
