#include "raytrace/direct.h"

#include <algorithm>
#include <cmath>

#include "raytrace/lights.h"
#include "raytrace/sampling.h"

namespace radray {

namespace {

/// Below this solid angle (of its bounding sphere) an area lamp is sampled by area alone
/// at a diffuse-only point: there the cosine lobe's density is at most 1/pi against an
/// area sample's >= 4 per sr, so the power heuristic gives the material sample under
/// 0.6 % of the weight, and finding that out costs a ray per hit.
constexpr float kSmallLampSr = 0.25f;

bool smallFrom(const AreaLight& al, const Vec3& p) {
  const float d = glm::length(p - al.center);
  if (!(d > al.radius)) return false;
  const float s = al.radius / d;
  return 2.0f * kPi * (1.0f - std::sqrt(std::max(0.0f, 1.0f - s * s))) < kSmallLampSr;
}

}  // namespace

PowerLampPicker::PowerLampPicker(const PreparedScene& scene)
    : mScene(scene), mAreaLightOfShape(scene.shapes.size(), -1) {
  std::vector<float> power;
  for (size_t i = 0; i < scene.areaLights.size(); ++i) {
    const AreaLight& al = scene.areaLights[i];
    const PreparedShape& s = scene.shapes[al.shape];
    const Rgb& e = s.emission;
    power.push_back(static_cast<float>((e.x + e.y + e.z) / 3.0 * al.area * (s.emitTwoSided ? 2.0 : 1.0)));
    mAreaLightOfShape[al.shape] = static_cast<int>(i);
  }
  mPick = Distribution1D(power);
}

float PowerLampPicker::pdf(size_t light, const Vec3& x, const Vec3& y, const Vec3& ny) const {
  return mPick.pmf(light) * areaLampPdf(mScene, mScene.areaLights[light], x, y, ny);
}

DirectLight estimateDirect(const PreparedScene& scene, const SurfacePoint& sp, const Vec3& n, const Vec3& ng,
                           const Vec3& wo, const Material& mat, PixelSampler& sampler, RayCounters& counters,
                           int areaSamples, const KnownLamps& known, const DirectPolicy& policy) {
  const int k = std::max(1, areaSamples);
  const float fk = static_cast<float>(k);
  DirectLight out;
  const bool diffuse = mat.hasDiffuse(), glossy = mat.hasSpecular();
  if (!diffuse && !glossy) return out;
  // f cos(theta_i) toward wo per unit irradiance from wi, by lobe: the text's lamp lighting
  // (n_d) or, at a path vertex, the BSDF the path samples (Material::evalCos).
  auto lobes = [&](const Vec3& wi) {
    DirectLight f;
    if (diffuse) {
      if (!policy.picker) {
        f.diffuse = mat.diffuseCos(n, wi);
      } else if (const float c = glm::dot(n, wi); c > 0.0f) {
        f.diffuse = mat.kd * (kInvPi * c);
      }
    }
    if (glossy) f.specular = mat.specularCos(n, wo, wi);
    return f;
  };
  auto carries = [](const DirectLight& f) { return maxComponent(f.diffuse + f.specular) > 0.0f; };
  auto add = [&](const DirectLight& f, const Rgb& irradiance) {
    if (diffuse) out.diffuse += f.diffuse * irradiance;
    if (glossy) out.specular += f.specular * irradiance;
  };

  auto areaDone = [&](size_t i) { return known.areaDone.contains(i); };
  LightSample ls;
  for (size_t j = 0; j < scene.lights.size(); ++j) {
    if (known.pointHidden.contains(j)) continue;
    if (!sampleLamp(scene.lights[j], sp, ls) || glm::dot(ng, ls.wi) <= 0.0f) continue;
    const DirectLight f = lobes(ls.wi);
    if (!carries(f)) continue;  // nothing to reflect: no shadow ray
    if (known.pointVisible.contains(j)) {
      add(f, ls.irradiance);
      continue;
    }
    ++counters.shadow;
    const Rgb tr = shadowTransmittance(scene, ls.shadowRay);  // 0, 1, or through thin panes
    if (maxComponent(tr) > 0.0f) add(f, ls.irradiance * tr);
  }

  // k points on area lamp i, picked with probability `pick` (1: every lamp is sampled),
  // each from its own 2D dimension of the sampler, MIS-weighted against the material's
  // density, or (`alone`) by area sampling alone.
  auto sampleAreaLampPoints = [&](size_t i, float pick, bool alone) {
    const AreaLight& al = scene.areaLights[i];
    const bool done = areaDone(i);
    for (int j = 0; j < k; ++j) {
      const Vec2 u = sampler.next2D();
      if (done) continue;
      if (!(pick > 0.0f) || !sampleAreaLamp(scene, al, sp, u, ls) || glm::dot(ng, ls.wi) <= 0.0f) continue;
      const DirectLight f = lobes(ls.wi);
      if (!carries(f)) continue;
      ++counters.shadow;
      const Rgb tr = shadowTransmittance(scene, ls.shadowRay);
      if (!(maxComponent(tr) > 0.0f)) continue;
      const float w = alone ? 1.0f : powerHeuristic(fk * pick * ls.pdf, mat.pdf(n, wo, ls.wi));
      add(f, ls.irradiance * tr * (w / (fk * pick)));
    }
  };

  if (policy.picker) {
    // A path vertex: one area lamp picked, its MIS partner the path's next segment; then
    // the environment map, likewise.
    if (!policy.picker->empty()) {
      float pick = 0.0f;
      const size_t li = policy.picker->pick(sampler.next1D(), pick);
      sampleAreaLampPoints(li, pick, false);
    }
    const Environment& env = scene.environment;
    if (env.canSample()) {
      Vec3 wi;
      float envPdf = 0.0f;
      const Vec2 u = sampler.next2D();
      if (env.sample(u, wi, envPdf) && glm::dot(ng, wi) > 0.0f) {
        const DirectLight f = lobes(wi);
        if (carries(f)) {
          ++counters.shadow;
          if (const Rgb tr = shadowTransmittance(scene, spawnRay(sp, wi)); maxComponent(tr) > 0.0f)
            add(f, env.radiance(wi) * tr * (powerHeuristic(envPdf, mat.pdf(n, wo, wi)) / envPdf));
        }
      }
    }
    return out;
  }

  if (scene.areaLights.empty()) return out;
  // Every area lamp the caller's (the hybrid's lamps seen whole or past a few blockers):
  // nothing to sample, and no sample dimensions drawn for nothing (each costs a scramble).
  if (known.areaDone.containsFirst(scene.areaLights.size())) return out;

  // Area sampling: k points per lamp, each from its own 2D dimension of the sampler. A
  // lamp small from a diffuse-only point is left to area sampling alone (smallFrom).
  bool anyMis = false;
  for (size_t i = 0; i < scene.areaLights.size(); ++i) {
    const bool alone = !glossy && smallFrom(scene.areaLights[i], sp.p);
    anyMis = anyMis || (!alone && !areaDone(i));
    sampleAreaLampPoints(i, 1.0f, alone);
  }

  // Material sampling: one direction; it counts where it reaches a lamp's emitting side.
  LobeSample bs;
  const float uLobe = sampler.next1D();
  const Vec2 u = sampler.next2D();  // drawn even when unused: later dimensions stay aligned
  if (!anyMis) return out;
  if (!mat.sample(n, wo, uLobe, u, bs) || bs.delta || glm::dot(bs.wi, ng) <= 0.0f) return out;
  ++counters.shadow;
  Hit hit;
  Rgb tr(1.0f);  // thin panes on the way pass the lamp's light, as the shadow rays above do
  if (!(scene.thinPanes ? intersectThroughPanes(scene, spawnRay(sp, bs.wi), hit, tr)
                        : scene.accel->intersect(spawnRay(sp, bs.wi), hit)))
    return out;
  const PreparedShape& s = scene.shapes[hit.shape];
  if (!s.emissive()) return out;
  const SurfacePoint lp = scene.surfacePoint(hit);
  if (!s.emitTwoSided && glm::dot(lp.ng, bs.wi) >= 0.0f) return out;  // its back
  const AreaLight* al = nullptr;
  for (size_t i = 0; i < scene.areaLights.size(); ++i)
    if (scene.areaLights[i].shape == hit.shape) al = areaDone(i) ? nullptr : &scene.areaLights[i];
  // Not an area lamp, the caller's, or one whose light came from area sampling alone.
  if (!al || (!glossy && smallFrom(*al, sp.p))) return out;
  const float pl = areaLampPdf(scene, *al, sp.p, lp.p, lp.ng);
  // E_perp estimate of this direction: L_e / pdf_b, weighted against area sampling.
  add(lobes(bs.wi), scene.emissionAt(lp) * tr * (powerHeuristic(bs.pdf, fk * pl) / bs.pdf));
  return out;
}

}  // namespace radray
