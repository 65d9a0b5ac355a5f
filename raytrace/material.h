// The shared material model at run time: every method evaluates lobes here.
#pragma once

#include "core/math.h"
#include "core/scene_desc.h"

namespace radray {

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
};

}  // namespace radray
