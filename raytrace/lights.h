// Lamp sampling shared by every method that computes direct light.
#pragma once

#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"

namespace radray {

/// Light arriving at a surface point from one lamp sample.
struct LightSample {
  Vec3 wi{0.0f};         ///< unit direction toward the lamp
  Rgb irradiance{0.0f};  ///< E_perp: W/m^2 on a surface facing wi (Monte Carlo estimate for area lamps)
  Ray shadowRay;         ///< visibility test; the sample counts only if it is not occluded
  float pdf = 0.0f;      ///< area lamps: the density of wi per steradian (0 for the others)
};

/// Samples point, spot or directional lamp `light` as seen from `sp` (deterministic).
/// Point: E_perp = I / d^2 (I in W/sr). Directional: E_perp = the lamp's irradiance
/// (W/m^2), from -direction, no fall-off. Spot: I times its profile, 1 inside the
/// falloff (beam) half-angle, 0 outside the cutoff, between them a cubic Hermite in
/// cos(theta) (SpotFalloff::Smooth) or linear in theta (Linear, Mitsuba's spot).
/// Returns false when the lamp sends nothing there.
bool sampleLamp(const PointLight& light, const SurfacePoint& sp, LightSample& out);

/// How sampleAreaLamp draws a point on an area lamp as seen from a point.
enum class LampSampling {
  Area,        ///< uniformly by area: p(w) = d^2 / (|cos theta_y| A)
  SolidAngle,  ///< uniformly in the solid angle the lamp fills: p(w) = 1 / omega
};
/// The strategy at x: by solid angle for a flat lamp (AreaLight::planar) that fills at
/// least 3e-4 sr from x (below, area sampling is as good and cheaper), up to the whole
/// hemisphere right under it, where area sampling misses nearly all of its light;
/// else by area (also where x sees only a one-sided flat lamp's back).
LampSampling lampSamplingAt(const AreaLight& light, const PreparedScene& scene, const Vec3& x);

/// Samples area lamp `light` as seen from `sp` with the 2D sample `u`, by the strategy of
/// lampSamplingAt: E_perp = L_e(y) / p(w), L_e(y) the emission (map) at the point y
/// the direction reaches; out.pdf = p(w) per steradian. By area, u.x picks a triangle by
/// area; by solid angle, by its solid angle, then Arvo's warp within it; either way u's
/// stratification covers the whole lamp. Returns false when the sample sees the lamp's
/// back (one-sided emitters) or lies on the point itself.
bool sampleAreaLamp(const PreparedScene& scene, const AreaLight& light, const SurfacePoint& sp, Vec2 u,
                    LightSample& out);
/// The same with the strategy forced (tests; SolidAngle returns false where the lamp is
/// not flat or x sees none of its emitting side).
bool sampleAreaLamp(const PreparedScene& scene, const AreaLight& light, const SurfacePoint& sp, Vec2 u,
                    LampSampling strategy, LightSample& out);
/// The density per steradian with which sampleAreaLamp at x draws the direction to the
/// lamp point y (normal ny): the MIS weight of a material-sampled ray that reaches it.
float areaLampPdf(const PreparedScene& scene, const AreaLight& light, const Vec3& x, const Vec3& y,
                  const Vec3& ny);

/// What of the light along a shadow ray reaches its origin: 0 when an opaque surface is
/// in the way (a refracting dielectric too: it bends the light away), else the product,
/// over the thin glass panes it crosses, of their transmittance (1 - R'(cos)) times
/// their tint. A pane passes light undeviated, so light can be sampled through it,
/// which is how a lamp or the sky lights a room through a window in every method.
/// Rgb(1) when nothing is in the way; one occlusion query when the scene has no pane.
Rgb shadowTransmittance(const PreparedScene& scene, const Ray& shadowRay);
/// Irradiance at `sp` on a plane of unit normal `n` straight from the point, spot and
/// directional lamps (sampleLamp), each shadow-tested through panes; `shadowRays`
/// counts the rays cast.
Rgb pointLampsIrradiance(const PreparedScene& scene, const SurfacePoint& sp, const Vec3& n,
                         uint64_t& shadowRays);
/// The first surface along `ray` that is not a thin pane: true and `hit` when there is
/// one, and `transmittance` the panes' product before it (as above; Rgb(1) when none).
bool intersectThroughPanes(const PreparedScene& scene, Ray ray, Hit& hit, Rgb& transmittance);

}  // namespace radray
