// Warps from the unit square to directions and points, each with its density: what
// the path tracer and the lobe samplers draw from. Local frames have +z as the normal.
#pragma once

#include <vector>

#include "core/math.h"

namespace radray {

/// Cosine-weighted hemisphere around +z (Malley's method: concentric disk, lifted).
/// Density p(w) = cos(theta) / pi per steradian.
Vec3 sampleCosineHemisphere(Vec2 u);
inline float cosineHemispherePdf(float cosTheta) { return cosTheta > 0.0f ? cosTheta * kInvPi : 0.0f; }

/// Uniform over the hemisphere z >= 0: p = 1 / (2 pi) per steradian.
Vec3 sampleUniformHemisphere(Vec2 u);
inline float uniformHemispherePdf() { return 0.5f * kInvPi; }

/// Uniform over the unit sphere: p = 1 / (4 pi) per steradian.
Vec3 sampleUniformSphere(Vec2 u);
inline float uniformSpherePdf() { return 0.25f * kInvPi; }

/// Shirley's concentric map of the square onto the unit disk (area-preserving up to a
/// constant: p = 1 / pi per unit area).
Vec2 sampleConcentricDisk(Vec2 u);

/// Uniform barycentrics (b0, b1, b2) over a triangle (Turk 1990: b0 = 1 - sqrt(u.x),
/// b1 = u.y sqrt(u.x)), the same warp PreparedScene::sampleAreaLight uses.
/// Density 1 / area per unit area.
Vec3 sampleUniformTriangle(Vec2 u);

/// Solid angle (sr) of the triangle with corners a, b, c seen from the origin (Van
/// Oosterom and Strackee 1983: tan(omega / 2) = |a . (b x c)| / (|a||b||c| + (a . b)|c|
/// + (a . c)|b| + (b . c)|a|)); the corners need not be unit.
double sphericalTriangleSolidAngle(const DVec3& a, const DVec3& b, const DVec3& c);

/// A direction uniform in solid angle over the spherical triangle with unit corners A,
/// B, C (Arvo 1995, "Stratified sampling of spherical triangles": u.x picks the
/// sub-triangle of area u.x times the whole, u.y the point along its arc from B), in
/// double precision. Density 1 / solid angle. `area`: the triangle's solid angle when the
/// caller has it (sphericalTriangleSolidAngle), else worked out. False when the
/// triangle is degenerate (zero area or a corner repeated).
bool sampleSphericalTriangle(const DVec3& A, const DVec3& B, const DVec3& C, Vec2 u, DVec3& dir,
                             double area = -1.0);

/// Blinn-Phong halfway vector around +z with density proportional to cos^n(theta_h):
/// cos(theta_h) = u.x^(1/(n+1)), p_h(h) = (n + 1) / (2 pi) cos^n(theta_h) per steradian.
Vec3 sampleBlinnPhongHalfway(Vec2 u, float exponent);
float blinnPhongHalfwayPdf(float cosThetaH, float exponent);
/// The density of wi = reflect(-wo, h) when h is drawn as above:
/// p(wi) = p_h(h) / (4 |wo . h|) (the reflection Jacobian; Walter et al. 2007, eq. 14).
/// All vectors in one frame whose +z is the normal; wo, wi unit.
float blinnPhongReflectedPdf(const Vec3& wo, const Vec3& wi, float exponent);

/// Frame helpers: local (+z = n) to world and back, with makeBasis's tangents.
Vec3 toWorld(const Vec3& local, const Vec3& n);
Vec3 toLocal(const Vec3& world, const Vec3& n);

/// Veach's power heuristic with beta = 2 for one sample of each of two strategies:
/// w_f = f^2 / (f^2 + g^2) (Veach 1997, eq. 9.13).
inline float powerHeuristic(float pdfF, float pdfG) {
  const float f = pdfF * pdfF, g = pdfG * pdfG;
  if (!(f > 0.0f)) return 0.0f;
  if (!std::isfinite(f)) return 1.0f;
  return f / (f + g);
}

/// A discrete distribution over n items with given non-negative weights.
class Distribution1D {
 public:
  Distribution1D() = default;
  explicit Distribution1D(const std::vector<float>& weights);
  size_t size() const { return mPmf.size(); }
  bool empty() const { return mPmf.empty(); }
  /// Picks an item with probability proportional to its weight; `pmf` is that probability.
  size_t sample(float u, float& pmf) const;
  float pmf(size_t i) const { return i < mPmf.size() ? mPmf[i] : 0.0f; }

 private:
  std::vector<float> mPmf;
  std::vector<float> mCdf;  ///< inclusive, ends at 1
};

}  // namespace radray
