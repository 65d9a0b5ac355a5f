#include "integrate/hybrid.h"

#include <cmath>

#include "raytrace/direct.h"
#include "raytrace/sampling.h"

namespace radray {

HybridIntegrator::HybridIntegrator(const PreparedScene& scene, const RadiositySolution* solution,
                                   const HybridOptions& options)
    : mScene(scene),
      mSolution(solution),
      mOptions(options),
      mMaxDepth(options.maxDepth >= 0 ? options.maxDepth : std::max(0, scene.render.maxDepth)) {
  if (solution && options.gather > 0) {
    auto images = std::make_unique<SpecularImages>(scene, std::min(mMaxDepth, 2));
    if (!images->empty()) mImages = std::move(images);
  }
}

std::vector<std::string> HybridIntegrator::termNames() const {
  return {"emission", "direct", "specular", "indirect", "glossy", "reflection"};
}

Rgb HybridIntegrator::reflectedFromSolution(const Hit& hit, const Vec3& wo) const {
  if (!mSolution) return Rgb(0.0f);
  const SurfacePoint sp = mScene.surfacePoint(hit);
  const bool front = glm::dot(sp.ng, wo) > 0.0f;
  const SideValues v = mSolution->at(sp, front, mOptions.shading);
  return glm::max(v.total - v.emitted, Rgb(0.0f)) * kInvPi;
}

Rgb HybridIntegrator::gatherRadiance(Ray ray, bool emissionViaMirrors, PixelSampler* glossySampler,
                                     RayCounters& counters) const {
  Rgb throughput(1.0f), sum(0.0f);
  for (int bounce = 0;; ++bounce) {
    ++counters.reflection;
    Hit hit;
    const Vec3 dir = glm::normalize(ray.dir);
    if (!mScene.accel->intersect(ray, hit)) return sum + throughput * mScene.environment.radiance(dir);
    sum += throughput * reflectedFromSolution(hit, -dir);
    const PreparedShape& shape = mScene.shapes[hit.shape];
    const Material& mat = mScene.materials[shape.material];
    const SurfacePoint sp = mScene.surfacePoint(hit);
    const bool front = glm::dot(sp.ng, dir) < 0.0f;
    if (bounce > 0 && emissionViaMirrors && shape.emissive() && (front || shape.emitTwoSided))
      sum += throughput * mScene.emissionAt(sp);
    if (!front && !mat.twoSided) return sum;
    if (glossySampler && mat.hasSpecular()) {
      const Vec3 gn = front ? sp.ns : -sp.ns, gg = front ? sp.ng : -sp.ng;
      Material lobe = mat;  // the glossy lobe alone: the solution holds the diffuse part
      lobe.kd = Rgb(0.0f);
      sum += throughput * estimateDirect(mScene, sp, gn, gg, -dir, lobe, *glossySampler, counters).specular;
      LobeSample ls;
      if (mat.sampleSpecular(gn, -dir, glossySampler->next2D(), ls) && glm::dot(ls.wi, gg) > 0.0f)
        sum += throughput * ls.weight * gatherRadiance(spawnRay(sp, ls.wi), false, nullptr, counters);
    }
    if (!mat.hasMirror() || bounce >= mMaxDepth) return sum;
    const Vec3 n = front ? sp.ns : -sp.ns;
    const Vec3 r = glm::reflect(dir, n);
    if (glm::dot(r, front ? sp.ng : -sp.ng) <= 0.0f) return sum;
    throughput *= mat.mirrorReflectance(-glm::dot(n, dir));
    if (mat.reflectionMap) return sum + throughput * mat.reflectionMap->radiance(r);  // the map, no ray
    ray = spawnRay(sp, r);
  }
}

void HybridIntegrator::sample(const Ray& cameraRay, PixelSampler& sampler, SampleResult& out,
                              RayCounters& counters) const {
  Ray ray = cameraRay;
  Rgb throughput(1.0f);
  for (int depth = 0;; ++depth) {
    const bool first = depth == 0;
    auto add = [&](int term, const Rgb& v) { out.terms[first ? term : kReflection] += throughput * v; };
    Hit hit;
    if (!mScene.accel->intersect(ray, hit)) {
      add(kEmission, mScene.environment.radiance(glm::normalize(ray.dir)));  // the light at infinity
      return;
    }
    SurfacePoint sp = mScene.surfacePoint(hit);
    const PreparedShape& shape = mScene.shapes[hit.shape];
    const Material mat = mScene.materialAt(sp, ray.dir);  // texture maps and bump, resolved once
    const Vec3 wo = -glm::normalize(ray.dir);
    const bool front = glm::dot(sp.ng, wo) > 0.0f;
    const Vec3 ng = front ? sp.ng : -sp.ng;
    const Vec3 n = front ? sp.ns : -sp.ns;
    if (first) {
      out.shape = hit.shape;
      out.normal = n;
      out.depth = hit.t * glm::length(ray.dir);
      out.albedo = mat.kd + mat.kr;
    }
    if (shape.emissive() && (front || shape.emitTwoSided)) add(kEmission, mScene.emissionAt(sp));
    if (!front && !mat.twoSided) return;  // the black back of a one-sided material

    const bool diffuse = mat.hasDiffuse(), glossy = mat.hasSpecular();
    if (diffuse || glossy) {
      // Lamps' direct light, exactly (shadow rays; area lamps sampled, MIS with the material).
      const DirectLight dl = estimateDirect(mScene, sp, n, ng, wo, mat, sampler, counters, mOptions.lampSamples);
      const Rgb direct = dl.diffuse, specular = dl.specular;
      add(kDirect, direct);
      add(kSpecular, specular);

      // Diffuse interreflection: the solution without the lamps' first bounce.
      if (diffuse && mSolution) {
        Rgb indirect(0.0f);
        if (mOptions.gather > 0) {
          Rgb sum(0.0f);
          for (int g = 0; g < mOptions.gather; ++g) {
            const Vec3 wi = toWorld(sampleCosineHemisphere(sampler.next2D()), n);
            if (glm::dot(wi, ng) <= 0.0f) continue;
            sum += gatherRadiance(spawnRay(sp, wi), false, &sampler, counters);
          }
          // (k_d / pi) * pi / N * sum: cosine-weighted estimate of the irradiance.
          indirect = mat.kd * sum / static_cast<float>(mOptions.gather);
          if (mImages) {  // lamps and emitters in mirrors (L S+ D): the gather leaves them out
            Pcg32 rng(static_cast<uint64_t>(sampler.next1D() * 4294967296.0), 0x5eed);
            uint64_t rays = 0;
            indirect += mat.kd * kInvPi * mImages->irradiance(sp, n, rng, 1, rays);
            counters.shadow += rays;
          }
        } else {
          const SideValues v = mSolution->at(sp, front, mOptions.shading);
          indirect = glm::max(v.total - v.direct - v.emitted, Rgb(0.0f)) * kInvPi;
        }
        add(kIndirect, indirect);
      }

      // The glossy lobe's reflection of the diffuse scene (lamps come from the samples above).
      if (glossy) {
        LobeSample ls;
        if (mat.sampleSpecular(n, wo, sampler.next2D(), ls) && glm::dot(ls.wi, ng) > 0.0f)
          add(kGlossy, ls.weight * gatherRadiance(spawnRay(sp, ls.wi), true, nullptr, counters));
      }
    }

    // Perfect mirrors: continue the chain.
    if (!mat.hasMirror() || depth >= mMaxDepth) return;
    const Vec3 r = glm::reflect(-wo, n);
    if (glm::dot(r, ng) <= 0.0f) return;
    throughput *= mat.mirrorReflectance(glm::dot(n, wo));
    if (mat.reflectionMap) {  // reflection mapping: the mirror reads the map, no ray
      out.terms[kReflection] += throughput * mat.reflectionMap->radiance(r);
      return;
    }
    ++counters.reflection;
    ray = spawnRay(sp, r);
  }
}

RadiosityDisplayIntegrator::RadiosityDisplayIntegrator(const PreparedScene& scene,
                                                       const RadiositySolution* solution,
                                                       const RadiosityDisplayOptions& options, int width,
                                                       int height)
    : mScene(scene), mSolution(solution), mOptions(options) {
  const Camera cam(scene.cameraDesc, width, height);
  mPixelAngle = 2.0f * cam.tanHalfY() / static_cast<float>(height);
  mPixelWorld = static_cast<float>(scene.cameraDesc.orthoHeight) / static_cast<float>(height);
}

void RadiosityDisplayIntegrator::sample(const Ray& cameraRay, PixelSampler& sampler, SampleResult& out,
                                        RayCounters& counters) const {
  Ray ray = cameraRay;
  Rgb throughput(1.0f);
  float travelled = 0.0f;
  for (int depth = 0;; ++depth) {
    Hit hit;
    if (!mScene.accel->intersect(ray, hit)) {  // the light at infinity, as in every method
      out.terms[0] += throughput * mScene.environment.radiance(glm::normalize(ray.dir));
      return;
    }
    const SurfacePoint sp = mScene.surfacePoint(hit);
    const Material& mat = mScene.materials[mScene.shapes[hit.shape].material];
    const Vec3 wo = -glm::normalize(ray.dir);
    const bool front = glm::dot(sp.ng, wo) > 0.0f;
    travelled += hit.t * glm::length(ray.dir);
    if (depth == 0) {
      out.shape = hit.shape;
      out.normal = front ? sp.ns : -sp.ns;
      out.depth = travelled;
      out.albedo = mat.kd + mat.kr;
    }
    if (!mSolution) {
      const PreparedShape& shape = mScene.shapes[hit.shape];
      if (shape.emissive() && (front || shape.emitTwoSided)) out.terms[0] += throughput * mScene.emissionAt(sp);
      return;
    }
    if (mOptions.meshLines > 0.0f) {
      // Half the line width, in world units at this distance.
      const float pixel = mScene.cameraDesc.type == CameraType::Orthographic ? mPixelWorld
                                                                             : travelled * mPixelAngle;
      if (mSolution->edgeDistance(sp, mOptions.meshEdges) < 0.5f * mOptions.meshLines * pixel) return;
    }
    const SideValues v = mSolution->at(sp, front, mOptions.shading);
    const Rgb b = v.total, bd = v.direct, be = v.emitted;
    out.terms[0] += throughput * be * kInvPi;
    out.terms[1] += throughput * bd * kInvPi;
    out.terms[2] += throughput * glm::max(b - bd - be, Rgb(0.0f)) * kInvPi;
    if (!mat.hasMirror() || depth >= mScene.render.maxDepth) return;
    const Vec3 n = front ? sp.ns : -sp.ns;
    const Vec3 r = glm::reflect(-wo, n);
    if (glm::dot(r, front ? sp.ng : -sp.ng) <= 0.0f) return;
    throughput *= mat.kr;
    ++counters.reflection;
    ray = spawnRay(sp, r);
  }
}

}  // namespace radray
