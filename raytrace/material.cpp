#include "raytrace/material.h"

#include <cmath>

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

}  // namespace radray
