#include "raytrace/lights.h"

#include <cmath>

namespace radray {

bool sampleLamp(const PointLight& light, const SurfacePoint& sp, LightSample& out) {
  if (light.type == LightType::Directional) {
    out.wi = -light.direction;
    out.irradiance = light.intensity;
    out.shadowRay = spawnRay(sp, out.wi);
    return maxComponent(out.irradiance) > 0.0f;
  }
  const Vec3 d = light.position - sp.p;
  const float dist2 = glm::dot(d, d);
  if (!(dist2 > 0.0f)) return false;
  out.wi = d / std::sqrt(dist2);
  Rgb intensity = light.intensity;
  if (light.type == LightType::Spot) {
    // Smooth fall-off between the beam and the cut-off cone (cubic Hermite in cos).
    const float c = glm::dot(-out.wi, light.direction);
    if (c <= light.cosCutoff) return false;
    if (c < light.cosFalloff) {
      if (light.falloffCurve == SpotFalloff::Linear) {
        // Mitsuba's spot: linear in the angle, (cutoff - theta) / (cutoff - beam_width).
        const float theta = std::acos(glm::clamp(c, -1.0f, 1.0f));
        const float width = light.cutoffRad - light.falloffRad;
        intensity *= width > 0.0f ? glm::clamp((light.cutoffRad - theta) / width, 0.0f, 1.0f) : 1.0f;
      } else {
        const float t = (c - light.cosCutoff) / (light.cosFalloff - light.cosCutoff);
        intensity *= t * t * (3.0f - 2.0f * t);
      }
    }
  }
  out.irradiance = intensity / dist2;  // inverse-square law, W/sr -> W/m^2
  out.shadowRay = spawnRayTo(sp, light.position);
  return maxComponent(out.irradiance) > 0.0f;
}

bool sampleAreaLamp(const PreparedScene& scene, const AreaLight& light, const SurfacePoint& sp,
                    Vec2 u, LightSample& out) {
  Vec3 y, ny;
  float pdfA = 0.0f;
  Rgb le(0.0f);
  scene.sampleAreaLight(light, u, y, ny, pdfA, &le);  // le: the emission map at y
  const Vec3 d = y - sp.p;
  const float dist2 = glm::dot(d, d);
  if (!(dist2 > 0.0f) || !(pdfA > 0.0f)) return false;
  out.wi = d / std::sqrt(dist2);
  const PreparedShape& s = scene.shapes[light.shape];
  float cosY = glm::dot(ny, -out.wi);
  if (s.emitTwoSided) cosY = std::abs(cosY);
  if (cosY <= 0.0f) return false;
  out.irradiance = le * (cosY / (dist2 * pdfA));
  out.shadowRay = spawnRayTo(sp, y, ny);
  return true;
}

}  // namespace radray
