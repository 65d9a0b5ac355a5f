#include "raytrace/material.h"

#include <cmath>

#include "raytrace/sampling.h"

namespace radray {

Material Material::fromDesc(const MaterialDesc& d) {
  Material m;
  m.kd = d.kd;
  m.ks = d.ks;
  m.ns = d.ns;
  m.phongNorm = d.phongNorm;
  m.kr = d.kr;
  m.metalTint = d.metalTint;
  m.twoSided = d.twoSided;
  return m;
}

Rgb Material::diffuseCos(const Vec3& n, const Vec3& wi) const {
  const float c = glm::dot(n, wi);
  if (c <= 0.0f) return Rgb(0.0f);
  return kd * (kInvPi * c);
}

Rgb Material::specularColor() const {
  const float peak = maxComponent(kd);
  if (metalTint <= 0.0f || peak <= 0.0f) return ks;
  // Keep the highlight's strength (k_s's largest component) and take the hue of k_d.
  const Rgb tinted = kd * (maxComponent(ks) / peak);
  return glm::mix(ks, tinted, glm::clamp(metalTint, 0.0f, 1.0f));
}

Rgb Material::specularCos(const Vec3& n, const Vec3& wo, const Vec3& wi) const {
  const float cosI = glm::dot(n, wi);
  const float cosO = glm::dot(n, wo);
  if (cosI <= 0.0f || cosO <= 0.0f) return Rgb(0.0f);
  const Vec3 hsum = wo + wi;
  const float hlen = glm::length(hsum);
  if (hlen <= 0.0f) return Rgb(0.0f);
  const float nh = glm::max(glm::dot(n, hsum / hlen), 0.0f);
  const float lobe = std::pow(nh, ns);
  if (phongNorm == PhongNorm::Raw) return specularColor() * (lobe * kInvPi);
  return specularColor() * (lobe * (ns + 8.0f) / (8.0f * kPi) * cosI);
}

Rgb Material::evalCos(const Vec3& n, const Vec3& wo, const Vec3& wi) const {
  Rgb f(0.0f);
  if (hasDiffuse()) f += diffuseCos(n, wi);
  if (hasSpecular()) f += specularCos(n, wo, wi);
  return f;
}

void Material::lobeProbabilities(float& pDiffuse, float& pSpecular, float& pMirror) const {
  auto mean = [](const Rgb& c) { return glm::max(0.0f, (c.x + c.y + c.z) / 3.0f); };
  const float d = mean(kd), s = hasSpecular() ? mean(specularColor()) : 0.0f, m = mean(kr);
  const float sum = d + s + m;
  if (!(sum > 0.0f)) {
    pDiffuse = pSpecular = pMirror = 0.0f;
    return;
  }
  pDiffuse = d / sum;
  pSpecular = s / sum;
  pMirror = m / sum;
}

float Material::pdf(const Vec3& n, const Vec3& wo, const Vec3& wi) const {
  float pd, ps, pm;
  lobeProbabilities(pd, ps, pm);
  float p = 0.0f;
  if (pd > 0.0f) p += pd * cosineHemispherePdf(glm::dot(n, wi));
  if (ps > 0.0f && glm::dot(n, wi) > 0.0f)
    p += ps * blinnPhongReflectedPdf(toLocal(wo, n), toLocal(wi, n), ns);
  return p;
}

bool Material::sample(const Vec3& n, const Vec3& wo, float uLobe, Vec2 u, LobeSample& out) const {
  float pd, ps, pm;
  lobeProbabilities(pd, ps, pm);
  if (!(pd + ps + pm > 0.0f)) return false;
  if (uLobe >= pd + ps && pm > 0.0f) {
    out.wi = glm::reflect(-wo, n);
    out.weight = kr / pm;
    out.pdf = pm;
    out.delta = true;
    return glm::dot(out.wi, n) > 0.0f;
  }
  out.delta = false;
  if (uLobe < pd || ps <= 0.0f) {
    out.wi = toWorld(sampleCosineHemisphere(u), n);
  } else {
    const Vec3 h = toWorld(sampleBlinnPhongHalfway(u, ns), n);
    out.wi = glm::reflect(-wo, h);
  }
  if (glm::dot(out.wi, n) <= 0.0f) return false;
  out.wi = glm::normalize(out.wi);
  out.pdf = pdf(n, wo, out.wi);
  if (!(out.pdf > 0.0f)) return false;
  out.weight = evalCos(n, wo, out.wi) / out.pdf;
  return true;
}

}  // namespace radray
