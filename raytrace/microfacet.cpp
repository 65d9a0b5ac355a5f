#include "raytrace/microfacet.h"

#include <algorithm>
#include <cmath>

namespace radray {

namespace {

inline float cos2(const Vec3& w) { return w.z * w.z; }
inline float sin2(const Vec3& w) { return std::max(0.0f, 1.0f - w.z * w.z); }
inline float tan2(const Vec3& w) { return sin2(w) / cos2(w); }

}  // namespace

float microfacetD(MicrofacetDistribution dist, float alpha, const Vec3& h) {
  if (h.z <= 0.0f) return 0.0f;
  const float c2 = cos2(h), a2 = alpha * alpha;
  if (dist == MicrofacetDistribution::Beckmann) {
    const float e = sin2(h) / (c2 * a2);  // tan^2 / a^2
    if (!(e < 80.0f)) return 0.0f;        // exp(-80): nothing left (and no 0/0 at the horizon)
    return std::exp(-e) / (kPi * a2 * c2 * c2);
  }
  // cos^4 (a^2 + tan^2)^2 = (a^2 cos^2 + sin^2)^2: finite up to the horizon. sin^2 from
  // h.x, h.y (not 1 - cos^2, nor cos^2 (a^2 - 1) + 1, which round to 0 at h = n when
  // a^2 < float epsilon and made D infinite for near-mirror roughness, e.g. 1e-4).
  const float a2c = std::max(a2, 1e-18f);  // d^2 >= 1e-36 stays a normal float
  const float d = a2c * c2 + (h.x * h.x + h.y * h.y);
  return a2c / (kPi * d * d);
}

float smithLambda(MicrofacetDistribution dist, float alpha, const Vec3& w) {
  if (w.z >= 1.0f) return 0.0f;
  const float t2 = tan2(w);
  if (!std::isfinite(t2)) return std::numeric_limits<float>::infinity();
  if (dist == MicrofacetDistribution::GGX) return 0.5f * (-1.0f + std::sqrt(1.0f + alpha * alpha * t2));
  // Beckmann: a = 1 / (alpha tan theta); Lambda = (erf(a) - 1) / 2 + exp(-a^2) / (2 a sqrt(pi)).
  const double a = 1.0 / (alpha * std::sqrt(static_cast<double>(t2)));
  if (a > 30.0) return 0.0f;
  return static_cast<float>(0.5 * (std::erf(a) - 1.0) + std::exp(-a * a) / (2.0 * a * std::sqrt(M_PI)));
}

float smithG2(MicrofacetDistribution dist, float alpha, const Vec3& wo, const Vec3& wi) {
  return 1.0f / (1.0f + smithLambda(dist, alpha, wo) + smithLambda(dist, alpha, wi));
}

float vCavityG(const Vec3& wo, const Vec3& wi, const Vec3& h) {
  const float oh = glm::dot(wo, h);
  if (!(oh > 0.0f)) return 0.0f;
  return std::min(1.0f, std::min(2.0f * h.z * wo.z / oh, 2.0f * h.z * wi.z / oh));
}

Rgb fresnelConductor(float cosTheta, const Rgb& eta, const Rgb& k) {
  const float c = glm::clamp(cosTheta, 0.0f, 1.0f);
  const float c2 = c * c, s2 = 1.0f - c2;
  Rgb out;
  for (int i = 0; i < 3; ++i) {
    const float e2 = eta[i] * eta[i], k2 = k[i] * k[i];
    const float t0 = e2 - k2 - s2;
    const float a2b2 = std::sqrt(std::max(0.0f, t0 * t0 + 4.0f * e2 * k2));
    const float t1 = a2b2 + c2;
    const float a = std::sqrt(std::max(0.0f, 0.5f * (a2b2 + t0)));
    const float t2 = 2.0f * c * a;
    const float rs = (t1 - t2) / (t1 + t2);
    const float t3 = c2 * a2b2 + s2 * s2;
    const float t4 = t2 * s2;
    const float rp = rs * (t3 - t4) / (t3 + t4);
    out[i] = 0.5f * (rp + rs);
  }
  return out;
}

Rgb fresnelSchlick(float cosTheta, const Rgb& f0) {
  const float m = 1.0f - glm::clamp(cosTheta, 0.0f, 1.0f);
  const float m2 = m * m;
  return f0 + (Rgb(1.0f) - f0) * (m2 * m2 * m);
}

float microfacetCos(MicrofacetDistribution dist, float alpha, bool vCavity, const Vec3& wo, const Vec3& wi) {
  if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
  const Vec3 hs = wo + wi;
  const float hl = glm::length(hs);
  if (!(hl > 0.0f)) return 0.0f;
  const Vec3 h = hs / hl;
  const float d = microfacetD(dist, alpha, h);
  if (!(d > 0.0f)) return 0.0f;
  const float g = vCavity ? vCavityG(wo, wi, h) : smithG2(dist, alpha, wo, wi);
  return d * g / (4.0f * wo.z);
}

Vec3 sampleMicrofacetNormal(MicrofacetDistribution dist, float alpha, const Vec3& wo, Vec2 u) {
  if (dist == MicrofacetDistribution::Beckmann) {
    const float t2 = -alpha * alpha * std::log1p(-std::min(u.x, 0x1.fffffep-1f));
    const float c = 1.0f / std::sqrt(1.0f + t2);
    const float s = std::sqrt(std::max(0.0f, 1.0f - c * c));
    const float phi = 2.0f * kPi * u.y;
    return Vec3(s * std::cos(phi), s * std::sin(phi), c);
  }
  // Heitz 2018, listing 1: stretch wo, sample the projected hemisphere, unstretch.
  const Vec3 vh = glm::normalize(Vec3(alpha * wo.x, alpha * wo.y, wo.z));
  const float lensq = vh.x * vh.x + vh.y * vh.y;
  const Vec3 t1 = lensq > 0.0f ? Vec3(-vh.y, vh.x, 0.0f) / std::sqrt(lensq) : Vec3(1.0f, 0.0f, 0.0f);
  const Vec3 t2 = glm::cross(vh, t1);
  const float r = std::sqrt(u.x), phi = 2.0f * kPi * u.y;
  const float p1 = r * std::cos(phi);
  float p2 = r * std::sin(phi);
  const float s = 0.5f * (1.0f + vh.z);
  p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * p2;
  const Vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(Vec3(alpha * nh.x, alpha * nh.y, std::max(1e-7f, nh.z)));
}

float fresnelDielectric(float cosThetaI, float eta) {
  cosThetaI = glm::clamp(cosThetaI, -1.0f, 1.0f);
  if (cosThetaI < 0.0f) {  // arriving from the transmitted side: swap the media
    eta = 1.0f / eta;
    cosThetaI = -cosThetaI;
  }
  const float sin2I = 1.0f - cosThetaI * cosThetaI;
  const float sin2T = sin2I / (eta * eta);
  if (sin2T >= 1.0f) return 1.0f;  // total internal reflection
  const float cosT = std::sqrt(std::max(0.0f, 1.0f - sin2T));
  const float rPar = (eta * cosThetaI - cosT) / (eta * cosThetaI + cosT);
  const float rPerp = (cosThetaI - eta * cosT) / (cosThetaI + eta * cosT);
  return 0.5f * (rPar * rPar + rPerp * rPerp);
}

float fresnelThinDielectric(float cosThetaI, float eta) {
  const float r = fresnelDielectric(std::abs(cosThetaI), eta);
  const float t = 1.0f - r;
  // r < 1 for any cos > 0 (a pane's two faces share eta, so there is no TIR); at
  // grazing r -> 1 and R' -> 1.
  if (!(r < 1.0f)) return 1.0f;
  return r + t * t * r / (1.0f - r * r);
}

bool refractDirection(const Vec3& wi, const Vec3& n, float eta, Vec3& wt) {
  const float cosI = glm::dot(n, wi);
  const float sin2T = std::max(0.0f, 1.0f - cosI * cosI) / (eta * eta);
  if (sin2T >= 1.0f) return false;
  const float cosT = std::sqrt(1.0f - sin2T);
  wt = glm::normalize(-wi / eta + (cosI / eta - cosT) * n);
  return true;
}

float microfacetNormalPdf(MicrofacetDistribution dist, float alpha, const Vec3& wo, const Vec3& h) {
  const float d = microfacetD(dist, alpha, h);
  if (dist == MicrofacetDistribution::Beckmann) return d * h.z;
  if (wo.z <= 0.0f) return 0.0f;
  return smithG1(dist, alpha, wo) * std::max(0.0f, glm::dot(wo, h)) * d / wo.z;
}

float microfacetReflectedPdf(MicrofacetDistribution dist, float alpha, const Vec3& wo, const Vec3& wi) {
  if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
  const Vec3 hs = wo + wi;
  const float hl = glm::length(hs);
  if (!(hl > 0.0f)) return 0.0f;
  const Vec3 h = hs / hl;
  const float oh = glm::dot(wo, h);
  if (!(oh > 0.0f)) return 0.0f;
  return microfacetNormalPdf(dist, alpha, wo, h) / (4.0f * oh);
}

}  // namespace radray
