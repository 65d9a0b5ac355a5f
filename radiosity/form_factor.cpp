#include "radiosity/form_factor.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "raytrace/lights.h"
#include "raytrace/sampler.h"

namespace radray {

namespace {

constexpr double kTwoPi = 6.283185307179586476925;

TriangleRule makeRule(int points) {
  TriangleRule r;
  auto add3 = [&](double a, double b, double w) {  // (a, b, b) and its permutations
    r.points.emplace_back(a, b, b);
    r.points.emplace_back(b, a, b);
    r.points.emplace_back(b, b, a);
    for (int i = 0; i < 3; ++i) r.weights.push_back(w);
  };
  switch (points) {
    case 1:
      r.points.emplace_back(1.0 / 3, 1.0 / 3, 1.0 / 3);
      r.weights.push_back(1.0);
      break;
    case 3:
      add3(2.0 / 3, 1.0 / 6, 1.0 / 3);
      break;
    case 6:  // Dunavant degree 4
      add3(1.0 - 2 * 0.445948490915965, 0.445948490915965, 0.223381589678011);
      add3(1.0 - 2 * 0.091576213509771, 0.091576213509771, 0.109951743655322);
      break;
    default:  // 7: Dunavant degree 5
      r.points.emplace_back(1.0 / 3, 1.0 / 3, 1.0 / 3);
      r.weights.push_back(0.225);
      add3(0.059715871789770, 0.470142064105115, 0.132394152788506);
      add3(0.797426985353087, 0.101286507323456, 0.125939180544827);
      break;
  }
  return r;
}

}  // namespace

const TriangleRule& triangleRule(int points) {
  static const TriangleRule r1 = makeRule(1), r3 = makeRule(3), r6 = makeRule(6), r7 = makeRule(7);
  switch (points) {
    case 1:
      return r1;
    case 3:
      return r3;
    case 6:
      return r6;
    default:
      return r7;
  }
}

double pointPolygonFormFactor(const DVec3& x, const DVec3& n, const DVec3* verts, int count) {
  // Clip to the half space dot(n, v - x) >= 0 (Sutherland-Hodgman), relative to x.
  std::array<DVec3, 24> small{};
  std::vector<DVec3> large;
  DVec3* r = small.data();
  if (count + 1 > static_cast<int>(small.size())) {
    large.resize(static_cast<size_t>(count) * 2);
    r = large.data();
  }
  int m = 0;
  for (int k = 0; k < count; ++k) {
    const DVec3 a = verts[k] - x, b = verts[(k + 1) % count] - x;
    const double ha = glm::dot(n, a), hb = glm::dot(n, b);
    if (ha >= 0.0) r[m++] = a;
    if ((ha >= 0.0) != (hb >= 0.0)) {
      const double t = ha / (ha - hb);
      r[m++] = a + t * (b - a);
    }
  }
  if (m < 3) return 0.0;
  double sum = 0.0;
  for (int k = 0; k < m; ++k) {
    const DVec3& a = r[k];
    const DVec3& b = r[(k + 1) % m];
    const DVec3 c = glm::cross(a, b);
    const double cl = glm::length(c);
    if (!(cl > 0.0)) continue;  // degenerate edge (or x on the contour): contributes nothing
    const double gamma = std::atan2(cl, glm::dot(a, b));
    sum += gamma * glm::dot(n, c) / cl;
  }
  return std::abs(sum) / kTwoPi;
}

double triangleToPolygonFormFactor(const DVec3 recv[3], const DVec3& n, const DVec3* src, int count,
                                   int rulePoints, int subdivisions) {
  const TriangleRule& rule = triangleRule(rulePoints);
  // Walk the 4^subdivisions midpoint sub-triangles (equal areas, so plain averaging).
  struct Tri {
    DVec3 p[3];
  };
  std::vector<Tri> tris{{{recv[0], recv[1], recv[2]}}};
  for (int s = 0; s < subdivisions; ++s) {
    std::vector<Tri> next;
    next.reserve(tris.size() * 4);
    for (const Tri& t : tris) {
      const DVec3 m01 = 0.5 * (t.p[0] + t.p[1]), m12 = 0.5 * (t.p[1] + t.p[2]), m20 = 0.5 * (t.p[2] + t.p[0]);
      next.push_back({{t.p[0], m01, m20}});
      next.push_back({{m01, t.p[1], m12}});
      next.push_back({{m20, m12, t.p[2]}});
      next.push_back({{m01, m12, m20}});
    }
    tris.swap(next);
  }
  double f = 0.0;
  for (const Tri& t : tris)
    for (size_t q = 0; q < rule.points.size(); ++q) {
      const glm::dvec3& l = rule.points[q];
      const DVec3 x = l.x * t.p[0] + l.y * t.p[1] + l.z * t.p[2];
      f += rule.weights[q] * pointPolygonFormFactor(x, n, src, count);
    }
  return f / static_cast<double>(tris.size());
}

float paneVisibility(const PreparedScene& scene, const Ray& shadowRay) {
  return meanComponent(shadowTransmittance(scene, shadowRay));
}

SurfacePoint nodeSurfacePoint(const PreparedScene& scene, const ElementNode& n, const glm::dvec3& l) {
  const glm::dvec2 b =
      l.x * glm::dvec2(n.bary[0]) + l.y * glm::dvec2(n.bary[1]) + l.z * glm::dvec2(n.bary[2]);
  return scene.surfacePoint(n.shape, n.prim, Vec2(b));
}

FormFactorEstimator::FormFactorEstimator(const PreparedScene& scene, const ElementMesh& mesh,
                                         const FormFactorOptions& options)
    : mScene(scene), mMesh(mesh), mOptions(options) {
  mGrid = options.raysPerPoint <= 0
              ? 0
              : static_cast<int>(std::ceil(std::sqrt(double(options.raysPerPoint)) - 1e-9));
}

bool FormFactorEstimator::mayInteract(int32_t recv, int recvSide, int32_t src, int srcSide) const {
  if (recv == src) return false;
  const ElementNode& a = mMesh.node(recv);
  const ElementNode& b = mMesh.node(src);
  const Vec3 na = recvSide ? -a.n : a.n, nb = srcSide ? -b.n : b.n;
  // Some corner of each strictly in front of the other's plane (relative to its size).
  auto anyInFront = [](const ElementNode& e, const Vec3& ne, const ElementNode& o) {
    const double scale = 1e-6 * std::sqrt(static_cast<double>(e.area) + o.area);
    for (int k = 0; k < 3; ++k)
      if (glm::dot(DVec3(ne), DVec3(o.p[k]) - DVec3(e.p[0])) > scale) return true;
    return false;
  };
  return anyInFront(a, na, b) && anyInFront(b, nb, a);
}

FormFactorSample FormFactorEstimator::estimate(int32_t recv, int recvSide, int32_t src, int srcSide) const {
  return run(recv, recvSide, src, srcSide, mGrid > 0, true);
}

FormFactorSample FormFactorEstimator::estimate(int32_t recv, int recvSide, int32_t src, int srcSide,
                                               double raysPerUnitF) const {
  return run(recv, recvSide, src, srcSide, mGrid > 0, true, raysPerUnitF);
}

FormFactorSample FormFactorEstimator::estimateUnoccluded(int32_t recv, int recvSide, int32_t src,
                                                         int srcSide) const {
  return run(recv, recvSide, src, srcSide, false, false);
}

int FormFactorEstimator::gridFor(double unoccluded, double raysPerUnitF) const {
  const double want = raysPerUnitF > 0.0 ? std::ceil(unoccluded * raysPerUnitF) : double(mGrid);
  return !(want < double(mGrid)) ? mGrid : std::max(1, static_cast<int>(want));  // NaN: all of them
}

FormFactorSample FormFactorEstimator::run(int32_t recv, int recvSide, int32_t src, int srcSide,
                                          bool visibility, bool link, double raysPerUnitF) const {
  FormFactorSample out;
  if (recv == src) return out;
  const ElementNode& r = mMesh.node(recv);
  const ElementNode& s = mMesh.node(src);
  const DVec3 nr = DVec3(recvSide ? -r.n : r.n);
  const DVec3 ns = DVec3(srcSide ? -s.n : s.n);
  const DVec3 sv[3] = {DVec3(s.p[0]), DVec3(s.p[1]), DVec3(s.p[2])};
  const DVec3 rv[3] = {DVec3(r.p[0]), DVec3(r.p[1]), DVec3(r.p[2])};
  const TriangleRule& rule = triangleRule(mOptions.rulePoints);
  double fmin = std::numeric_limits<double>::infinity(), fmax = 0.0;
  int passedAll = 0, castAll = 0;
  constexpr size_t kMaxRule = 16;
  double fqs[kMaxRule];
  double fine7 = -1.0;
  if (rule.points.size() > kMaxRule) throw std::logic_error("triangle rule with more than 16 points");
  // Lambert's formula at receiver point l (barycentric); 0 unless the source side faces
  // it (the point strictly in front of the source's plane).
  auto lambertAt = [&](const glm::dvec3& l) {
    const DVec3 x = l.x * rv[0] + l.y * rv[1] + l.z * rv[2];
    return glm::dot(x - sv[0], ns) > 0.0 ? pointPolygonFormFactor(x, nr, sv, 3) : 0.0;
  };
  for (size_t q = 0; q < rule.points.size(); ++q) {
    const double fq = lambertAt(rule.points[q]);
    fqs[q] = fq;
    fmin = std::min(fmin, fq);
    fmax = std::max(fmax, fq);
    out.unoccluded += rule.weights[q] * fq;
  }
  // The transfer a link carries: its unoccluded part by the 7-point rule (degree 5),
  // its visible fraction from the rule points' rays (below). Lambert's formula rises
  // steeply toward a near source, so the 3-point rule is low there (2.7 % for two equal
  // right triangles meeting at a right angle), and by the same fraction at every level:
  // a receiver's links to near sources at its own level and to the rest at its
  // ancestors' then sum to less than its hemisphere (0.992 of it, area-weighted, in a
  // closed box lit by a lamp at the default bound: 0.8 % of each bounce lost). The
  // 3-point values still decide the refinement (estimateUnoccluded, spread). One rule
  // for all of a receiver's links keeps a closed box's row sums exactly 1.
  if (link && out.unoccluded > 0.0 && rule.points.size() < 7) {
    const TriangleRule& fine = triangleRule(7);
    fine7 = 0.0;
    for (size_t q = 0; q < fine.points.size(); ++q) fine7 += fine.weights[q] * lambertAt(fine.points[q]);
  }
  // The stratification grid: all of raysPerPoint, or as many as the transfer needs.
  const int grid = mGrid > 0 ? gridFor(out.unoccluded, raysPerUnitF) : 0;
  // Draws with kernel 0 (source points behind x's tangent plane) cast no ray; a smaller
  // grid gets as many draws as the full one had before x counts as seeing nothing.
  const int rounds = grid > 0 ? 4 * (mGrid * mGrid) / (grid * grid) : 0;
  if (visibility) out.grid = grid;
  for (size_t q = 0; q < rule.points.size(); ++q) {
    const glm::dvec3& l = rule.points[q];
    const DVec3 x = l.x * rv[0] + l.y * rv[1] + l.z * rv[2];
    const double fq = fqs[q];
    if (fq <= 0.0) continue;
    if (!visibility) {
      out.f += rule.weights[q] * fq;
      continue;
    }
    const SurfacePoint xp = nodeSurfacePoint(mScene, r, l);
    // Stratified jittered points on the source triangle (Turk's sqrt warp per stratum).
    Pcg32 rng(hashCombine(mOptions.seed, hashCombine(static_cast<uint64_t>(recv) * 2 + recvSide,
                                                     static_cast<uint64_t>(src) * 2 + srcSide)),
              q);
    // Each ray is weighted by the point-to-area kernel cos_x cos_y / r^2 at its source
    // point (a ratio estimator of the kernel-weighted visible fraction): an occluder
    // hiding the part of the source that matters most then counts as much as it should.
    // Source points behind the receiver's tangent plane (or seeing the source's back)
    // have kernel 0 and say nothing about this point's visibility; when a whole round of
    // them does, draw up to three more rounds, and count the point as occluded if the
    // visible part is still missed (it is a sliver: its F_q is tiny).
    int passed = 0, cast = 0;
    double wPassed = 0.0, wAll = 0.0;
    for (int round = 0; round < rounds && wAll == 0.0; ++round)
      for (int gy = 0; gy < grid; ++gy)
        for (int gx = 0; gx < grid; ++gx) {
          const Vec2 u = rng.next2D();
          const double u1 = (gx + u.x) / grid, u2 = (gy + u.y) / grid;
          const double su = std::sqrt(u1);
          const glm::dvec3 ls(1.0 - su, u2 * su, su * (1.0 - u2));
          const DVec3 y = ls.x * sv[0] + ls.y * sv[1] + ls.z * sv[2];
          const DVec3 dxy = y - x;
          const double r2 = glm::dot(dxy, dxy);
          const double k =
              r2 > 0.0 ? std::max(0.0, glm::dot(nr, dxy)) * std::max(0.0, -glm::dot(ns, dxy)) / (r2 * r2)
                       : 0.0;
          if (!(k > 0.0)) continue;  // no ray needed
          const SurfacePoint yp = nodeSurfacePoint(mScene, s, ls);
          const Vec3 target = offsetRayOrigin(yp.p, yp.pError, yp.ng, xp.p - yp.p);
          ++cast;
          wAll += k;
          Ray shadow = spawnRayTo(xp, target);
          shadow.tMax = 1.0f;  // target is already off the source: stopping 1e-4 short lets rays pass under
                               // an occluder standing on it
          if (const float t = paneVisibility(mScene, shadow); t > 0.0f) ++passed, wPassed += k * t;
        }
    out.rays += static_cast<uint32_t>(cast);
    passedAll += passed;
    castAll += cast;
    const double vis = wAll > 0.0 ? wPassed / wAll : 0.0;
    out.f += rule.weights[q] * fq * vis;
  }
  out.spread = fmax > 0.0 ? fmax - fmin : 0.0;
  out.partial = passedAll > 0 && passedAll < castAll;
  if (fine7 >= 0.0) {  // the rule points' visible fraction of the 7-point transfer
    out.f = out.f / out.unoccluded * fine7;
    out.unoccluded = fine7;
  }
  return out;
}

}  // namespace radray
