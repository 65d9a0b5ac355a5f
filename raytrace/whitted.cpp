#include "raytrace/whitted.h"

#include "raytrace/direct.h"
#include "raytrace/shading_frame.h"

namespace radray {

WhittedIntegrator::WhittedIntegrator(const PreparedScene& scene) : mScene(scene) {}

std::vector<std::string> WhittedIntegrator::termNames() const {
  return {"emission", "direct", "specular", "ambient", "reflection"};
}

void WhittedIntegrator::sample(const Ray& ray, const PixelFootprint& footprint, PixelSampler& sampler,
                               SampleResult& out, RayCounters& counters) const {
  trace(ray, footprint, 0, sampler, counters, &out);
}

Rgb WhittedIntegrator::trace(const Ray& ray, const PixelFootprint& footprint, int depth,
                             PixelSampler& sampler, RayCounters& counters, SampleResult* first) const {
  Hit hit;
  if (!mScene.accel->intersect(ray, hit)) {
    // Every escaping ray sees the light at infinity (the background of camera rays too,
    // as in the other methods, so that they can be compared pixel for pixel).
    const Rgb sky = mScene.environment.radiance(glm::normalize(ray.dir));
    if (first) first->terms[kEmission] = sky;
    return sky;
  }
  const ShadingFrame frame(mScene, ray, hit, footprint);
  const SurfacePoint& sp = frame.sp;
  const PreparedShape& shape = frame.shape;
  const Material& mat = frame.mat;
  const Vec3 &wo = frame.wo, &ng = frame.ng, &n = frame.n;
  const bool front = frame.front;
  if (first) frame.recordFirstHit(*first);

  Rgb emission(0.0f), direct(0.0f), specular(0.0f), ambient(0.0f), reflection(0.0f);
  if (frame.emitsTowardWo()) emission = mScene.emissionAt(sp);

  if (front || mat.twoSided || mat.hasGlass()) {
    const bool diffuse = mat.hasDiffuse(), glossy = mat.hasSpecular();
    if (diffuse || glossy) {
      // Lamps' direct light: shadow rays; area lamps sampled (soft shadows), MIS with
      // the material so points next to a lamp keep a low variance.
      // The text's ambient term, unshadowed: k_d times the cosine-weighted mean of the
      // light at infinity around n (the uniform ambient exactly when nothing varies).
      if (shape.shading == ShadingModel::Gouraud) {
        // Gouraud: the lighting at the triangle's vertices (with their averaged normals),
        // interpolated across it; highlights inside the polygon are missed, as in the text.
        const UVec3 tri = shape.indices[hit.prim];
        const float w[3] = {1.0f - sp.b1 - sp.b2, sp.b1, sp.b2};
        for (int k = 0; k < 3; ++k) {
          SurfacePoint v = sp;
          v.p = shape.positions[tri[k]];
          Vec3 nv = shape.normals[tri[k]];
          if (glm::dot(nv, ng) < 0.0f) nv = -nv;
          if (!(glm::dot(nv, nv) > 0.0f)) nv = ng;
          const DirectLight dl = estimateDirect(mScene, v, nv, ng, wo, mat, sampler, counters);
          direct += w[k] * dl.diffuse;
          specular += w[k] * dl.specular;
          ambient += w[k] * (mat.kd * mScene.environment.ambientCos(nv));
        }
      } else {
        const DirectLight dl = estimateDirect(mScene, sp, n, ng, wo, mat, sampler, counters);
        direct = dl.diffuse;
        specular = dl.specular;
        ambient = mat.kd * mScene.environment.ambientCos(n);
      }
    }
    if (mat.hasMirror() && depth < mScene.render.mirrorDepth) {
      const Vec3 r = glm::reflect(-wo, n);
      if (glm::dot(r, ng) > 0.0f) {
        ++counters.reflection;
        reflection =
            mat.mirrorReflectance(glm::dot(n, wo)) *
            (mat.reflectionMap ? mat.reflectionMap->radiance(r)  // reflection mapping
                               : trace(spawnRay(sp, r), footprint, depth + 1, sampler, counters, nullptr));
      }
    }
    if (mat.hasGlass() && depth < mScene.render.mirrorDepth) {
      // Whitted's refraction: the reflected and the transmitted ray are both traced (a
      // tree, cut at the mirror depth), each weighted by its lobe's share R or 1 - R
      // (sampleGlass's pdf) times its weight; past the critical angle R = 1 and only the
      // reflected ray is traced.
      for (const bool transmit : {false, true}) {
        LobeSample bs;  // uLobe 0 reflects unless R = 0; 1 always transmits
        if (!mat.sampleGlass(n, wo, front, transmit ? 1.0f : 0.0f, bs) || bs.transmitted != transmit)
          continue;
        if (!(bs.pdf > 0.0f)) continue;
        if ((glm::dot(bs.wi, ng) <= 0.0f) != bs.transmitted) continue;  // wrong side of the geometry
        ++counters.reflection;
        reflection +=
            bs.pdf * bs.weight * trace(spawnRay(sp, bs.wi), footprint, depth + 1, sampler, counters, nullptr);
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
