#include "raytrace/material.h"

#include <cmath>

#include "raytrace/microfacet.h"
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
  m.nd = d.nd;
  m.model = d.model;
  m.distribution = d.distribution;
  m.alpha = d.roughness;
  m.fresnelModel = d.fresnel;
  m.eta = d.eta;
  m.k = d.k;
  m.f0 = d.f0;
  m.bumpScale = d.bumpScale;
  m.glass = d.glass;
  m.ior = d.ior;
  m.glassReflect = d.glassReflect;
  m.glassTransmit = d.glassTransmit;
  if (d.reflectionMap.type != EnvironmentType::None)
    m.reflectionMap = std::make_shared<const Environment>(d.reflectionMap, Rgb(0.0f));
  return m;
}

Rgb Material::fresnel(float cosTheta) const {
  switch (fresnelModel) {
    case FresnelModel::None:
      return Rgb(1.0f);
    case FresnelModel::Schlick:
      return fresnelSchlick(cosTheta, f0);
    case FresnelModel::Conductor:
      return fresnelConductor(cosTheta, eta, k);
  }
  return Rgb(1.0f);
}

Rgb Material::mirrorReflectance(float cosThetaO) const {
  if (fresnelModel == FresnelModel::None) return kr;
  return kr * fresnel(cosThetaO);
}

float Material::glassReflectance(float cosThetaO, bool entering) const {
  switch (glass) {
    case GlassType::None:
      return 0.0f;
    case GlassType::Dielectric:
      return fresnelDielectric(cosThetaO, entering ? ior : 1.0f / ior);
    case GlassType::Thin:
      return fresnelThinDielectric(cosThetaO, ior);
  }
  return 0.0f;
}

bool Material::sampleGlass(const Vec3& n, const Vec3& wo, bool entering, float uLobe, LobeSample& out) const {
  if (!hasGlass()) return false;
  const float cosO = glm::dot(n, wo);
  if (!(cosO > 0.0f)) return false;
  const float r = glassReflectance(cosO, entering);
  out.delta = true;
  out.eta = 1.0f;
  // Each lobe is chosen with its own probability, so weight = (R or 1 - R) tint / p = tint.
  if (uLobe < r) {
    out.wi = glm::reflect(-wo, n);
    out.weight = glassReflect;
    out.pdf = r;
    out.transmitted = false;
    return true;
  }
  out.pdf = 1.0f - r;
  out.transmitted = true;
  if (glass == GlassType::Thin) {
    out.wi = -wo;
    out.weight = glassTransmit;
    return true;
  }
  const float eta = entering ? ior : 1.0f / ior;
  if (!refractDirection(wo, n, eta, out.wi)) return false;  // r = 1 there: not reached
  out.eta = eta;
  out.weight = glassTransmit / (eta * eta);
  return true;
}

Rgb Material::diffuseCos(const Vec3& n, const Vec3& wi) const {
  const float c = glm::dot(n, wi);
  if (c <= 0.0f) return Rgb(0.0f);
  return kd * (kInvPi * (nd == 1.0f ? c : std::pow(c, nd)));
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
  if (isMicrofacet()) {
    const Vec3 lo = toLocal(wo, n), li = toLocal(wi, n);
    const float g = microfacetCos(distribution, alpha, model == SpecularModel::CookTorrance, lo, li);
    if (!(g > 0.0f)) return Rgb(0.0f);
    return specularColor() * fresnel(glm::dot(wo, hsum / hlen)) * g;
  }
  const float nh = glm::max(glm::dot(n, hsum / hlen), 0.0f);
  const float lobe = std::pow(nh, ns);
  if (phongNorm == PhongNorm::Raw) return specularColor() * (lobe * kInvPi);
  return specularColor() * (lobe * (ns + 8.0f) / (8.0f * kPi) * cosI);
}

Rgb Material::evalCos(const Vec3& n, const Vec3& wo, const Vec3& wi) const {
  Rgb f(0.0f);
  if (hasDiffuse()) {
    const float c = glm::dot(n, wi);
    if (c > 0.0f) f += kd * (kInvPi * c);  // Lambert: n_d is for lamps' direct light only
  }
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
  if (ps > 0.0f) p += ps * specularPdf(n, wo, wi);
  return p;
}

Vec3 Material::specularDirection(const Vec3& n, const Vec3& wo, Vec2 u) const {
  if (isMicrofacet()) {
    const Vec3 lo = toLocal(wo, n);
    if (lo.z <= 0.0f) return -n;  // below: rejected by the caller
    return glm::reflect(-wo, toWorld(sampleMicrofacetNormal(distribution, alpha, lo, u), n));
  }
  return glm::reflect(-wo, toWorld(sampleBlinnPhongHalfway(u, ns), n));
}

float Material::specularPdf(const Vec3& n, const Vec3& wo, const Vec3& wi) const {
  if (glm::dot(n, wi) <= 0.0f) return 0.0f;
  if (isMicrofacet()) return microfacetReflectedPdf(distribution, alpha, toLocal(wo, n), toLocal(wi, n));
  return blinnPhongReflectedPdf(toLocal(wo, n), toLocal(wi, n), ns);
}

bool Material::sampleSpecular(const Vec3& n, const Vec3& wo, Vec2 u, LobeSample& out) const {
  if (!hasSpecular()) return false;
  out.delta = false;
  out.wi = specularDirection(n, wo, u);
  if (glm::dot(out.wi, n) <= 0.0f) return false;
  out.wi = glm::normalize(out.wi);
  out.pdf = specularPdf(n, wo, out.wi);
  if (!(out.pdf > 0.0f)) return false;
  out.weight = specularCos(n, wo, out.wi) / out.pdf;
  return true;
}

bool Material::sample(const Vec3& n, const Vec3& wo, float uLobe, Vec2 u, LobeSample& out) const {
  float pd, ps, pm;
  lobeProbabilities(pd, ps, pm);
  if (!(pd + ps + pm > 0.0f)) return false;
  if (uLobe >= pd + ps && pm > 0.0f) {
    out.wi = glm::reflect(-wo, n);
    out.weight = mirrorReflectance(glm::dot(n, wo)) / pm;
    out.pdf = pm;
    out.delta = true;
    return glm::dot(out.wi, n) > 0.0f;
  }
  out.delta = false;
  if (uLobe < pd || ps <= 0.0f) {
    out.wi = toWorld(sampleCosineHemisphere(u), n);
  } else {
    out.wi = specularDirection(n, wo, u);
  }
  if (glm::dot(out.wi, n) <= 0.0f) return false;
  out.wi = glm::normalize(out.wi);
  out.pdf = pdf(n, wo, out.wi);
  if (!(out.pdf > 0.0f)) return false;
  out.weight = evalCos(n, wo, out.wi) / out.pdf;
  return true;
}

}  // namespace radray
