#include "raytrace/lights.h"

#include <cmath>

#include "raytrace/sampling.h"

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

namespace {

/// Below this a lamp is sampled by area: as good there, and cheaper. There is no upper
/// bound: pbrt-v4 falls back to area sampling above 6.22 sr, but 1e-4 m under this
/// project's 2 x 1 m test lamp that kept 2e-9 of a form factor of 1 in 4096 samples
/// (the light is all in a spot of the lamp as wide as the distance), while Arvo's warp
/// in double precision is exact there (HardLight.AFlatLampSampledNearItsPlane...).
constexpr double kMinSphericalSr = 3e-4;

/// Each triangle's solid angle from x (a flat lamp's emitting side only); the sum.
double triangleSolidAngles(const PreparedScene& scene, const AreaLight& light, const Vec3& x,
                           double omegas[kMaxSphericalLampTriangles]) {
  const PreparedShape& s = scene.shapes[light.shape];
  const double h = double(glm::dot(light.normal, x)) - light.offset;  // height above the lamp's plane
  if (!(h > 0.0) && !(s.emitTwoSided && h < 0.0)) return 0.0;
  const DVec3 dx(x);
  double sum = 0.0;
  for (size_t i = 0; i < s.indices.size(); ++i) {
    const UVec3 t = s.indices[i];
    omegas[i] = sphericalTriangleSolidAngle(DVec3(s.positions[t.x]) - dx, DVec3(s.positions[t.y]) - dx,
                                            DVec3(s.positions[t.z]) - dx);
    sum += omegas[i];
  }
  return sum;
}

/// The one rule lampSamplingAt, sampleAreaLamp and areaLampPdf share: the lamp's solid
/// angle from x (each triangle's in `omegas`), or 0 where it is sampled by area.
double solidAngleIfSampledSo(const PreparedScene& scene, const AreaLight& light, const Vec3& x,
                             double omegas[kMaxSphericalLampTriangles]) {
  if (!light.planar) return 0.0;
  const double omega = triangleSolidAngles(scene, light, x, omegas);
  return omega >= kMinSphericalSr ? omega : 0.0;
}

/// The density per steradian of area sampling's direction from x to y (normal ny).
float areaDensity(const AreaLight& light, const Vec3& x, const Vec3& y, const Vec3& ny) {
  const Vec3 d = y - x;
  const float dist2 = glm::dot(d, d);
  if (!(dist2 > 0.0f)) return 0.0f;
  const float cosY = std::abs(glm::dot(ny, d)) / std::sqrt(dist2);
  if (!(cosY > 0.0f)) return 0.0f;
  return dist2 / (cosY * static_cast<float>(light.area));
}

bool sampleByArea(const PreparedScene& scene, const AreaLight& light, const SurfacePoint& sp, Vec2 u,
                  LightSample& out) {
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
  out.pdf = areaDensity(light, sp.p, y, ny);
  out.shadowRay = spawnRayTo(sp, y, ny);
  return true;
}

bool sampleBySolidAngle(const PreparedScene& scene, const AreaLight& light, const SurfacePoint& sp, Vec2 u,
                        double omegas[kMaxSphericalLampTriangles], double omega, LightSample& out) {
  if (!(omega > 0.0)) return false;
  const PreparedShape& s = scene.shapes[light.shape];
  // The triangle by its share of the solid angle, u.x reused inside its bin.
  const size_t n = s.indices.size();
  double target = double(u.x) * omega, acc = 0.0;
  size_t i = 0;
  for (; i + 1 < n && acc + omegas[i] <= target; ++i) acc += omegas[i];
  if (!(omegas[i] > 0.0)) return false;
  const float ux = static_cast<float>(glm::clamp((target - acc) / omegas[i], 0.0, double(0x1.fffffep-1f)));
  const UVec3 t = s.indices[i];
  const DVec3 dx(sp.p), p0(s.positions[t.x]), p1(s.positions[t.y]), p2(s.positions[t.z]);
  DVec3 dir;
  if (!sampleSphericalTriangle(glm::normalize(p0 - dx), glm::normalize(p1 - dx), glm::normalize(p2 - dx),
                               Vec2(ux, u.y), dir, omegas[i]))
    return false;
  // Where the direction meets the lamp's plane, and its barycentrics for the emission map.
  const DVec3 nrm(light.normal);
  const double cosY = glm::dot(nrm, dir);
  const double dist = (double(light.offset) - glm::dot(nrm, dx)) / cosY;
  if (!(dist > 0.0) || !std::isfinite(dist)) return false;
  const DVec3 y = dx + dist * dir;
  const DVec3 e1 = p1 - p0, e2 = p2 - p0, v = y - p0;
  const double d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
  const double d20 = glm::dot(v, e1), d21 = glm::dot(v, e2), den = d00 * d11 - d01 * d01;
  if (!(den > 0.0)) return false;
  const float b1 = static_cast<float>(glm::clamp((d11 * d20 - d01 * d21) / den, 0.0, 1.0));
  const float b2 = static_cast<float>(glm::clamp((d00 * d21 - d01 * d20) / den, 0.0, 1.0 - double(b1)));
  out.wi = Vec3(dir);
  out.irradiance =
      scene.emissionAt(light.shape, static_cast<uint32_t>(i), b1, b2) * static_cast<float>(omega);
  out.pdf = static_cast<float>(1.0 / omega);
  out.shadowRay = spawnRayTo(sp, Vec3(y), light.normal);
  return true;
}

}  // namespace

LampSampling lampSamplingAt(const AreaLight& light, const PreparedScene& scene, const Vec3& x) {
  double omegas[kMaxSphericalLampTriangles];
  return solidAngleIfSampledSo(scene, light, x, omegas) > 0.0 ? LampSampling::SolidAngle : LampSampling::Area;
}

bool sampleAreaLamp(const PreparedScene& scene, const AreaLight& light, const SurfacePoint& sp, Vec2 u,
                    LampSampling strategy, LightSample& out) {
  if (strategy == LampSampling::Area) return sampleByArea(scene, light, sp, u, out);
  if (!light.planar) return false;
  double omegas[kMaxSphericalLampTriangles];
  const double omega = triangleSolidAngles(scene, light, sp.p, omegas);
  return sampleBySolidAngle(scene, light, sp, u, omegas, omega, out);
}

bool sampleAreaLamp(const PreparedScene& scene, const AreaLight& light, const SurfacePoint& sp, Vec2 u,
                    LightSample& out) {
  double omegas[kMaxSphericalLampTriangles];
  const double omega = solidAngleIfSampledSo(scene, light, sp.p, omegas);
  return omega > 0.0 ? sampleBySolidAngle(scene, light, sp, u, omegas, omega, out)
                     : sampleByArea(scene, light, sp, u, out);
}

float areaLampPdf(const PreparedScene& scene, const AreaLight& light, const Vec3& x, const Vec3& y,
                  const Vec3& ny) {
  double omegas[kMaxSphericalLampTriangles];
  const double omega = solidAngleIfSampledSo(scene, light, x, omegas);
  return omega > 0.0 ? static_cast<float>(1.0 / omega) : areaDensity(light, x, y, ny);
}

namespace {

/// Panes one shadow ray crosses at most; past them it counts as blocked (a scene of
/// stacked panes transmits (1 - R')^64 < 1e-2 of the light there anyway).
constexpr int kMaxPanes = 64;

}  // namespace

bool intersectThroughPanes(const PreparedScene& scene, Ray ray, Hit& hit, Rgb& transmittance) {
  transmittance = Rgb(1.0f);
  for (int k = 0; k <= kMaxPanes; ++k) {
    if (!scene.accel->intersect(ray, hit)) return false;
    const Material& m = scene.materials[scene.shapes[hit.shape].material];
    if (m.glass != GlassType::Thin || k == kMaxPanes) return true;
    // Straight through: the pane's share 1 - R' at this incidence, then on from the far
    // side with what is left of the ray's extent (t is in units of |dir|, unchanged).
    const SurfacePoint sp = scene.surfacePoint(hit);
    const Vec3 d = glm::normalize(ray.dir);
    transmittance *= (1.0f - m.glassReflectance(std::abs(glm::dot(sp.ng, d)), true)) * m.glassTransmit;
    const Vec3 from = offsetRayOrigin(sp.p, sp.pError, sp.ng, ray.dir);
    const float advanced = glm::dot(from - ray.origin, ray.dir) / glm::dot(ray.dir, ray.dir);
    ray.origin = from;
    ray.tMax -= advanced;
    ray.tMin = 0.0f;
    if (!(ray.tMax > 0.0f)) return false;
  }
  return true;
}

Rgb pointLampsIrradiance(const PreparedScene& scene, const SurfacePoint& sp, const Vec3& n,
                         uint64_t& shadowRays) {
  Rgb h(0.0f);
  for (const PointLight& lamp : scene.lights) {
    LightSample ls;
    if (!sampleLamp(lamp, sp, ls)) continue;
    const float c = glm::dot(n, ls.wi);
    if (c <= 0.0f) continue;
    ++shadowRays;
    const Rgb through = shadowTransmittance(scene, ls.shadowRay);  // opaque: 0; panes pass light
    if (!(maxComponent(through) > 0.0f)) continue;
    h += through * ls.irradiance * c;
  }
  return h;
}

Rgb shadowTransmittance(const PreparedScene& scene, const Ray& shadowRay) {
  if (!scene.thinPanes) return scene.accel->occluded(shadowRay) ? Rgb(0.0f) : Rgb(1.0f);
  Hit hit;
  Rgb t;
  return intersectThroughPanes(scene, shadowRay, hit, t) ? Rgb(0.0f) : t;
}

}  // namespace radray
