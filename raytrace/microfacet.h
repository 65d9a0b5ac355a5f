// Microfacet reflection: normal distributions (Beckmann, GGX), Smith and V-cavity masking,
// Fresnel for conductors and Schlick's approximation, and importance sampling of the
// distribution. Every direction is in a local frame whose +z is the macro normal; every
// vector is unit. References: Walter et al. 2007 (W07), Heitz 2014 (H14), Heitz 2018
// (H18), Cook and Torrance 1982 (CT82), pbrt-v3 sec. 8.2 and 8.4.
#pragma once

#include "core/math.h"
#include "core/scene_desc.h"

namespace radray {

/// D(h), normalised so that the integral of D(h) cos(theta_h) over the hemisphere is 1.
/// Beckmann: exp(-tan^2 / a^2) / (pi a^2 cos^4) (W07 eq. 25);
/// GGX:      a^2 / (pi cos^4 (a^2 + tan^2)^2)    (W07 eq. 33). 0 for h.z <= 0.
float microfacetD(MicrofacetDistribution dist, float alpha, const Vec3& h);

/// Smith's Lambda(w) (H14 eq. 72 and 86): Beckmann exact with erf, GGX
/// (-1 + sqrt(1 + a^2 tan^2)) / 2.
float smithLambda(MicrofacetDistribution dist, float alpha, const Vec3& w);
/// Smith's masking G1(w) = 1 / (1 + Lambda(w)) (H14 eq. 43).
inline float smithG1(MicrofacetDistribution dist, float alpha, const Vec3& w) {
  return 1.0f / (1.0f + smithLambda(dist, alpha, w));
}
/// Height-correlated masking-shadowing G2 = 1 / (1 + Lambda(wo) + Lambda(wi)) (H14 eq. 99).
float smithG2(MicrofacetDistribution dist, float alpha, const Vec3& wo, const Vec3& wi);
/// The V-cavity term of Torrance-Sparrow used by Cook-Torrance (CT82 eq. 3):
/// G = min(1, 2 (n.h)(n.wo) / (wo.h), 2 (n.h)(n.wi) / (wo.h)).
float vCavityG(const Vec3& wo, const Vec3& wi, const Vec3& h);

/// Unpolarised Fresnel reflectance of a conductor with complex IOR eta + i k (relative
/// to the outside medium), per channel, at incidence cos(theta) (pbrt-v3 eq. 8.3; exact).
/// At normal incidence ((eta - 1)^2 + k^2) / ((eta + 1)^2 + k^2); 1 at grazing.
Rgb fresnelConductor(float cosTheta, const Rgb& eta, const Rgb& k);
/// Unpolarised Fresnel reflectance of a smooth dielectric interface, the mean of the s-
/// and p-polarised terms (pbrt-v4 eq. 9.4-9.5). `cosThetaI` is measured on the side the
/// light arrives from (negative: it arrives from the other side, and eta is inverted);
/// `eta` = n_t / n_i, the transmitted side's index over the incident side's. 1 past
/// the critical angle (total internal reflection); ((eta - 1) / (eta + 1))^2 at normal
/// incidence.
float fresnelDielectric(float cosThetaI, float eta);
/// A thin pane's reflectance, both faces and every interreflection between them summed:
/// R' = R + T^2 R / (1 - R^2) with R = fresnelDielectric(cosThetaI, eta), T = 1 - R
/// (pbrt-v4 sec. 9.5.1). Its transmittance is 1 - R' (no absorption).
float fresnelThinDielectric(float cosThetaI, float eta);
/// Refracts `wi` (unit, pointing away from the surface on the side of `n`) through a
/// surface with relative IOR `eta` = n_t / n_i into `wt` (unit, on the other side).
/// False on total internal reflection. Snell: sin(theta_t) = sin(theta_i) / eta.
bool refractDirection(const Vec3& wi, const Vec3& n, float eta, Vec3& wt);
/// Schlick's approximation F = f0 + (1 - f0) (1 - cos)^5 (Schlick 1994, eq. 15).
Rgb fresnelSchlick(float cosTheta, const Rgb& f0);

/// f cos(theta_i) of the microfacet BRDF k F D G / (4 cos_i cos_o) without k and F:
/// D G / (4 cos_o), with G the height-correlated Smith term (`vCavity` false) or the
/// V-cavity term. 0 unless both directions are above the surface.
float microfacetCos(MicrofacetDistribution dist, float alpha, bool vCavity, const Vec3& wo, const Vec3& wi);

/// Draws a microfacet normal for the outgoing direction wo (wo.z > 0):
/// GGX: the distribution of visible normals D_wo(h) = G1(wo) max(0, wo.h) D(h) / wo.z (H18);
/// Beckmann: D(h) cos(theta_h) (W07 eq. 28-29).
Vec3 sampleMicrofacetNormal(MicrofacetDistribution dist, float alpha, const Vec3& wo, Vec2 u);
/// Density per steradian of sampleMicrofacetNormal's h.
float microfacetNormalPdf(MicrofacetDistribution dist, float alpha, const Vec3& wo, const Vec3& h);
/// Density of wi = reflect(-wo, h) with h drawn as above: p_h(h) / (4 |wo.h|) (W07 eq. 14),
/// for GGX G1(wo) D(h) / (4 wo.z). 0 when wi or wo is below the surface.
float microfacetReflectedPdf(MicrofacetDistribution dist, float alpha, const Vec3& wo, const Vec3& wi);

}  // namespace radray
