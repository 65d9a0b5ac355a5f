#include "radiosity/mesher_cdt.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <list>

namespace radray {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct FaceInfo {
  int nesting = -1;
  bool inDomain() const { return nesting % 2 == 1; }
};
using Vb = CGAL::Triangulation_vertex_base_2<K>;
using Fbi = CGAL::Triangulation_face_base_with_info_2<FaceInfo, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, Fbi>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using Point = K::Point_2;

/// Flood fill by nesting level across constrained edges (CGAL's polygon-domain example):
/// faces inside the triangle's boundary get odd levels.
void markDomains(Cdt& cdt, Cdt::Face_handle start, int index, std::list<Cdt::Edge>& border) {
  if (start->info().nesting != -1) return;
  std::list<Cdt::Face_handle> queue;
  queue.push_back(start);
  while (!queue.empty()) {
    Cdt::Face_handle fh = queue.front();
    queue.pop_front();
    if (fh->info().nesting != -1) continue;
    fh->info().nesting = index;
    for (int i = 0; i < 3; ++i) {
      const Cdt::Edge e(fh, i);
      Cdt::Face_handle n = fh->neighbor(i);
      if (n->info().nesting != -1) continue;
      if (cdt.is_constrained(e)) border.push_back(e);
      else queue.push_back(n);
    }
  }
}

void markDomains(Cdt& cdt) {
  for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info().nesting = -1;
  std::list<Cdt::Edge> border;
  markDomains(cdt, cdt.infinite_face(), 0, border);
  while (!border.empty()) {
    const Cdt::Edge e = border.front();
    border.pop_front();
    Cdt::Face_handle n = e.first->neighbor(e.second);
    if (n->info().nesting == -1) markDomains(cdt, n, e.first->info().nesting + 1, border);
  }
}

struct Bounds {
  Vec3 lo{std::numeric_limits<float>::infinity()}, hi{-std::numeric_limits<float>::infinity()};
  void add(const Vec3& p) { lo = glm::min(lo, p), hi = glm::max(hi, p); }
  bool overlaps(const Bounds& o, float eps) const {
    return lo.x <= o.hi.x + eps && o.lo.x <= hi.x + eps && lo.y <= o.hi.y + eps && o.lo.y <= hi.y + eps &&
           lo.z <= o.hi.z + eps && o.lo.z <= hi.z + eps;
  }
};

/// Clips the barycentric segment a-b to b1 >= 0, b2 >= 0, b1 + b2 <= 1 (Liang-Barsky).
bool clipToTriangle(glm::dvec2& a, glm::dvec2& b) {
  double t0 = 0.0, t1 = 1.0;
  const glm::dvec2 d = b - a;
  // Half planes as f(p) = c . p + c0 >= 0.
  const double c[3][3] = {{1, 0, 0}, {0, 1, 0}, {-1, -1, 1}};
  for (const auto& h : c) {
    const double fa = h[0] * a.x + h[1] * a.y + h[2];
    const double fd = h[0] * d.x + h[1] * d.y;
    if (fd == 0.0) {
      if (fa < -1e-9) return false;
      continue;
    }
    const double t = -fa / fd;
    if (fd > 0.0) t0 = std::max(t0, t);
    else t1 = std::min(t1, t);
  }
  if (t1 - t0 <= 1e-7) return false;
  const glm::dvec2 na = a + t0 * d, nb = a + t1 * d;
  a = na, b = nb;
  return true;
}

}  // namespace

std::vector<std::vector<std::vector<BarySegment>>> findContactSegments(const PreparedScene& scene,
                                                                      const std::vector<bool>& wanted) {
  const size_t ns = scene.shapes.size();
  std::vector<std::vector<std::vector<BarySegment>>> out(ns);
  std::vector<Bounds> shapeBounds(ns);
  for (size_t s = 0; s < ns; ++s)
    for (const Vec3& p : scene.shapes[s].positions) shapeBounds[s].add(p);
  const Vec3 ext = scene.boundsMax - scene.boundsMin;
  const float sceneEps = 1e-5f * std::max({ext.x, ext.y, ext.z, 1e-6f});

  auto triBounds = [&](const PreparedShape& sh, uint32_t t) {
    Bounds b;
    for (int k = 0; k < 3; ++k) b.add(sh.positions[sh.indices[t][k]]);
    return b;
  };
  for (size_t s = 0; s < ns; ++s) {
    if (s >= wanted.size() || !wanted[s]) continue;
    const PreparedShape& sh = scene.shapes[s];
    out[s].resize(sh.indices.size());
    for (size_t u = 0; u < ns; ++u) {
      if (u == s || !shapeBounds[s].overlaps(shapeBounds[u], sceneEps)) continue;
      const PreparedShape& other = scene.shapes[u];
      // Candidates on each side: triangles that overlap the other shape's bounds.
      std::vector<uint32_t> mine, theirs;
      std::vector<Bounds> theirBounds;
      for (uint32_t t = 0; t < sh.indices.size(); ++t)
        if (triBounds(sh, t).overlaps(shapeBounds[u], sceneEps)) mine.push_back(t);
      for (uint32_t t = 0; t < other.indices.size(); ++t) {
        const Bounds b = triBounds(other, t);
        if (b.overlaps(shapeBounds[s], sceneEps)) theirs.push_back(t), theirBounds.push_back(b);
      }
      for (uint32_t t : mine) {
        const Vec3 p0 = sh.positions[sh.indices[t].x], p1 = sh.positions[sh.indices[t].y],
                   p2 = sh.positions[sh.indices[t].z];
        const Bounds tb = triBounds(sh, t);
        const glm::dvec3 a(p0), e1 = glm::dvec3(p1) - a, e2 = glm::dvec3(p2) - a;
        const glm::dvec3 n = glm::cross(e1, e2);
        const double nl = glm::length(n);
        if (!(nl > 0.0) || !std::isfinite(nl)) continue;
        const glm::dvec3 un = n / nl;
        const double a11 = glm::dot(e1, e1), a12 = glm::dot(e1, e2), a22 = glm::dot(e2, e2);
        const double det = a11 * a22 - a12 * a12;
        auto baryOf = [&](const glm::dvec3& p) {
          const glm::dvec3 d = p - a;
          const double r1 = glm::dot(e1, d), r2 = glm::dot(e2, d);
          return glm::dvec2((a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det);
        };
        const double lt = std::sqrt(std::max({a11, a22, glm::dot(e2 - e1, e2 - e1)}));
        for (size_t c = 0; c < theirs.size(); ++c) {
          if (!tb.overlaps(theirBounds[c], sceneEps)) continue;
          const UVec3 ot = other.indices[theirs[c]];
          glm::dvec3 q[3];
          double d[3];
          double lu = 0.0;
          for (int k = 0; k < 3; ++k) q[k] = glm::dvec3(other.positions[ot[k]]);
          for (int k = 0; k < 3; ++k) lu = std::max(lu, glm::length(q[(k + 1) % 3] - q[k]));
          const double eps = 1e-5 * std::max(lt, lu);
          int sgn[3], zeros = 0, pos = 0, neg = 0;
          for (int k = 0; k < 3; ++k) {
            d[k] = glm::dot(un, q[k] - a);
            sgn[k] = std::abs(d[k]) <= eps ? 0 : d[k] > 0 ? 1 : -1;
            zeros += sgn[k] == 0, pos += sgn[k] > 0, neg += sgn[k] < 0;
          }
          if (zeros == 3 || (zeros == 0 && (pos == 0 || neg == 0))) continue;  // coplanar, or one side
          std::vector<glm::dvec3> pts;
          for (int k = 0; k < 3; ++k)
            if (sgn[k] == 0) pts.push_back(q[k] - d[k] * un);
          for (int k = 0; k < 3; ++k) {
            const int j = (k + 1) % 3;
            if (sgn[k] * sgn[j] < 0) {
              const double t = d[k] / (d[k] - d[j]);
              const glm::dvec3 x = q[k] + t * (q[j] - q[k]);
              pts.push_back(x - glm::dot(un, x - a) * un);
            }
          }
          if (pts.size() != 2) continue;  // touches at a point only
          glm::dvec2 b0 = baryOf(pts[0]), b1 = baryOf(pts[1]);
          if (!clipToTriangle(b0, b1)) continue;
          // Along one of the triangle's own edges: already a boundary.
          const double tol = 1e-6;
          const glm::dvec3 l0(1 - b0.x - b0.y, b0.x, b0.y), l1(1 - b1.x - b1.y, b1.x, b1.y);
          if ((std::abs(l0.x) < tol && std::abs(l1.x) < tol) || (std::abs(l0.y) < tol && std::abs(l1.y) < tol) ||
              (std::abs(l0.z) < tol && std::abs(l1.z) < tol))
            continue;
          out[s][t].push_back({Vec2(b0), Vec2(b1)});
        }
      }
    }
  }
  return out;
}

std::vector<std::array<Vec2, 3>> triangulateWithConstraints(const Vec3 p[3],
                                                            const std::vector<BarySegment>& segments) {
  const glm::dvec3 a(p[0]), e1 = glm::dvec3(p[1]) - a, e2 = glm::dvec3(p[2]) - a;
  const double l1 = glm::length(e1);
  const glm::dvec3 x = e1 / l1;
  const glm::dvec3 yv = e2 - glm::dot(e2, x) * x;
  const glm::dvec3 y = yv / glm::length(yv);
  // (b1, b2) -> the plane's orthonormal frame and back.
  const glm::dvec2 E1(l1, 0.0), E2(glm::dot(e2, x), glm::dot(e2, y));
  const double det = E1.x * E2.y - E2.x * E1.y;
  auto toPlane = [&](glm::dvec2 b) { return Point(b.x * E1.x + b.y * E2.x, b.x * E1.y + b.y * E2.y); };
  auto toBary = [&](const Point& q) {
    return Vec2(static_cast<float>((q.x() * E2.y - E2.x * q.y()) / det),
                static_cast<float>((E1.x * q.y() - q.x() * E1.y) / det));
  };
  Cdt cdt;
  const Point c0 = toPlane({0, 0}), c1 = toPlane({1, 0}), c2 = toPlane({0, 1});
  cdt.insert_constraint(c0, c1);
  cdt.insert_constraint(c1, c2);
  cdt.insert_constraint(c2, c0);
  // Weld endpoints closer than 1e-6 of the triangle's size: neighbouring faces of one
  // object give the same crossing point twice, rounded differently, and two constraints
  // that nearly share an end would otherwise meet in a cascade of tiny intersections.
  const double weld = 1e-6 * std::max({l1, glm::length(e2), glm::length(e2 - e1)});
  std::vector<Point> ends;
  std::vector<Cdt::Vertex_handle> handles;
  auto vertexOf = [&](const Point& q) {
    for (size_t i = 0; i < ends.size(); ++i)
      if (std::abs(ends[i].x() - q.x()) <= weld && std::abs(ends[i].y() - q.y()) <= weld) return handles[i];
    ends.push_back(q);
    handles.push_back(cdt.insert(q));
    return handles.back();
  };
  for (const BarySegment& s : segments) {
    const Cdt::Vertex_handle v0 = vertexOf(toPlane(glm::dvec2(s[0]))), v1 = vertexOf(toPlane(glm::dvec2(s[1])));
    if (v0 != v1) cdt.insert_constraint(v0, v1);
  }
  markDomains(cdt);
  const double minArea = 1e-10 * 0.5 * std::abs(det);
  std::vector<std::array<Vec2, 3>> out;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (!f->info().inDomain()) continue;
    const Point& q0 = f->vertex(0)->point();
    const Point& q1 = f->vertex(1)->point();
    const Point& q2 = f->vertex(2)->point();
    const double area2 = (q1.x() - q0.x()) * (q2.y() - q0.y()) - (q2.x() - q0.x()) * (q1.y() - q0.y());
    if (std::abs(area2) * 0.5 < minArea) continue;
    std::array<Vec2, 3> t = {toBary(q0), toBary(q1), toBary(q2)};
    // Keep the input's orientation in barycentric space ((0,0), (1,0), (0,1) is CCW).
    const float o = (t[1].x - t[0].x) * (t[2].y - t[0].y) - (t[2].x - t[0].x) * (t[1].y - t[0].y);
    if (o < 0.0f) std::swap(t[1], t[2]);
    out.push_back(t);
  }
  return out;
}

}  // namespace radray
