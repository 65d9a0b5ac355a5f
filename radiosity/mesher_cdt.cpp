#include "radiosity/mesher_cdt.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <list>
#include <unordered_map>

#include "core/hash.h"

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

struct Bounds {
  Vec3 lo{std::numeric_limits<float>::infinity()}, hi{-std::numeric_limits<float>::infinity()};
  void add(const Vec3& p) { lo = glm::min(lo, p), hi = glm::max(hi, p); }
  bool overlaps(const Bounds& o, float eps) const {
    return lo.x <= o.hi.x + eps && o.lo.x <= hi.x + eps && lo.y <= o.hi.y + eps && o.lo.y <= hi.y + eps &&
           lo.z <= o.hi.z + eps && o.lo.z <= hi.z + eps;
  }
};

/// How two triangles' edges are taken to be one edge (buildShapeEdges).
enum class EdgeMatch {
  Index,     ///< the same two vertex indices: a vertex split for normals or uvs splits its edges
  Position,  ///< the same two corner positions, bit for bit: split vertices still meet
};

/// The edges of one shape's triangles, each once, in the order they first appear
/// (triangle by triangle, edge k from corner k to corner k + 1). Half-edge 3 t + k is
/// triangle t's edge k.
struct ShapeEdges {
  static constexpr uint32_t kNone = ~0u;
  struct Edge {
    uint32_t first = kNone;   ///< the first half-edge along it (it runs the edge's way)
    uint32_t second = kNone;  ///< the second, kNone when there is none
    uint32_t count = 0;       ///< how many half-edges run along it (more than 2: not manifold)
  };
  std::vector<Edge> edges;
  std::vector<uint32_t> edgeOf;  ///< per half-edge: its edge
};

ShapeEdges buildShapeEdges(const PreparedShape& sh, EdgeMatch match) {
  // A corner's identity: its vertex index or, by position, the first vertex with the
  // same position bits (hashed exactly: no tolerance, as equal bits are what meet).
  std::vector<uint32_t> vertexId(sh.positions.size());
  if (match == EdgeMatch::Index) {
    for (uint32_t v = 0; v < vertexId.size(); ++v) vertexId[v] = v;
  } else {
    using Bits = std::array<uint32_t, 3>;
    struct BitsHash {
      size_t operator()(const Bits& b) const { return static_cast<size_t>(fnv1aOf(b)); }
    };
    std::unordered_map<Bits, uint32_t, BitsHash> firstAt;
    firstAt.reserve(sh.positions.size());
    for (uint32_t v = 0; v < vertexId.size(); ++v) {
      Bits b;
      std::memcpy(b.data(), &sh.positions[v], sizeof(Bits));
      vertexId[v] = firstAt.emplace(b, v).first->second;
    }
  }
  ShapeEdges out;
  out.edgeOf.resize(sh.indices.size() * 3);
  std::unordered_map<uint64_t, uint32_t> index;  // (smaller id, larger id) -> edge
  index.reserve(sh.indices.size() * 2);
  for (uint32_t t = 0; t < sh.indices.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = vertexId[sh.indices[t][k]], b = vertexId[sh.indices[t][(k + 1) % 3]];
      const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      const uint32_t h = t * 3 + static_cast<uint32_t>(k);
      const auto [it, fresh] = index.emplace(key, static_cast<uint32_t>(out.edges.size()));
      if (fresh) out.edges.push_back({h, ShapeEdges::kNone, 0});
      ShapeEdges::Edge& e = out.edges[it->second];
      if (e.count == 1) e.second = h;
      ++e.count;
      out.edgeOf[h] = it->second;
    }
  return out;
}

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
    if (fd > 0.0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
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
  // Every triangle's bounds, grown by its seam tolerance (kContactSeam of its longest
  // edge) or the hovering gap (kNearGap), so two triangles that may meet within the
  // tolerance, or one hover near the other, have overlapping bounds.
  struct Tri {
    Bounds b;
    float longest = 0.0f;
  };
  std::vector<std::vector<Tri>> tris(ns);
  std::vector<Bounds> shapeBounds(ns);
  for (size_t s = 0; s < ns; ++s) {
    const PreparedShape& sh = scene.shapes[s];
    tris[s].resize(sh.indices.size());
    for (size_t t = 0; t < sh.indices.size(); ++t) {
      Tri& tr = tris[s][t];
      for (int k = 0; k < 3; ++k) {
        const Vec3 p = sh.positions[sh.indices[t][k]], q = sh.positions[sh.indices[t][(k + 1) % 3]];
        tr.b.add(p);
        tr.longest = std::max(tr.longest, glm::length(q - p));
      }
      const Vec3 grow(std::max(kContactSeam, kNearGap) * tr.longest);  // a seam, or a face hovering near
      tr.b.lo -= grow, tr.b.hi += grow;
      shapeBounds[s].add(tr.b.lo), shapeBounds[s].add(tr.b.hi);
    }
  }
  // A uniform grid over one shape's triangles (cells about the median triangle's size;
  // a triangle over kMaxCellsPerTri cells, a ground plane under a room, is listed apart
  // and tested against every query), so a shape's contacts with its own other faces (a
  // wall meeting the roof of the same mesh) cost its neighbours, not its square.
  struct Grid {
    Vec3 lo{0.0f}, hi{0.0f};
    float cell = 1.0f;
    std::unordered_map<uint64_t, std::vector<uint32_t>> cells;
    std::vector<uint32_t> big;
    std::vector<uint32_t> stamp;
    uint32_t query = 0;
    glm::ivec3 cellOf(const Vec3& p) const { return glm::ivec3(glm::floor((p - lo) / cell)); }
    static uint64_t key(const glm::ivec3& c) {
      return (uint64_t(uint32_t(c.x) & 0x1fffff) << 42) | (uint64_t(uint32_t(c.y) & 0x1fffff) << 21) |
             uint64_t(uint32_t(c.z) & 0x1fffff);
    }
  };
  constexpr int64_t kMaxCellsPerTri = 64;
  auto buildGrid = [&](size_t u) {
    Grid g;
    const auto& ts = tris[u];
    std::vector<float> sizes;
    sizes.reserve(ts.size());
    for (const Tri& t : ts) sizes.push_back(maxComponent(t.b.hi - t.b.lo));
    if (sizes.empty()) return g;
    std::nth_element(sizes.begin(), sizes.begin() + sizes.size() / 2, sizes.end());
    const Vec3 ext = shapeBounds[u].hi - shapeBounds[u].lo;
    g.cell = std::max({sizes[sizes.size() / 2], maxComponent(ext) / 1024.0f, 1e-12f});
    g.lo = shapeBounds[u].lo, g.hi = shapeBounds[u].hi;
    g.stamp.assign(ts.size(), 0);
    for (uint32_t t = 0; t < ts.size(); ++t) {
      const glm::ivec3 a = g.cellOf(ts[t].b.lo), b = g.cellOf(ts[t].b.hi);
      const glm::i64vec3 n = glm::i64vec3(b - a) + int64_t(1);
      if (n.x * n.y * n.z > kMaxCellsPerTri) {
        g.big.push_back(t);
        continue;
      }
      for (int z = a.z; z <= b.z; ++z)
        for (int y = a.y; y <= b.y; ++y)
          for (int x = a.x; x <= b.x; ++x) g.cells[Grid::key({x, y, z})].push_back(t);
    }
    return g;
  };
  // The triangles of the grid's shape whose grown bounds overlap `q`, each once.
  auto candidates = [&](Grid& g, const std::vector<Tri>& ts, const Bounds& q, std::vector<uint32_t>& found) {
    found.clear();
    if (++g.query == 0) std::fill(g.stamp.begin(), g.stamp.end(), 0), g.query = 1;
    auto visit = [&](uint32_t t) {
      if (g.stamp[t] == g.query) return;
      g.stamp[t] = g.query;
      if (ts[t].b.overlaps(q, 0.0f)) found.push_back(t);
    };
    for (uint32_t t : g.big) visit(t);
    const glm::ivec3 a = g.cellOf(glm::max(q.lo, g.lo)), b = g.cellOf(glm::min(q.hi, g.hi));
    const glm::i64vec3 n = glm::i64vec3(b - a) + int64_t(1);
    if (n.x <= 0 || n.y <= 0 || n.z <= 0) return;
    if (n.x * n.y * n.z > int64_t(g.cells.size())) {
      for (const auto& c : g.cells)
        for (uint32_t t : c.second) visit(t);
    } else {
      for (int z = a.z; z <= b.z; ++z)
        for (int y = a.y; y <= b.y; ++y)
          for (int x = a.x; x <= b.x; ++x) {
            const auto it = g.cells.find(Grid::key({x, y, z}));
            if (it != g.cells.end())
              for (uint32_t t : it->second) visit(t);
          }
    }
  };

  // Across each edge of a shape's triangle: the triangle on its other side (by position),
  // -1 where there is none (an open mesh's outline), -2 where there are several. By
  // position, so a hovering face's outline runs where the mesh is open, not where its
  // vertices are split. Of an edge with three or more triangles the second keeps the
  // first as its neighbour and the others get -2: so it was before the two builders
  // were one, and it stays (which faces are inside a hovering part, not which are lit).
  auto edgeNeighbours = [&](const PreparedShape& sh) {
    const ShapeEdges se = buildShapeEdges(sh, EdgeMatch::Position);
    std::vector<int32_t> across(sh.indices.size() * 3, -1);
    for (uint32_t h = 0; h < across.size(); ++h) {
      const ShapeEdges::Edge& e = se.edges[se.edgeOf[h]];
      if (e.count < 2) continue;
      if (h == e.first)
        across[h] = e.count == 2 ? static_cast<int32_t>(e.second / 3) : -2;
      else if (h == e.second)
        across[h] = static_cast<int32_t>(e.first / 3);
      else
        across[h] = -2;
    }
    return across;
  };

  std::vector<uint32_t> found;
  for (size_t u = 0; u < ns; ++u) {
    bool needed = false;
    for (size_t s = 0; s < ns && !needed; ++s)
      needed = s < wanted.size() && wanted[s] && shapeBounds[s].overlaps(shapeBounds[u], 0.0f);
    if (!needed) continue;
    Grid grid = buildGrid(u);
    const PreparedShape& other = scene.shapes[u];
    std::vector<int32_t> across;  // edgeNeighbours(other), when a face of it hovers near a plane
    for (size_t s = 0; s < ns; ++s) {
      if (s >= wanted.size() || !wanted[s] || !shapeBounds[s].overlaps(shapeBounds[u], 0.0f)) continue;
      const PreparedShape& sh = scene.shapes[s];
      const bool self = s == u;
      out[s].resize(sh.indices.size());
      for (uint32_t t = 0; t < sh.indices.size(); ++t) {
        if (!tris[s][t].b.overlaps(shapeBounds[u], 0.0f)) continue;
        const UVec3 mt = sh.indices[t];
        const Vec3 p0 = sh.positions[mt.x], p1 = sh.positions[mt.y], p2 = sh.positions[mt.z];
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
        candidates(grid, tris[u], tris[s][t].b, found);
        std::sort(found.begin(), found.end());  // the segments' order, whatever the grid's
        for (uint32_t c : found) {
          const UVec3 ot = other.indices[c];
          if (self) {
            // A neighbour in its own mesh (a shared corner) meets the triangle at that
            // corner or along a shared edge: nothing to constrain.
            bool shares = c == t;
            for (int i = 0; i < 3 && !shares; ++i)
              for (int j = 0; j < 3 && !shares; ++j) shares = other.positions[ot[i]] == sh.positions[mt[j]];
            if (shares) continue;
          }
          glm::dvec3 q[3];
          double d[3];
          for (int k = 0; k < 3; ++k) q[k] = glm::dvec3(other.positions[ot[k]]);
          // Within the seam tolerance a corner counts as on the plane (and is moved onto
          // it): exports leave faces meant to meet a few millimetres apart.
          const double eps = double(kContactSeam) * std::min(tris[s][t].longest, tris[u][c].longest);
          // A seam: a corner taken onto the plane that is not on it to rounding.
          const double exact = 1e-5 * std::max(tris[s][t].longest, tris[u][c].longest);
          int sgn[3], zeros = 0, pos = 0, neg = 0;
          bool seam = false;
          for (int k = 0; k < 3; ++k) {
            d[k] = glm::dot(un, q[k] - a);
            sgn[k] = std::abs(d[k]) <= eps ? 0 : d[k] > 0 ? 1 : -1;
            zeros += sgn[k] == 0, pos += sgn[k] > 0, neg += sgn[k] < 0;
            seam = seam || (sgn[k] == 0 && std::abs(d[k]) > exact);
          }
          if (zeros == 0 && (pos == 0 || neg == 0)) {
            // On one side. A face of another shape hovering near the plane and parallel
            // to it (a lamp hung 2 cm under a ceiling, a board on a wall) shades the
            // plane's patch under it from the room: its outline, projected onto the
            // plane, is where the light changes, so it is a contact line too (else the
            // elements straddle it and the dark patch's vertices darken the lit ceiling
            // around the lamp: the Cornell box's halo). Only faces within kNearGap of
            // their own size and kNearCos of parallel; the outline is the edges whose
            // neighbour across is not such a face itself.
            if (self) continue;
            auto hovers = [&](uint32_t f) {
              const UVec3 ft = other.indices[f];
              const glm::dvec3 f0(other.positions[ft[0]]), f1(other.positions[ft[1]]),
                  f2(other.positions[ft[2]]);
              const glm::dvec3 fn = glm::cross(f1 - f0, f2 - f0);
              const double fl = glm::length(fn);
              if (!(fl > 0.0)) return false;
              if (std::abs(glm::dot(fn / fl, un)) < kNearCos) return false;
              const double gap = double(kNearGap) * tris[u][f].longest;
              for (const glm::dvec3& x : {f0, f1, f2})
                if (std::abs(glm::dot(un, x - a)) > gap) return false;
              return true;
            };
            if (!hovers(c)) continue;
            if (across.empty()) across = edgeNeighbours(other);
            for (int k = 0; k < 3; ++k) {
              const int32_t nb = across[size_t(c) * 3 + size_t(k)];
              if (nb >= 0 && hovers(static_cast<uint32_t>(nb))) continue;  // inside the hovering part
              const glm::dvec3 x0 = q[k] - d[k] * un, x1 = q[(k + 1) % 3] - d[(k + 1) % 3] * un;
              glm::dvec2 b0 = baryOf(x0), b1 = baryOf(x1);
              if (clipToTriangle(b0, b1)) out[s][t].push_back({Vec2(b0), Vec2(b1)});
            }
            continue;
          }
          if (zeros == 3) continue;  // coplanar
          std::vector<glm::dvec3> pts;
          for (int k = 0; k < 3; ++k)
            if (sgn[k] == 0) pts.push_back(q[k] - d[k] * un);
          for (int k = 0; k < 3; ++k) {
            const int j = (k + 1) % 3;
            if (sgn[k] * sgn[j] < 0) {
              const double tt = d[k] / (d[k] - d[j]);
              const glm::dvec3 x = q[k] + tt * (q[j] - q[k]);
              pts.push_back(x - glm::dot(un, x - a) * un);
            }
          }
          if (pts.size() != 2) continue;  // touches at a point only
          glm::dvec2 b0 = baryOf(pts[0]), b1 = baryOf(pts[1]);
          // Across a seam, an end within the tolerance of the triangle's boundary is moved
          // onto it: a roof ending a seam short of two walls then reaches the corner
          // where they meet, where a segment stopping 5 mm short left a sliver from floor
          // to parapet that straddled the roof line. (Real contacts keep their ends:
          // grown past a box's corner, its footprint's sides would cross.)
          if (!clipToTriangle(b0, b1)) continue;
          if (const double len = glm::length(pts[1] - pts[0]); seam && len > 0.0) {
            const glm::dvec3 grow = (pts[1] - pts[0]) * (eps / len);
            glm::dvec2 g0 = baryOf(pts[0] - grow), g1 = baryOf(pts[1] + grow);
            auto onBoundary = [](const glm::dvec2& b) {
              return std::min({1.0 - b.x - b.y, b.x, b.y}) < 1e-9;
            };
            if (clipToTriangle(g0, g1)) {
              if (onBoundary(g0) && !onBoundary(b0)) b0 = g0;
              if (onBoundary(g1) && !onBoundary(b1)) b1 = g1;
            }
          }
          // Along one of the triangle's own edges: snapped onto it exactly (the edge is a
          // constraint already; the segment only marks it and splits it where it ends).
          const double tol = 1e-6;
          const glm::dvec3 l0(1 - b0.x - b0.y, b0.x, b0.y), l1(1 - b1.x - b1.y, b1.x, b1.y);
          if (std::abs(l0.y) < tol && std::abs(l1.y) < tol)
            b0.x = b1.x = 0.0;  // edge 2: b1 = 0
          else if (std::abs(l0.z) < tol && std::abs(l1.z) < tol)
            b0.y = b1.y = 0.0;  // edge 0: b2 = 0
          else if (std::abs(l0.x) < tol && std::abs(l1.x) < tol)
            b0.y = 1.0 - b0.x, b1.y = 1.0 - b1.x;  // edge 1
          out[s][t].push_back({Vec2(b0), Vec2(b1)});
        }
      }
    }
  }
  return out;
}

std::vector<std::vector<std::vector<BarySegment>>> findShadowSegments(const PreparedScene& scene,
                                                                      const std::vector<bool>& wanted,
                                                                      double maxWork) {
  const size_t ns = scene.shapes.size();
  std::vector<std::vector<std::vector<BarySegment>>> out(ns);
  bool anySharp = false;
  for (const PointLight& l : scene.lights) anySharp = anySharp || maxComponent(l.intensity) > 0.0f;
  if (!anySharp) return out;
  // Edges of every shape with their (one or two) faces, by vertex indices: an edge
  // between vertices split for normals or uvs is a boundary edge, so a silhouette (an
  // extra constraint only refines the mesh). Of three or more faces, the first two count.
  struct Edge {
    uint32_t shape, a, b;
    int32_t f0 = -1, f1 = -1;
  };
  std::vector<Edge> edges;
  for (uint32_t u = 0; u < ns; ++u) {
    const PreparedShape& sh = scene.shapes[u];
    const ShapeEdges se = buildShapeEdges(sh, EdgeMatch::Index);
    for (const ShapeEdges::Edge& e : se.edges) {
      const uint32_t t = e.first / 3, k = e.first % 3;
      edges.push_back({u, sh.indices[t][k], sh.indices[t][(k + 1) % 3], static_cast<int32_t>(t),
                       e.second == ShapeEdges::kNone ? -1 : static_cast<int32_t>(e.second / 3)});
    }
  }
  size_t receivers = 0;
  for (size_t s = 0; s < ns; ++s)
    if (s < wanted.size() && wanted[s]) receivers += scene.shapes[s].indices.size();
  for (size_t s = 0; s < ns; ++s)
    if (s < wanted.size() && wanted[s]) out[s].resize(scene.shapes[s].indices.size());
  for (const PointLight& lamp : scene.lights) {
    if (!(maxComponent(lamp.intensity) > 0.0f)) continue;
    const bool directional = lamp.type == LightType::Directional;
    const glm::dvec3 L(lamp.position), D(lamp.direction);
    // Silhouette edges from this lamp.
    std::vector<std::array<glm::dvec3, 2>> sil;
    std::vector<uint32_t> silShape;
    for (const Edge& e : edges) {
      const PreparedShape& sh = scene.shapes[e.shape];
      auto facing = [&](int32_t f) {
        const glm::dvec3 n(sh.faceNormals[static_cast<size_t>(f)]);
        const glm::dvec3 p(sh.positions[sh.indices[static_cast<size_t>(f)].x]);
        return (directional ? -glm::dot(n, D) : glm::dot(n, L - p)) > 0.0;
      };
      if (e.f1 >= 0 && facing(e.f0) == facing(e.f1)) continue;
      sil.push_back({glm::dvec3(sh.positions[e.a]), glm::dvec3(sh.positions[e.b])});
      silShape.push_back(e.shape);
    }
    if (sil.empty() || double(sil.size()) * double(receivers) > maxWork) continue;
    for (size_t s = 0; s < ns; ++s) {
      if (s >= wanted.size() || !wanted[s]) continue;
      const PreparedShape& sh = scene.shapes[s];
      for (uint32_t t = 0; t < sh.indices.size(); ++t) {
        const glm::dvec3 a(sh.positions[sh.indices[t].x]), e1 = glm::dvec3(sh.positions[sh.indices[t].y]) - a,
                                                           e2 = glm::dvec3(sh.positions[sh.indices[t].z]) - a;
        glm::dvec3 n = glm::cross(e1, e2);
        const double nl = glm::length(n);
        if (!(nl > 0.0) || !std::isfinite(nl)) continue;
        n /= nl;
        // Orient the plane's normal toward the lamp; dL: the lamp's height above it.
        double dL = directional ? -glm::dot(n, D) : glm::dot(n, L - a);
        if (dL == 0.0) continue;
        if (dL < 0.0) n = -n, dL = -dL;
        const double a11 = glm::dot(e1, e1), a12 = glm::dot(e1, e2), a22 = glm::dot(e2, e2);
        const double det = a11 * a22 - a12 * a12;
        const double size = std::sqrt(std::max({a11, a22, glm::dot(e2 - e1, e2 - e1)}));
        const double eps = 1e-6 * size;
        auto project = [&](const glm::dvec3& q) {
          const double d = glm::dot(n, q - a);
          const glm::dvec3 x = directional ? q - D * (d / glm::dot(n, D)) : L + (q - L) * (dL / (dL - d));
          const glm::dvec3 v = x - a;
          const double r1 = glm::dot(e1, v), r2 = glm::dot(e2, v);
          return glm::dvec2((a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det);
        };
        for (size_t c = 0; c < sil.size(); ++c) {
          if (silShape[c] == s) continue;  // a shape's own shadow on itself: not here
          const glm::dvec3 q0 = sil[c][0], q1 = sil[c][1];
          const double d0 = glm::dot(n, q0 - a), d1 = glm::dot(n, q1 - a);
          // Keep the part strictly between the plane and the lamp: eps < d < dL - eps.
          double t0 = 0.0, t1 = 1.0;
          auto clipAbove = [&](double lo, bool greater) {  // d(t) > lo (greater) or d(t) < lo
            const double f0 = greater ? d0 - lo : lo - d0, f1 = greater ? d1 - lo : lo - d1;
            if (f0 <= 0.0 && f1 <= 0.0) return false;
            if (f0 < 0.0) t0 = std::max(t0, f0 / (f0 - f1));
            if (f1 < 0.0) t1 = std::min(t1, f0 / (f0 - f1));
            return t0 < t1;
          };
          if (!clipAbove(eps, true)) continue;
          if (!directional && !clipAbove(dL * (1.0 - 1e-6), false)) continue;
          glm::dvec2 b0 = project(q0 + t0 * (q1 - q0)), b1 = project(q0 + t1 * (q1 - q0));
          if (!(std::isfinite(b0.x) && std::isfinite(b0.y) && std::isfinite(b1.x) && std::isfinite(b1.y)))
            continue;
          if (!clipToTriangle(b0, b1)) continue;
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
    const Cdt::Vertex_handle v0 = vertexOf(toPlane(glm::dvec2(s[0]))),
                             v1 = vertexOf(toPlane(glm::dvec2(s[1])));
    if (v0 != v1) cdt.insert_constraint(v0, v1);
  }
  // Faces inside the triangle: its edges are constraints, so no face straddles them and
  // the centroid decides. (A nesting-level flood fill across constrained edges assumes
  // closed constraint polygons; a dangling one, a shadow edge ending inside the
  // triangle, flipped the level and dropped the faces beyond it.)
  const double minArea = 1e-10 * 0.5 * std::abs(det);
  std::vector<std::array<Vec2, 3>> out;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    const Point& q0 = f->vertex(0)->point();
    const Point& q1 = f->vertex(1)->point();
    const Point& q2 = f->vertex(2)->point();
    const Point cq((q0.x() + q1.x() + q2.x()) / 3.0, (q0.y() + q1.y() + q2.y()) / 3.0);
    const double cb1 = (cq.x() * E2.y - E2.x * cq.y()) / det, cb2 = (E1.x * cq.y() - cq.x() * E1.y) / det;
    if (cb1 < 0.0 || cb2 < 0.0 || cb1 + cb2 > 1.0) continue;  // outside the input triangle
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

uint8_t edgesOnSegments(const std::array<Vec2, 3>& t, const std::vector<BarySegment>& segments, float tol) {
  auto near = [&](const Vec2& q, const BarySegment& s) {
    const glm::dvec2 a(s[0]), d = glm::dvec2(s[1]) - a, v = glm::dvec2(q) - a;
    const double l2 = glm::dot(d, d);
    const double u = l2 > 0.0 ? std::clamp(glm::dot(v, d) / l2, 0.0, 1.0) : 0.0;
    return glm::length(v - u * d) <= tol;
  };
  uint8_t bits = 0;
  for (int k = 0; k < 3; ++k)
    for (const BarySegment& s : segments)
      if (near(t[k], s) && near(t[(k + 1) % 3], s) && glm::length(t[(k + 1) % 3] - t[k]) > 0.0f) {
        bits |= static_cast<uint8_t>(1u << k);
        break;
      }
  return bits;
}

}  // namespace radray
