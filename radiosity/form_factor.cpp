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

// ---------------------------------------------------------------------------------------
// Extended form factors through planar mirrors (virtual images).

namespace radray {

namespace {

/// A small convex polygon for Sutherland-Hodgman clipping.
struct Poly {
  std::array<DVec3, 40> v;
  int n = 0;
};

/// Keeps the part of `p` with dot(e, v - o) >= 0.
void clipHalfSpace(Poly& p, const DVec3& e, const DVec3& o) {
  if (p.n == 0) return;
  Poly out;
  for (int k = 0; k < p.n && out.n + 2 <= static_cast<int>(out.v.size()); ++k) {
    const DVec3& a = p.v[k];
    const DVec3& b = p.v[(k + 1) % p.n];
    const double ha = glm::dot(e, a - o), hb = glm::dot(e, b - o);
    if (ha >= 0.0) out.v[out.n++] = a;
    if ((ha >= 0.0) != (hb >= 0.0)) out.v[out.n++] = a + (ha / (ha - hb)) * (b - a);
  }
  p = out.n >= 3 ? out : Poly{};
}

/// Reflection in the plane through `o` with unit normal `n`, as an affine map.
glm::dmat3 reflectionMatrix(const DVec3& n) { return glm::dmat3(1.0) - 2.0 * glm::outerProduct(n, n); }

bool someVertexInFront(const DVec3* verts, int count, const DVec3& n, const DVec3& o, double eps) {
  for (int k = 0; k < count; ++k)
    if (glm::dot(n, verts[k] - o) > eps) return true;
  return false;
}

}  // namespace

SpecularImages::SpecularImages(const PreparedScene& scene, int maxBounces, size_t maxChains) : mScene(scene) {
  if (maxBounces <= 0) return;
  // Nothing to image without lamps or emitters (the sky through mirrors is followed by
  // the sources' rays, not imaged): no facets, and no warning that some were cut.
  if (scene.lights.empty() && scene.areaLights.empty()) return;
  mPlaneOf.resize(scene.shapes.size());
  // Facets: each triangle of a mirror shape, per reflective side.
  int planes = 0;
  for (uint32_t s = 0; s < scene.shapes.size(); ++s) {
    const PreparedShape& sh = scene.shapes[s];
    const Material& m = scene.materials[static_cast<size_t>(sh.material)];
    if (!m.hasMirror() || m.reflectionMap || sh.indices.empty())
      continue;  // a reflection map shows its image, not the scene
    // Curved (vertex normals off the face normal): the facets' images are not what the
    // ray pass reflects (it reflects about the shading normal).
    bool curved = false;
    for (uint32_t t = 0; t < sh.indices.size() && !curved && !sh.normals.empty(); ++t) {
      const UVec3 tri = sh.indices[t];
      for (uint32_t v : {tri.x, tri.y, tri.z})
        curved |= std::abs(glm::dot(sh.normals[v], sh.faceNormals[t])) < 0.99996f;  // 0.5 degrees
    }
    if (curved) {
      ++mCurvedShapes;
      continue;
    }
    if (mFacets.size() + sh.indices.size() * (m.twoSided ? 2 : 1) > maxChains) {
      mTruncated = true;  // too many facets to image at every sample point
      continue;
    }
    mPlaneOf[s].assign(sh.indices.size(), -1);
    std::vector<std::pair<DVec3, double>> shapePlanes;  // (normal, offset) seen so far, with their ids
    std::vector<int> shapePlaneIds;
    for (uint32_t t = 0; t < sh.indices.size(); ++t) {
      Facet f;
      f.shape = s;
      f.prim = t;
      const UVec3 tri = sh.indices[t];
      f.p[0] = DVec3(sh.positions[tri.x]), f.p[1] = DVec3(sh.positions[tri.y]),
      f.p[2] = DVec3(sh.positions[tri.z]);
      f.n = DVec3(sh.faceNormals[t]);
      const double scale = std::max({glm::length(f.p[1] - f.p[0]), glm::length(f.p[2] - f.p[0]), 1e-30});
      const double off = glm::dot(f.n, f.p[0]);
      int id = -1;
      for (size_t k = 0; k < shapePlanes.size(); ++k)
        if (glm::dot(shapePlanes[k].first, f.n) > 1.0 - 1e-6 &&
            std::abs(shapePlanes[k].second - off) < 1e-5 * scale)
          id = shapePlaneIds[k];
      if (id < 0) {
        id = planes++;
        shapePlanes.emplace_back(f.n, off);
        shapePlaneIds.push_back(id);
      }
      f.plane = id;
      mPlaneOf[s][t] = id;
      mFacets.push_back(f);
      if (m.twoSided) {
        f.n = -f.n;
        mFacets.push_back(f);
      }
    }
  }
  if (mFacets.empty()) return;
  for (const AreaLight& al : scene.areaLights) {
    const PreparedShape& sh = scene.shapes[al.shape];
    for (uint32_t t = 0; t < sh.indices.size(); ++t) {
      Emitter e;
      e.shape = al.shape;
      e.prim = t;
      const UVec3 tri = sh.indices[t];
      e.p[0] = DVec3(sh.positions[tri.x]), e.p[1] = DVec3(sh.positions[tri.y]),
      e.p[2] = DVec3(sh.positions[tri.z]);
      e.n = DVec3(sh.faceNormals[t]);
      const Vec2 whole[3] = {Vec2(0.0f), Vec2(1.0f, 0.0f), Vec2(0.0f, 1.0f)};
      e.radiance = scene.meanEmission(al.shape, t, whole);  // an emission map: its mean over the triangle
      e.twoSided = sh.emitTwoSided;
      mEmitters.push_back(e);
    }
  }
  // Chains, breadth first: extend each chain of length k by every facet f with
  // f partly in front of the last facet and the last partly in front of f.
  auto eps = [](const Facet& f) {
    return 1e-7 * (glm::length(f.p[1] - f.p[0]) + glm::length(f.p[2] - f.p[0]));
  };
  std::vector<std::vector<int>> level;
  for (int f = 0; f < static_cast<int>(mFacets.size()); ++f) level.push_back({f});
  std::vector<std::vector<int>> all = level;
  for (int depth = 2; depth <= maxBounces && !level.empty(); ++depth) {
    std::vector<std::vector<int>> next;
    for (const std::vector<int>& c : level) {
      const Facet& last = mFacets[static_cast<size_t>(c.back())];
      for (int f = 0; f < static_cast<int>(mFacets.size()); ++f) {
        const Facet& g = mFacets[static_cast<size_t>(f)];
        if (g.plane == last.plane) continue;
        if (!someVertexInFront(g.p, 3, last.n, last.p[0], eps(last)) ||
            !someVertexInFront(last.p, 3, g.n, g.p[0], eps(g)))
          continue;
        if (all.size() + next.size() >= maxChains) {
          mTruncated = true;
          break;
        }
        std::vector<int> e = c;
        e.push_back(f);
        next.push_back(std::move(e));
      }
    }
    all.insert(all.end(), next.begin(), next.end());
    level.swap(next);
  }
  for (const std::vector<int>& ids : all) {
    Chain c;
    c.facets = ids;
    // Images of the facets: f_j under R_1 ... R_{j-1}; the composite maps.
    Affine m;  // R_1 ... R_{j-1} so far
    for (int id : ids) {
      const Facet& f = mFacets[static_cast<size_t>(id)];
      for (int k = 0; k < 3; ++k) c.imageFacets.push_back(m.point(f.p[k]));
      c.imageNormals.push_back(glm::normalize(m.vector(f.n)));
      // m <- m R_f, with R_f(y) = Q (y - o) + o = Q y + (o - Q o).
      const glm::dmat3 q = reflectionMatrix(f.n);
      const DVec3 b = f.p[0] - q * f.p[0];
      m.b = m.a * b + m.b;
      m.a = m.a * q;
    }
    c.toImage = m;
    c.toReal.a = glm::inverse(m.a);
    c.toReal.b = -(c.toReal.a * m.b);
    const Facet& last = mFacets[static_cast<size_t>(ids.back())];
    // Sources in front of the last facet, facing it.
    for (int e = 0; e < static_cast<int>(mEmitters.size()); ++e) {
      const Emitter& em = mEmitters[static_cast<size_t>(e)];
      if (!someVertexInFront(em.p, 3, last.n, last.p[0], eps(last))) continue;
      if (!em.twoSided && !someVertexInFront(last.p, 3, em.n, em.p[0], eps(last))) continue;
      EmitterImage im;
      im.emitter = e;
      for (int k = 0; k < 3; ++k) im.v[k] = m.point(em.p[k]);
      im.n = glm::normalize(m.vector(em.n));
      c.emitters.push_back(im);
    }
    for (int l = 0; l < static_cast<int>(scene.lights.size()); ++l) {
      const PointLight& lamp = scene.lights[static_cast<size_t>(l)];
      if (lamp.type == LightType::Directional) {
        if (!(glm::dot(-DVec3(lamp.direction), last.n) > 0.0)) continue;
      } else if (!(glm::dot(DVec3(lamp.position) - last.p[0], last.n) > 0.0)) {
        continue;
      }
      LampImage im;
      im.lamp = l;
      im.light = lamp;
      im.light.position = Vec3(m.point(DVec3(lamp.position)));
      im.light.direction = Vec3(glm::normalize(m.vector(DVec3(lamp.direction))));
      c.lamps.push_back(im);
    }
    if (!c.emitters.empty() || !c.lamps.empty()) mChains.push_back(std::move(c));
  }
}

bool SpecularImages::tracePath(const Chain& c, const SurfacePoint& x, Vec3 dir, const Vec3& target,
                               const Vec3* targetNormal, bool toInfinity, bool exactFacet, Rgb& kr,
                               uint64_t& rays) const {
  SurfacePoint cur = x;
  kr = Rgb(1.0f);
  for (int id : c.facets) {
    const Facet& f = mFacets[static_cast<size_t>(id)];
    Hit h;
    ++rays;
    if (!mScene.accel->intersect(spawnRay(cur, dir), h)) return false;
    const std::vector<int>& planes = mPlaneOf[h.shape];
    if (planes.empty() || planes[h.prim] != f.plane) return false;  // blocked, or another mirror
    if (exactFacet && h.prim != f.prim) return false;  // the image through the neighbour counts it
    const Vec3 fn = Vec3(f.n);
    const float cosI = -glm::dot(dir, fn);
    if (!(cosI > 0.0f)) return false;  // the facet's other side
    cur = mScene.surfacePoint(h);
    const Material& m = mScene.materials[static_cast<size_t>(mScene.shapes[h.shape].material)];
    kr *= m.mirrorReflectance(cosI);
    dir = glm::normalize(dir + 2.0f * cosI * fn);  // reflect in the facet's plane
  }
  ++rays;
  if (toInfinity) return !mScene.accel->occluded(spawnRay(cur, dir));
  if (!(glm::dot(dir, target - cur.p) > 0.0f)) return false;
  return !mScene.accel->occluded(targetNormal ? spawnRayTo(cur, target, *targetNormal)
                                              : spawnRayTo(cur, target));
}

Rgb SpecularImages::irradiance(const SurfacePoint& sp, const Vec3& n, Pcg32& rng, int raysPerImage,
                               uint64_t& rays) const {
  Rgb total(0.0f);
  if (mChains.empty()) return total;
  const DVec3 x(sp.p), nx(n);
  for (const Chain& c : mChains) {
    // The receiver must be in front of every facet image (it sees their reflective sides).
    const size_t k = c.facets.size();
    bool visible = true;
    for (size_t j = 0; j < k && visible; ++j)
      visible = glm::dot(x - c.imageFacets[3 * j], c.imageNormals[j]) > 0.0;
    if (!visible) continue;
    // Some facet image must be above the receiver's tangent plane.
    if (!someVertexInFront(&c.imageFacets[0], 3, nx, x, 0.0)) continue;

    // Area emitters: clip each image to the frustum of the facet images.
    for (const EmitterImage& im : c.emitters) {
      const Emitter& em = mEmitters[static_cast<size_t>(im.emitter)];
      if (!em.twoSided && !(glm::dot(x - im.v[0], im.n) > 0.0)) continue;  // its back faces x
      Poly p;
      p.n = 3;
      for (int q = 0; q < 3; ++q) p.v[q] = im.v[q];
      clipHalfSpace(p, nx, x);
      for (size_t j = 0; j < k && p.n; ++j) {
        const DVec3* fv = &c.imageFacets[3 * j];
        clipHalfSpace(p, -c.imageNormals[j], fv[0]);  // beyond the mirror's plane
        for (int e = 0; e < 3 && p.n; ++e) {
          const DVec3 a = fv[e] - x, b = fv[(e + 1) % 3] - x, o = fv[(e + 2) % 3] - x;
          DVec3 pl = glm::cross(a, b);
          if (glm::dot(pl, o) < 0.0) pl = -pl;
          clipHalfSpace(p, pl, x);
        }
      }
      if (p.n < 3) continue;
      const double f = pointPolygonFormFactor(x, nx, p.v.data(), p.n);
      if (!(f > 0.0)) continue;
      const Rgb e = kPi * em.radiance * static_cast<float>(f);  // unoccluded, unattenuated
      // The part that arrives: kernel-weighted mean of (path open) * k_r over points
      // drawn uniformly on the clipped image.
      std::array<double, 40> cdf{};
      double area = 0.0;
      for (int t = 1; t + 1 < p.n; ++t) {
        area += 0.5 * glm::length(glm::cross(p.v[t] - p.v[0], p.v[t + 1] - p.v[0]));
        cdf[static_cast<size_t>(t)] = area;
      }
      if (!(area > 0.0)) continue;
      const int nRays = std::max(1, raysPerImage);
      Rgb wSum(0.0f);
      double wAll = 0.0;
      for (int r = 0; r < nRays; ++r) {
        DVec3 y;
        if (raysPerImage <= 0) {
          y = DVec3(0.0);
          for (int q = 0; q < p.n; ++q) y += p.v[q];
          y /= static_cast<double>(p.n);
        } else {
          const double u = (r + rng.next1D()) / nRays * area;
          int t = 1;
          while (t + 2 < p.n && cdf[static_cast<size_t>(t)] < u) ++t;
          const Vec2 w = rng.next2D();
          const double su = std::sqrt(double(w.x));
          y = (1.0 - su) * p.v[0] + su * (1.0 - w.y) * p.v[t] + su * w.y * p.v[t + 1];
        }
        const DVec3 d = y - x;
        const double r2 = glm::dot(d, d);
        if (!(r2 > 0.0)) continue;
        const double cy = em.twoSided ? std::abs(glm::dot(im.n, d)) : -glm::dot(im.n, d);
        const double kern = std::max(0.0, glm::dot(nx, d)) * std::max(0.0, cy) / (r2 * r2);
        if (!(kern > 0.0)) continue;
        wAll += kern;
        const DVec3 yReal = c.toReal.point(y);
        const Vec3 en = Vec3(em.n);
        // The emitter's side that the last reflection point sees (an isometry keeps sides).
        const Vec3 toward = glm::dot(im.n, x - y) >= 0.0 ? en : -en;
        Rgb kr;
        if (raysPerImage <= 0) {
          kr = Rgb(1.0f);
          for (int id : c.facets) {
            const Facet& fc = mFacets[static_cast<size_t>(id)];
            kr *= mScene.materials[static_cast<size_t>(mScene.shapes[fc.shape].material)].kr;
          }
        } else if (!tracePath(c, sp, Vec3(glm::normalize(d)), Vec3(yReal), &toward, false, false, kr, rays)) {
          continue;
        }
        wSum += static_cast<float>(kern) * kr;
      }
      if (wAll > 0.0) total += e * wSum / static_cast<float>(wAll);
    }

    // Point, spot and directional lamps: their images, exactly.
    for (const LampImage& im : c.lamps) {
      LightSample ls;
      if (!sampleLamp(im.light, sp, ls)) continue;
      const float cosX = glm::dot(n, ls.wi);
      if (!(cosX > 0.0f)) continue;
      const PointLight& real = mScene.lights[static_cast<size_t>(im.lamp)];
      Rgb kr;
      const bool infinite = real.type == LightType::Directional;
      if (!tracePath(c, sp, ls.wi, real.position, nullptr, infinite, true, kr, rays)) continue;
      total += ls.irradiance * cosX * kr;
    }
  }
  return total;
}

}  // namespace radray
