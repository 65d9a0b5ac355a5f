// The shared material model at run time: every method evaluates lobes here.
#pragma once

#include <memory>

#include "core/math.h"
#include "core/scene_desc.h"
#include "raytrace/environment.h"

namespace radray {

/// One direction drawn from a material's lobes (Material::sample).
struct LobeSample {
  Vec3 wi{0.0f};             ///< unit direction the light arrives from
  Rgb weight{0.0f};          ///< f cos(theta_i) / pdf: the factor the path's throughput takes
  float pdf = 0.0f;          ///< solid-angle density over all non-delta lobes (for MIS); for the
                             ///< mirror, the probability of having chosen it
  bool delta = false;        ///< the perfect mirror or glass: no density, no next-event estimation through it
  bool transmitted = false;  ///< glass: wi is on the other side of the surface from wo
  float eta = 1.0f;  ///< relative IOR crossed (n_t / n_i of the radiance's way in; 1 unless refracted)
};

/// A material ready for shading. Lobes are evaluated as f(wo, wi) cos(theta_i): the
/// radiance reflected toward wo per unit irradiance arriving from wi on a surface
/// facing it (so a lamp of irradiance E_perp reflects f cos(theta_i) E_perp).
struct Material {
  Rgb kd{0.0f};
  Rgb ks{0.0f};
  float ns = 0.0f;
  PhongNorm phongNorm = PhongNorm::Raw;
  Rgb kr{0.0f};
  float metalTint = 0.0f;
  bool twoSided = true;
  float nd = 1.0f;  ///< Lambert exponent: diffuseCos only (lamps' direct light), see below
  SpecularModel model = SpecularModel::BlinnPhong;
  MicrofacetDistribution distribution = MicrofacetDistribution::GGX;
  float alpha = 0.1f;  ///< microfacet roughness
  FresnelModel fresnelModel = FresnelModel::None;
  Rgb eta{1.0f}, k{0.0f};  ///< conductor IOR
  Rgb f0{0.04f};           ///< Schlick
  // Texture maps: ids into PreparedScene::textures (-1: none). PreparedScene::materialAt
  // replaces kd, ks, ns, alpha by the maps' filtered values at a hit; in the material as
  // prepared they hold the maps' means (so hasDiffuse() and the like stay right).
  int kdMap = -1, ksMap = -1, nsMap = -1, roughnessMap = -1;
  int bumpMap = -1;                             ///< height map (data); the shading normal follows it
  float bumpScale = 0.0f;                       ///< metres of displacement per unit height
  GlassType glass = GlassType::None;            ///< glass lobes (MaterialDesc::glass); then kd, ks, kr are 0
  float ior = 1.5f;                             ///< glass: inside over outside
  Rgb glassReflect{1.0f}, glassTransmit{1.0f};  ///< glass: tints of reflection and transmission
  /// Mirror reflections read this map by the reflected direction instead of tracing.
  std::shared_ptr<const Environment> reflectionMap;

  static Material fromDesc(const MaterialDesc& d);

  bool hasMaps() const { return kdMap >= 0 || ksMap >= 0 || nsMap >= 0 || roughnessMap >= 0 || bumpMap >= 0; }

  bool isMicrofacet() const { return model != SpecularModel::BlinnPhong; }
  /// F(cos theta) of the microfacet lobe and the mirror (1 for FresnelModel::None).
  Rgb fresnel(float cosTheta) const;
  /// The perfect mirror's reflectance toward wo: k_r F(n . wo) (k_r exactly when F = 1).
  Rgb mirrorReflectance(float cosThetaO) const;

  bool hasGlass() const { return glass != GlassType::None; }
  /// Glass: the fraction of light arriving along -wo (cos(theta_o) = n . wo on wo's side)
  /// that the surface reflects: the dielectric Fresnel R (1 under total internal
  /// reflection), or a thin pane's R' (microfacet.h); `entering`: wo is on the outside
  /// (the side the normals point to). The rest, 1 - R, is transmitted (no absorption
  /// before the tints).
  float glassReflectance(float cosThetaO, bool entering) const;
  /// Glass's two delta lobes: reflection with probability R = glassReflectance (weight
  /// glassReflect), else transmission (weight glassTransmit): refracted by Snell's law
  /// for a dielectric, straight through (-wo) for a thin pane. Refraction into a medium of
  /// relative index eta scales radiance by 1 / eta^2 (L / n^2 is invariant along a ray;
  /// pbrt-v4 sec. 9.5.2, Mitsuba 3 likewise), which cancels on leaving a closed object.
  /// `n` is the shading normal on wo's side. False for a non-glass material.
  bool sampleGlass(const Vec3& n, const Vec3& wo, bool entering, float uLobe, LobeSample& out) const;

  bool hasDiffuse() const { return maxComponent(kd) > 0.0f; }
  bool hasSpecular() const { return maxComponent(ks) > 0.0f; }
  bool hasMirror() const { return maxComponent(kr) > 0.0f; }

  /// Lambertian as lamps light it: (k_d / pi) cos(theta_i)^n_d. `n`, `wi` unit, on the
  /// same side. n_d = 1 is Lambert; n_d != 1 is the text's non-physical exponent (n_d < 1
  /// broader, > 1 narrower), for lamps' direct light only: evalCos (the BSDF every
  /// bounce and the radiosity solve use) keeps n_d = 1.
  Rgb diffuseCos(const Vec3& n, const Vec3& wi) const;
  /// The specular lobe f_s cos(theta_i), by `model`:
  /// BlinnPhong, with the halfway vector H = (wo + wi) / |wo + wi|:
  ///   Raw (the text's k_s (N.H)^n_s): k_s (N.H)^n_s / pi, with no cos(theta_i), so that
  ///   L = E_perp / pi [k_d (N.L) + k_s (N.H)^n_s]   (the text's lighting formula);
  ///   Energy: k_s (n_s + 8) / (8 pi) (N.H)^n_s cos(theta_i) (Blinn-Phong normalised).
  /// CookTorrance / TorranceSparrow: k_s F(wo.h) D(h) G / (4 cos_o) (microfacet.h), with
  ///   G the V-cavity term / Smith's height-correlated term.
  /// k_s is specularColor() in every model.
  Rgb specularCos(const Vec3& n, const Vec3& wo, const Vec3& wi) const;
  /// The highlight's colour: k_s, blended toward the object's colour by metal_tint.
  Rgb specularColor() const;

  // Sampling, for the path tracer. The non-delta part of the BSDF is Lambert (n_d = 1)
  // plus the specular lobe exactly as defined above (so in Raw mode it is the text's
  // non-physical lobe, f cos = k_s (N.H)^n_s / pi); the mirror k_r F is a delta lobe.

  bool hasNonDelta() const { return hasDiffuse() || hasSpecular(); }
  /// f cos(theta_i) of the non-delta lobes: (k_d / pi) cos(theta_i) + specularCos.
  Rgb evalCos(const Vec3& n, const Vec3& wo, const Vec3& wi) const;
  /// Probabilities of choosing the diffuse, Blinn-Phong and mirror lobes in sample(),
  /// proportional to the mean of k_d, specularColor() and k_r; they sum to 1 (or are all 0).
  void lobeProbabilities(float& pDiffuse, float& pSpecular, float& pMirror) const;
  /// Solid-angle density with which sample() draws wi through a non-delta lobe:
  /// p_d cos(theta_i) / pi + p_s p_BlinnPhong(wi | wo) (one-sample MIS over the lobes).
  float pdf(const Vec3& n, const Vec3& wo, const Vec3& wi) const;
  /// Draws a lobe with `uLobe`, then a direction with `u`: cosine-weighted for k_d,
  /// for k_s the halfway vector ~ cos^n_s(theta_h) (Blinn-Phong) or a microfacet normal
  /// (GGX: visible normals; Beckmann: D cos) reflected, the mirror direction for k_r. `n` is the shading
  /// normal on wo's side. Returns false when the sample carries nothing (below the surface, or an all-black
  /// material).
  bool sample(const Vec3& n, const Vec3& wo, float uLobe, Vec2 u, LobeSample& out) const;

  /// The specular (k_s) lobe alone, for methods that handle glossy reflection apart from
  /// the diffuse part (the hybrid pass): its own sampler's density (Blinn-Phong halfway
  /// ~ cos^n_s, GGX visible normals, Beckmann D cos, all reflected), and a sample with
  /// weight specularCos / specularPdf. False when nothing is reflected.
  float specularPdf(const Vec3& n, const Vec3& wo, const Vec3& wi) const;
  bool sampleSpecular(const Vec3& n, const Vec3& wo, Vec2 u, LobeSample& out) const;
  /// The specular sampler's direction (unnormalised; may lie below the surface).
  Vec3 specularDirection(const Vec3& n, const Vec3& wo, Vec2 u) const;
};

}  // namespace radray
