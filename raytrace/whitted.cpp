#include "raytrace/whitted.h"

#include "raytrace/lights.h"

namespace radray {

WhittedIntegrator::WhittedIntegrator(const PreparedScene& scene) : mScene(scene) {}

std::vector<std::string> WhittedIntegrator::termNames() const {
  return {"emission", "direct", "specular", "ambient", "reflection"};
}

void WhittedIntegrator::sample(const Ray& ray, PixelSampler& sampler, SampleResult& out,
                               RayCounters& counters) const {
  trace(ray, 0, sampler, counters, &out);
}

Rgb WhittedIntegrator::trace(const Ray& ray, int depth, PixelSampler& sampler, RayCounters& counters,
                             SampleResult* first) const {
  Hit hit;
  if (!mScene.accel->intersect(ray, hit)) return Rgb(0.0f);  // black background
  const SurfacePoint sp = mScene.surfacePoint(hit);
  const PreparedShape& shape = mScene.shapes[hit.shape];
  const Material& mat = mScene.materials[shape.material];
  const Vec3 wo = -glm::normalize(ray.dir);
  const bool front = glm::dot(sp.ng, wo) > 0.0f;
  const Vec3 ng = front ? sp.ng : -sp.ng;
  Vec3 n = front ? sp.ns : -sp.ns;

  if (first) {
    first->shape = hit.shape;
    first->normal = n;
    first->depth = hit.t * glm::length(ray.dir);
    first->albedo = mat.kd + mat.kr;
  }

  Rgb emission(0.0f), direct(0.0f), specular(0.0f), ambient(0.0f), reflection(0.0f);
  if (shape.emissive() && (front || shape.emitTwoSided)) emission = shape.emission;

  if (front || mat.twoSided) {
    const bool diffuse = mat.hasDiffuse(), glossy = mat.hasSpecular();
    if (diffuse || glossy) {
      auto addLight = [&](const LightSample& ls) {
        if (glm::dot(ng, ls.wi) <= 0.0f) return;  // below the surface itself
        ++counters.shadow;
        if (mScene.accel->occluded(ls.shadowRay)) return;
        if (diffuse) direct += mat.diffuseCos(n, ls.wi) * ls.irradiance;
        if (glossy) specular += mat.specularCos(n, wo, ls.wi) * ls.irradiance;
      };
      LightSample ls;
      for (const auto& lamp : mScene.lights)
        if (sampleLamp(lamp, sp, ls)) addLight(ls);
      for (const auto& al : mScene.areaLights) {
        const Vec2 u = sampler.next2D();
        if (al.shape == hit.shape) continue;  // a lamp does not light itself
        if (sampleAreaLamp(mScene, al, sp, u, ls)) addLight(ls);
      }
      ambient = mat.kd * mScene.render.ambient;
    }
    if (mat.hasMirror() && depth < mScene.render.maxDepth) {
      const Vec3 r = glm::reflect(-wo, n);
      if (glm::dot(r, ng) > 0.0f) {
        ++counters.reflection;
        reflection = mat.kr * trace(spawnRay(sp, r), depth + 1, sampler, counters, nullptr);
      }
    }
  }

  if (first) {
    first->terms[kEmission] = emission;
    first->terms[kDirect] = direct;
    first->terms[kSpecular] = specular;
    first->terms[kAmbient] = ambient;
    first->terms[kReflection] = reflection;
  }
  return emission + direct + specular + ambient + reflection;
}

}  // namespace radray
