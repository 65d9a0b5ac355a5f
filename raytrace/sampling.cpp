#include "raytrace/sampling.h"

#include <algorithm>
#include <cmath>

namespace radray {

Vec2 sampleConcentricDisk(Vec2 u) {
  // Shirley and Chiu 1997, in pbrt-v3's form (sec. 13.6.2).
  const Vec2 o = 2.0f * u - Vec2(1.0f);
  if (o.x == 0.0f && o.y == 0.0f) return Vec2(0.0f);
  float r, theta;
  if (std::abs(o.x) > std::abs(o.y)) {
    r = o.x;
    theta = 0.25f * kPi * (o.y / o.x);
  } else {
    r = o.y;
    theta = 0.5f * kPi - 0.25f * kPi * (o.x / o.y);
  }
  return r * Vec2(std::cos(theta), std::sin(theta));
}

Vec3 sampleCosineHemisphere(Vec2 u) {
  const Vec2 d = sampleConcentricDisk(u);
  const float z = std::sqrt(std::max(0.0f, 1.0f - d.x * d.x - d.y * d.y));
  return Vec3(d.x, d.y, z);
}

Vec3 sampleUniformHemisphere(Vec2 u) {
  const float z = u.x;
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  const float phi = 2.0f * kPi * u.y;
  return Vec3(r * std::cos(phi), r * std::sin(phi), z);
}

Vec3 sampleUniformSphere(Vec2 u) {
  const float z = 1.0f - 2.0f * u.x;
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  const float phi = 2.0f * kPi * u.y;
  return Vec3(r * std::cos(phi), r * std::sin(phi), z);
}

Vec3 sampleUniformTriangle(Vec2 u) {
  const float su = std::sqrt(u.x);
  const float b0 = 1.0f - su, b1 = u.y * su;
  return Vec3(b0, b1, 1.0f - b0 - b1);
}

Vec3 sampleBlinnPhongHalfway(Vec2 u, float exponent) {
  const float cosT = std::pow(u.x, 1.0f / (exponent + 1.0f));
  const float sinT = std::sqrt(std::max(0.0f, 1.0f - cosT * cosT));
  const float phi = 2.0f * kPi * u.y;
  return Vec3(sinT * std::cos(phi), sinT * std::sin(phi), cosT);
}

float blinnPhongHalfwayPdf(float cosThetaH, float exponent) {
  if (cosThetaH <= 0.0f) return 0.0f;
  return (exponent + 1.0f) * 0.5f * kInvPi * std::pow(cosThetaH, exponent);
}

float blinnPhongReflectedPdf(const Vec3& wo, const Vec3& wi, float exponent) {
  const Vec3 hs = wo + wi;
  const float hl = glm::length(hs);
  if (!(hl > 0.0f)) return 0.0f;
  // The halfway vector on the normal's side (h and -h reflect wo to the same wi).
  const Vec3 h = hs.z >= 0.0f ? hs / hl : -hs / hl;
  const float oh = std::abs(glm::dot(wo, h));
  if (!(oh > 0.0f)) return 0.0f;
  return blinnPhongHalfwayPdf(h.z, exponent) / (4.0f * oh);
}

Vec3 toWorld(const Vec3& local, const Vec3& n) {
  Vec3 t, b;
  makeBasis(n, t, b);
  return local.x * t + local.y * b + local.z * n;
}

Vec3 toLocal(const Vec3& world, const Vec3& n) {
  Vec3 t, b;
  makeBasis(n, t, b);
  return Vec3(glm::dot(world, t), glm::dot(world, b), glm::dot(world, n));
}

Distribution1D::Distribution1D(const std::vector<float>& weights) {
  double total = 0.0;
  for (float w : weights) total += std::max(0.0f, w);
  mPmf.resize(weights.size());
  mCdf.resize(weights.size());
  double acc = 0.0;
  for (size_t i = 0; i < weights.size(); ++i) {
    const double w = total > 0.0 ? std::max(0.0f, weights[i]) / total : 1.0 / weights.size();
    mPmf[i] = static_cast<float>(w);
    acc += w;
    mCdf[i] = static_cast<float>(acc);
  }
  if (!mCdf.empty()) mCdf.back() = 1.0f;
}

size_t Distribution1D::sample(float u, float& pmf) const {
  auto it = std::upper_bound(mCdf.begin(), mCdf.end(), u);
  size_t i = std::min<size_t>(static_cast<size_t>(it - mCdf.begin()), mCdf.size() - 1);
  while (i > 0 && mPmf[i] == 0.0f) --i;  // never pick a zero-weight item at a boundary
  pmf = mPmf[i];
  return i;
}

double sphericalTriangleSolidAngle(const DVec3& a, const DVec3& b, const DVec3& c) {
  const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
  const double num = std::abs(glm::dot(a, glm::cross(b, c)));
  const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(a, c) * lb + glm::dot(b, c) * la;
  double omega = 2.0 * std::atan2(num, den);
  if (omega < 0.0) omega += 2.0 * M_PI;  // den < 0: the triangle spans more than a hemisphere's worth
  return omega;
}

bool sampleSphericalTriangle(const DVec3& A, const DVec3& B, const DVec3& C, Vec2 u, DVec3& dir,
                             double area) {
  auto unit = [](const DVec3& v, DVec3& out) {
    const double l = glm::length(v);
    if (!(l > 1e-300)) return false;
    out = v / l;
    return true;
  };
  // The angle alpha at A, between the great circles A B and A C, by its cosine and sine.
  DVec3 nAB, nAC;
  if (!unit(glm::cross(A, B), nAB) || !unit(glm::cross(A, C), nAC)) return false;
  const double cosAlpha = glm::clamp(glm::dot(nAB, nAC), -1.0, 1.0);
  const double sinAlpha = std::sqrt(std::max(0.0, 1.0 - cosAlpha * cosAlpha));
  if (!(area >= 0.0)) area = sphericalTriangleSolidAngle(A, B, C);
  if (!(area > 0.0) || !(sinAlpha > 0.0)) return false;
  // The sub-triangle A B C' of area u.x * area: C' on the arc A C at cos b' = q (Arvo's
  // eq. 7 and 8), with sin and cos of (area' - alpha) expanded.
  const double areaHat = double(u.x) * area;
  const double sinH = std::sin(areaHat), cosH = std::cos(areaHat);
  const double s = sinH * cosAlpha - cosH * sinAlpha, t = cosH * cosAlpha + sinH * sinAlpha;
  const double cosC = glm::dot(A, B);
  const double uu = t - cosAlpha, vv = s + sinAlpha * cosC;
  const double den = (vv * s + uu * t) * sinAlpha;
  double q = den != 0.0 ? ((vv * t - uu * s) * cosAlpha - vv) / den : 1.0;
  q = glm::clamp(q, -1.0, 1.0);
  DVec3 perpCA;
  if (!unit(C - glm::dot(C, A) * A, perpCA)) return false;
  const DVec3 cHat = q * A + std::sqrt(std::max(0.0, 1.0 - q * q)) * perpCA;
  // A point on the arc from B to C', uniform in the sub-triangle's added area.
  const double z = 1.0 - double(u.y) * (1.0 - glm::dot(cHat, B));
  DVec3 perpCB;
  if (!unit(cHat - glm::dot(cHat, B) * B, perpCB)) {
    dir = B;  // C' = B: the arc is a point
    return true;
  }
  dir = z * B + std::sqrt(std::max(0.0, 1.0 - z * z)) * perpCB;
  return true;
}

}  // namespace radray
