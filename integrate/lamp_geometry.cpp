#include "integrate/lamp_geometry.h"

#include <algorithm>
#include <cmath>

namespace radray {

double atan2NonNegative(double s, double c) {
  // atan on [0, inf): reduced to |x| <= 0.66 (x > tan(3 pi / 8): pi/2 - atan(1/x); x >
  // 0.66: pi/4 + atan((x - 1) / (x + 1))), then x + x z P(z) / Q(z), z = x^2, with the
  // minimax coefficients of S. L. Moshier's Cephes library (atan.c); the pi/2 and pi/4
  // offsets carry their low bits. 2.7 times cheaper than glibc's atan2 here, within
  // 5e-16 of it (tests/integrate/test_lamp_visibility.cpp).
  constexpr double kP[] = {-8.750608600031904122785e-1, -1.615753718733365076637e1,
                           -7.500855792314704667340e1, -1.228866684490136173410e2,
                           -6.485021904942025371773e1};
  constexpr double kQ[] = {2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
                           4.853903996359136964868e2, 1.945506571482613964425e2};
  constexpr double kTan3Pi8 = 2.41421356237309504880, kMoreBits = 6.123233995736765886130e-17;
  constexpr double kPi = 3.14159265358979323846, kHalfPi = 1.57079632679489661923,
                   kQuarterPi = 0.78539816339744830962;
  auto atanPositive = [&](double x) {
    double base = 0.0, low = 0.0;
    if (x > kTan3Pi8) {
      base = kHalfPi;
      low = kMoreBits;
      x = -1.0 / x;
    } else if (x > 0.66) {
      base = kQuarterPi;
      low = 0.5 * kMoreBits;
      x = (x - 1.0) / (x + 1.0);
    }
    const double z = x * x;
    const double p = (((kP[0] * z + kP[1]) * z + kP[2]) * z + kP[3]) * z + kP[4];
    const double q = ((((z + kQ[0]) * z + kQ[1]) * z + kQ[2]) * z + kQ[3]) * z + kQ[4];
    return base + (x * z * p / q + x + low);
  };
  if (c > 0.0) return atanPositive(s / c);
  if (c < 0.0) return kPi - atanPositive(s / -c);
  return s > 0.0 ? kHalfPi : 0.0;
}

double lambertPolygonSum(const DVec3& x, const DVec3& n, const DVec3* p, size_t count) {
  // theta_i (n . gamma_i) = atan2(|a x b|, a . b) (n . (a x b)) / |a x b|: no need to
  // normalise a and b (atan2 is scale-free).
  double sum = 0.0;
  const DVec3 first = p[0] - x;
  DVec3 prev = first;
  for (size_t i = 0; i < count; ++i) {
    const DVec3 q = i + 1 < count ? p[i + 1] - x : first;
    const DVec3 cr = glm::cross(prev, q);
    const double len = std::sqrt(glm::dot(cr, cr));
    if (len > 0.0) sum += atan2NonNegative(len, glm::dot(prev, q)) * glm::dot(n, cr) / len;
    prev = q;
  }
  return sum;
}

namespace lamp_geometry {

namespace {

bool outsideSomeFace(const Shaft& s, const DVec3* pts, size_t n) {
  for (const Plane& f : s.faces) {
    bool out = true;
    for (size_t i = 0; i < n && out; ++i) out = f.at(pts[i]) >= -s.tol;
    if (out) return true;
  }
  return false;
}

/// True when the unit axis `a` separates the shaft's hull from the polygon (touching
/// within tol counts as separated: an occluder on the shaft's boundary blocks no
/// segment from the element's inside to the lamp's).
bool separatesOn(const Shaft& s, const DVec3& a, const Poly3& poly) {
  double hlo = INFINITY, hhi = -INFINITY, plo = INFINITY, phi = -INFINITY;
  for (const DVec3& p : s.hull) {
    const double d = glm::dot(a, p);
    hlo = std::min(hlo, d);
    hhi = std::max(hhi, d);
  }
  for (int i = 0; i < poly.n; ++i) {
    const double d = glm::dot(a, poly.p[i]);
    plo = std::min(plo, d);
    phi = std::max(phi, d);
  }
  return plo >= hhi - s.tol || phi <= hlo + s.tol;
}

/// The separating axis theorem for the convex shaft and a convex polygon: beyond the
/// shaft's faces (tested first), the polygon's normal and every cross product of one of
/// its edges with an edge the hull may have. Extra axes only add tests, so the set of
/// hull edges may be a superset.
bool separated(const Shaft& s, const Poly3& poly) {
  if (outsideSomeFace(s, poly.p, static_cast<size_t>(poly.n))) return true;
  const int n = poly.n;
  DVec3 normal(0.0);
  for (int i = 1; i + 1 < n; ++i) normal += glm::cross(poly.p[i] - poly.p[0], poly.p[i + 1] - poly.p[0]);
  const double nl = glm::length(normal);
  if (nl > 0.0 && separatesOn(s, normal / nl, poly)) return true;
  for (int i = 0; i < n; ++i) {
    const DVec3 e = poly.p[i + 1 < n ? i + 1 : 0] - poly.p[i];
    const double el2 = glm::dot(e, e);
    if (!(el2 > 0.0)) continue;
    for (const DVec3& h : s.edges) {
      const DVec3 a = glm::cross(e, h);
      const double a2 = glm::dot(a, a);
      if (!(a2 > 1e-12 * el2 * glm::dot(h, h))) continue;  // (nearly) parallel: no axis
      if (separatesOn(s, a / std::sqrt(a2), poly)) return true;
    }
  }
  return false;
}

/// Adds the plane through a, b, c when every hull point lies on one side of it.
void addFaceIfSupporting(const DVec3& a, const DVec3& b, const DVec3& c, const std::vector<DVec3>& hull,
                         double tol, std::vector<Plane>& faces) {
  DVec3 m = glm::cross(b - a, c - a);
  const double len = glm::length(m);
  if (!(len > 1e-24)) return;
  m /= len;
  const double d = glm::dot(m, a);
  double lo = 0.0, hi = 0.0;
  for (const DVec3& p : hull) {
    const double s = glm::dot(m, p) - d;
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  if (hi <= tol)
    faces.push_back({m, d});
  else if (lo >= -tol)
    faces.push_back({-m, -d});
}

/// Where the line o + s d meets the plane of triangle (a, b, c): its barycentrics u (of
/// b), v (of c) and the line's parameter s (Moller and Trumbore 1997, double precision).
/// False when the line is parallel to the triangle.
bool lineMeetsTriangle(const DVec3& o, const DVec3& d, const DVec3& a, const DVec3& b, const DVec3& c,
                       double& u, double& v, double& s) {
  const DVec3 e1 = b - a, e2 = c - a, pv = glm::cross(d, e2);
  const double det = glm::dot(e1, pv);
  if (!(std::abs(det) > 0.0)) return false;
  const DVec3 tv = o - a, qv = glm::cross(tv, e1);
  u = glm::dot(tv, pv) / det;
  v = glm::dot(d, qv) / det;
  s = glm::dot(e2, qv) / det;
  return true;
}

}  // namespace

LampPart lampOnSide(const ElementNode& el, const LampShape& lamp, double sign, double tol, LampShape& out) {
  const std::vector<std::array<DVec3, 3>>& lampTris = lamp.tris;
  const DVec3 n(el.n), e0(el.p[0]);
  if (lamp.hasPlane) {
    double lo = INFINITY, hi = -INFINITY;
    for (int k = 0; k < 3; ++k) {
      const double h = glm::dot(lamp.normal, DVec3(el.p[k])) - lamp.offset;
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
    const bool lit = lo > tol || (lamp.twoSided && hi < -tol);
    if (!lit) return !lamp.twoSided && hi <= 0.0 ? LampPart::None : LampPart::Unknown;
  }
  out = LampShape{};
  out.hasPlane = lamp.hasPlane;
  out.normal = lamp.normal;
  out.offset = lamp.offset;
  out.twoSided = lamp.twoSided;
  out.shape = lamp.shape;
  // Keep s < -tol for the plane -sign (n . p - n . e0): strictly on that side.
  const Plane away{-sign * n, -sign * glm::dot(n, e0)};
  if (lampTris.empty()) {  // a point: kept or not
    for (const DVec3& p : lamp.points)
      if (away.at(p) < -tol) out.points.push_back(p);
    out.edges = lamp.edges;
    if (out.points.size() != lamp.points.size())
      return out.points.empty() ? LampPart::None : LampPart::Unknown;
    return LampPart::Some;
  }
  Poly3 tri, clipped;
  for (const std::array<DVec3, 3>& t : lampTris) {
    tri.n = 0;
    for (const DVec3& v : t) tri.push(v);
    clip3(tri, away, clipped, tol);
    for (int k = 0; k < clipped.n; ++k) {
      const DVec3& c = clipped.p[k];
      out.edges.emplace_back(c, clipped.p[k + 1 < clipped.n ? k + 1 : 0]);
      if (std::find(out.points.begin(), out.points.end(), c) == out.points.end()) out.points.push_back(c);
    }
  }
  return out.points.size() >= 3 ? LampPart::Some : LampPart::None;
}

Shaft makeShaft(const ElementNode& el, const LampShape& lamp, double sign, bool elementSideOfLamp) {
  Shaft s;
  std::vector<DVec3> hull(lamp.points);
  const DVec3 e[3] = {DVec3(el.p[0]), DVec3(el.p[1]), DVec3(el.p[2])};
  hull.insert(hull.end(), e, e + 3);
  s.hull = hull;
  for (int k = 0; k < 3; ++k) {
    s.edges.push_back(e[(k + 1) % 3] - e[k]);
    for (const DVec3& p : lamp.points) s.edges.push_back(p - e[k]);
  }
  for (const auto& [a, b] : lamp.edges) s.edges.push_back(b - a);
  DVec3 lo(INFINITY), hi(-INFINITY);
  for (const DVec3& p : hull) lo = glm::min(lo, p), hi = glm::max(hi, p);
  s.centre = 0.5 * (lo + hi);
  for (const DVec3& p : hull) s.radius = std::max(s.radius, glm::length(p - s.centre));
  // 1e-6 of the shaft, and at most 1e-3 of the element's width: a needle along a wall
  // keeps the wall that stands 2e-5 m beside it (window room, measured).
  double longest2 = 0.0;
  for (int k = 0; k < 3; ++k)
    longest2 = std::max(longest2, glm::dot(e[(k + 1) % 3] - e[k], e[(k + 1) % 3] - e[k]));
  const double width = glm::length(glm::cross(e[1] - e[0], e[2] - e[0])) / std::sqrt(longest2);
  s.tol = std::min(1e-6 * s.radius, 1e-3 * width);
  const DVec3 n(el.n);
  s.clipElement = {-sign * n, -sign * glm::dot(n, e[0])};
  s.faces.push_back(s.clipElement);
  if (lamp.hasPlane) {
    const double ls = elementSideOfLamp ? 1.0 : -1.0;  // the element on the lamp's normal side
    s.clipLamp = {-ls * lamp.normal, -ls * lamp.offset};
    s.hasLampPlane = true;
    s.faces.push_back(s.clipLamp);
  }
  for (int k = 0; k < 3; ++k)
    for (const DVec3& p : lamp.points) addFaceIfSupporting(e[k], e[(k + 1) % 3], p, hull, s.tol, s.faces);
  for (const auto& [a, b] : lamp.edges)
    for (int k = 0; k < 3; ++k) addFaceIfSupporting(a, b, e[k], hull, s.tol, s.faces);
  return s;
}

/// The triangles that meet the shaft (clipped to its slab), tested against `candidates`
/// (a parent's blockers) or else everything the BVH finds near it. False when there are
/// more than `maxBlockers` of them, or more than `maxCandidates` candidates to test.
bool collectBlockers(const PreparedScene& scene, const std::vector<uint8_t>& closedShape, const Shaft& s,
                     const LampShape& lamp, const std::vector<BlockerTriangle>* candidates,
                     size_t maxCandidates, size_t maxBlockers, std::vector<BlockerTriangle>& out,
                     uint64_t& tests) {
  out.clear();
  bool ok = true;
  Poly3 tri, sliced, poly;
  auto test = [&](const BlockerTriangle& v) {
    ++tests;
    if (outsideSomeFace(s, v.v.data(), 3)) return true;
    tri.n = 0;
    for (const DVec3& c : v.v) tri.push(c);
    clip3(tri, s.clipElement, sliced, s.tol);
    if (s.hasLampPlane)
      clip3(sliced, s.clipLamp, poly, s.tol);
    else
      poly.assign(sliced);
    if (poly.n < 3 || separated(s, poly)) return true;
    if (out.size() >= maxBlockers) return ok = false;
    out.push_back(v);
    return true;
  };
  if (candidates) {
    for (const BlockerTriangle& v : *candidates)
      if (!test(v)) break;
    return ok;
  }
  size_t seen = 0;
  scene.accel->trianglesNear(
      Vec3(s.centre), static_cast<float>(s.radius * (1.0 + 1e-5)), [&](uint32_t shape, uint32_t prim) {
        if (shape == lamp.shape) return true;
        if (++seen > maxCandidates) return ok = false;  // too much near the shaft: sample it
        const PreparedShape& sh = scene.shapes[shape];
        const UVec3 t = sh.indices[prim];
        const BlockerTriangle v{
            {DVec3(sh.positions[t.x]), DVec3(sh.positions[t.y]), DVec3(sh.positions[t.z])},
            closedShape[shape] != 0,
            shape};
        // Spatial splits may report a triangle twice: keep one.
        for (const BlockerTriangle& b : out)
          if (b == v) return true;
        return test(v);
      });
  return ok;
}

/// P minus the convex counter-clockwise polygon T, as convex pieces added to `out`: the
/// part of P outside T's first edge, then of the rest outside its second, ...
void subtractConvex(const Poly2& P, const Poly2& T, double minArea2, PieceList& out, Poly2& restA,
                    Poly2& restB) {
  // Wholly outside one of T's edges (touching along it, as the shadows of a closed shape's
  // neighbouring faces do): P stays whole, not cut along T's other edges' lines.
  for (int i = 0; i < T.n; ++i) {
    const DVec2& a = T.p[i];
    const DVec2 e = T.p[i + 1 < T.n ? i + 1 : 0] - a;
    const double tol = 1e-12 * glm::dot(e, e);
    bool outside = true;
    for (int k = 0; k < P.n && outside; ++k) outside = cross2(e, P.p[k] - a) <= tol;
    if (outside) {
      if (Poly2* o = out.add()) o->assign(P);
      return;
    }
  }
  const Poly2* rest = &P;
  Poly2* next = &restA;
  for (int i = 0; i < T.n && rest->n >= 3; ++i) {
    const DVec2& a = T.p[i];
    const DVec2& b = T.p[i + 1 < T.n ? i + 1 : 0];
    Poly2* piece = out.add();
    if (!piece) return;
    clip2(*rest, a, b, -1.0, *piece);
    if (piece->n < 3 || !(area2(*piece) > minArea2)) --out.n;
    clip2(*rest, a, b, 1.0, *next);
    rest = next;
    next = next == &restA ? &restB : &restA;
  }
}

/// Every edge (by its corners' positions: vertices split for normals or uvs still meet)
/// shared by exactly two triangles, which run it in opposite directions. Shapes of more
/// than 4096 triangles are not looked at (false): insideClosed tests them one by one.
bool isClosed(const PreparedShape& s) {
  if (s.indices.empty() || s.indices.size() > 4096) return false;
  using Key = std::array<float, 6>;
  std::vector<std::pair<Key, int>> edges;  // (smaller corner, larger corner), +1 / -1 by direction
  edges.reserve(s.indices.size() * 3);
  for (const UVec3& t : s.indices)
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = s.positions[t[k]], b = s.positions[t[(k + 1) % 3]];
      const Key ka{a.x, a.y, a.z, b.x, b.y, b.z}, kb{b.x, b.y, b.z, a.x, a.y, a.z};
      if (ka < kb)
        edges.emplace_back(ka, 1);
      else
        edges.emplace_back(kb, -1);
    }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size(); i += 2)
    if (i + 1 >= edges.size() || edges[i].first != edges[i + 1].first ||
        edges[i].second + edges[i + 1].second != 0 ||
        (i + 2 < edges.size() && edges[i + 2].first == edges[i].first))
      return false;
  return true;
}

/// Whether the segment a-b crosses triangle t strictly inside both (1e-9 of the way
/// from either end, and of t's edges): conservative at the edges.
bool segmentCrossesInside(const DVec3& a, const DVec3& b, const BlockerTriangle& t) {
  double u, v, s;
  if (!lineMeetsTriangle(a, b - a, t.v[0], t.v[1], t.v[2], u, v, s)) return false;
  return u > 1e-9 && v > 1e-9 && u + v < 1.0 - 1e-9 && s > 1e-9 && s < 1.0 - 1e-9;
}

/// Whether q lies inside closed shape s: the parity of a ray's crossings of its
/// triangles (the direction is generic, so edges are not grazed).
bool insideClosed(const PreparedShape& s, const DVec3& q) {
  const DVec3 d = glm::normalize(DVec3(0.5773502, 0.6123724, 0.5400617));
  int crossings = 0;
  for (const UVec3& t : s.indices) {
    double u, v, along;
    if (!lineMeetsTriangle(q, d, DVec3(s.positions[t.x]), DVec3(s.positions[t.y]), DVec3(s.positions[t.z]), u,
                           v, along))
      continue;
    if (u >= 0.0 && u <= 1.0 && v >= 0.0 && u + v <= 1.0 && along > 0.0) ++crossings;
  }
  return (crossings & 1) != 0;
}

/// The convex hull of 2D points, counter-clockwise (Andrew's monotone chain); indices.
std::vector<size_t> convexHull2(const std::vector<DVec2>& pts) {
  std::vector<size_t> idx(pts.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
    return pts[a].x < pts[b].x || (pts[a].x == pts[b].x && pts[a].y < pts[b].y);
  });
  std::vector<size_t> h(2 * idx.size());
  size_t k = 0;
  for (size_t i = 0; i < idx.size(); ++i) {
    while (k >= 2 && cross2(pts[h[k - 1]] - pts[h[k - 2]], pts[idx[i]] - pts[h[k - 2]]) <= 0.0) --k;
    h[k++] = idx[i];
  }
  for (size_t i = idx.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross2(pts[h[k - 1]] - pts[h[k - 2]], pts[idx[i]] - pts[h[k - 2]]) <= 0.0) --k;
    h[k++] = idx[i];
  }
  h.resize(k > 1 ? k - 1 : k);
  return h;
}

}  // namespace lamp_geometry
}  // namespace radray
