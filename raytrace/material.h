// The shared material model at run time: every method evaluates lobes here.
#pragma once

#include "core/math.h"
#include "core/scene_desc.h"

namespace radray {

/// One direction drawn from a material's lobes (Material::sample).
struct LobeSample {
  Vec3 wi{0.0f};       ///< unit direction the light arrives from
  Rgb weight{0.0f};    ///< f cos(theta_i) / pdf: the factor the path's throughput takes
  float pdf = 0.0f;    ///< solid-angle density over all non-delta lobes (for MIS); for the
                       ///< mirror, the probability of having chosen it
  bool delta = false;  ///< the perfect mirror: no density, no next-event estimation through it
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

  static Material fromDesc(const MaterialDesc& d);

  bool hasDiffuse() const { return maxComponent(kd) > 0.0f; }
  bool hasSpecular() const { return maxComponent(ks) > 0.0f; }
  bool hasMirror() const { return maxComponent(kr) > 0.0f; }

  /// Lambertian: (k_d / pi) cos(theta_i). `n`, `wi` unit, on the same side.
  Rgb diffuseCos(const Vec3& n, const Vec3& wi) const;
  /// Blinn-Phong with the halfway vector H = (wo + wi) / |wo + wi|.
  /// Raw (the text's k_s (N.H)^n_s): k_s (N.H)^n_s / pi, with no cos(theta_i), so that
  ///   L = E_perp / pi [k_d (N.L) + k_s (N.H)^n_s]   (the text's lighting formula).
  /// Energy: k_s (n_s + 8) / (8 pi) (N.H)^n_s cos(theta_i) (Blinn-Phong normalised).
  Rgb specularCos(const Vec3& n, const Vec3& wo, const Vec3& wi) const;
  /// The highlight's colour: k_s, blended toward the object's colour by metal_tint.
  Rgb specularColor() const;

  // Sampling, for the path tracer. The non-delta part of the BSDF is the sum of the
  // two lobes above exactly as they are defined (so in Raw mode it is the text's
  // non-physical lobe, f cos = k_s (N.H)^n_s / pi); the mirror k_r is a delta lobe.

  bool hasNonDelta() const { return hasDiffuse() || hasSpecular(); }
  /// f cos(theta_i) of the non-delta lobes: diffuseCos + specularCos.
  Rgb evalCos(const Vec3& n, const Vec3& wo, const Vec3& wi) const;
  /// Probabilities of choosing the diffuse, Blinn-Phong and mirror lobes in sample(),
  /// proportional to the mean of k_d, specularColor() and k_r; they sum to 1 (or are all 0).
  void lobeProbabilities(float& pDiffuse, float& pSpecular, float& pMirror) const;
  /// Solid-angle density with which sample() draws wi through a non-delta lobe:
  /// p_d cos(theta_i) / pi + p_s p_BlinnPhong(wi | wo) (one-sample MIS over the lobes).
  float pdf(const Vec3& n, const Vec3& wo, const Vec3& wi) const;
  /// Draws a lobe with `uLobe`, then a direction with `u`: cosine-weighted for k_d,
  /// the halfway vector ~ cos^n_s(theta_h) reflected for k_s, the mirror direction for
  /// k_r. `n` is the shading normal on wo's side. Returns false when the sample carries
  /// nothing (below the surface, or an all-black material).
  bool sample(const Vec3& n, const Vec3& wo, float uLobe, Vec2 u, LobeSample& out) const;
};

}  // namespace radray
