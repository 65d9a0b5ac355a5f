// Lamp sampling shared by every method that computes direct light.
#pragma once

#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"

namespace radray {

/// Light arriving at a surface point from one lamp sample.
struct LightSample {
  Vec3 wi{0.0f};           ///< unit direction toward the lamp
  Rgb irradiance{0.0f};    ///< E_perp: W/m^2 on a surface facing wi (Monte Carlo estimate for area lamps)
  Ray shadowRay;           ///< visibility test; the sample counts only if it is not occluded
};

/// Samples point, spot or directional lamp `light` as seen from `sp` (deterministic).
/// Point: E_perp = I / d^2 (I in W/sr). Directional: E_perp = the lamp's irradiance
/// (W/m^2), from -direction, no fall-off. Spot: I times its profile, 1 inside the
/// falloff (beam) half-angle, 0 outside the cutoff, between them a cubic Hermite in
/// cos(theta) (SpotFalloff::Smooth) or linear in theta (Linear, Mitsuba's spot).
/// Returns false when the lamp sends nothing there.
bool sampleLamp(const PointLight& light, const SurfacePoint& sp, LightSample& out);

/// Samples area lamp `light` uniformly by area with the 2D sample `u`.
/// E_perp = L_e(y) |cos theta_y| / (d^2 pdf_A), L_e(y) the emission (map) at the sampled point y. Returns false when the sample sees the
/// lamp's back (one-sided emitters) or lies on the point itself.
bool sampleAreaLamp(const PreparedScene& scene, const AreaLight& light, const SurfacePoint& sp,
                    Vec2 u, LightSample& out);

}  // namespace radray
